//! One run for instruction counting, not timing:
//!
//!   cargo bench --bench profile_damper --no-run
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* RTOL [METHOD [speeds]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_speeds [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_noenergy [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_metrics [METHOD]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_speeds_again [METHOD [RTOL]]
//!   valgrind --tool=callgrind target/release/deps/profile_damper-* engine_start_metrics_again [METHOD]
//!
//! RTOL: the two-inertia damper case of benches/work_precision.py (1 s, 10 kHz output) at that
//! rtol (default 1e-6), atol = 1e-3·rtol as in the work-precision runs; METHOD is an
//! `Options::method` name (default esdirk32); `speeds` records the node speeds only. `engine_start`: the
//! engine start of benches/fixtures/engine_start_2p5s.json with its 10 kHz trajectory (at RTOL,
//! atol scaled with it, when given); `engine_start_speeds`: the same run recording the node
//! speeds only (`Options::record`, what the work-precision peers write); `engine_start_noenergy`:
//! every group but the energy ledger;
//! `engine_start_metrics`: the same run through `run_batch`, metrics only (what `sweep_100`
//! measures per case). The `_again` forms build the fixture's model once more before the one
//! they run (a sweep's second case with the same engine): their count minus the plain form's
//! is the cost of building the model again. Each prints the statistics and a digest of every output value, which
//! stays the same when a change to the core leaves the arithmetic bit for bit.

mod fixtures;

use hevtorsion::test_models::two_inertias;
use hevtorsion::{run_batch, simulate, Case, Method, Options, Recorded, Trajectory};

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
        "engine_start" | "engine_start_speeds" | "engine_start_noenergy" => {
            let fx = fixtures::load("engine_start_2p5s");
            let rtol = std::env::args().nth(3).map_or(fx.options.rtol, |a| a.parse().expect("RTOL"));
            let atol = fx.options.atol * rtol / fx.options.rtol;
            let record = match arg.as_str() {
                "engine_start" => Recorded::ALL,
                "engine_start_noenergy" => Recorded { energy: false, ..Recorded::ALL },
                _ => speeds,
            };
            let r = simulate(&model(&fx).compile().unwrap(), &Options { method, rtol, atol, record, ..fx.options }).unwrap();
            println!("{:?}\n{}", r.stats, report(&r));
        }
        "engine_start_metrics" => {
            let fx = fixtures::load("engine_start_2p5s");
            let case = Case { model: model(&fx), options: Options { method, ..fx.options }, metrics: fixtures::engine_start_metrics() };
            let o = run_batch(&[case], Some(1), false).unwrap().pop().unwrap().unwrap();
            let values = o.windows.iter().flat_map(|w| w.signals.iter().flat_map(|s| [s.mean, s.min, s.max, s.pp, s.rms]));
            println!("{:?}\ndigest {:016x}", o.stats, digest(values));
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
