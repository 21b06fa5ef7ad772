//! Jacobian and factorization reuse: the Jacobian of the current mode is kept while Newton
//! converges fast, and the factorized Newton matrix for as long as the step size stays. A
//! method that needs the exact Jacobian at each step's start (Rosenbrock) keeps it only for
//! the retries of a rejected step.

use nalgebra::{DMatrix, DVector};

use crate::driveline::system::{JacobianWork, Mode, ModeOps, System};
use crate::output::result::Stats;
use crate::solver::method::Stepper;

/// A Newton contraction ratio above this asks for a fresh Jacobian at the next step.
const REFRESH_CONTRACTION: f64 = 0.2;

pub(crate) struct JacobianReuse {
    /// The Jacobian, written in place at each evaluation.
    jac: DMatrix<f64>,
    work: JacobianWork,
    /// Whether `jac` holds the Jacobian the present Newton matrix may use.
    valid: bool,
    /// The step size the stepper's Newton matrix was last factorized for.
    factored_h: Option<f64>,
    /// Whether a Jacobian may serve the steps after the one it was made for.
    across_steps: bool,
}

impl JacobianReuse {
    pub(crate) fn new(sys: &System, across_steps: bool) -> Self {
        JacobianReuse { jac: DMatrix::zeros(sys.dim(), sys.dim()), work: JacobianWork::new(sys), valid: false, factored_h: None, across_steps }
    }

    /// Make the Newton matrix for a step of size h from (t, y) ready: a new Jacobian when the
    /// old one was dropped, a new factorization when h changed. Returns whether J is new.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn prepare(&mut self, sys: &System, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps, h: f64, stepper: &mut Stepper, stats: &mut Stats) -> bool {
        let fresh = !self.valid;
        if fresh {
            sys.jacobian_into(t, y, mode, ops, &mut self.jac, &mut self.work);
            self.valid = true;
            stats.jacobian_evaluations += 1;
            self.factored_h = None;
            stepper.forget_jacobian();
        }
        if self.factored_h != Some(h) {
            stepper.newton_matrix(&self.jac, h);
            self.factored_h = Some(h);
            stats.factorizations += 1;
        }
        fresh
    }

    /// The next step evaluates the Jacobian afresh (a new mode, a breakpoint passed, Newton
    /// failing on a kept one).
    pub(crate) fn invalidate(&mut self) {
        self.valid = false;
    }

    /// A step was accepted: a method that takes the Jacobian of each step's start drops it.
    pub(crate) fn accepted(&mut self) {
        if !self.across_steps {
            self.valid = false;
        }
    }

    /// A step converged with this contraction ratio: a slow one asks for a fresh Jacobian.
    pub(crate) fn after_step(&mut self, contraction: f64) {
        if contraction > REFRESH_CONTRACTION {
            self.valid = false;
        }
    }
}
