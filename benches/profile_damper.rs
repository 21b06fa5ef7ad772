//! One run for instruction counting, not timing:
//!
//!   cargo bench --bench profile_damper --no-run
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* RTOL [METHOD [speeds]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_default [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_speeds [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_metrics [METHOD]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_study_metrics [METHOD]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_speeds_again [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_metrics_again [METHOD]
//!
//! RTOL: the two-inertia damper case of benches/work_precision.py (1 s, 10 kHz output) at that
//! rtol (default 1e-6), atol = 1e-3·rtol as in the work-precision runs; METHOD is an
//! `Options::method` name (default esdirk32); `speeds` records the node speeds only. `engine_start`: the
//! engine start of benches/fixtures/engine_start_2p5s.json with its 10 kHz trajectory (at RTOL,
//! atol scaled with it, when given), every group recorded; `engine_start_default`: the same run
//! recording what a run records unless told (`Recorded::DEFAULT`, no ledger); `engine_start_speeds`:
//! recording the node speeds only (`Options::record`, what the work-precision peers write);
//! `engine_start_metrics`: the same run through `run_batch`, metrics only (what `sweep_100`
//! measures per case); `engine_start_study_metrics`: the same run with the study's windows
//! (drag, crank, start, ignition to idle, idle; `ht.scenarios.engine_start`) and signals (every
//! node's speed and acceleration, the damper's angle and torque: `ht.metrics.default_signals`),
//! what a case of the study's sweep streams. The `_again` forms build the fixture's model once more before the one
//! they run (a sweep's second case with the same engine): their count minus the plain form's
//! is the cost of building the model again. Each prints the statistics and a digest of every output value, which
//! stays the same when a change to the core leaves the arithmetic bit for bit.

mod fixtures;

use hevtorsion::test_models::two_inertias;
use hevtorsion::{run_batch, simulate, Case, Edge, Method, MetricSpec, Options, Quantity, Recorded, Signal, Trajectory, WindowSpec};

fn damper_case(rtol: f64, method: Method, record: Recorded) -> Trajectory {
    let sys = two_inertias().compile().unwrap();
    let opts = Options { t_end: 1.0, rtol, atol: 1e-3 * rtol, sample_rate: Some(1e4), method, record, ..Default::default() };
    simulate(&sys, &opts).unwrap()
}

/// Order-dependent digest of the bits of a sequence of values.
fn digest(values: impl Iterator<Item = f64>) -> u64 {
    values.fold(0xcbf29ce484222325u64, |h, x| (h ^ x.to_bits()).wrapping_mul(0x100000001b3))
}

/// Digests of the output columns and of the energy ledger, and the ledger's largest residual.
fn report(r: &Trajectory) -> String {
    let e = &r.energy;
    let columns = [&r.t, &r.angle, &r.speed, &r.accel, &r.damper_angle, &r.damper_torque, &r.limiter_slip, &r.friction_torque, &r.source_torque, &r.torque];
    let outputs = digest(columns.iter().flat_map(|c| c.iter().copied()).chain(r.friction_state.iter().map(|&s| s as f64)));
    let ledger = [&e.kinetic, &e.potential, &e.source, &e.viscous, &e.friction, &e.residual];
    let energy = digest(ledger.iter().flat_map(|c| c.iter().copied()));
    let residual = e.residual.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    format!("digest {outputs:016x}, energy digest {energy:016x}, largest |energy residual| {residual:.3e} J")
}

/// The windows and signals of the study's engine start (python/hevtorsion/zhang2024/scenarios.py,
/// `engine_start` with its defaults: drag from 0.5 s, the idle window the last 0.5 s), its
/// ignition and idle speeds read from the fixture file's engine.
fn study_metrics(name: &str) -> MetricSpec {
    let path = format!("{}/benches/fixtures/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&path).expect("the fixture")).expect("JSON");
    let spec = &file["spec"];
    let engine = spec["sources"].as_array().and_then(|s| s.iter().find(|s| s["kind"] == "engine")).expect("an engine source");
    let level = |v: &serde_json::Value| v.as_f64().expect("a speed");
    let (ignition, idle) = (level(&engine["ignition_speed"]), level(&engine["governor"]["target_speed"]));
    let crossing = |level: f64, after: Option<Edge>| Edge::Crossing { node: "engine".into(), level, after: after.map(Box::new) };
    let fired = crossing(ignition, None);
    let idling = crossing(idle, Some(fired.clone()));
    let window = |name: &str, start: Edge, end: Edge, after: Option<Edge>| WindowSpec { name: name.into(), start, end, after };
    let nodes = spec["nodes"].as_array().expect("nodes").iter().map(|n| n["name"].as_str().expect("a node name").to_string());
    let mut signals: Vec<Signal> = nodes.flat_map(|n| [Quantity::Speed, Quantity::Accel].map(|quantity| Signal { quantity, element: n.clone() })).collect();
    signals.extend([Quantity::DamperAngle, Quantity::DamperTorque].map(|quantity| Signal { quantity, element: "damper".into() }));
    MetricSpec {
        windows: vec![
            window("drag", Edge::Time(0.5), fired.clone(), None),
            window("crank", crossing(0.5, None), fired.clone(), None),
            window("start", Edge::Time(0.5), idling.clone(), None),
            window("ignition_to_idle", fired, idling.clone(), None),
            window("idle", Edge::End { before: 0.5 }, Edge::End { before: 0.0 }, Some(idling)),
        ],
        signals,
    }
}

fn main() {
    let arg = std::env::args().nth(1).unwrap_or_else(|| "1e-6".into());
    let (arg, again) = match arg.strip_suffix("_again") {
        Some(plain) if plain.starts_with("engine_start") => (plain.to_string(), true),
        _ => (arg, false),
    };
    let model = |fx: &fixtures::Fixture| {
        if again {
            drop(fx.model());
        }
        fx.model()
    };
    let method: Method = std::env::args().nth(2).map_or(Ok(Default::default()), |a| a.parse()).unwrap();
    let speeds = Recorded { speed: true, ..Recorded::NONE };
    match arg.as_str() {
        "engine_start" | "engine_start_default" | "engine_start_speeds" => {
            let fx = fixtures::load("engine_start_2p5s");
            let rtol = std::env::args().nth(3).map_or(fx.options.rtol, |a| a.parse().expect("RTOL"));
            let atol = fx.options.atol * rtol / fx.options.rtol;
            let record = match arg.as_str() {
                "engine_start" => Recorded::ALL,
                "engine_start_default" => Recorded::DEFAULT,
                _ => speeds,
            };
            let r = simulate(&model(&fx).compile().unwrap(), &Options { method, rtol, atol, record, ..fx.options }).unwrap();
            println!("{:?}\n{}", r.stats, report(&r));
        }
        "engine_start_metrics" | "engine_start_study_metrics" => {
            let fx = fixtures::load("engine_start_2p5s");
            let metrics = if arg == "engine_start_metrics" { fixtures::engine_start_metrics() } else { study_metrics("engine_start_2p5s") };
            let case = Case { model: model(&fx), options: Options { method, ..fx.options }, metrics };
            let o = run_batch(&[case], Some(1), false).unwrap().pop().unwrap().unwrap();
            let values = o.windows.iter().flat_map(|w| w.signals.iter().flat_map(|s| [s.mean, s.min, s.max, s.pp, s.rms]));
            let bounds = o.windows.iter().flat_map(|w| [w.t0, w.t1, w.count as f64]);
            println!("{:?}\ndigest {:016x}, windows' bounds and counts {:016x}", o.stats, digest(values), digest(bounds));
        }
        rtol => {
            let record = match std::env::args().nth(3).as_deref() {
                None => Recorded::ALL,
                Some("speeds") => speeds,
                Some(other) => panic!("{other:?}: the third argument of the damper case is \"speeds\" or nothing"),
            };
            let r = damper_case(rtol.parse().expect("RTOL, engine_start, engine_start_speeds or engine_start_metrics"), method, record);
            println!("{:?}\n{}", r.stats, report(&r));
        }
    }
}
