//! Engine excitation: torque sources on the engine node's crank angle.
//!
//! Two models, both [`TorqueSource`](crate::sources::TorqueSource)s:
//!
//! * [`FourStrokeEngine`]: a physical four-stroke multi-cylinder engine. Per cylinder it
//!   combines slider-crank kinematics, a closed-cycle cylinder pressure (polytropic
//!   compression of the trapped charge, single-zone Wiebe heat release, polytropic
//!   expansion), the gas-exchange strokes, the reciprocating-mass inertia torque, and a
//!   friction-and-pumping torque. A speed switch gives ignition and an idle governor
//!   (PI, with one internal state) sets the load.
//! * [`HarmonicOrderEngine`]: mean torque plus engine orders with speed-dependent
//!   amplitudes, `T = T_mean(ω) + Σ_k A_k(ω)·sin(o_k·θ + φ_k)`.
//!
//! # Conventions
//!
//! The crank angle θ is the engine node's own angle, so orders follow the real speed.
//! **θ = 0 is the firing TDC of the first cylinder of the firing order**. Cylinder
//! `firing_order[k]` reaches firing TDC at θ = k·4π/z (even firing, z cylinders). Each
//! cylinder's cycle angle φ ∈ [0, 4π) has firing TDC at 0, EVO at π (BDC), gas-exchange TDC
//! at 2π and IVC at 3π (BDC). Torques are positive in the direction of rotation (the engine
//! drives at positive speed). Cylinders are identical and fire evenly, so the summed torque
//! does not depend on the firing order; the order only labels the cylinders
//! ([`FourStrokeEngine::cylinder_pressure`]). Uneven firing and cylinder-to-cylinder
//! variation (misfire) are not modelled.
//!
//! The parts: [`params`] (the parameters and their checks), [`cycle`] (slider-crank
//! kinematics and the cycle tables), [`memo`] (those tables built once per parameter set and
//! shared by the engines built with it), [`model`] (the four-stroke engine as a torque source:
//! ignition latch, governor, friction) and [`harmonic`] (the order-harmonic engine).

mod cycle;
mod harmonic;
mod memo;
mod model;
mod params;

pub use cycle::SliderCrank;
pub use harmonic::HarmonicOrderEngine;
pub use model::{FourStrokeEngine, LATCH_RATE};
pub use params::{EngineParams, IdleGovernor};

/// Helpers shared by the engine tests: cycle means and order amplitudes over 720°.
#[cfg(test)]
mod testing {
    use super::cycle::FOUR_PI;
    use crate::sources::{NodeState, TorqueSource};

    pub fn st(angle: f64, speed: f64) -> NodeState {
        NodeState::at(angle, speed)
    }
    /// Mean over one engine cycle by the rectangle rule on `n` points (periodic integrand).
    pub fn cycle_mean(n: usize, f: impl Fn(f64) -> f64) -> f64 {
        (0..n).map(|i| f(FOUR_PI * i as f64 / n as f64)).sum::<f64>() / n as f64
    }
    /// Amplitude of order `o` (per revolution) of f over one engine cycle.
    pub fn order_amplitude(n: usize, o: f64, f: impl Fn(f64) -> f64) -> f64 {
        let (mut a, mut b) = (0.0, 0.0);
        for i in 0..n {
            let th = FOUR_PI * i as f64 / n as f64;
            let v = f(th);
            a += v * (o * th).sin();
            b += v * (o * th).cos();
        }
        2.0 * (a * a + b * b).sqrt() / n as f64
    }

    pub fn check_partials(e: &dyn TorqueSource, x: NodeState, z: &[f64], tol: f64) {
        let (da, dw) = e.torque_partials(0.0, x, z);
        let (ha, hw) = (1e-6, 1e-5);
        let fa = (e.torque(0.0, st(x.angle + ha, x.speed), z) - e.torque(0.0, st(x.angle - ha, x.speed), z)) / (2.0 * ha);
        let fw = (e.torque(0.0, st(x.angle, x.speed + hw), z) - e.torque(0.0, st(x.angle, x.speed - hw), z)) / (2.0 * hw);
        let sa = 1.0 + da.abs();
        let sw = 1.0 + dw.abs();
        assert!((da - fa).abs() < tol * sa, "∂T/∂θ at {x:?}: {da} vs {fa}");
        assert!((dw - fw).abs() < tol * sw, "∂T/∂ω at {x:?}: {dw} vs {fw}");
    }
}
