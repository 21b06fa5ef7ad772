//! Metrics of a run accumulated sample by sample, so a sweep keeps no trajectory: per
//! evaluation window and per signal, the mean, the extremes and the RMS of the fluctuation
//! about the window mean (Welford's one-pass update). The windows are declarative: their
//! edges are fixed times, the end of the run, or the first time a node's speed reaches a
//! level after another edge, found in the run itself as the samples arrive. A finished run
//! (`Record`) is evaluated by feeding its samples through the same code (`evaluate`), so a
//! batch and a kept trajectory give the same instants and numbers.

use nalgebra::DVector;

use crate::error::{finite, non_negative, ModelError, SolverError};
use crate::output::sink::{last_sample_time, Columns, Outputs, Sample, Sink};
use crate::solver::simulate::Options;
use crate::driveline::system::{Mode, ModeOps, System};

/// One edge of an evaluation window.
#[derive(Debug, Clone, PartialEq)]
pub enum Edge {
    /// A fixed instant [s].
    Time(f64),
    /// The last output instant minus `before` [s].
    End { before: f64 },
    /// The first output instant at or after `after` (the first sample when `None`) where the
    /// speed of `node` is at or above `level` [rad/s]; when the sample before it was below the
    /// level, the instant is interpolated linearly between the two.
    Crossing { node: String, level: f64, after: Option<Box<Edge>> },
}

impl Edge {
    fn describe(&self) -> String {
        match self {
            Edge::Time(t) => format!("t = {t} s"),
            Edge::End { before } => format!("the end of the run minus {before} s"),
            Edge::Crossing { node, level, after } => {
                let from = after.as_ref().map_or(String::new(), |a| format!(" after {}", a.describe()));
                format!("the first time the speed of {node:?} reaches {level} rad/s{from}")
            }
        }
    }
}

/// A named evaluation window: the samples with start <= t <= end. `after`, if given, is an
/// edge the window must not start before (an idle window of fixed length, after idle speed).
#[derive(Debug, Clone, PartialEq)]
pub struct WindowSpec {
    pub name: String,
    pub start: Edge,
    pub end: Edge,
    pub after: Option<Edge>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Quantity {
    /// Node speed [rad/s].
    Speed,
    /// Node angular acceleration [rad/s²].
    Accel,
    /// Damper wind-up angle [rad].
    DamperAngle,
    /// Damper torque [N m].
    DamperTorque,
}

/// A signal to summarize: a quantity of a named node or damper.
#[derive(Debug, Clone, PartialEq)]
pub struct Signal {
    pub quantity: Quantity,
    pub element: String,
}

/// What to measure in a run: every signal in every window.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct MetricSpec {
    pub windows: Vec<WindowSpec>,
    pub signals: Vec<Signal>,
}

/// Summary of one signal over one window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Summary {
    pub mean: f64,
    pub min: f64,
    pub max: f64,
    /// Peak to peak: max − min.
    pub pp: f64,
    /// RMS of the fluctuation about the window mean (the population standard deviation).
    pub rms: f64,
}

/// The metrics of one window: where it lay, how many samples it held, each signal's summary.
#[derive(Debug, Clone, PartialEq)]
pub struct WindowMetrics {
    pub name: String,
    pub t0: f64,
    pub t1: f64,
    pub count: usize,
    pub signals: Vec<Summary>,
}

/// Welford's running means and sums of squared deviations, with the extremes, of a window's
/// signals: one array per statistic, so that one sample updates all signals in one loop over
/// plain arrays (each signal's arithmetic as it would be alone).
#[derive(Debug, Clone)]
struct Running {
    mean: Vec<f64>,
    m2: Vec<f64>,
    min: Vec<f64>,
    max: Vec<f64>,
}

impl Running {
    fn new(signals: usize) -> Self {
        Running { mean: vec![0.0; signals], m2: vec![0.0; signals], min: vec![f64::INFINITY; signals], max: vec![f64::NEG_INFINITY; signals] }
    }

    /// Take the `n`-th sample of every signal, `x`.
    fn push(&mut self, n: usize, x: &[f64]) {
        let n = n as f64;
        let stats = self.mean.iter_mut().zip(&mut self.m2).zip(&mut self.min).zip(&mut self.max);
        for ((((mean, m2), min), max), &x) in stats.zip(x) {
            let delta = x - *mean;
            *mean += delta / n;
            *m2 += delta * (x - *mean);
            *min = min.min(x);
            *max = max.max(x);
        }
    }

    /// The summary of signal `k` over `n` samples.
    fn summary(&self, k: usize, n: usize) -> Summary {
        let (min, max) = (self.min[k], self.max[k]);
        Summary { mean: self.mean[k], min, max, pp: max - min, rms: (self.m2[k] / n as f64).sqrt() }
    }
}

/// An edge as the accumulator tracks it: known, or a crossing still looked for.
#[derive(Debug, Clone, Copy)]
enum EdgeState {
    Known(f64),
    /// Crossing of `level` by the speed of node `node`, after edge number `after` (if any);
    /// `scanning` once samples past that edge are being examined.
    Pending { node: usize, level: f64, after: Option<usize>, scanning: bool },
}

/// Samples kept: the newest, the one an edge may fall on, and the one before that.
const HISTORY: usize = 3;

/// One output sample as far as the metrics need it.
#[derive(Debug, Clone)]
struct Point {
    /// Sample number in the run.
    index: usize,
    t: f64,
    speed: Vec<f64>,
    values: Vec<f64>,
    /// Whether `values` holds the signal values (a sample no window takes has none).
    filled: bool,
}

/// Which sample `Tracker::take` asks the signal values of.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Asked {
    /// The sample being taken.
    Newest,
    /// The one before it, left without values, which a window opening at the newest takes.
    Previous,
}

struct Window {
    start: usize,
    end: usize,
    after: Option<usize>,
    open: bool,
    count: usize,
    running: Running,
}

/// The windows' edges and running summaries, fed one output sample at a time: by the
/// streaming `Accumulator` as a run goes, or by `evaluate` over a finished record.
struct Tracker {
    spec: MetricSpec,
    signals: Vec<(Quantity, usize)>,
    edges: Vec<EdgeState>,
    /// For each edge, its description (for errors) and which window it belongs to.
    edge_names: Vec<(String, String)>,
    windows: Vec<Window>,
    /// The last three samples, newest last: a crossing interpolates against the sample
    /// before it, and an edge found at one sample may fall exactly on the one before (when
    /// interpolation rounds to it). A chain of such ties is not followed further back.
    history: Vec<Point>,
}

/// The streaming accumulator: a `Sink` fed the run's uniform output samples.
pub(crate) struct Accumulator {
    tracker: Tracker,
    /// The output columns the signals read: the node speeds at every sample (the windows'
    /// crossings read them), the rest only at samples a window takes.
    out: Outputs,
    /// The last sample, held while a window whose start is still pending may open at the next
    /// sample and take it.
    held: Held,
}

/// The state of a sample whose signals are not evaluated yet, and the mode it lies in: a
/// window that opens at the next sample takes this one too when it lies inside.
struct Held {
    t: f64,
    y: DVector<f64>,
    /// The mode of the held sample and its maps, copied only when it differs from the one held
    /// before (a mode changes at events, not from sample to sample; its maps are a function of
    /// it, `System::mode_ops`).
    mode: Option<(Mode, ModeOps)>,
}

impl Held {
    fn hold(&mut self, s: &Sample<'_>) {
        self.t = s.t;
        self.y.copy_from(s.y);
        if self.mode.as_ref().is_none_or(|(m, _)| m != s.mode) {
            self.mode = Some((s.mode.clone(), s.ops.clone()));
        }
    }
}

impl Accumulator {
    /// Resolve the spec's names against the system; `End` edges are known from the options.
    pub(crate) fn new(sys: &System, opts: &Options, spec: &MetricSpec) -> Result<Self, ModelError> {
        let rate = opts.sample_rate.ok_or_else(|| ModelError::Invalid {
            element: "metrics".into(),
            parameter: "sample_rate".into(),
            reason: "must be given: metrics are taken on the uniform output grid".into(),
        })?;
        let dampers: Vec<String> = sys.dampers.iter().map(|d| d.name.clone()).collect();
        let tracker = Tracker::new(&sys.node_names, &dampers, last_sample_time(opts.t_end, rate), spec)?;
        let reads = |f: fn(Quantity) -> bool| tracker.signals.iter().any(|&(q, _)| f(q));
        let columns = Columns { accel: reads(|q| q == Quantity::Accel), dampers: reads(|q| matches!(q, Quantity::DamperAngle | Quantity::DamperTorque)), ..Columns::NONE };
        let held = Held { t: f64::NAN, y: DVector::zeros(sys.dim()), mode: None };
        Ok(Accumulator { out: Outputs::new(sys, columns), tracker, held })
    }

    /// The metrics of the whole run, or the first window an edge or a sample is missing from.
    pub(crate) fn finish(&self) -> Result<Vec<WindowMetrics>, ModelError> {
        self.tracker.finish()
    }
}

/// The signals' values at `s` into `p` (the point of that sample, with its node speeds).
fn fill(out: &mut Outputs, sys: &System, s: &Sample<'_>, signals: &[(Quantity, usize)], p: &mut Point) -> Result<(), SolverError> {
    out.derived(sys, s)?;
    p.values.extend(signals.iter().map(|&(q, i)| match q {
        Quantity::Speed => p.speed[i],
        Quantity::Accel => out.accel[i],
        Quantity::DamperAngle => out.damper_angle[i],
        Quantity::DamperTorque => out.damper_torque[i],
    }));
    Ok(())
}

/// A finished run's columns as the metrics read them: row-major, one row per output instant
/// (`speed` and `accel` of `node_names.len()` columns, the damper columns of `damper_names.len()`).
pub struct Record<'a> {
    pub t: &'a [f64],
    pub node_names: &'a [String],
    pub speed: &'a [f64],
    pub accel: &'a [f64],
    pub damper_names: &'a [String],
    pub damper_angle: &'a [f64],
    pub damper_torque: &'a [f64],
}

/// The metrics of a finished run: its samples fed in order through the same code that
/// streams them in a batch, so both give the same instants and the same numbers. `End`
/// edges count from the record's last instant.
pub fn evaluate(rec: &Record<'_>, spec: &MetricSpec) -> Result<Vec<WindowMetrics>, ModelError> {
    let invalid = |parameter: &str, reason: String| ModelError::Invalid { element: "metrics".into(), parameter: parameter.into(), reason };
    let n = rec.t.len();
    let &t_last = rec.t.last().ok_or_else(|| invalid("t", "holds no output instant".into()))?;
    let (nodes, dampers) = (rec.node_names.len(), rec.damper_names.len());
    // Speeds carry the crossings; the other columns are checked where a signal reads them (a
    // run may record speeds only).
    let reads = |q: Quantity| spec.signals.iter().any(|s| s.quantity == q);
    let columns = [
        ("speed", true, rec.speed.len(), nodes),
        ("accel", reads(Quantity::Accel), rec.accel.len(), nodes),
        ("damper_angle", reads(Quantity::DamperAngle), rec.damper_angle.len(), dampers),
        ("damper_torque", reads(Quantity::DamperTorque), rec.damper_torque.len(), dampers),
    ];
    for (name, read, len, cols) in columns {
        if read && len != n * cols {
            return Err(invalid(name, format!("holds {len} values, not {n} instants × {cols} columns")));
        }
    }
    let mut tracker = Tracker::new(rec.node_names, rec.damper_names, t_last, spec)?;
    for (i, &t) in rec.t.iter().enumerate() {
        let mut point = tracker.recycle(nodes);
        point.speed.extend_from_slice(&rec.speed[i * nodes..(i + 1) * nodes]);
        point.values.extend(tracker.signals.iter().map(|&(q, j)| match q {
            Quantity::Speed => rec.speed[i * nodes + j],
            Quantity::Accel => rec.accel[i * nodes + j],
            Quantity::DamperAngle => rec.damper_angle[i * dampers + j],
            Quantity::DamperTorque => rec.damper_torque[i * dampers + j],
        }));
        tracker.insert(t, point);
    }
    tracker.finish()
}

impl Tracker {
    /// Resolve the spec's names against the nodes and dampers; `End` edges count from `t_last`.
    fn new(node_names: &[String], damper_names: &[String], t_last: f64, spec: &MetricSpec) -> Result<Self, ModelError> {
        let mut signals = Vec::with_capacity(spec.signals.len());
        for s in &spec.signals {
            let index = match s.quantity {
                Quantity::Speed | Quantity::Accel => node_index(node_names, "metrics", &s.element)?,
                Quantity::DamperAngle | Quantity::DamperTorque => damper_names.iter().position(|d| *d == s.element).ok_or_else(|| ModelError::Invalid {
                    element: "metrics".into(),
                    parameter: "damper".into(),
                    reason: format!("{:?} is not a damper of the model", s.element),
                })?,
            };
            signals.push((s.quantity, index));
        }
        let mut acc = Tracker { spec: spec.clone(), signals, edges: Vec::new(), edge_names: Vec::new(), windows: Vec::new(), history: Vec::with_capacity(HISTORY) };
        for w in &spec.windows {
            let element = format!("window {:?}", w.name);
            let start = acc.add_edge(node_names, &element, "start", &w.start, t_last)?;
            let end = acc.add_edge(node_names, &element, "end", &w.end, t_last)?;
            let after = match &w.after {
                Some(a) => Some(acc.add_edge(node_names, &element, "after", a, t_last)?),
                None => None,
            };
            acc.windows.push(Window { start, end, after, open: false, count: 0, running: Running::new(spec.signals.len()) });
        }
        Ok(acc)
    }

    /// Flatten an edge (its `after` edges first) and return its index.
    fn add_edge(&mut self, nodes: &[String], element: &str, which: &str, edge: &Edge, t_last: f64) -> Result<usize, ModelError> {
        let state = match edge {
            Edge::Time(t) => EdgeState::Known(finite(element, which, *t)?),
            Edge::End { before } => EdgeState::Known(t_last - non_negative(element, &format!("{which} (end before)"), *before)?),
            Edge::Crossing { node, level, after } => {
                let after = match after {
                    Some(a) => Some(self.add_edge(nodes, element, which, a, t_last)?),
                    None => None,
                };
                EdgeState::Pending { node: node_index(nodes, element, node)?, level: finite(element, &format!("{which} level"), *level)?, after, scanning: false }
            }
        };
        self.edges.push(state);
        self.edge_names.push((element.to_string(), format!("{which}, {}", edge.describe())));
        Ok(self.edges.len() - 1)
    }

    /// Look for pending crossings at the newest sample and, at the first sample where the
    /// edge they follow is known, also at the sample before it (when at or past that edge).
    fn resolve_edges(&mut self) {
        let h = &self.history;
        let newest = h.len() - 1;
        for k in 0..self.edges.len() {
            let EdgeState::Pending { node, level, after, scanning } = self.edges[k] else { continue };
            let from = match after.map(|a| self.edges[a]) {
                None => f64::NEG_INFINITY,
                Some(EdgeState::Known(t)) => t,
                Some(EdgeState::Pending { .. }) => continue,
            };
            let first = if scanning || newest == 0 { newest } else { newest - 1 };
            self.edges[k] = EdgeState::Pending { node, level, after, scanning: true };
            for i in first..=newest {
                let x = h[i].speed[node];
                if h[i].t >= from && x >= level {
                    let t = if h[i].index == 0 || h[i - 1].speed[node] >= level {
                        h[i].t
                    } else {
                        let (t0, x0) = (h[i - 1].t, h[i - 1].speed[node]);
                        t0 + (level - x0) * (h[i].t - t0) / (x - x0)
                    };
                    self.edges[k] = EdgeState::Known(t);
                    break;
                }
            }
        }
    }

    fn feed(&mut self) {
        let newest = self.history.len() - 1;
        for w in &mut self.windows {
            let Some((t0, end)) = span(&self.edges, w) else { continue };
            // a window that opens now takes the previous sample too if it lies inside
            let first = if !w.open && newest > 0 { newest - 1 } else { newest };
            w.open = true;
            for i in first..=newest {
                let p = &self.history[i];
                if p.t >= t0 && p.t <= end {
                    debug_assert!(p.filled && p.values.len() == w.running.mean.len(), "a sample a window takes has its signal values (take)");
                    w.count += 1;
                    w.running.push(w.count, &p.values);
                }
            }
        }
    }

    /// The metrics of the whole run, or the first window an edge or a sample is missing from.
    fn finish(&self) -> Result<Vec<WindowMetrics>, ModelError> {
        let mut out = Vec::with_capacity(self.windows.len());
        for (w, spec) in self.windows.iter().zip(&self.spec.windows) {
            let known = |e: usize| match self.edges[e] {
                EdgeState::Known(t) => Ok(t),
                EdgeState::Pending { .. } => {
                    let (element, what) = &self.edge_names[e];
                    let t_last = self.history.last().map_or(0.0, |p| p.t);
                    Err(ModelError::Invalid { element: element.clone(), parameter: what.clone(), reason: format!("is never reached by the end of the run (t = {t_last} s)") })
                }
            };
            let bounds = [known(w.start)?, known(w.end)?];
            if let Some(a) = w.after {
                let ta = known(a)?;
                if bounds[0] < ta {
                    return Err(ModelError::Invalid {
                        element: format!("window {:?}", spec.name),
                        parameter: format!("start (t = {} s)", bounds[0]),
                        reason: format!("comes before its {} at t = {ta} s", self.edge_names[a].1),
                    });
                }
            }
            if w.count == 0 {
                return Err(ModelError::Invalid {
                    element: format!("window {:?}", spec.name),
                    parameter: format!("[{}, {}] s", bounds[0], bounds[1]),
                    reason: "holds no output sample".into(),
                });
            }
            out.push(WindowMetrics { name: spec.name.clone(), t0: bounds[0], t1: bounds[1], count: w.count, signals: (0..self.spec.signals.len()).map(|k| w.running.summary(k, w.count)).collect() });
        }
        Ok(out)
    }
}

fn node_index(node_names: &[String], element: &str, node: &str) -> Result<usize, ModelError> {
    node_names.iter().position(|n| n == node).ok_or_else(|| ModelError::UnknownNode { element: element.into(), node: node.into() })
}

impl Sink for Accumulator {
    /// The metrics summarize speeds, accelerations and damper quantities, never energies.
    fn wants_ledger(&self) -> bool {
        false
    }

    /// The signals' columns (a force evaluation where they include accelerations) are evaluated
    /// only at the samples a window takes: the node speeds first find the edges this sample
    /// resolves; a window that opens here takes the sample before it too when that lies inside,
    /// so a sample is held (its state and mode kept, unevaluated) while a window's start is
    /// pending, and evaluated at the next sample only if the window opening there takes it.
    /// Before a window's known start and after every known end nothing is evaluated (before the
    /// engine of an engine start first moves, and between idle speed and the idle window).
    fn sample(&mut self, sys: &System, s: &Sample<'_>) -> Result<(), SolverError> {
        self.out.speeds(sys, s)?;
        let mut point = self.tracker.recycle(self.out.speed.len());
        point.speed.extend_from_slice(self.out.speed.as_slice());
        let (out, held) = (&mut self.out, &self.held);
        let hold = self.tracker.take(s.t, point, |asked, signals, p| match asked {
            Asked::Newest => fill(out, sys, s, signals, p),
            Asked::Previous => {
                debug_assert_eq!(held.t, p.t, "the sample asked for is the one held");
                let (mode, ops) = held.mode.as_ref().expect("a held sample keeps its mode");
                fill(out, sys, &Sample { t: held.t, y: &held.y, mode, ops, integrals: &|| [0.0; 3], e0: 0.0 }, signals, p)
            }
        })?;
        if hold {
            self.held.hold(s);
        }
        Ok(())
    }
}

impl Tracker {
    /// An empty point for the next sample of `nodes` speeds: the oldest one's storage once
    /// the history is full.
    fn recycle(&mut self, nodes: usize) -> Point {
        let mut point = if self.history.len() == HISTORY {
            self.history.remove(0)
        } else {
            Point { index: 0, t: 0.0, speed: Vec::with_capacity(nodes), values: Vec::with_capacity(self.signals.len()), filled: false }
        };
        point.speed.clear();
        point.values.clear();
        point.filled = false;
        point
    }

    /// Take one sample at time t, its node speeds and signal values filled in.
    fn insert(&mut self, t: f64, mut point: Point) {
        point.filled = true;
        self.push(t, point);
        self.feed();
    }

    /// Take the sample at t with its node speeds (`point.speed`): find the edges it resolves,
    /// have `fill` write the signal values of each sample a window takes (this one; the one
    /// before, when it was left without values and a window opening here takes it too), then
    /// feed the windows. Returns whether this sample was left without values while a window's
    /// start is pending: that window may open at the next sample and take it, so the caller
    /// keeps what `fill` needs to evaluate it then.
    fn take<E>(&mut self, t: f64, point: Point, mut fill: impl FnMut(Asked, &[(Quantity, usize)], &mut Point) -> Result<(), E>) -> Result<bool, E> {
        self.push(t, point);
        let newest = self.history.len() - 1;
        if newest > 0 && !self.history[newest - 1].filled && self.opening_takes_previous() {
            fill(Asked::Previous, &self.signals, &mut self.history[newest - 1])?;
            self.history[newest - 1].filled = true;
        }
        let hold = if self.takes_newest() {
            fill(Asked::Newest, &self.signals, &mut self.history[newest])?;
            self.history[newest].filled = true;
            false
        } else {
            self.may_open()
        };
        self.feed();
        Ok(hold)
    }

    /// Add a sample with its node speeds and find the edges it resolves.
    fn push(&mut self, t: f64, mut point: Point) {
        point.index = self.history.last().map_or(0, |p| p.index + 1);
        point.t = t;
        self.history.push(point);
        self.resolve_edges();
    }

    /// Whether `feed` will take the newest sample into some window, with the edges found up to
    /// it: a window whose start is known and not later, and whose end is not known and earlier.
    fn takes_newest(&self) -> bool {
        let t = self.history.last().expect("a sample pushed").t;
        self.windows.iter().any(|w| self.inside(w, t))
    }

    /// Whether a window that opens at the newest sample (its start found there) will take the
    /// sample before it too, which it does when that lies inside (`feed`).
    fn opening_takes_previous(&self) -> bool {
        let h = &self.history;
        h.len() > 1 && self.windows.iter().any(|w| !w.open && self.inside(w, h[h.len() - 2].t))
    }

    /// Whether some window's start is still pending with its end not known to lie before the
    /// newest sample: it may open at the next sample and take this one.
    fn may_open(&self) -> bool {
        let t = self.history.last().expect("a sample pushed").t;
        self.windows.iter().any(|w| matches!(self.edges[w.start], EdgeState::Pending { .. }) && !matches!(self.edges[w.end], EdgeState::Known(t1) if t > t1))
    }

    /// Whether window `w` takes a sample at t: its start known at or before t, its end not known
    /// before t (`feed`'s test).
    fn inside(&self, w: &Window, t: f64) -> bool {
        span(&self.edges, w).is_some_and(|(t0, end)| t >= t0 && t <= end)
    }
}

/// A window's start and end as far as they are known: none while its start is pending, an
/// end still pending as infinity.
fn span(edges: &[EdgeState], w: &Window) -> Option<(f64, f64)> {
    let EdgeState::Known(t0) = edges[w.start] else { return None };
    let end = match edges[w.end] {
        EdgeState::Known(t1) => t1,
        EdgeState::Pending { .. } => f64::INFINITY,
    };
    Some((t0, end))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::driveline::model::Model;

    /// An edge found by interpolation that rounds onto the sample before it: the crossing
    /// that follows it and the window it opens take that sample too, as on a whole record.
    #[test]
    fn an_edge_rounding_onto_the_previous_sample_is_honoured() {
        let mut m = Model::new();
        m.inertia("a", 1.0);
        let sys = m.compile().unwrap();
        let below = 1.0 - f64::EPSILON / 2.0;
        // interpolation 1 + (1 - below)·1/(2 - below) rounds to exactly 1
        assert_eq!(1.0 + (1.0 - below) * (2.0 - 1.0) / (2.0 - below), 1.0);
        let a = Edge::Crossing { node: "a".into(), level: 1.0, after: None };
        let b = Edge::Crossing { node: "a".into(), level: 0.5, after: Some(Box::new(a.clone())) };
        let spec = MetricSpec {
            windows: vec![WindowSpec { name: "w".into(), start: a, end: Edge::Time(2.5), after: None }, WindowSpec { name: "v".into(), start: b, end: Edge::Time(2.5), after: None }],
            signals: vec![Signal { quantity: Quantity::Speed, element: "a".into() }],
        };
        let opts = Options { t_end: 3.0, sample_rate: Some(1.0), ..Default::default() };
        let mut acc = Accumulator::new(&sys, &opts, &spec).unwrap().tracker;
        let x = [0.0, below, 2.0, 3.0];
        for (k, &v) in x.iter().enumerate() {
            let mut point = acc.recycle(1);
            point.speed.push(v);
            point.values.push(v);
            acc.insert(k as f64, point);
        }
        let w = acc.finish().unwrap();
        // a at t = 1 exactly (sample 1); b, the first sample at or after a with x >= 0.5, is
        // sample 1 too, interpolated against sample 0
        assert_eq!((w[0].t0, w[0].count, w[0].signals[0].min), (1.0, 2, below));
        assert_eq!(w[1].t0, 0.5 / below);
        assert_eq!(w[1].count, 2);
    }

    /// Feed `speed` (node "a", one sample a second) through `take`, each sample's signal value
    /// its speed: which samples were asked for at their own time, which later (the one before
    /// a window that opens), and which were held.
    fn asked_for(tr: &mut Tracker, speed: &[f64]) -> (Vec<bool>, Vec<bool>, Vec<bool>) {
        let (mut now, mut later, mut held) = (vec![false; speed.len()], vec![false; speed.len()], Vec::new());
        for (k, &v) in speed.iter().enumerate() {
            let mut point = tr.recycle(1);
            point.speed.push(v);
            let hold = tr
                .take(k as f64, point, |asked, _, p| {
                    match asked {
                        Asked::Newest => now[p.index] = true,
                        Asked::Previous => later[p.index] = true,
                    }
                    p.values.push(speed[p.index]);
                    Ok::<(), ()>(())
                })
                .unwrap();
            held.push(hold);
        }
        (now, later, held)
    }

    /// Only the samples a window takes are asked for their signal values: none before a
    /// window's known start or after every known end; while a start is pending a sample is
    /// held, and asked for at the next sample only if the window opening there takes it.
    #[test]
    fn only_samples_a_window_takes_are_asked_for_values() {
        let up = Edge::Crossing { node: "a".into(), level: 2.0, after: None };
        let spec = MetricSpec {
            windows: vec![
                WindowSpec { name: "rise".into(), start: Edge::Time(1.0), end: up.clone(), after: None },
                WindowSpec { name: "tail".into(), start: Edge::End { before: 2.0 }, end: Edge::End { before: 0.0 }, after: Some(up.clone()) },
            ],
            signals: vec![Signal { quantity: Quantity::Speed, element: "a".into() }],
        };
        let speed = [0.0, 0.5, 1.0, 1.5, 2.5, 3.0, 3.0, 3.0, 3.0, 3.0];
        let mut tr = Tracker::new(&["a".into()], &[], 9.0, &spec).unwrap();
        let (now, later, held) = asked_for(&mut tr, &speed);
        // rise: t = 1 up to the crossing at t = 3.5 (found at sample 4); tail: t = 7 … 9
        assert_eq!(now, [false, true, true, true, false, false, false, true, true, true]);
        assert!(!later.contains(&true) && !held.contains(&true));
        let w = tr.finish().unwrap();
        assert_eq!((w[0].t0, w[0].t1, w[0].count), (1.0, 3.5, 3));
        assert_eq!((w[1].t0, w[1].count, w[1].signals[0].mean), (7.0, 3, 3.0));
        // A start still pending: the samples are held, not evaluated, until it is found at
        // sample 4 (t = 3.5), which takes sample 4 on and not sample 3.
        let after = |start: Edge| MetricSpec { windows: vec![WindowSpec { name: "after".into(), start, end: Edge::Time(9.0), after: None }], ..spec.clone() };
        let mut tr = Tracker::new(&["a".into()], &[], 9.0, &after(up)).unwrap();
        let (now, later, held) = asked_for(&mut tr, &speed);
        assert_eq!(now, [false, false, false, false, true, true, true, true, true, true]);
        assert!(!later.contains(&true));
        assert_eq!(held, [true, true, true, true, false, false, false, false, false, false]);
        assert_eq!(tr.finish().unwrap()[0].count, 6);
        // Found at sample 2 by interpolation that rounds onto sample 1 (t = 1): sample 1,
        // held, is asked for then.
        let below = 1.0 - f64::EPSILON / 2.0;
        let mut tr = Tracker::new(&["a".into()], &[], 9.0, &after(Edge::Crossing { node: "a".into(), level: 1.0, after: None })).unwrap();
        let (now, later, held) = asked_for(&mut tr, &[0.0, below, 2.0, 3.0]);
        assert_eq!((now, later, held), (vec![false, false, true, true], vec![false, true, false, false], vec![true, true, false, false]));
        let w = tr.finish().unwrap();
        assert_eq!((w[0].t0, w[0].count, w[0].signals[0].min), (1.0, 3, below));
    }

    use crate::test_models::Xorshift as Rng;

    const LEVELS: [f64; 6] = [-1.0, 0.0, 0.5, 1.0, 2.0, 3.5];

    /// A random edge: a time on or between the samples (t = k / 10), an end offset, or a
    /// crossing of a level, after another edge up to `depth` deep.
    fn random_edge(rng: &mut Rng, depth: usize, n: usize) -> Edge {
        match rng.below(if depth == 0 { 2 } else { 4 }) {
            0 => Edge::Time((rng.below(2 * n + 2) as f64 - 1.0) / 20.0),
            1 => Edge::End { before: rng.below(n / 2 + 2) as f64 / 10.0 },
            _ => {
                let after = if rng.below(2) == 0 { None } else { Some(Box::new(random_edge(rng, depth - 1, n))) };
                Edge::Crossing { node: rng.pick(&["a", "b"]).into(), level: rng.pick(&LEVELS), after }
            }
        }
    }

    /// Random records with random windows (crossings that chain, plateaus at a level, a value
    /// just below a level followed by a jump, so that a crossing rounds onto the sample before
    /// it): the values asked for on demand (`take`, as a run streams them) give exactly the
    /// metrics of the record with every value present (`evaluate`), or the same error.
    #[test]
    fn values_on_demand_give_the_metrics_of_every_value() {
        let mut rng = Rng(0x9e3779b97f4a7c15);
        let names: Vec<String> = vec!["a".into(), "b".into()];
        let dampers: Vec<String> = vec!["d".into()];
        let signals = [(Quantity::Speed, "b"), (Quantity::DamperAngle, "d"), (Quantity::Speed, "a")].map(|(quantity, e)| Signal { quantity, element: e.into() }).to_vec();
        let special = [1.0 - f64::EPSILON / 2.0, 2.0 - f64::EPSILON, 0.5 - f64::EPSILON / 4.0, 1e18, -1e18];
        let (mut ok, mut refused, mut later, mut held, mut skipped) = (0, 0, 0, 0, 0);
        for _ in 0..4000 {
            let n = 2 + rng.below(40);
            let t: Vec<f64> = (0..n).map(|k| k as f64 / 10.0).collect();
            let mut speed = vec![0.0; 2 * n];
            let mut a = rng.pick(&[-1.0, 0.0, 0.5]);
            for k in 0..n {
                a += rng.pick(&[-0.5, 0.0, 0.5, 1.0]);
                let b = if rng.below(6) == 0 { rng.pick(&special) } else { rng.pick(&LEVELS) + rng.pick(&[-0.5, 0.0, 0.0, 0.5]) };
                speed[2 * k] = if rng.below(8) == 0 { rng.pick(&special) } else { a };
                speed[2 * k + 1] = b;
            }
            let angle: Vec<f64> = (0..n).map(|_| rng.next_u64() as f64 / u64::MAX as f64 - 0.5).collect();
            let windows = (0..1 + rng.below(3))
                .map(|i| {
                    let after = if rng.below(3) == 0 { Some(random_edge(&mut rng, 1, n)) } else { None };
                    WindowSpec { name: format!("w{i}"), start: random_edge(&mut rng, 2, n), end: random_edge(&mut rng, 2, n), after }
                })
                .collect();
            let spec = MetricSpec { windows, signals: signals.clone() };
            let rec = Record { t: &t, node_names: &names, speed: &speed, accel: &[], damper_names: &dampers, damper_angle: &angle, damper_torque: &[] };
            let every = evaluate(&rec, &spec);
            let mut tr = Tracker::new(&names, &dampers, t[n - 1], &spec).unwrap();
            let mut asked = vec![false; n];
            for k in 0..n {
                let mut point = tr.recycle(2);
                point.speed.extend_from_slice(&speed[2 * k..2 * k + 2]);
                let hold = tr
                    .take(t[k], point, |how, sig, p| {
                        let i = p.index;
                        assert!(!asked[i], "sample {i} asked for twice");
                        asked[i] = true;
                        later += (how == Asked::Previous) as usize;
                        p.values.extend(sig.iter().map(|&(q, j)| if q == Quantity::DamperAngle { angle[i] } else { speed[2 * i + j] }));
                        Ok::<(), ()>(())
                    })
                    .unwrap();
                held += hold as usize;
            }
            skipped += asked.iter().filter(|&&a| !a).count();
            let streamed = tr.finish();
            match (&every, &streamed) {
                (Ok(x), Ok(y)) => {
                    assert_eq!(x, y, "{spec:?}");
                    ok += 1;
                }
                (Err(x), Err(y)) => {
                    assert_eq!(x, y, "{spec:?}");
                    refused += 1;
                }
                _ => panic!("{spec:?}: {every:?} against {streamed:?}"),
            }
        }
        // every path was exercised: windows measured and refused, samples held, asked for at
        // the next sample, and never asked for
        assert!(ok > 500 && refused > 500 && later > 20 && held > 1000 && skipped > 1000, "{ok} {refused} {later} {held} {skipped}");
    }

    #[test]
    fn welford_summary_of_a_known_sequence() {
        let mut r = Running::new(1);
        let x = [2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0];
        for (n, &v) in x.iter().enumerate() {
            r.push(n + 1, &[v]);
        }
        let s = r.summary(0, x.len());
        assert_eq!((s.mean, s.min, s.max, s.pp, s.rms), (5.0, 2.0, 9.0, 7.0, 2.0));
    }

    /// A finished record evaluated afterwards gives what the batch streamed as it ran: the
    /// same instants, counts and summaries, bit for bit; and refuses a record whose columns
    /// do not fit its instants.
    #[test]
    fn a_finished_record_gives_the_streamed_metrics() {
        use crate::analysis::batch::{run_case, Case};
        use crate::sources::{Constant, TorqueSource};
        use std::sync::Arc;

        let mut m = Model::new();
        m.inertia("a", 0.2).inertia("b", 0.05).damper("d", "a", "b", crate::Damper::linear(500.0, 2.0));
        let drive: Arc<dyn TorqueSource> = Arc::new(Constant(30.0));
        m.torque("a", drive);
        let up = Edge::Crossing { node: "a".into(), level: 20.0, after: None };
        let spec = MetricSpec {
            windows: vec![WindowSpec { name: "up".into(), start: Edge::Time(0.01), end: up.clone(), after: None }, WindowSpec { name: "late".into(), start: Edge::End { before: 0.1 }, end: Edge::End { before: 0.0 }, after: Some(up) }],
            signals: [(Quantity::Speed, "b"), (Quantity::Accel, "a"), (Quantity::DamperAngle, "d"), (Quantity::DamperTorque, "d")].map(|(quantity, e)| Signal { quantity, element: e.into() }).to_vec(),
        };
        let case = Case { model: m, options: Options { t_end: 0.4, sample_rate: Some(1000.0), ..Default::default() }, metrics: spec.clone() };
        let out = run_case(&case, true).unwrap();
        let tr = out.trajectory.unwrap();
        let rec = Record { t: &tr.t, node_names: &tr.node_names, speed: &tr.speed, accel: &tr.accel, damper_names: &tr.damper_names, damper_angle: &tr.damper_angle, damper_torque: &tr.damper_torque };
        assert_eq!(evaluate(&rec, &spec).unwrap(), out.windows);
        assert!(out.windows[0].t1 > out.windows[0].t0 && out.windows[1].count >= 100);
        let short = Record { speed: &tr.speed[1..], ..rec };
        assert!(matches!(evaluate(&short, &spec), Err(ModelError::Invalid { parameter, .. }) if parameter == "speed"));
    }

    /// Windows whose starts are pending crossings, in a run: the samples held while they are
    /// pending (their state and mode kept, evaluated only if the window opening at the next
    /// sample takes them) give the metrics of the kept trajectory with every value present,
    /// bit for bit.
    #[test]
    fn held_samples_give_the_metrics_of_the_kept_trajectory() {
        use crate::analysis::batch::{run_case, Case};
        use crate::sources::{Harmonic, TorqueSource};
        use std::sync::Arc;

        let mut m = Model::new();
        m.inertia("a", 0.2).inertia("b", 0.05).damper("d", "a", "b", crate::Damper::linear(500.0, 4.0));
        let drive: Arc<dyn TorqueSource> = Arc::new(Harmonic::new("a", 20.0, vec![30.0], vec![60.0], vec![0.0]).unwrap());
        m.torque("a", drive);
        let crossing = |level: f64, after: Option<Edge>| Edge::Crossing { node: "a".into(), level, after: after.map(Box::new) };
        let up = crossing(20.0, None);
        let later = Edge::Crossing { node: "b".into(), level: 25.0, after: Some(Box::new(up.clone())) };
        let window = |name: &str, start: Edge, end: Edge| WindowSpec { name: name.into(), start, end, after: None };
        let spec = MetricSpec {
            windows: vec![window("moving", crossing(0.5, None), up.clone()), window("up", up, Edge::Time(0.3)), window("later", later, Edge::End { before: 0.0 })],
            signals: [(Quantity::Speed, "b"), (Quantity::Accel, "a"), (Quantity::DamperAngle, "d"), (Quantity::DamperTorque, "d")].map(|(quantity, e)| Signal { quantity, element: e.into() }).to_vec(),
        };
        let case = Case { model: m, options: Options { t_end: 0.4, sample_rate: Some(1000.0), ..Default::default() }, metrics: spec.clone() };
        let out = run_case(&case, true).unwrap();
        let tr = out.trajectory.unwrap();
        let rec = Record { t: &tr.t, node_names: &tr.node_names, speed: &tr.speed, accel: &tr.accel, damper_names: &tr.damper_names, damper_angle: &tr.damper_angle, damper_torque: &tr.damper_torque };
        assert_eq!(evaluate(&rec, &spec).unwrap(), out.windows);
        // each start found in the run, after samples held for it
        let [moving, up, later] = [0, 1, 2].map(|i| &out.windows[i]);
        assert!(moving.t0 > 0.0 && moving.t1 == up.t0 && later.t0 > up.t0, "{:?}", out.windows);
        assert!(moving.count > 10 && up.count > 10 && later.count > 10, "{:?}", out.windows);
    }
}
