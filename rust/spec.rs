//! The spec: the one description of a model and its run that the core reads. The Python
//! layer's dicts (`hevtorsion/_spec.py`), the benches' JSON fixtures and the fuzz target's
//! inputs are all read into these structs, and [`Spec::model`] and [`RunSpec::options`] are
//! the one way from them to a [`Model`] and [`Options`]. Keys are the public Python names
//! (`hysteresis`, `static`, `kinetic`, `capacity`). A reader wraps its deserializer in
//! `serde_path_to_error`, so a key of the wrong type or a missing one is reported with its
//! path (`dampers[0].hysteresis[1].play`); the Python edge raises it as a `ModelError`.
//!
//! Every list of a spec may be left out (empty); within an entry every key is required
//! except those marked optional. Sources are tagged by `"kind"` and kept flat, as the Python
//! layer writes them.

use std::sync::Arc;

use indexmap::IndexMap;
use serde::{Deserialize, Deserializer};

use crate::analysis::modal::ModalState;
use crate::driveline::damper::{Damper, FrictionElement, Limiter, Spring};
use crate::driveline::model::Model;
use crate::driveline::system::{Capacity, System};
use crate::error::ModelError;
use crate::output::metrics::{Edge, MetricSpec, Quantity, Signal, WindowSpec};
use crate::solver::simulate::{Options, Recorded};
use crate::sources::engine::{EngineParams, FourStrokeEngine, HarmonicOrderEngine};
use crate::sources::motor::{CarrierLoop, Control, Motor, SCurve};
use crate::sources::road::{RoadLoad, RoadParams};
use crate::sources::{Constant, Harmonic, Interp, Servo, Table, TorqueSource};

/// An `Option` whose key must be present (its value may be None): serde alone reads a
/// missing `Option` as None, which would make a forgotten `inertia` a junction.
pub(crate) fn required<'de, D: Deserializer<'de>, T: Deserialize<'de>>(d: D) -> Result<Option<T>, D::Error> {
    Option::deserialize(d)
}

/// A driveline: the lists the Python builder fills, in the order the core builds them.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct Spec {
    pub nodes: Vec<Node>,
    pub shafts: Vec<Shaft>,
    pub gears: Vec<Gear>,
    pub planetaries: Vec<Planetary>,
    pub clutches: Vec<Clutch>,
    pub dampers: Vec<DamperSpec>,
    pub sources: Vec<Source>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Node {
    pub name: String,
    /// None: a massless junction.
    #[serde(deserialize_with = "required")]
    pub inertia: Option<f64>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Shaft {
    pub name: String,
    pub a: String,
    pub b: String,
    pub stiffness: f64,
    pub damping: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Gear {
    pub name: String,
    pub a: String,
    pub b: String,
    pub ratio: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Planetary {
    pub name: String,
    pub sun: String,
    pub carrier: String,
    pub ring: String,
    pub ratio: f64,
}

#[derive(Debug, Clone, Deserialize)]
pub struct Clutch {
    pub name: String,
    pub a: String,
    pub b: String,
    /// The static capacity (breakaway torque).
    pub capacity: CapacitySpec,
    pub kinetic: CapacitySpec,
}

/// A clutch capacity: a number [N·m], or a table in time (linear, held at the ends).
#[derive(Debug, Clone, Deserialize)]
#[serde(untagged, expecting = "a number or a table {\"t\": [...], \"torque\": [...]}")]
pub enum CapacitySpec {
    Constant(f64),
    Table { t: Vec<f64>, torque: Vec<f64> },
}

/// A damper entry: its ends and the damper's law, the spring's stages kept flat.
#[derive(Debug, Clone, Deserialize)]
pub struct DamperSpec {
    pub name: String,
    pub input: String,
    pub output: String,
    pub drive_rates: Vec<f64>,
    pub drive_angles: Vec<f64>,
    pub coast_rates: Vec<f64>,
    pub coast_angles: Vec<f64>,
    pub viscous: f64,
    /// The friction elements (optional: none).
    #[serde(default)]
    pub hysteresis: Vec<FrictionElement>,
    /// Optional: none.
    #[serde(default)]
    pub limiter: Option<Limiter>,
}

/// A torque source on `node`; `sensor` (optional) is the node a speed controller measures.
#[derive(Debug, Clone, Deserialize)]
pub struct Source {
    pub node: String,
    #[serde(default)]
    pub sensor: Option<String>,
    #[serde(flatten)]
    pub kind: SourceKind,
}

/// An enum tagged by `"kind"` (`{"kind": "engine", ...}`, as the Python layer writes it), and
/// its twin keyed by the kind (`{"engine": {...}}`): read the keyed way, the value a source was
/// refused for is found by its key, which the tag's buffering hides, so the Python edge reads a
/// refused entry again that way to name the key. One list of variants makes both.
macro_rules! tagged {
    ($(#[$doc:meta])* $name:ident = $remote:literal, $keyed:ident { $($variant:ident $fields:tt,)* }) => {
        $(#[$doc])*
        #[derive(Debug, Clone, Deserialize)]
        #[serde(tag = "kind", rename_all = "snake_case")]
        pub enum $name { $($variant $fields,)* }

        #[derive(Deserialize)]
        #[serde(remote = $remote, rename_all = "snake_case")]
        enum $keyed { $($variant $fields,)* }
    };
}

tagged!(
    /// What a source is and its parameters.
    SourceKind = "SourceKind", SourceByKind {
    Constant { torque: f64 },
    Table { t: Vec<f64>, torque: Vec<f64> },
    Harmonic { mean: f64, amplitudes: Vec<f64>, omegas: Vec<f64>, phases: Vec<f64> },
    Servo { t: Vec<f64>, angle: Vec<f64>, stiffness: f64, damping: f64 },
    Engine(EngineParams),
    HarmonicEngine { speeds: Vec<f64>, mean: Vec<f64>, orders: Vec<f64>, amplitudes: Vec<Vec<f64>>, phases: Vec<f64> },
    Motor(MotorSpec),
    Road(RoadParams),
});

tagged!(
    /// A machine's control; tables are (time, value) pairs of lists.
    ControlSpec = "ControlSpec", ControlByKind {
    Torque { t: Vec<f64>, torque: Vec<f64> },
    Speed { t: Vec<f64>, target: Vec<f64>, kp: f64, ki: f64, enable_t: Vec<f64>, enable: Vec<f64>, feedforward_t: Vec<f64>, feedforward: Vec<f64> },
    Carrier(CarrierSpec),
});

/// A source keyed by its kind (see [`tagged`]).
#[derive(Deserialize)]
pub struct KeyedSource(#[serde(with = "SourceByKind")] pub SourceKind);

/// A control keyed by its kind (see [`tagged`]).
#[derive(Deserialize)]
pub struct KeyedControl(#[serde(with = "ControlByKind")] pub ControlSpec);

#[derive(Debug, Clone, Deserialize)]
pub struct MotorSpec {
    pub max_torque: f64,
    pub max_power: f64,
    pub control: ControlSpec,
    /// (order, amplitude, phase) of ripple on the rotor angle.
    pub ripple: Vec<(f64, f64, f64)>,
}

/// The carrier loop of [`CarrierLoop`], its S-curve target (`start`, `duration`, `speed`) flat.
#[derive(Debug, Clone, Deserialize)]
pub struct CarrierSpec {
    pub i0_own: f64,
    pub i0_other: f64,
    pub other_max_torque: f64,
    pub other_max_power: f64,
    pub start: f64,
    pub duration: f64,
    pub speed: f64,
    pub angle0: f64,
    pub inertia: f64,
    pub ring_coupling: f64,
    pub drag_const: f64,
    pub drag_smoothing_speed: f64,
    pub drag_viscous: f64,
    pub ring_demand: f64,
    pub kp: f64,
    pub ki: f64,
    pub integral_limit: f64,
    pub enable_t: Vec<f64>,
    pub enable: Vec<f64>,
}

/// How to run a spec; every key but `t_end` is optional (the core's defaults).
#[derive(Debug, Clone, Default, Deserialize)]
pub struct RunSpec {
    pub t_end: f64,
    #[serde(default)]
    pub rtol: Option<f64>,
    #[serde(default)]
    pub atol: Option<f64>,
    #[serde(default)]
    pub max_step: Option<f64>,
    #[serde(default)]
    pub sample_rate: Option<f64>,
    #[serde(default)]
    pub max_steps: Option<i64>,
    /// An `Options::method` name.
    #[serde(default)]
    pub method: Option<String>,
    /// node -> (angle, speed), in the order given.
    #[serde(default)]
    pub initial: Option<IndexMap<String, (f64, f64)>>,
    /// The output groups to record (`Recorded::NAMES`); absent: all of them.
    #[serde(default)]
    pub outputs: Option<Vec<String>>,
}

fn table(element: &str, name: &str, t: &[f64], y: &[f64]) -> Result<Interp, ModelError> {
    Interp::new(element, name, t.to_vec(), y.to_vec())
}

impl CapacitySpec {
    fn capacity(&self, element: &str) -> Result<Capacity, ModelError> {
        Ok(match self {
            CapacitySpec::Constant(c) => Capacity::Constant(*c),
            CapacitySpec::Table { t, torque } => table(element, "torque", t, torque)?.into(),
        })
    }
}

impl DamperSpec {
    /// The damper's law (its ends aside).
    pub fn damper(&self) -> Damper {
        Damper {
            spring: Spring {
                drive_rates: self.drive_rates.clone(),
                drive_angles: self.drive_angles.clone(),
                coast_rates: self.coast_rates.clone(),
                coast_angles: self.coast_angles.clone(),
            },
            hysteresis: self.hysteresis.clone(),
            limiter: self.limiter.clone(),
            viscous: self.viscous,
        }
    }
}

/// A road load as read, its parameters checked; `element` names it in errors.
pub fn road(element: &str, r: &RoadParams) -> Result<RoadLoad, ModelError> {
    RoadLoad::new(element, r)
}

impl MotorSpec {
    fn motor(&self, el: &str) -> Result<Motor, ModelError> {
        let control = match &self.control {
            ControlSpec::Torque { t, torque } => Control::Torque(table(el, "torque", t, torque)?),
            ControlSpec::Speed { t, target, kp, ki, enable_t, enable, feedforward_t, feedforward } => Control::Speed {
                target: table(el, "target", t, target)?,
                kp: *kp,
                ki: *ki,
                enable: table(el, "enable", enable_t, enable)?,
                feedforward: table(el, "feedforward", feedforward_t, feedforward)?,
            },
            ControlSpec::Carrier(c) => Control::Carrier(Box::new(CarrierLoop {
                i0_own: c.i0_own,
                i0_other: c.i0_other,
                other_max_torque: c.other_max_torque,
                other_max_power: c.other_max_power,
                target: SCurve { start: c.start, duration: c.duration, speed: c.speed },
                angle0: c.angle0,
                inertia: c.inertia,
                ring_coupling: c.ring_coupling,
                drag_const: c.drag_const,
                drag_smoothing_speed: c.drag_smoothing_speed,
                drag_viscous: c.drag_viscous,
                ring_demand: c.ring_demand,
                kp: c.kp,
                ki: c.ki,
                integral_limit: c.integral_limit,
                enable: table(el, "enable", &c.enable_t, &c.enable)?,
            })),
        };
        Motor::new(el, self.max_torque, self.max_power, control, self.ripple.clone())
    }
}

impl SourceKind {
    /// The source, its parameters checked; `el` names it in errors.
    pub fn source(&self, el: &str) -> Result<Arc<dyn TorqueSource>, ModelError> {
        Ok(match self {
            SourceKind::Constant { torque } => Arc::new(Constant::new(el, *torque)?),
            SourceKind::Table { t, torque } => Arc::new(Table::new(el, t.clone(), torque.clone())?),
            SourceKind::Harmonic { mean, amplitudes, omegas, phases } => Arc::new(Harmonic::new(el, *mean, amplitudes.clone(), omegas.clone(), phases.clone())?),
            SourceKind::Servo { t, angle, stiffness, damping } => Arc::new(Servo::new(el, t.clone(), angle.clone(), *stiffness, *damping)?),
            SourceKind::Engine(p) => Arc::new(FourStrokeEngine::new(el, p.clone())?),
            SourceKind::HarmonicEngine { speeds, mean, orders, amplitudes, phases } => {
                Arc::new(HarmonicOrderEngine::new(el, speeds.clone(), mean.clone(), orders.clone(), amplitudes.clone(), phases.clone())?)
            }
            SourceKind::Motor(m) => Arc::new(m.motor(el)?),
            SourceKind::Road(r) => Arc::new(road(el, r)?),
        })
    }
}

impl Spec {
    /// The model, built in the spec's order. The builder keeps the first refused parameter
    /// (`Model::check`); a source whose parameters are refused fails here at once.
    pub fn model(&self) -> Result<Model, ModelError> {
        let mut m = Model::new();
        for n in &self.nodes {
            match n.inertia {
                Some(j) => m.inertia(&n.name, j),
                None => m.junction(&n.name),
            };
        }
        for s in &self.shafts {
            m.shaft(&s.name, &s.a, &s.b, s.stiffness, s.damping);
        }
        for g in &self.gears {
            m.gear(&g.name, &g.a, &g.b, g.ratio);
        }
        for p in &self.planetaries {
            m.planetary(&p.name, &p.sun, &p.carrier, &p.ring, p.ratio);
        }
        for c in &self.clutches {
            let capacity = c.capacity.capacity(&format!("{}.capacity", c.name))?;
            let kinetic = c.kinetic.capacity(&format!("{}.kinetic", c.name))?;
            m.clutch(&c.name, &c.a, &c.b, capacity, kinetic);
        }
        for d in &self.dampers {
            m.damper(&d.name, &d.input, &d.output, d.damper());
        }
        for s in &self.sources {
            let src = s.kind.source(&format!("source on {:?}", s.node))?;
            match &s.sensor {
                Some(sensor) => m.torque_sensed(&s.node, sensor, src),
                None => m.torque(&s.node, src),
            };
        }
        Ok(m)
    }
}

impl RunSpec {
    /// The run options, the core's defaults where the spec leaves one out.
    pub fn options(&self) -> Result<Options, ModelError> {
        let d = Options::default();
        let max_steps = match self.max_steps {
            None => d.max_steps,
            Some(k) if k >= 1 => k as usize,
            Some(k) => return Err(ModelError::InvalidValue { element: "options".into(), parameter: "max_steps".into(), value: k as f64, reason: "must be at least 1" }),
        };
        Ok(Options {
            t_end: self.t_end,
            rtol: self.rtol.unwrap_or(d.rtol),
            atol: self.atol.unwrap_or(d.atol),
            max_step: self.max_step.unwrap_or(d.max_step),
            sample_rate: self.sample_rate,
            max_steps,
            initial: self.initial.iter().flatten().map(|(node, &(a, v))| (node.clone(), a, v)).collect(),
            method: match &self.method {
                None => d.method,
                Some(name) => name.parse()?,
            },
            record: match &self.outputs {
                None => d.record,
                Some(names) => Recorded::from_names(names)?,
            },
        })
    }
}

/// What a batch case measures: every signal in every window (`_core.pyi`, simulate_batch).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct MetricsSpec {
    pub windows: Vec<WindowEntry>,
    pub signals: Vec<SignalEntry>,
}

#[derive(Debug, Clone, Deserialize)]
pub struct WindowEntry {
    pub name: String,
    pub start: EdgeSpec,
    pub end: EdgeSpec,
    /// Optional: an edge the window must not start before.
    #[serde(default)]
    pub after: Option<EdgeSpec>,
}

/// A window edge, tagged by `"kind"` (see [`Edge`]).
#[derive(Debug, Clone, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum EdgeSpec {
    Time { t: f64 },
    End { before: f64 },
    Crossing {
        node: String,
        level: f64,
        #[serde(default)]
        after: Option<Box<EdgeSpec>>,
    },
}

#[derive(Debug, Clone, Deserialize)]
pub struct SignalEntry {
    #[serde(with = "QuantityName")]
    pub quantity: Quantity,
    pub element: String,
}

/// The spec's names of a [`Quantity`].
#[derive(Deserialize)]
#[serde(remote = "Quantity", rename_all = "snake_case")]
enum QuantityName {
    Speed,
    Accel,
    DamperAngle,
    DamperTorque,
}

impl EdgeSpec {
    fn edge(&self) -> Edge {
        match self {
            EdgeSpec::Time { t } => Edge::Time(*t),
            EdgeSpec::End { before } => Edge::End { before: *before },
            EdgeSpec::Crossing { node, level, after } => Edge::Crossing { node: node.clone(), level: *level, after: after.as_ref().map(|a| Box::new(a.edge())) },
        }
    }
}

impl MetricsSpec {
    pub fn metrics(&self) -> MetricSpec {
        MetricSpec {
            windows: self.windows.iter().map(|w| WindowSpec { name: w.name.clone(), start: w.start.edge(), end: w.end.edge(), after: w.after.as_ref().map(EdgeSpec::edge) }).collect(),
            signals: self.signals.iter().map(|s| Signal { quantity: s.quantity, element: s.element.clone() }).collect(),
        }
    }
}

/// The state a modal analysis linearizes about (`_core.pyi`, modal); what it leaves out is
/// every coupling stuck and no wind-up.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct ModalSpec {
    pub stuck: Option<IndexMap<String, bool>>,
    pub wind_up: Option<IndexMap<String, f64>>,
}

impl ModalSpec {
    pub fn state(&self, sys: &System) -> Result<ModalState, ModelError> {
        let unknown = |parameter: &str, what: &str, name: &str| ModelError::Invalid { element: "modal".into(), parameter: parameter.into(), reason: format!("names an unknown {what} {name:?}") };
        let mut ms = ModalState::locked(sys);
        for (name, &stuck) in self.stuck.iter().flatten() {
            let j = sys.couplings.iter().position(|c| &c.name == name).ok_or_else(|| unknown("stuck", "friction coupling", name))?;
            ms.stuck[j] = stuck;
        }
        for (name, &angle) in self.wind_up.iter().flatten() {
            let d = sys.dampers.iter().position(|x| &x.name == name).ok_or_else(|| unknown("wind_up", "damper", name))?;
            ms.wind_up[d] = angle;
        }
        Ok(ms)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::simulate::simulate;
    use crate::test_models::{damper_pair, engine_torque, staged_damper};

    fn read<T: serde::de::DeserializeOwned>(json: &str) -> Result<T, serde_path_to_error::Error<serde_json::Error>> {
        serde_path_to_error::deserialize(&mut serde_json::Deserializer::from_str(json))
    }

    /// The damper case as the Python layer writes it: read from the dict's JSON, it is the
    /// model the builder makes, run for run bit for bit.
    #[test]
    fn a_spec_builds_the_model_the_builder_makes() {
        let json = r#"{
            "nodes": [{"name": "engine", "inertia": 0.25}, {"name": "carrier", "inertia": 0.06}],
            "shafts": [{"name": "load", "a": "carrier", "b": "ground", "stiffness": 0.0, "damping": 0.2}],
            "dampers": [{"name": "damper", "input": "engine", "output": "carrier",
                "drive_rates": [170.0, 800.0, 5e4], "drive_angles": [0.12, 0.38],
                "coast_rates": [170.0, 800.0, 5e4], "coast_angles": [0.12, 0.38], "viscous": 0.0,
                "hysteresis": [{"hysteresis": 3.2, "drive_windows": null, "coast_windows": null, "play": 0.0},
                               {"hysteresis": 5.8, "drive_windows": [], "coast_windows": [[0.0, 0.05], [0.2, 0.3]], "play": 0.0}],
                "limiter": null}],
            "sources": [{"node": "engine", "kind": "harmonic", "mean": 20.0, "amplitudes": [120.0, 40.0],
                "omegas": [209.43951023931953, 418.87902047863906], "phases": [0.0, 0.3]}]
        }"#;
        let spec: Spec = read(json).unwrap();
        // JSON has no infinity: the staged damper's last window closed at 0.3 rad
        let mut damper = staged_damper();
        damper.hysteresis[1].coast_windows = Some(vec![(0.0, 0.05), (0.2, 0.3)]);
        assert_eq!(spec.dampers[0].damper(), damper);
        let run: RunSpec = read(r#"{"t_end": 0.2, "sample_rate": 1000.0, "initial": {"carrier": [0.0, 1.0], "engine": [0.0, 2.0]}}"#).unwrap();
        let opts = run.options().unwrap();
        assert_eq!(opts.initial, vec![("carrier".to_string(), 0.0, 1.0), ("engine".to_string(), 0.0, 2.0)], "the nodes in the order given");
        let from_spec = simulate(&spec.model().unwrap().compile().unwrap(), &opts).unwrap();
        let mut m = damper_pair(0.25, 0.06, damper);
        m.shaft("load", "carrier", "ground", 0.0, 0.2).torque("engine", engine_torque());
        let built = simulate(&m.compile().unwrap(), &opts).unwrap();
        assert_eq!((from_spec.speed, from_spec.damper_torque, from_spec.events), (built.speed, built.damper_torque, built.events));
    }

    #[test]
    fn a_missing_key_is_named_and_a_junction_needs_its_none() {
        let e = read::<Spec>(r#"{"nodes": [{"name": "a"}]}"#).unwrap_err();
        assert_eq!((e.path().to_string(), e.inner().to_string().starts_with("missing field `inertia`")), ("nodes[0]".to_string(), true), "{e}");
        let spec: Spec = read(r#"{"nodes": [{"name": "a", "inertia": null}]}"#).unwrap();
        assert_eq!(spec.nodes[0].inertia, None);
        let e = read::<Spec>(r#"{"dampers": [{"name": "d", "input": "a", "output": "b", "drive_rates": [1.0], "drive_angles": [],
            "coast_rates": [1.0], "coast_angles": [], "viscous": 0.0, "hysteresis": [{"hysteresis": 1.0, "drive_windows": null, "coast_windows": null, "play": "x"}]}]}"#)
            .unwrap_err();
        assert_eq!(e.path().to_string(), "dampers[0].hysteresis[0].play");
    }

    #[test]
    fn sources_and_controls_are_told_apart_by_their_kind() {
        let e = read::<Spec>(r#"{"sources": [{"node": "a", "kind": "wind"}]}"#).unwrap_err();
        assert!(e.to_string().contains("unknown variant `wind`"), "{e}");
        let spec: Spec = read(r#"{"sources": [{"node": "a", "sensor": "b", "kind": "motor", "max_torque": 10.0, "max_power": 1e3,
            "control": {"kind": "torque", "t": [0.0], "torque": [1.0]}, "ripple": [[2.0, 0.5, 0.0]]}]}"#).unwrap();
        let s = &spec.sources[0];
        assert_eq!(s.sensor.as_deref(), Some("b"));
        assert!(matches!(&s.kind, SourceKind::Motor(m) if matches!(m.control, ControlSpec::Torque { .. }) && m.ripple == [(2.0, 0.5, 0.0)]));
    }

    /// The engine's parameters go out (`engine_defaults`) and come back in by the same names.
    #[test]
    fn the_engine_parameters_round_trip() {
        let p = EngineParams::diesel_2p3();
        let mut value = serde_json::to_value(&p).unwrap();
        value["kind"] = "engine".into();
        value["node"] = "crank".into();
        let source: Source = serde_json::from_value(value).unwrap();
        assert!(matches!(source.kind, SourceKind::Engine(q) if q == p));
    }

    #[test]
    fn bad_run_options_are_model_errors() {
        let e = read::<RunSpec>(r#"{"t_end": 1.0, "max_steps": 0}"#).unwrap().options().unwrap_err();
        assert_eq!(e.fields().parameter.as_deref(), Some("max_steps"));
        assert!(read::<RunSpec>(r#"{"t_end": 1.0, "method": "rk4"}"#).unwrap().options().is_err());
        assert!(read::<RunSpec>(r#"{"rtol": 1e-6}"#).is_err(), "t_end is required");
        let e = read::<RunSpec>(r#"{"t_end": 1.0, "outputs": ["speed", "torque"]}"#).unwrap().options().unwrap_err();
        assert_eq!(e.fields().parameter.as_deref(), Some("outputs"));
        assert!(e.to_string().contains("\"torque\" is not an output group"), "{e}");
    }

    #[test]
    fn outputs_name_the_groups_recorded_and_default_to_all_but_the_ledger() {
        let opts = |json: &str| read::<RunSpec>(json).unwrap().options().unwrap().record;
        assert_eq!(opts(r#"{"t_end": 1.0}"#), Recorded { energy: false, ..Recorded::ALL });
        assert_eq!(opts(r#"{"t_end": 1.0, "outputs": ["speed", "energy"]}"#), Recorded { speed: true, energy: true, ..Recorded::NONE });
    }
}
