//! The one seam between the driver loop and an integration method: everything that differs
//! from one method to the next (its tableau, its Newton matrix, its step, its dense output,
//! the order of its error estimate and how long its Jacobian may be kept) is matched here, so
//! a new method is one more variant.

use nalgebra::{DMatrix, DVector};

use crate::solver::esdirk::{self, Rhs, StepResult, StepWork, Tableau};
use crate::solver::linear::NewtonMatrix;
use crate::solver::options::{Method, Options};
use crate::solver::rodas5p::{self, Rodas5P};

/// The dense output of the step just taken: the state at its fraction s, into the vector given.
pub(crate) type Dense<'a> = dyn Fn(f64, &mut DVector<f64>) + 'a;

/// A method with the vectors and the Newton matrix its steps reuse.
pub(crate) struct Stepper {
    kind: Kind,
    newton: NewtonMatrix,
}

enum Kind {
    /// Any stiffly accurate ESDIRK tableau (esdirk32, esdirk43).
    Esdirk { tab: Tableau, work: StepWork },
    /// The Rosenbrock method Rodas5P.
    Rodas { tab: Box<Rodas5P>, work: rodas5p::Work },
}

impl Stepper {
    /// A state of length `dim` whose first `n` coordinates have p′ = v (their speeds next):
    /// the stage solves are made on the system reduced by those n (see `linear`).
    pub(crate) fn new(method: Method, dim: usize, n: usize) -> Self {
        let esdirk = |tab: Tableau| {
            let work = StepWork::new(dim, tab.stages());
            Kind::Esdirk { tab, work }
        };
        let kind = match method {
            Method::Esdirk32 => esdirk(Tableau::esdirk32()),
            Method::Esdirk43 => esdirk(Tableau::esdirk43()),
            Method::Rodas5p => Kind::Rodas { tab: Box::new(Rodas5P::new()), work: rodas5p::Work::new(dim) },
        };
        Stepper { kind, newton: NewtonMatrix::new(dim, n) }
    }

    /// The step-size exponent: the error estimate is O(h^(q̂+1)) for an embedded order q̂.
    pub(crate) fn exponent(&self) -> f64 {
        match &self.kind {
            Kind::Esdirk { tab, .. } => -1.0 / (tab.embedded_order as f64 + 1.0),
            Kind::Rodas { .. } => -1.0 / 5.0,
        }
    }

    /// Whether a Jacobian may serve later steps: simplified Newton only needs one close to
    /// the state's, a Rosenbrock method's order conditions assume the exact one at each step's
    /// start (its LU is then per step, and holding h to reuse it gains nothing).
    pub(crate) fn keeps_jacobian(&self) -> bool {
        matches!(self.kind, Kind::Esdirk { .. })
    }

    /// Factorize the Newton matrix I − hγJ for step size `h` from the Jacobian `jac` (a
    /// Rosenbrock step solves with (I/(hγ) − J), the same matrix scaled); the steps after it
    /// solve with it until the next.
    pub(crate) fn newton_matrix(&mut self, jac: &DMatrix<f64>, h: f64) {
        let gamma = match &self.kind {
            Kind::Esdirk { tab, .. } => tab.gamma,
            Kind::Rodas { tab, .. } => tab.gamma,
        };
        self.newton.factor(jac, h * gamma);
    }

    /// A new Jacobian: what the method learnt about the old one is forgotten.
    pub(crate) fn forget_jacobian(&mut self) {
        match &mut self.kind {
            Kind::Esdirk { work, .. } => work.forget_rate(),
            Kind::Rodas { .. } => {}
        }
    }

    /// Whether the step and its dense output take the slopes at the step's ends, `k1` and
    /// `f1`: an ESDIRK's first stage and Hermite output do; a Rosenbrock step takes the slope at
    /// its start from inside the step itself.
    pub(crate) fn uses_end_slopes(&self) -> bool {
        matches!(self.kind, Kind::Esdirk { .. })
    }

    /// One step of size `h` from (t, y) with f(t, y) = `k1`; `None` when its solve fails.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn step(&mut self, rhs: &mut Rhs<'_>, t: f64, y: &DVector<f64>, k1: &DVector<f64>, h: f64, opts: &Options) -> Option<StepResult> {
        let newton = &self.newton;
        match &mut self.kind {
            Kind::Esdirk { tab, work } => esdirk::step(tab, rhs, t, y, k1, h, newton, opts.atol, opts.rtol, work),
            Kind::Rodas { tab, work } => {
                let r = rodas5p::step(tab, rhs, t, y, h, newton, opts.atol, opts.rtol, work)?;
                Some(StepResult { y1: r.y1, error: r.error, newton_iterations: 0, rhs_evaluations: r.rhs_evaluations, contraction: 0.0 })
            }
        }
    }

    /// The state at t + s·h inside the step just taken from (y0, f0) to (y1, f1), into `y`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn dense(&self, y0: &DVector<f64>, f0: &DVector<f64>, y1: &DVector<f64>, f1: &DVector<f64>, h: f64, s: f64, y: &mut DVector<f64>) {
        match &self.kind {
            Kind::Esdirk { tab, work } => esdirk::dense(tab, work, y0, f0, y1, f1, h, s, y),
            Kind::Rodas { work, .. } => rodas5p::dense(work, y0, y1, s, y),
        }
    }
}
