//! Small models shared by the unit tests, the criterion benches, the fuzz seeds and users who
//! want a known case to start from: each is written once, here.

use std::f64::consts::PI;
use std::sync::Arc;

use crate::driveline::damper::{Damper, FrictionElement, Limiter, Spring};
use crate::driveline::model::Model;
use crate::sources::{Constant, Harmonic, Servo};

/// Two-stage damper with a larger coast-side H in two windows, shaped as the paper's
/// variable design (170/800 N·m/rad, stages to 0.12 and 0.38 rad, then a stop).
pub fn staged_damper() -> Damper {
    let spring = Spring { drive_rates: vec![170.0, 800.0, 5e4], drive_angles: vec![0.12, 0.38], coast_rates: vec![170.0, 800.0, 5e4], coast_angles: vec![0.12, 0.38] };
    Damper {
        spring,
        hysteresis: vec![FrictionElement::everywhere(3.2), FrictionElement::in_coast_windows(5.8, vec![(0.0, 0.05), (0.2, f64::INFINITY)])],
        limiter: None,
        viscous: 0.0,
    }
}

/// The paper's variable-hysteresis damper: two stages and the stop at 22° on both sides,
/// H1 everywhere and the coast pack in two windows, the 220/200 N·m limiter.
pub fn variable_damper() -> Damper {
    let deg = PI / 180.0;
    let rates = vec![3.0 / deg, 14.0 / deg, 1.0e5];
    let angles = vec![7.0 * deg, 22.0 * deg];
    let (h1, h2) = (3.208215230049243, 9.032015772320282);
    Damper {
        spring: Spring { drive_rates: rates.clone(), drive_angles: angles.clone(), coast_rates: rates, coast_angles: angles },
        hysteresis: vec![FrictionElement::everywhere(h1), FrictionElement::in_coast_windows(h2 - h1, vec![(0.0, 1.5 * deg), (10.0 * deg, f64::INFINITY)])],
        limiter: Some(Limiter { r#static: 220.0, kinetic: 200.0, plate_inertia: 0.030 }),
        viscous: 0.2,
    }
}

/// Mean torque plus the 2nd and 4th orders of a four-cylinder engine near 1000 r/min.
pub fn engine_torque() -> Arc<Harmonic> {
    let w = 1000.0 * PI / 30.0;
    Arc::new(Harmonic::new("engine", 20.0, vec![120.0, 40.0], vec![2.0 * w, 4.0 * w], vec![0.0, 0.3]).unwrap())
}

/// Nodes "engine" and "carrier" of these inertias [kg·m²], joined by `damper` ("damper").
pub fn damper_pair(engine: f64, carrier: f64, damper: Damper) -> Model {
    let mut m = Model::new();
    m.inertia("engine", engine).inertia("carrier", carrier).damper("damper", "engine", "carrier", damper);
    m
}

/// The damper case: the staged damper between engine and carrier, a viscous load on the
/// carrier, driven by `engine_torque` (also the case of benches/work_precision.py).
pub fn two_inertias() -> Model {
    let mut m = damper_pair(0.25, 0.06, staged_damper());
    m.shaft("load", "carrier", "ground", 0.0, 0.2);
    m.torque("engine", engine_torque());
    m
}

/// A seven-inertia driveline (engine, carrier, ring, gear, differential, wheel, body) with
/// the staged damper at its head, shafts between the rest and a viscous road load.
pub fn chain7() -> Model {
    let mut m = Model::new();
    let j = [0.25, 0.06, 0.04, 0.05, 0.15, 2.8, 40.0];
    let names = ["engine", "carrier", "ring", "gear", "diff", "wheel", "body"];
    for (n, &ji) in names.iter().zip(&j) {
        m.inertia(n, ji);
    }
    m.damper("damper", "engine", "carrier", staged_damper());
    let k = [2e4, 3e4, 2.5e4, 1.5e4, 8e3];
    for i in 1..6 {
        m.shaft(&format!("shaft{i}"), names[i], names[i + 1], k[i - 1], 2.0);
    }
    m.shaft("road", "body", "ground", 0.0, 5.0);
    m.torque("engine", engine_torque());
    m
}

/// A torsion bench: `damper` ("d") between a rig inertia `j` ("rig") and ground, the rig
/// driven by a critically damped servo of stiffness `k` along the angle path (t, angle).
pub fn servo_rig(damper: Damper, j: f64, k: f64, t: Vec<f64>, angle: Vec<f64>) -> Model {
    let mut m = Model::new();
    m.inertia("rig", j).damper("d", "rig", "ground", damper);
    m.torque("rig", Arc::new(Servo::new("servo", t, angle, k, 2.0 * (k * j).sqrt()).unwrap()));
    m
}

/// An engine "e" through a linear damper "d" onto the carrier "c" of a planetary set "pg"
/// (sun "s", ring "r"), the ring geared to a wheel "w" on a half-shaft "hs" to ground, a
/// brake "brake" that can hold the sun, and a constant 25 N·m on the engine: a gear, a
/// planetary and a coupling whose stuck set changes the mode's accelerations and reactions.
pub fn braked_planetary() -> Model {
    let mut m = Model::new();
    m.inertia("e", 0.2).inertia("s", 0.01).inertia("c", 0.05).inertia("r", 0.04).inertia("w", 1.5)
        .damper("d", "e", "c", Damper::linear(800.0, 6.0))
        .planetary("pg", "s", "c", "r", -2.6)
        .gear("fd", "r", "w", 3.5)
        .shaft("hs", "w", "ground", 2000.0, 1.0)
        .clutch("brake", "s", "ground", 40.0, 30.0)
        .torque("e", Arc::new(Constant(25.0)));
    m
}

/// A small deterministic generator (xorshift) for the randomized unit tests, no dependency for it.
#[cfg(test)]
pub(crate) struct Xorshift(pub u64);

#[cfg(test)]
impl Xorshift {
    pub(crate) fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        self.0
    }

    /// Uniform in [−1, 1).
    pub(crate) fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }

    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    pub(crate) fn pick<T: Clone>(&mut self, from: &[T]) -> T {
        from[self.below(from.len())].clone()
    }
}
