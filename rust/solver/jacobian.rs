//! Jacobian and factorization reuse: the Jacobian of the current mode is kept while Newton
//! converges fast, and the factorized Newton matrix for as long as the step size stays. A
//! method that needs the exact Jacobian at each step's start (Rosenbrock) keeps it only for
//! the retries of a rejected step.

use nalgebra::{DMatrix, DVector};

use crate::driveline::system::{Mode, ModeOps, System};
use crate::output::result::Stats;
use crate::solver::method::Stepper;

/// A Newton contraction ratio above this asks for a fresh Jacobian at the next step.
const REFRESH_CONTRACTION: f64 = 0.2;

pub(crate) struct JacobianReuse {
    jac: Option<DMatrix<f64>>,
    /// The step size the stepper's Newton matrix was last factorized for.
    factored_h: Option<f64>,
    /// Whether a Jacobian may serve the steps after the one it was made for.
    across_steps: bool,
}

impl JacobianReuse {
    pub(crate) fn new(across_steps: bool) -> Self {
        JacobianReuse { jac: None, factored_h: None, across_steps }
    }

    /// Make the Newton matrix for a step of size h from (t, y) ready: a new Jacobian when the
    /// old one was dropped, a new factorization when h changed. Returns whether J is new.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn prepare(&mut self, sys: &System, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps, h: f64, stepper: &mut Stepper, stats: &mut Stats) -> bool {
        let fresh = self.jac.is_none();
        if fresh {
            self.jac = Some(sys.jacobian(t, y, mode, ops));
            stats.jacobian_evaluations += 1;
            self.factored_h = None;
            stepper.forget_jacobian();
        }
        if self.factored_h != Some(h) {
            stepper.newton_matrix(self.jac.as_ref().unwrap(), h);
            self.factored_h = Some(h);
            stats.factorizations += 1;
        }
        fresh
    }

    /// The next step evaluates the Jacobian afresh (a new mode, a breakpoint passed, Newton
    /// failing on a kept one).
    pub(crate) fn invalidate(&mut self) {
        self.jac = None;
    }

    /// A step was accepted: a method that takes the Jacobian of each step's start drops it.
    pub(crate) fn accepted(&mut self) {
        if !self.across_steps {
            self.jac = None;
        }
    }

    /// A step converged with this contraction ratio: a slow one asks for a fresh Jacobian.
    pub(crate) fn after_step(&mut self, contraction: f64) {
        if contraction > REFRESH_CONTRACTION {
            self.jac = None;
        }
    }
}
