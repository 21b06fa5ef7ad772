//! The simulator's driver loop: adaptive steps inside one mode, the first event of each step
//! located on its dense output, the mode changed there and the step restarted. Each job of
//! the loop is a small policy of its own: the method (`method`), step-size control
//! (`step_control`), Jacobian reuse (`jacobian`), event location (`events`), stick-slip mode
//! changes (`modes`), the initial state (`initial`), the energy ledger (`ledger`) and the
//! output samples (`sampling`).

use std::time::Instant;

use nalgebra::DVector;

use crate::driveline::system::{RhsWork, System};
use crate::error::{Error, SolverError};
use crate::output::result::{Event, Stats, Trajectory};
use crate::output::sink::{check_output_size, Recorder, Sink};
use crate::solver::events::{self, locate, watches};
use crate::solver::initial::{start, Start};
use crate::solver::jacobian::JacobianReuse;
use crate::solver::ledger::Ledger;
use crate::solver::method::Stepper;
use crate::solver::modes::{apply_event, EventLog};
use crate::solver::sampling::Sampler;
use crate::solver::step_control::{restart_cap, StepControl};

pub use crate::solver::options::{Method, Options, Recorded};

/// Integrate the system from the initial state to `t_end`.
pub fn simulate(sys: &System, opts: &Options) -> Result<Trajectory, Error> {
    check_output_size(sys, opts)?;
    let mut rec = Recorder::new(sys, opts);
    let (stats, events) = run(sys, opts, &mut rec)?;
    Ok(rec.finish(stats, events))
}

/// Integrate, handing every output sample to `sink`; returns the statistics and the event log.
pub(crate) fn run(sys: &System, opts: &Options, sink: &mut dyn Sink) -> Result<(Stats, Vec<Event>), Error> {
    let clock = Instant::now();
    opts.validate()?;
    let mut stepper = Stepper::new(opts.method, sys.dim(), sys.n());
    let Start { mut y, mut mode, mut ops, e0 } = start(sys, opts)?;
    let mut out = Sampler::new(sys, opts, sink, e0);
    let mut ledger = Ledger::new(out.wants_ledger());
    let mut t = 0.0;
    out.emit(t, &y, &mode, &ops, &|| ledger.integrals)?;
    let mut k1 = sys.rhs(t, &y, &mode, &ops);
    if k1.iter().any(|x| !x.is_finite()) {
        return Err(SolverError::NonFinite { t, element: "initial state".into() }.into());
    }
    let mut control = StepControl::new(sys, opts, &y, &k1, stepper.exponent(), stepper.keeps_jacobian());
    let mut jacobian = JacobianReuse::new(sys, stepper.keeps_jacobian());
    let mut log = EventLog::new(opts.t_end);
    let mut stats = Stats::default();
    let mut rhs_work = RhsWork::new(sys);
    let mut probes = events::Scratch::new(sys);
    // The event functions of the current mode; only an event changes the mode.
    let mut list = watches(sys, &mode);

    while t < opts.t_end {
        if stats.steps + stats.rejected_steps >= opts.max_steps {
            return Err(SolverError::TooManySteps { t, max_steps: opts.max_steps }.into());
        }
        let t_stop = control.next_stop(t);
        // A gap of a few ulps left before a stop by rounding is not worth a step.
        if t_stop - t <= 1e-12 * t_stop.abs() {
            t = t_stop;
            if t >= opts.t_end {
                out.reached_end(t, &y, &mode, &ops, &|| ledger.integrals)?;
                break;
            }
            k1 = sys.rhs(t, &y, &mode, &ops);
            continue;
        }
        let (h, mut hit_stop) = control.size(t, t_stop)?;
        let fresh = jacobian.prepare(sys, t, &y, &mode, &ops, h, &mut stepper, &mut stats);
        // Stage times never reach past a source breakpoint: evaluate on its left.
        let t_left = if hit_stop && t_stop < opts.t_end { t_stop.next_down() } else { f64::INFINITY };
        let mut rhs = |tt: f64, yy: &DVector<f64>, out: &mut DVector<f64>| sys.rhs_into(tt.min(t_left), yy, &mode, &ops, out, &mut rhs_work);
        let Some(res) = stepper.step(&mut rhs, t, &y, &k1, h, opts) else {
            stats.rejected_steps += 1;
            // A kept Jacobian gets refreshed and one more try at this h before h shrinks.
            if fresh { control.newton_failed() } else { jacobian.invalidate() }
            continue;
        };
        jacobian.after_step(res.contraction);
        stats.newton_iterations += res.newton_iterations;
        stats.rhs_evaluations += res.rhs_evaluations;
        if !(res.error <= 1.0) || res.y1.iter().any(|x| !x.is_finite()) {
            stats.rejected_steps += 1;
            control.rejected(res.error);
            continue;
        }
        let t_full = if hit_stop { t_stop } else { t + h };
        let y1 = res.y1;
        let mut f1 = DVector::zeros(sys.dim());
        if stepper.uses_end_slopes() {
            rhs(t_full, &y1, &mut f1);
            stats.rhs_evaluations += 1;
        }
        let dense = |s: f64, out: &mut DVector<f64>| stepper.dense(&y, &k1, &y1, &f1, h, s, out);

        // The step ends at its first event, if it has one.
        let end = (t_full.min(t_left), rhs_work.forces());
        let event = locate(sys, t, h, t_full, &y1, end, &mode, &ops, &list, &dense, &mut probes);
        let s_end = event.map_or(1.0, |(s, _)| s);
        // The state at the step's end: at its event, or the step's own y1.
        let (t1, y_event) = match event {
            Some((s, _)) => {
                hit_stop = false;
                let mut ye = DVector::zeros(sys.dim());
                dense(s, &mut ye);
                (t + s * h, Some(ye))
            }
            None => (t_full, None),
        };
        let y_new = y_event.as_ref().unwrap_or(&y1);
        let quad = ledger.over_step(sys, t, h, s_end, &y, y_new, t_left, &mode, &dense);
        out.step(t, h, t1, y_new, &mode, &ops, &dense, &quad)?;
        ledger.advance(&quad);
        jacobian.accepted();
        stats.steps += 1;
        t = t1;
        y = y_event.unwrap_or(y1);

        let mut restart = None;
        if let Some((_, i)) = event {
            stats.events += 1;
            let slope_before = sys.rhs(t, &y, &mode, &ops);
            let applied = apply_event(sys, t, &mut y, &mut mode, &mut ops, list[i])?;
            ledger.event(applied.loss);
            log.record(t, applied.changes)?;
            list = watches(sys, &mode);
            k1 = sys.rhs(t, &y, &mode, &ops);
            stats.rhs_evaluations += 2;
            jacobian.invalidate();
            restart = Some(restart_cap(&slope_before, &k1, &y, opts, t));
        } else if hit_stop {
            // Past a source breakpoint the law (and so the Jacobian) changes.
            k1 = sys.rhs(t, &y, &mode, &ops);
            stats.rhs_evaluations += 1;
            jacobian.invalidate();
        } else {
            k1 = f1;
        }
        control.accepted(res.error, hit_stop, restart);
    }
    out.finish(&y, &mode, &ops, &|| ledger.integrals)?;
    stats.wall_time = clock.elapsed().as_secs_f64();
    Ok((stats, log.into_events()))
}

#[cfg(test)]
#[path = "simulate_tests.rs"]
mod tests;
