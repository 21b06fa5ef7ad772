//! Where the output samples of a run go: the state at one output instant (`Sample`), the
//! columns computed from it once for every sink (`Outputs`), the energy ledger, and the two
//! sinks, a trajectory (`Recorder`) and the streaming window metrics of `output::metrics`.

use nalgebra::DVector;

use crate::driveline::system::{Mode, ModeOps, System};
use crate::error::{ModelError, SolverError};
use crate::output::result::{Energy, Event, Stats, Trajectory};
use crate::output::torque::ReactionWork;
use crate::solver::simulate::{Options, Recorded};

/// Largest number of output values (samples × columns) a call may produce.
pub const MAX_OUTPUT_VALUES: f64 = 1e8;

/// The state at one output instant, as the simulator hands it to a `Sink`.
pub(crate) struct Sample<'a> {
    pub t: f64,
    pub y: &'a DVector<f64>,
    pub mode: &'a Mode,
    pub ops: &'a ModeOps,
    /// Source work, viscous and friction dissipation since t = 0, evaluated only by the
    /// sinks that record the energy ledger (the quadrature costs three force evaluations).
    pub integrals: &'a dyn Fn() -> [f64; 3],
    /// Stored energy at t = 0, for the ledger's residual.
    pub e0: f64,
}

/// Which output columns a sink reads beyond the node speeds (which every sink gets).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Columns {
    pub angle: bool,
    /// Node accelerations (a force evaluation).
    pub accel: bool,
    /// Damper wind-up, torque and limiter slip.
    pub dampers: bool,
    /// The friction couplings' torques.
    pub friction: bool,
    /// The sources' torques (a force evaluation).
    pub sources: bool,
}

impl Columns {
    pub(crate) const NONE: Columns = Columns { angle: false, accel: false, dampers: false, friction: false, sources: false };

    /// Whether any column beyond the node speeds is read (`Outputs::derived` has nothing to do
    /// otherwise).
    fn beyond_speeds(self) -> bool {
        self.angle || self.accel || self.dampers || self.friction || self.sources
    }

    /// The columns a trajectory of these groups needs: the element torques are computed from
    /// all of them.
    pub(crate) fn of(r: Recorded) -> Columns {
        let all = r.torques;
        Columns { angle: r.angle || all, accel: r.accel || all, dampers: r.dampers || all, friction: r.friction || all, sources: r.source_torque || all }
    }
}

/// Everything recorded at one output instant, computed in one place so trajectories and
/// streamed metrics see the same numbers, and checked finite there. One per sink, kept across
/// the samples of a run: `evaluate` writes the columns the sink reads into these buffers.
pub(crate) struct Outputs {
    columns: Columns,
    pub angle: DVector<f64>,
    pub speed: DVector<f64>,
    pub accel: DVector<f64>,
    pub damper_angle: Vec<f64>,
    pub damper_torque: Vec<f64>,
    /// Each damper's spring and viscous torque (its torque without the friction elements'),
    /// which the element torques' force balance reads.
    pub damper_elastic: Vec<f64>,
    pub limiter_slip: Vec<f64>,
    pub friction_torque: Vec<f64>,
    /// Torque the sources put on each node (summed per node).
    pub source_torque: Vec<f64>,
    /// Each source's torque, in `System::sources` order.
    pub each_source: Vec<f64>,
    /// The reduced accelerations.
    reduced_accel: DVector<f64>,
    /// The stuck couplings' torques.
    stuck_tau: DVector<f64>,
    forces: DVector<f64>,
    scratch: DVector<f64>,
}

impl Outputs {
    pub(crate) fn new(sys: &System, columns: Columns) -> Self {
        let (n, nodes, dampers) = (sys.n(), sys.node_names.len(), sys.dampers.len());
        Outputs {
            columns,
            angle: DVector::zeros(nodes),
            speed: DVector::zeros(nodes),
            accel: DVector::zeros(nodes),
            damper_angle: vec![0.0; dampers],
            damper_torque: vec![0.0; dampers],
            damper_elastic: vec![0.0; dampers],
            limiter_slip: vec![0.0; dampers],
            friction_torque: vec![0.0; sys.couplings.len()],
            source_torque: vec![0.0; nodes],
            each_source: vec![0.0; sys.sources.len()],
            reduced_accel: DVector::zeros(n),
            stuck_tau: DVector::zeros(0),
            forces: DVector::zeros(n),
            scratch: DVector::zeros(n),
        }
    }

    /// The outputs at a sample. A state or force beyond the range of f64 is a failure in
    /// time, named by the node, damper or coupling, never a NaN in a result.
    pub(crate) fn evaluate(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError> {
        self.speeds(sys, s)?;
        self.derived(sys, s)
    }

    /// The node speeds alone (what the metrics' crossings read at every sample), checked finite.
    pub(crate) fn speeds(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError> {
        let n = sys.n();
        sys.nodes_into(&s.y.as_slice()[n..2 * n], self.speed.as_mut_slice());
        match self.speed.as_slice().iter().position(|x| !x.is_finite()) {
            Some(i) => Err(SolverError::NonFinite { t: s.t, element: sys.node_names[i].clone() }),
            None => Ok(()),
        }
    }

    /// Every other column the sink reads, after `speeds` at the same sample.
    pub(crate) fn derived(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError> {
        let c = self.columns;
        if !c.beyond_speeds() {
            return Ok(());
        }
        let n = sys.n();
        let p = s.y.rows(0, n);
        let v = s.y.rows(n, n);
        // The forces (and with them the sources' torques) only where a column needs them; a
        // stuck coupling's torque comes from them too.
        let stuck = (c.dampers || c.friction) && !s.ops.stuck.is_empty();
        if c.accel || c.sources || stuck {
            sys.forces_and_sources_into(s.t, s.y, s.mode, &mut self.forces, &mut self.scratch, &mut self.each_source);
        }
        if c.accel {
            s.ops.accel_into(self.forces.as_slice(), self.reduced_accel.as_mut_slice());
            sys.nodes_into(self.reduced_accel.as_slice(), self.accel.as_mut_slice());
        }
        if stuck {
            sys.stuck_torques_into(s.t, s.mode, s.ops, &self.forces, &mut self.stuck_tau);
        }
        if c.friction {
            for (j, x) in self.friction_torque.iter_mut().enumerate() {
                *x = -sys.coupling_torque(j, s.mode, s.ops, &self.stuck_tau, s.t);
            }
        }
        if c.dampers {
            for (d, part) in sys.dampers.iter().enumerate() {
                let theta = part.g.dot(&p);
                let rate = part.g.dot(&v);
                let seg = &part.law.segments[s.mode.segment[d]];
                let friction = match part.hysteresis {
                    None => 0.0,
                    Some(j) if c.friction => self.friction_torque[j],
                    Some(j) => -sys.coupling_torque(j, s.mode, s.ops, &self.stuck_tau, s.t),
                };
                let elastic = seg.spring_torque(theta) + part.law.viscous * rate;
                self.damper_angle[d] = theta;
                self.damper_elastic[d] = elastic;
                self.damper_torque[d] = elastic + friction;
                self.limiter_slip[d] = part.limiter.map_or(0.0, |l| sys.couplings[l].g.dot(&p));
            }
        }
        if c.angle {
            sys.nodes_into(&s.y.as_slice()[..n], self.angle.as_mut_slice());
        }
        if c.sources {
            clear(&mut self.source_torque);
            for (part, &tau) in sys.sources.iter().zip(&self.each_source) {
                self.source_torque[part.node] += tau;
            }
        }
        self.check_finite(sys, s.t)
    }

    /// The columns `derived` wrote, checked finite in one pass; names are looked up only for a
    /// value that is not (a clone per sample cost more than the rest of the outputs).
    fn check_finite(&self, sys: &System, t: f64) -> Result<(), SolverError> {
        fn pick(wanted: bool, col: &[f64]) -> &[f64] {
            if wanted { col } else { &[] }
        }
        let c = self.columns;
        let columns: [&[f64]; 7] = [
            pick(c.angle, self.angle.as_slice()),
            pick(c.accel, self.accel.as_slice()),
            pick(c.dampers, &self.damper_angle),
            pick(c.dampers, &self.damper_torque),
            pick(c.dampers, &self.limiter_slip),
            pick(c.friction, &self.friction_torque),
            pick(c.sources, &self.source_torque),
        ];
        if columns.iter().all(|col| col.iter().all(|x| x.is_finite())) {
            return Ok(());
        }
        let node = |i: usize| sys.node_names[i].clone();
        let damper = |i: usize| sys.dampers[i].name.clone();
        let coupling = |i: usize| sys.couplings[i].name.clone();
        let names: [&dyn Fn(usize) -> String; 7] = [&node, &node, &damper, &damper, &damper, &coupling, &node];
        match columns.iter().enumerate().find_map(|(k, col)| col.iter().position(|x| !x.is_finite()).map(|i| (k, i))) {
            Some((k, i)) => Err(SolverError::NonFinite { t, element: names[k](i) }),
            None => Ok(()),
        }
    }
}

/// x = 0, at a constant length: a few stores, not a call to memset.
pub(crate) fn clear(x: &mut [f64]) {
    at_constant_size!(x.len(), |m| x[..m].fill(0.0));
}

/// The energy ledger at a sample: kinetic, potential, source work, viscous and friction
/// dissipation, residual [J], checked finite.
/// `work` (length n) is scratch.
pub(crate) fn ledger(sys: &System, s: &Sample<'_>, work: &mut DVector<f64>) -> Result<[f64; 6], SolverError> {
    let ke = sys.kinetic_energy_with(s.y, work);
    let pe = sys.potential_energy_with(s.y, s.mode, work);
    let [source, viscous, dissipated] = (s.integrals)();
    let energy = [ke, pe, source, viscous, dissipated, ke + pe - s.e0 - source + viscous + dissipated];
    if energy.iter().any(|x| !x.is_finite()) {
        return Err(SolverError::NonFinite { t: s.t, element: "energy ledger".into() });
    }
    Ok(energy)
}

/// Where the output samples of a run go: a trajectory, or metrics that stream.
pub(crate) trait Sink {
    fn sample(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError>;
    /// Whether the sink reads `Sample::integrals`.
    fn wants_ledger(&self) -> bool;
}

/// A sink that keeps every sample of the groups the options record: the trajectory
/// `simulate` returns.
pub(crate) struct Recorder {
    /// The samples so far; `traj.recorded` says which groups it keeps.
    traj: Trajectory,
    out: Outputs,
    torque: Vec<f64>,
    reactions: ReactionWork,
}

impl Recorder {
    /// A recorder for a run with these options, its columns reserved for the samples of a
    /// uniform grid (no reallocation as they grow); a group not recorded stays empty.
    pub(crate) fn new(sys: &System, opts: &Options) -> Self {
        let r = opts.record;
        let k = expected_samples(sys, opts);
        let column = |on: bool, width: usize| Vec::with_capacity(if on { k * width } else { 0 });
        let (nodes, dampers, couplings) = (sys.node_names.len(), sys.dampers.len(), sys.couplings.len());
        let energy = || column(r.energy, 1);
        Recorder {
            traj: Trajectory {
                node_names: sys.node_names.clone(),
                damper_names: sys.dampers.iter().map(|d| d.name.clone()).collect(),
                friction_names: sys.couplings.iter().map(|c| c.name.clone()).collect(),
                torque_names: sys.torques.names.clone(),
                recorded: r,
                t: column(true, 1),
                angle: column(r.angle, nodes),
                speed: column(r.speed, nodes),
                accel: column(r.accel, nodes),
                damper_angle: column(r.dampers, dampers),
                damper_torque: column(r.dampers, dampers),
                limiter_slip: column(r.dampers, dampers),
                friction_state: Vec::with_capacity(if r.friction { k * couplings } else { 0 }),
                friction_torque: column(r.friction, couplings),
                source_torque: column(r.source_torque, nodes),
                torque: column(r.torques, sys.torques.names.len()),
                energy: Energy { kinetic: energy(), potential: energy(), viscous: energy(), friction: energy(), source: energy(), residual: energy() },
                ..Default::default()
            },
            out: Outputs::new(sys, Columns::of(r)),
            torque: vec![0.0; sys.torques.names.len()],
            reactions: ReactionWork::new(&sys.torques),
        }
    }

    pub(crate) fn finish(mut self, stats: Stats, events: Vec<Event>) -> Trajectory {
        self.traj.stats = stats;
        self.traj.events = events;
        self.traj
    }
}

impl Sink for Recorder {
    fn wants_ledger(&self) -> bool {
        self.traj.recorded.energy
    }

    fn sample(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError> {
        let r = self.traj.recorded;
        self.out.evaluate(sys, s)?;
        let energy = if r.energy { Some(ledger(sys, s, &mut self.out.scratch)?) } else { None };
        let out = &self.out;
        if r.torques {
            sys.torques.evaluate(sys, out, &mut self.reactions, &mut self.torque);
            if let Some(i) = self.torque.iter().position(|x| !x.is_finite()) {
                return Err(SolverError::NonFinite { t: s.t, element: sys.torques.names[i].clone() });
            }
        }
        let tr = &mut self.traj;
        tr.t.push(s.t);
        let keep = |on: bool, column: &mut Vec<f64>, x: &[f64]| {
            if on {
                column.extend_from_slice(x);
            }
        };
        keep(r.angle, &mut tr.angle, out.angle.as_slice());
        keep(r.speed, &mut tr.speed, out.speed.as_slice());
        keep(r.accel, &mut tr.accel, out.accel.as_slice());
        keep(r.dampers, &mut tr.damper_angle, &out.damper_angle);
        keep(r.dampers, &mut tr.damper_torque, &out.damper_torque);
        keep(r.dampers, &mut tr.limiter_slip, &out.limiter_slip);
        if r.friction {
            tr.friction_state.extend(s.mode.slip.iter().map(|x| x.code()));
        }
        keep(r.friction, &mut tr.friction_torque, &out.friction_torque);
        keep(r.source_torque, &mut tr.source_torque, &out.source_torque);
        keep(r.torques, &mut tr.torque, &self.torque);
        if let Some(energy) = energy {
            let en = &mut tr.energy;
            for (column, x) in [&mut en.kinetic, &mut en.potential, &mut en.source, &mut en.viscous, &mut en.friction, &mut en.residual].into_iter().zip(energy) {
                column.push(x);
            }
        }
        Ok(())
    }
}

/// Values per sample of a trajectory of the groups recorded.
pub(crate) fn output_columns(sys: &System, r: Recorded) -> usize {
    let (nodes, dampers, couplings) = (sys.node_names.len(), sys.dampers.len(), sys.couplings.len());
    let widths = [
        (r.angle, nodes),
        (r.speed, nodes),
        (r.accel, nodes),
        (r.dampers, 3 * dampers),
        (r.friction, 2 * couplings),
        (r.source_torque, nodes),
        (r.torques, sys.torques.names.len()),
        (r.energy, 6),
    ];
    1 + widths.iter().filter(|(on, _)| *on).map(|(_, w)| w).sum::<usize>()
}

/// How many samples the uniform grid of the options holds (at most one more), 0 when there is
/// no grid or the options are not valid (they are checked later).
pub(crate) fn expected_samples(sys: &System, opts: &Options) -> usize {
    match opts.sample_rate {
        Some(rate) if rate > 0.0 && opts.t_end > 0.0 => {
            let k = (opts.t_end * rate).floor() + 2.0;
            if k * output_columns(sys, opts.record) as f64 <= MAX_OUTPUT_VALUES { k as usize } else { 0 }
        }
        _ => 0,
    }
}

/// Refuse a trajectory too large to keep in memory (options not yet validated pass here).
pub(crate) fn check_output_size(sys: &System, opts: &Options) -> Result<(), ModelError> {
    let columns = output_columns(sys, opts.record);
    if let Some(rate) = opts.sample_rate {
        let values = (opts.t_end * rate + 1.0) * columns as f64;
        if values > MAX_OUTPUT_VALUES {
            return Err(ModelError::Invalid {
                element: "options".into(),
                parameter: "sample_rate".into(),
                reason: format!("{rate} Hz over t_end = {} s gives {values:.3e} output values (> {MAX_OUTPUT_VALUES:e}); lower sample_rate or t_end, or record fewer outputs", opts.t_end),
            });
        }
    }
    Ok(())
}

/// The last instant of the uniform output grid at `rate` up to `t_end` (what `run` emits last).
pub(crate) fn last_sample_time(t_end: f64, rate: f64) -> f64 {
    let mut k = (t_end * rate).floor().max(0.0);
    while on_grid((k + 1.0) / rate, t_end) {
        k += 1.0;
    }
    while k > 0.0 && !on_grid(k / rate, t_end) {
        k -= 1.0;
    }
    k / rate
}

/// Whether a grid instant lies within the run (t_end, up to its rounding).
pub(crate) fn on_grid(ts: f64, t_end: f64) -> bool {
    ts <= t_end * (1.0 + 1e-12)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::simulate::simulate;
    use crate::test_models::two_inertias;

    /// A recorder of some groups keeps exactly those, each the full run's column bit for bit,
    /// and the run's steps and events are the full run's.
    #[test]
    fn a_recorder_keeps_only_the_groups_selected() {
        let sys = two_inertias().compile().unwrap();
        let opts = Options { t_end: 0.3, sample_rate: Some(5000.0), record: Recorded::ALL, ..Default::default() };
        let full = simulate(&sys, &opts).unwrap();
        let record = Recorded { speed: true, dampers: true, energy: true, ..Recorded::NONE };
        let some = simulate(&sys, &Options { record, ..opts.clone() }).unwrap();
        assert!(full.stats.events > 0);
        assert_eq!((some.recorded, some.recorded.names()), (record, vec!["speed", "dampers", "energy"]));
        assert_eq!((&some.t, &some.events), (&full.t, &full.events));
        assert_eq!((some.stats.steps, some.stats.rhs_evaluations, some.stats.jacobian_evaluations), (full.stats.steps, full.stats.rhs_evaluations, full.stats.jacobian_evaluations));
        assert_eq!((&some.speed, &some.damper_angle, &some.damper_torque, &some.limiter_slip), (&full.speed, &full.damper_angle, &full.damper_torque, &full.limiter_slip));
        assert_eq!(some.energy, full.energy);
        let empty = [&some.angle, &some.accel, &some.friction_torque, &some.source_torque, &some.torque];
        assert!(empty.iter().all(|c| c.is_empty()) && some.friction_state.is_empty(), "unrecorded groups stay empty");
        // element torques alone are the full run's, from the columns computed for them
        let torques = simulate(&sys, &Options { record: Recorded { torques: true, ..Recorded::NONE }, ..opts.clone() }).unwrap();
        assert_eq!((&torques.torque, torques.speed.len(), torques.energy.kinetic.len()), (&full.torque, 0, 0));
    }

    /// The node accelerations over the nonzero entries of each mode's accel, through changes of
    /// the stuck set and back, are those of the dense product accel·f bit for bit.
    #[test]
    fn sample_accelerations_follow_the_stuck_set_bit_for_bit() {
        use crate::driveline::system::{Mode, Play, Slip};

        let m = crate::test_models::braked_planetary();
        let sys = m.compile().unwrap();
        let mut y = DVector::zeros(sys.dim());
        for i in 0..sys.n() {
            y[i] = 0.01 * (i as f64 + 1.0);
            y[sys.n() + i] = -0.3 * i as f64;
        }
        let mode = |brake: Slip, damper: Slip| Mode { slip: vec![brake, damper], segment: vec![0], play: vec![vec![Play::Engaged]] };
        let modes = [mode(Slip::Stuck, Slip::Forward), mode(Slip::Forward, Slip::Backward), mode(Slip::Stuck, Slip::Stuck), mode(Slip::Stuck, Slip::Forward)];
        let mut out = Outputs::new(&sys, Columns::of(Recorded::ALL));
        let mut dense = vec![0.0; sys.node_names.len()];
        for mode in &modes {
            let ops = sys.mode_ops(mode);
            let s = Sample { t: 0.1, y: &y, mode, ops: &ops, integrals: &|| [0.0; 3], e0: 0.0 };
            out.evaluate(&sys, &s).unwrap();
            sys.nodes_into((&ops.accel * sys.forces(0.1, &y, mode)).as_slice(), &mut dense);
            let bits = |x: &[f64]| x.iter().map(|v| v.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(out.accel.as_slice()), bits(&dense), "{:?}", mode.slip);
            assert!(out.accel.iter().any(|&a| a != 0.0));
        }
    }

    /// The size limit counts the recorded columns only: t and the speeds of two nodes are 3
    /// values a sample, everything 4·2 + 3 + 2·1 + 2 + 7 = 22 (two nodes, one damper, its
    /// hysteresis coupling, the damper's and the load's torques, t and the ledger).
    #[test]
    fn the_output_size_counts_the_recorded_columns() {
        let sys = two_inertias().compile().unwrap();
        assert_eq!((sys.node_names.len(), sys.dampers.len(), sys.couplings.len(), sys.torques.names.len()), (2, 1, 1, 2));
        let speeds = Recorded { speed: true, ..Recorded::NONE };
        assert_eq!((output_columns(&sys, Recorded::ALL), output_columns(&sys, speeds), output_columns(&sys, Recorded::NONE)), (22, 3, 1));
        // 1e7 samples: 2.2e8 values in all, 3e7 with speeds only
        let opts = Options { t_end: 10.0, sample_rate: Some(1e6), ..Default::default() };
        assert!(check_output_size(&sys, &opts).is_err());
        assert!(check_output_size(&sys, &Options { record: speeds, ..opts }).is_ok());
    }

    #[test]
    fn groups_are_read_by_name_once_each() {
        assert_eq!(Recorded::from_names(&Recorded::NAMES).unwrap(), Recorded::ALL);
        assert_eq!(Recorded::from_names::<&str>(&[]).unwrap(), Recorded::NONE);
        assert_eq!(Recorded::from_names(&["accel", "speed"]).unwrap(), Recorded { accel: true, speed: true, ..Recorded::NONE });
        for (names, why) in [(&["speed", "sped"][..], "\"sped\" is not an output group; known: angle, speed"), (&["speed", "speed"][..], "\"speed\" is named twice")] {
            let e = Recorded::from_names(names).unwrap_err();
            assert_eq!((e.fields().element.as_deref(), e.fields().parameter.as_deref()), (Some("options"), Some("outputs")));
            assert!(e.to_string().contains(why), "{e}");
        }
    }
}
