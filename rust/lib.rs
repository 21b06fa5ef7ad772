//! hevtorsion: torsional vibration of hybrid-vehicle drivelines and the design of
//! the clutch torsional damper. A driveline of inertias, shafts, gears, planetary
//! sets, dampers and clutches is reduced to independent coordinates and integrated
//! by an L-stable implicit method with exact stick-slip switching.
//!
//! Build a model with [`Model`] as below, or describe it as data in a [`spec::Spec`] (the
//! structs the Python layer's dicts, the benches' fixtures and the fuzz target are read into)
//! and let `Spec::model` build it. [`test_models`] holds small known cases to start from.
//!
//! ```
//! use std::sync::Arc;
//! use hevtorsion::{Damper, Model, Options, simulate, sources::Constant};
//! let mut m = Model::new();
//! m.inertia("engine", 0.2).inertia("carrier", 0.05)
//!  .damper("damper", "engine", "carrier", Damper::linear(500.0, 4.0))
//!  .torque("engine", Arc::new(Constant(10.0)));
//! let sys = m.compile().unwrap();
//! let res = simulate(&sys, &Options { t_end: 0.1, ..Default::default() }).unwrap();
//! assert!(res.speed_of("carrier").unwrap().last().unwrap() > &0.0);
//! assert!(res.speed_of("carier").is_err()); // an unknown name, not a panic
//! ```

/// `$call` with `$m` bound to a literal for the sizes 1–10 of a driveline's small systems, so
/// that an `#[inline(always)]` loop nest it calls unrolls (at these sizes the loops' own overhead
/// is most of the work); any other size as it comes. A macro, not a function taking a closure:
/// through a closure the sizes stopped being constants (+12 % instructions on the engine start).
macro_rules! at_constant_size {
    ($size:expr, |$m:ident| $call:expr) => {
        match $size {
            1 => { let $m = 1; $call }
            2 => { let $m = 2; $call }
            3 => { let $m = 3; $call }
            4 => { let $m = 4; $call }
            5 => { let $m = 5; $call }
            6 => { let $m = 6; $call }
            7 => { let $m = 7; $call }
            8 => { let $m = 8; $call }
            9 => { let $m = 9; $call }
            10 => { let $m = 10; $call }
            $m => $call,
        }
    };
}

/// Kernels on plain slices for the short vectors of a driveline's forces and an integrator's
/// steps, where nalgebra's generic iteration costs more than the arithmetic; each forms its
/// entries exactly as the nalgebra operation it stands for.
pub(crate) mod slices {
    /// a·b summed in index order (as nalgebra's dot for fewer than 8 entries).
    pub(crate) fn dot(a: &[f64], b: &[f64]) -> f64 {
        a.iter().zip(b).fold(0.0, |s, (x, y)| s + x * y)
    }

    /// y += a·x, each entry a·x + y as nalgebra's `axpy` with β = 1 forms it (`a·x·1 + 1·y`,
    /// both products by one exact).
    pub(crate) fn axpy(a: f64, x: &[f64], y: &mut [f64]) {
        for (yi, &xi) in y.iter_mut().zip(x) {
            *yi = a * xi + *yi;
        }
    }
}

pub mod analysis;
pub mod driveline;
pub mod error;
pub mod output;
pub mod solver;
pub mod sources;
pub mod spec;
pub mod test_models;

#[cfg(feature = "python")]
mod python;

pub use analysis::batch::{run_batch, Case, Failure, Outcome};
pub use driveline::damper::{Damper, FrictionElement, Limiter, Spring};
pub use output::metrics::{Edge, MetricSpec, Quantity, Signal, Summary, WindowMetrics, WindowSpec};
pub use error::{Error, ModelError, SolverError};
pub use analysis::modal::{modal, Modal, ModalState};
pub use driveline::model::{Model, GROUND};
pub use driveline::system::Capacity;
pub use output::result::{Event, Trajectory, UnknownName};
pub use solver::simulate::{simulate, Method, Options, Recorded};
