//! Validation of the simulator against analytic solutions and invariants.

use std::sync::Arc;

use crate::driveline::damper::{Damper, FrictionElement, Spring};
use crate::driveline::model::Model;
use crate::output::result::Trajectory;
use crate::solver::simulate::{simulate, Method, Options, Recorded};
use crate::sources::{Constant, NodeState, TorqueSource};
use crate::test_models::servo_rig;

/// Mass on a spring with Coulomb friction, released from x0: the amplitude falls
/// by 2F/k every half cycle and motion stops at the first turning point with |x| ≤ F/k.
#[test]
fn coulomb_oscillator_matches_analytic_decay() {
    let (j, k, h) = (0.5, 200.0, 6.0); // friction F = H/2 = 3 N·m, F/k = 0.015 rad
    let f = h / 2.0;
    let x0 = 0.1;
    let mut m = Model::new();
    m.inertia("mass", j).damper("d", "mass", "ground", Damper::linear(k, h));
    let sys = m.compile().unwrap();
    let opts = Options { t_end: 2.0, rtol: 1e-9, atol: 1e-12, initial: vec![("mass".into(), x0, 0.0)], ..Default::default() };
    let res = simulate(&sys, &opts).unwrap();
    let turning: Vec<(f64, f64)> = res
        .events
        .iter()
        .filter(|e| e.element == "d.hysteresis")
        .map(|e| {
            let i = res.t.iter().position(|&t| t == e.t).unwrap();
            (e.t, res.angle[i])
        })
        .collect();
    // analytic turning points: x_n = (-1)^n (x0 - 2nF/k), until |x_n| <= F/k
    let omega = (k / j).sqrt();
    let mut expected = Vec::new();
    let mut amp = x0;
    let mut n = 0;
    while amp > f / k {
        n += 1;
        amp -= 2.0 * f / k;
        expected.push((n as f64 * std::f64::consts::PI / omega, if n % 2 == 1 { -amp } else { amp }));
        if amp.abs() <= f / k {
            break;
        }
    }
    assert_eq!(turning.len(), expected.len(), "{turning:?} vs {expected:?}");
    for ((t, x), (te, xe)) in turning.iter().zip(&expected) {
        assert!((x - xe).abs() <= 1e-6 * x0, "x {x} vs {xe}");
        assert!((t - te).abs() <= 1e-6 * te, "t {t} vs {te}");
    }
    // it stays stuck where it stopped
    let last = *res.angle.last().unwrap();
    assert!((last - expected.last().unwrap().1).abs() < 1e-6 * x0);
    assert!(last.abs() <= f / k);
    assert_eq!(*res.friction_state.last().unwrap(), 0);
}

/// Energy ledger closes on a driven, damped, friction-laden chain.
#[test]
fn energy_ledger_closes() {
    let mut m = Model::new();
    m.inertia("a", 0.2).inertia("b", 0.1).inertia("c", 0.3);
    m.damper("d", "a", "b", Damper::linear(800.0, 5.0));
    m.shaft("s", "b", "c", 3000.0, 0.5);
    m.shaft("g", "c", "ground", 0.0, 0.2);
    m.torque("a", Arc::new(crate::sources::Harmonic::new("h", 20.0, vec![30.0], vec![60.0], vec![0.0]).unwrap()));
    let sys = m.compile().unwrap();
    let res = simulate(&sys, &Options { t_end: 1.0, rtol: 1e-9, atol: 1e-11, record: Recorded::ALL, ..Default::default() }).unwrap();
    let throughput = res.energy.source.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    let worst = res.energy.residual.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(throughput > 1.0);
    assert!(worst < 1e-6 * throughput, "residual {worst} of {throughput}");
}

/// A first-order lag as a stateful source: torque z with ż = (u − z)/τ. Checks the
/// plumbing of internal source states against the closed form.
#[derive(Debug)]
struct Lag {
    target: f64,
    tau: f64,
}

impl TorqueSource for Lag {
    fn torque(&self, _t: f64, _x: NodeState, z: &[f64]) -> f64 {
        z[0]
    }
    fn n_states(&self) -> usize {
        1
    }
    fn initial_states(&self) -> Vec<f64> {
        vec![0.0]
    }
    fn state_rates(&self, _t: f64, _x: NodeState, z: &[f64], out: &mut [f64]) {
        out[0] = (self.target - z[0]) / self.tau;
    }
}

#[test]
fn stateful_source_integrates_its_state() {
    let (jm, u, tau) = (2.0, 10.0, 0.1);
    let mut m = Model::new();
    m.inertia("x", jm).torque("x", Arc::new(Lag { target: u, tau }));
    let sys = m.compile().unwrap();
    let res = simulate(&sys, &Options { t_end: 0.5, rtol: 1e-10, atol: 1e-12, ..Default::default() }).unwrap();
    let t = *res.t.last().unwrap();
    // ω(t) = (u/J)(t − τ(1 − e^{−t/τ}))
    let w = u / jm * (t - tau * (1.0 - (-t / tau).exp()));
    let got = *res.speed.last().unwrap();
    assert!((got - w).abs() < 1e-7 * w, "{got} vs {w}");
}

/// Quasi-static bench: output held, input driven slowly by a stiff servo. In every
/// window the loop width is the H of the elements acting there.
#[test]
fn bench_loop_width_equals_hysteresis_in_each_window() {
    let (h1, h2) = (3.0, 9.0);
    let a1 = 0.05;
    let a2 = 0.15;
    let damper = Damper {
        spring: Spring { drive_rates: vec![300.0], drive_angles: vec![], coast_rates: vec![300.0], coast_angles: vec![] },
        hysteresis: vec![
            FrictionElement::everywhere(h1),
            FrictionElement::in_coast_windows(h2 - h1, vec![(0.0, a1), (a2, f64::INFINITY)]),
        ],
        limiter: None,
        viscous: 0.0,
    };
    let amp = 0.25;
    let period = 4.0;
    let t = vec![0.0, period / 4.0, 3.0 * period / 4.0, period];
    let angle = vec![0.0, amp, -amp, 0.0];
    let sys = servo_rig(damper, 1e-3, 3e5, t, angle).compile().unwrap();
    let res = simulate(&sys, &Options { t_end: period, rtol: 1e-8, atol: 1e-10, sample_rate: Some(20_000.0), ..Default::default() }).unwrap();
    let n = res.t.len();
    let width_at = |theta: f64| -> f64 {
        // loading (θ rising) and unloading branch torques at θ, by linear interpolation
        let mut up = None;
        let mut down = None;
        for i in 1..n {
            let (x0, x1) = (res.damper_angle[i - 1], res.damper_angle[i]);
            if (x0 - theta) * (x1 - theta) <= 0.0 && x0 != x1 {
                let w = (theta - x0) / (x1 - x0);
                let tq = res.damper_torque[i - 1] + w * (res.damper_torque[i] - res.damper_torque[i - 1]);
                if x1 > x0 { up = Some(tq) } else { down = Some(tq) }
            }
        }
        up.unwrap() - down.unwrap()
    };
    for (theta, expect) in [(0.1, h1), (-0.02, h2), (-0.1, h1), (-0.2, h2)] {
        let w = width_at(theta);
        assert!((w - expect).abs() < 5e-3 * expect, "width at {theta}: {w} vs {expect}");
    }
}

#[test]
fn identical_input_gives_identical_output() {
    let build = || {
        let mut m = Model::new();
        m.inertia("a", 0.2).inertia("b", 0.1).damper("d", "a", "b", Damper::linear(500.0, 4.0));
        m.torque("a", Arc::new(Constant(30.0)));
        m.compile().unwrap()
    };
    let o = Options { t_end: 0.3, ..Default::default() };
    let r1 = simulate(&build(), &o).unwrap();
    let r2 = simulate(&build(), &o).unwrap();
    assert_eq!(r1.t, r2.t);
    assert_eq!(r1.angle, r2.angle);
    assert_eq!(r1.events, r2.events);
}

/// Found by the fuzz target: an initial speed of 4e291 rad/s is finite, but its kinetic
/// energy is not, and the ledger came back as NaN.
#[test]
fn an_initial_state_with_infinite_energy_is_a_model_error() {
    let mut m = Model::new();
    m.inertia("a", 0.5);
    let sys = m.compile().unwrap();
    let opts = Options { t_end: 0.01, initial: vec![("a".into(), 0.0, 4.4e291)], ..Default::default() };
    match simulate(&sys, &opts) {
        Err(crate::Error::Model(e)) => assert!(e.to_string().contains("initial"), "{e}"),
        other => panic!("expected a ModelError, got {other:?}"),
    }
}

/// A state that stays finite while its energy (recorded) overflows is a SolverError naming the time,
/// never a result holding NaN.
#[test]
fn energy_overflowing_in_time_is_a_solver_error() {
    let mut m = Model::new();
    m.inertia("a", 1.0).torque("a", Arc::new(Constant(1e160)));
    let sys = m.compile().unwrap();
    // 5e307 J at the start; the torque doubles the speed within 1e-6 s
    let opts = Options { t_end: 1e-3, initial: vec![("a".into(), 1e150, 1e154)], record: Recorded::ALL, ..Default::default() };
    match simulate(&sys, &opts) {
        Err(crate::Error::Solver(e @ crate::SolverError::NonFinite { .. })) => assert!(e.to_string().contains("t = "), "{e}"),
        other => panic!("expected SolverError::NonFinite, got {other:?}"),
    }
}

/// Found by the property tests: a damper stuck exactly on the edge between a side with
/// friction and one without chattered (round-off took the frozen wind-up across the edge,
/// the frictionless side let it slip back, and so on, 500 times in 1e-17 s). The wind-up
/// cannot move while stuck, so it now stays stuck, as the friction on its side holds it.
#[test]
fn a_damper_stuck_on_a_stage_edge_stays_stuck() {
    let coast_only_far = Some(vec![(0.005, f64::INFINITY)]);
    let damper = Damper {
        spring: Spring::linear(1000.0),
        hysteresis: vec![
            FrictionElement { hysteresis: 99.30988299085101, drive_windows: None, coast_windows: coast_only_far.clone(), play: 0.0 },
            FrictionElement::everywhere(0.0),
            FrictionElement { hysteresis: 5.79549414641065, drive_windows: None, coast_windows: coast_only_far, play: 0.0033591981371791776 },
        ],
        limiter: None,
        viscous: 0.0,
    };
    let mut m = Model::new();
    m.inertia("n1", 1.2589254117941673)
        .shaft("s", "n1", "ground", 62.10522826131733, 0.0)
        .inertia("n2", 0.001892633217138493)
        .damper("d", "n2", "n1", damper)
        .torque("n2", Arc::new(Constant(0.6253090235219363)));
    let sys = m.compile().unwrap();
    let res = simulate(&sys, &Options { t_end: 0.005, ..Default::default() }).unwrap();
    // 0.63 N·m is far below the 49.7 N·m the drive-side friction holds: nothing slips
    assert!(res.events.is_empty(), "{:?}", &res.events[..res.events.len().min(6)]);
    assert!(res.friction_state.iter().all(|&s| s == 0));
    let (j1, j2, k, f): (f64, f64, f64, f64) = (1.2589254117941673, 0.001892633217138493, 62.10522826131733, 0.6253090235219363);
    // stuck together: one inertia j1 + j2 on the shaft, released at rest from 0
    let omega = (k / (j1 + j2)).sqrt();
    for (i, &t) in res.t.iter().enumerate() {
        let expected = f / k * (1.0 - (omega * t).cos());
        assert!((res.angle[2 * i] - expected).abs() <= 1e-6 * f / k, "t {t}: {} vs {expected}", res.angle[2 * i]);
        assert!(res.damper_angle[i].abs() <= 1e-12 * f / k, "wind-up {}", res.damper_angle[i]);
    }
}

/// Found by the trap tests: table points closer than 1e-12 s were taken for rounding gaps
/// and stepped over, so a torque acting for 2 ns moved nothing. The gap that is rounding
/// is relative to the time now; the node follows x = a t²/2 of the constant torque.
#[test]
fn a_finely_tabulated_torque_is_integrated_not_skipped() {
    let n = 10_000;
    let t: Vec<f64> = (0..n).map(|k| k as f64 * 2e-13).collect();
    let mut m = Model::new();
    m.inertia("a", 1e-6).torque("a", Arc::new(crate::sources::Table::new("src", t, vec![40.0; n]).unwrap()));
    let sys = m.compile().unwrap();
    let t_end = (n - 1) as f64 * 2e-13;
    let res = simulate(&sys, &Options { t_end, ..Default::default() }).unwrap();
    let a = 40.0 / 1e-6;
    let (x, v) = (*res.angle.last().unwrap(), *res.speed.last().unwrap());
    assert!((v - a * t_end).abs() <= 1e-9 * a * t_end, "speed {v} vs {}", a * t_end);
    assert!((x - 0.5 * a * t_end * t_end).abs() <= 1e-9 * a * t_end * t_end, "angle {x}");
}

/// Both methods on x'' = −ω²x against x₀ cos ωt, sampled from the dense output: the error
/// follows the tolerance, and the steps grow as rtol^(−1/p) for a method of order p (the
/// error estimate of an embedded method of order p − 1 is O(h^p)).
#[test]
fn each_method_shows_its_order_on_a_linear_oscillator() {
    let (j, k, x0) = (0.5f64, 200.0f64, 0.1f64);
    let omega: f64 = (k / j).sqrt();
    let mut m = Model::new();
    m.inertia("mass", j).shaft("s", "mass", "ground", k, 0.0);
    let sys = m.compile().unwrap();
    let solve = |method: Method, rtol: f64| {
        let opts = Options { t_end: 1.0, rtol, atol: 1e-6 * rtol * x0, sample_rate: Some(1000.0), initial: vec![("mass".into(), x0, 0.0)], method, ..Default::default() };
        let res = simulate(&sys, &opts).unwrap();
        let err = res.t.iter().zip(&res.angle).map(|(t, x)| (x - x0 * (omega * t).cos()).abs()).fold(0.0, f64::max);
        (res.stats.steps as f64, err / x0)
    };
    for (method, order) in [(Method::Esdirk32, 3.0), (Method::Esdirk43, 4.0)] {
        let (n1, e1) = solve(method, 1e-5);
        let (n2, e2) = solve(method, 1e-9);
        let observed = 4.0 / (n2 / n1).log10();
        assert!((observed - order).abs() < 0.4, "{method:?}: steps {n1} → {n2}, order {observed}");
        eprintln!("{method:?}: steps {n1} → {n2}, order {observed:.2}, errors {e1:.2e}, {e2:.2e}");
        // tolerance proportionality: the error falls with rtol, by 10⁴ give or take 10^0.5
        assert!(((e2 / e1).log10() + 4.0).abs() < 0.5, "{method:?}: errors {e1:e}, {e2:e}");
        // the fourth-order pair's estimate is the looser one: ~30 rtol here, ~3 rtol for the third
        assert!(e1 < 50.0 * 1e-5 && e2 < 50.0 * 1e-9, "{method:?}: errors {e1:e}, {e2:e}");
    }
}

/// Rodas5P on the same oscillator over 10 s (over 1 s its 54 steps at rtol 1e-5 are still
/// ramping up from the first step: 1.46× more steps per decade there, 1.58× = 10^(1/5) from
/// 1e-9 on): the steps grow as rtol^(−1/5), its estimate being that of an embedded order 4,
/// and the error stays below a few rtol. On a linear problem the step itself is of order 6
/// (its stability function matches eᶻ to O(z⁷)), so the error falls faster than rtol.
#[test]
fn rodas5p_shows_its_order_on_a_linear_oscillator() {
    let (j, k, x0) = (0.5f64, 200.0f64, 0.1f64);
    let omega: f64 = (k / j).sqrt();
    let mut m = Model::new();
    m.inertia("mass", j).shaft("s", "mass", "ground", k, 0.0);
    let sys = m.compile().unwrap();
    let solve = |rtol: f64| {
        let opts = Options { t_end: 10.0, rtol, atol: 1e-6 * rtol * x0, sample_rate: Some(1000.0), initial: vec![("mass".into(), x0, 0.0)], method: Method::Rodas5p, ..Default::default() };
        let res = simulate(&sys, &opts).unwrap();
        let err = res.t.iter().zip(&res.angle).map(|(t, x)| (x - x0 * (omega * t).cos()).abs()).fold(0.0, f64::max);
        (res.stats.steps as f64, err / x0)
    };
    let (n1, e1) = solve(1e-5);
    let (n2, e2) = solve(1e-9);
    let observed = 4.0 / (n2 / n1).log10();
    assert!((observed - 5.0).abs() < 0.3, "steps {n1} → {n2}, order {observed}");
    assert!(e1 < 5.0 * 1e-5 && e2 < 5.0 * 1e-9, "errors {e1:e}, {e2:e}");
    assert!((e2 / e1).log10() < -4.0, "errors {e1:e}, {e2:e}");
}

#[test]
fn methods_parse_by_name_and_an_unknown_one_is_named() {
    for name in Method::NAMES {
        assert_eq!(name.parse::<Method>().unwrap().name(), name);
    }
    let err = "rk45".parse::<Method>().unwrap_err().to_string();
    assert!(err.contains("method") && err.contains("rk45"), "{err}");
}

/// Bench rig through a coast side with neither friction nor spring rate: at θ = 0 the
/// drive-side friction drops out while sliding, a force step the servo answers in
/// microseconds. The rig keeps the servo's speed 4a/T and the damper's torque there is
/// the viscous term alone (the step after that event once spanned the leg, and the dense
/// output read −19 rad/s).
/// One cycle of a dynamic torsion bench: the damper between a small rig inertia `j` and
/// ground, the rig driven by a critically damped servo of stiffness `k` along the triangle
/// 0 → amp → −amp → amp over 1.25 s, sampled at 4 kHz.
fn bench_rig(damper: Damper, amp: f64, k: f64, j: f64) -> Trajectory {
    let sys = servo_rig(damper, j, k, vec![0.0, 0.25, 0.75, 1.25], vec![0.0, amp, -amp, amp]).compile().unwrap();
    let opts = Options { t_end: 1.25, rtol: 1e-8, atol: 1e-12, sample_rate: Some(4000.0), max_steps: 10_000_000, ..Default::default() };
    simulate(&sys, &opts).unwrap()
}

#[test]
fn rig_keeps_the_servo_speed_where_no_friction_and_no_spring_act() {
    let damper = Damper {
        spring: Spring { drive_rates: vec![0.0, 1e4], drive_angles: vec![0.125], coast_rates: vec![0.0, 1e6], coast_angles: vec![0.25] },
        hysteresis: vec![FrictionElement { hysteresis: 1.0, drive_windows: None, coast_windows: Some(vec![]), play: 0.0 }],
        limiter: None,
        viscous: 1.0,
    };
    let (amp, period, k, j) = (0.2, 1.0, 1e9, 1e-3);
    let rate = 4.0 * amp / period;
    let res = bench_rig(damper, amp, k, j);
    let worst = res.speed.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(worst < rate * (1.0 + 1e-3), "rig speed up to {worst} rad/s, servo {rate}");
    // coast leg, away from the corners: friction 0, spring 0, torque = viscous · rate
    for (i, &t) in res.t.iter().enumerate() {
        if res.damper_angle[i] < -0.01 && (t - 0.75).abs() > 0.01 {
            let expect = 1.0 * res.speed[i];
            assert!((res.damper_torque[i] - expect).abs() < 1e-6, "t = {t}: torque {} vs {expect}", res.damper_torque[i]);
            assert!((res.speed[i].abs() - rate).abs() < 1e-4 * rate, "t = {t}: speed {}", res.speed[i]);
        }
    }
}

/// A free-play plate freed by a reversal leaves the edge it was pushed at, and θ moves
/// away from it at zero speed first: the next contact is at the other edge, a play later
/// (the short step after the reversal once met the edge behind by round-off and lost the
/// element's friction for the rest of the leg).
#[test]
fn a_plate_freed_by_a_reversal_next_meets_the_other_edge() {
    let play = 0.001953125;
    let damper = Damper {
        spring: Spring { drive_rates: vec![0.0, 1e4], drive_angles: vec![0.125], coast_rates: vec![0.0, 1e5], coast_angles: vec![0.125] },
        hysteresis: vec![FrictionElement { hysteresis: 1.0, drive_windows: None, coast_windows: None, play }],
        limiter: None,
        viscous: 0.0,
    };
    let (amp, k, j) = (0.00634765625, 1e8, 1e-3);
    let res = bench_rig(damper, amp, k, j);
    let contacts: Vec<(f64, &str)> = res.events.iter().filter(|e| e.element == "d.hysteresis[0]" && e.after != "free").map(|e| (e.t, e.after.as_str())).collect();
    let names: Vec<&str> = contacts.iter().map(|c| c.1).collect();
    assert_eq!(names, ["contact+", "contact-", "contact+"], "{:?}", res.events);
    // each contact after a reversal comes a full play of travel later: play / (4a/T) s
    let travel = play / (4.0 * amp);
    for (&(t, _), reversal) in contacts[1..].iter().zip([0.25, 0.75]) {
        assert!((t - reversal - travel).abs() < 1e-4, "contact at {t}, reversal at {reversal}");
    }
}

