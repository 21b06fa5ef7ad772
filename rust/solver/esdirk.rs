//! ESDIRK3(2)4L[2]SA (Kennedy & Carpenter, NASA/TM-2016-219173, §5.2): an L-stable,
//! stiffly accurate, third-order singly diagonally implicit Runge–Kutta method with
//! an explicit first stage. Stiff accuracy makes y₁ the last stage and the explicit
//! first stage makes f(y₀) free, so a cubic Hermite interpolant between the step
//! ends is a third-order dense output at no extra cost.
//!
//! The embedded second-order solution used for error control is ours: weights b̂
//! on stages 1, 2 and 4 with b̂₄ = γ/2 that satisfy the two first- and second-order
//! conditions and not the third-order ones; its estimate is filtered by (I − hγJ)⁻¹
//! (Hairer & Wanner, Solving ODEs II, §IV.8) so that stiff components do not
//! inflate it.

use nalgebra::DVector;

use crate::solver::linear::NewtonMatrix;

/// A stiffly accurate ESDIRK method with an embedded method of one order less.
#[derive(Debug, Clone)]
pub struct Tableau {
    pub gamma: f64,
    pub a: Vec<Vec<f64>>,
    pub b: Vec<f64>,
    pub b_hat: Vec<f64>,
    pub c: Vec<f64>,
    /// Order of the embedded method: the error estimate is O(h^(order+1)).
    pub embedded_order: usize,
    /// Dense output weights bᵢ(θ) = Σⱼ dense[i][j]·θ^(j+1); `None`: the cubic Hermite
    /// interpolant of the step's end values and slopes.
    pub dense: Option<Vec<Vec<f64>>>,
}

impl Tableau {
    pub fn stages(&self) -> usize {
        self.c.len()
    }

    pub fn esdirk32() -> Self {
        let g = 0.435_866_521_508_458_999_416_019_45_f64;
        let c3 = 0.6;
        let c = [0.0, 2.0 * g, c3, 1.0];
        let a32 = c3 * (c3 - 2.0 * g) / (4.0 * g);
        let a31 = c3 - a32 - g;
        let b3 = (1.0 - 6.0 * g + 6.0 * g * g) / (3.0 * c3 * (c3 - 2.0 * g));
        let b2 = (-2.0 + 3.0 * c3 + 6.0 * g * (1.0 - c3)) / (12.0 * g * (c3 - 2.0 * g));
        let b1 = 1.0 - b2 - b3 - g;
        let a = vec![
            vec![0.0, 0.0, 0.0, 0.0],
            vec![g, g, 0.0, 0.0],
            vec![a31, a32, g, 0.0],
            vec![b1, b2, b3, g],
        ];
        // b̂ on stages 1, 2, 4 with b̂4 = γ/2: Σb̂ = 1 and Σb̂c = 1/2 fix the rest.
        let bh4 = 0.5 * g;
        let bh2 = (0.5 - bh4) / c[1];
        let b_hat = vec![1.0 - bh2 - bh4, bh2, 0.0, bh4];
        Tableau { gamma: g, a, b: vec![b1, b2, b3, g], b_hat, c: c.to_vec(), embedded_order: 2, dense: None }
    }
}

/// Weighted RMS norm with scale atol + rtol·|y|.
pub fn error_norm(e: &DVector<f64>, scale: &DVector<f64>) -> f64 {
    let n = e.len().max(1) as f64;
    (e.as_slice().iter().zip(scale.as_slice()).map(|(x, s)| (x / s) * (x / s)).sum::<f64>() / n).sqrt()
}

/// y += a·x on the vectors' slices (`slices::axpy`).
fn axpy(y: &mut DVector<f64>, a: f64, x: &DVector<f64>) {
    crate::slices::axpy(a, x.as_slice(), y.as_mut_slice());
}

pub struct StepResult {
    pub y1: DVector<f64>,
    /// Filtered error estimate in the weighted norm (≤ 1 accepts the step).
    pub error: f64,
    pub newton_iterations: usize,
    pub rhs_evaluations: usize,
    /// Largest Newton contraction ratio |Δₖ|/|Δₖ₋₁| seen in any stage (0 when every
    /// stage converged in one iteration): how well the Newton matrix still fits.
    pub contraction: f64,
}

/// f(t, y) written into its third argument.
pub type Rhs<'a> = dyn FnMut(f64, &DVector<f64>, &mut DVector<f64>) + 'a;

/// The vectors of one step, allocated once per run: the stage solves do no heap traffic.
pub struct StepWork {
    k: Vec<DVector<f64>>,
    base: DVector<f64>,
    y: DVector<f64>,
    f: DVector<f64>,
    dy: DVector<f64>,
    scale: DVector<f64>,
    /// Newton's contraction rate as last measured with this Jacobian (1 until measured).
    rate: f64,
}

impl StepWork {
    pub fn new(dim: usize, stages: usize) -> Self {
        let z = || DVector::zeros(dim);
        StepWork { k: (0..stages).map(|_| z()).collect(), base: z(), y: z(), f: z(), dy: z(), scale: z(), rate: 1.0 }
    }

    /// A new Jacobian: its contraction rate is measured afresh.
    pub fn forget_rate(&mut self) {
        self.rate = 1.0;
    }
}

/// Newton stops when the estimated remaining error θ/(1 − θ)·|Δ| is below this fraction of
/// the error tolerance (θ the contraction rate).
const NEWTON_TOL: f64 = 1e-2;

/// One step from (t0, y0) with f(y0) = `k1`, given the factorization of I − hγJ
/// (J may be the Jacobian of an earlier state: simplified Newton only needs it close).
/// `rhs(t, y, out)` writes f(t, y) into `out`.
/// Returns `None` when Newton's iteration does not converge.
#[allow(clippy::too_many_arguments)]
pub fn step(
    tab: &Tableau,
    rhs: &mut Rhs<'_>,
    t0: f64,
    y0: &DVector<f64>,
    k1: &DVector<f64>,
    h: f64,
    newton: &NewtonMatrix,
    atol: f64,
    rtol: f64,
    w: &mut StepWork,
) -> Option<StepResult> {
    let StepWork { k, base, y, f, dy, scale, rate } = w;
    for (s, x) in scale.as_mut_slice().iter_mut().zip(y0.as_slice()) {
        *s = atol + rtol * x.abs();
    }
    k[0].copy_from(k1);
    let hg = h * tab.gamma;
    let mut iters = 0;
    let mut evals = 0;
    let mut contraction: f64 = 0.0;
    let stages = tab.stages();
    for i in 1..stages {
        base.copy_from(y0);
        for (j, kj) in k[..i].iter().enumerate() {
            axpy(base, h * tab.a[i][j], kj);
        }
        // Predictor: the stage's slope extrapolated from the slopes of the stages before it
        // (constant from one, linear from two, quadratic from three, in c), so the first Newton
        // correction is small and often already within the test.
        y.copy_from(base);
        let c = &tab.c;
        for j in 0..i {
            let l: f64 = (0..i).filter(|&m| m != j).map(|m| (c[i] - c[m]) / (c[j] - c[m])).product();
            axpy(y, hg * l, &k[j]);
        }
        let mut converged = false;
        let mut previous = f64::INFINITY;
        for _ in 0..10 {
            rhs(t0 + tab.c[i] * h, y, f);
            evals += 1;
            // residual y − base − hγ f (one pass, each entry as subtraction and axpy form
            // it), solved in place for the Newton correction
            for ((d, (&yi, &bi)), &fi) in dy.as_mut_slice().iter_mut().zip(y.as_slice().iter().zip(base.as_slice())).zip(f.as_slice()) {
                *d = -hg * fi + (yi - bi);
            }
            if !newton.solve_mut(dy) {
                return None;
            }
            for (yi, &di) in y.as_mut_slice().iter_mut().zip(dy.as_slice()) {
                *yi -= di;
            }
            iters += 1;
            let size = error_norm(dy, scale);
            if !size.is_finite() {
                return None;
            }
            if previous.is_finite() {
                let theta = size / previous;
                contraction = contraction.max(theta);
                if theta < 0.9 && size * theta / (1.0 - theta) < NEWTON_TOL {
                    *rate = theta;
                    converged = true;
                    break;
                }
                if size > 2.0 * previous {
                    *rate = 1.0;
                    return None;
                }
            } else if size < 1e-3 || (size <= 1.0 && *rate < 0.9 && size * *rate / (1.0 - *rate) < NEWTON_TOL) {
                // A first correction within the tolerance, on the rate this Jacobian showed
                // before (Radau5's test, Hairer & Wanner, Solving ODEs II, §IV.8), trusted a
                // little less each time it is reused.
                *rate = rate.max(f64::EPSILON).powf(0.8);
                converged = true;
                break;
            }
            previous = size;
        }
        if !converged {
            *rate = 1.0;
            return None;
        }
        for (ki, (&yi, &bi)) in k[i].as_mut_slice().iter_mut().zip(y.as_slice().iter().zip(base.as_slice())) {
            *ki = (yi - bi) / hg;
        }
    }
    let mut y1 = y0.clone();
    let e = dy;
    e.fill(0.0);
    for i in 0..stages {
        axpy(&mut y1, h * tab.b[i], &k[i]);
        axpy(e, h * (tab.b[i] - tab.b_hat[i]), &k[i]);
    }
    if !newton.solve_mut(e) {
        return None;
    }
    for ((s, a), b) in scale.as_mut_slice().iter_mut().zip(y0.as_slice()).zip(y1.as_slice()) {
        *s = atol + rtol * a.abs().max(b.abs());
    }
    let error = error_norm(e, scale);
    Some(StepResult { y1, error, newton_iterations: iters, rhs_evaluations: evals, contraction })
}

/// The state at t0 + s·h inside the step just taken with `w` (its stage slopes are still
/// there) into `y`: the tableau's own dense output, or the cubic Hermite interpolant.
#[allow(clippy::too_many_arguments)]
pub fn dense(tab: &Tableau, w: &StepWork, y0: &DVector<f64>, f0: &DVector<f64>, y1: &DVector<f64>, f1: &DVector<f64>, h: f64, s: f64, y: &mut DVector<f64>) {
    let Some(p) = &tab.dense else {
        return hermite(y0, f0, y1, f1, h, s, y);
    };
    y.copy_from(y0);
    for (k, row) in w.k.iter().zip(p) {
        let (mut bi, mut power) = (0.0, 1.0);
        for coef in row {
            power *= s;
            bi += coef * power;
        }
        axpy(y, h * bi, k);
    }
}

/// Cubic Hermite interpolation on [t0, t0 + h] from the end values and slopes, into `y`.
pub fn hermite(y0: &DVector<f64>, f0: &DVector<f64>, y1: &DVector<f64>, f1: &DVector<f64>, h: f64, s: f64, y: &mut DVector<f64>) {
    let s2 = s * s;
    let s3 = s2 * s;
    let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
    let h10 = s3 - 2.0 * s2 + s;
    let h01 = -2.0 * s3 + 3.0 * s2;
    let h11 = s3 - s2;
    let (a, b) = (h * h10, h * h11);
    // one pass over zipped slices (the operator form makes three temporaries; indexing checks
    // each of the four bounds per entry)
    let ends = y0.as_slice().iter().zip(f0.as_slice()).zip(y1.as_slice().iter().zip(f1.as_slice()));
    for (yi, ((&y0i, &f0i), (&y1i, &f1i))) in y.as_mut_slice().iter_mut().zip(ends) {
        *yi = y0i * h00 + f0i * a + y1i * h01 + f1i * b;
    }
}

/// Checks shared by the tableaux' tests.
#[cfg(test)]
pub(crate) mod check {
    use nalgebra::DMatrix;

    use super::*;

    /// Residuals of the order conditions up to order 4 (the eight trees) for weights `w`
    /// against θ: the step's weights at θ = 1, a dense output's bᵢ(θ) otherwise.
    pub fn residuals(tab: &Tableau, w: &[f64], theta: f64) -> [f64; 8] {
        let (a, c) = (&tab.a, &tab.c);
        let n = tab.stages();
        let s = |f: &dyn Fn(usize) -> f64| (0..n).map(|i| w[i] * f(i)).sum::<f64>();
        let ac = |i: usize| (0..n).map(|j| a[i][j] * c[j]).sum::<f64>();
        let ac2 = |i: usize| (0..n).map(|j| a[i][j] * c[j] * c[j]).sum::<f64>();
        let aac = |i: usize| (0..n).map(|j| a[i][j] * ac(j)).sum::<f64>();
        let t = theta;
        [
            s(&|_| 1.0) - t,
            s(&|i| c[i]) - t.powi(2) / 2.0,
            s(&|i| c[i] * c[i]) - t.powi(3) / 3.0,
            s(&|i| ac(i)) - t.powi(3) / 6.0,
            s(&|i| c[i].powi(3)) - t.powi(4) / 4.0,
            s(&|i| c[i] * ac(i)) - t.powi(4) / 8.0,
            s(&|i| ac2(i)) - t.powi(4) / 12.0,
            s(&|i| aac(i)) - t.powi(4) / 24.0,
        ]
    }

    /// Every row sums to its c (the stage times are consistent).
    pub fn rows_sum_to_c(tab: &Tableau) {
        for i in 0..tab.stages() {
            let row: f64 = tab.a[i].iter().sum();
            assert!((row - tab.c[i]).abs() < 1e-14, "row sum {i}: {row} against c = {}", tab.c[i]);
        }
    }

    /// R(z) on y' = λy at a large negative z: L-stability asks R(−∞) = 0.
    pub fn stability_at(tab: &Tableau, z: f64) -> f64 {
        let n = tab.stages();
        let mut k = vec![0.0; n];
        k[0] = z;
        for i in 1..n {
            let base: f64 = 1.0 + (0..i).map(|j| tab.a[i][j] * k[j]).sum::<f64>();
            k[i] = z * base / (1.0 - z * tab.gamma);
        }
        1.0 + (0..n).map(|i| tab.b[i] * k[i]).sum::<f64>()
    }

    /// I − hγJ factorized, on the system reduced by `n` coordinates with p′ = v (0: whole).
    pub fn newton_matrix(jac: &DMatrix<f64>, h: f64, gamma: f64, n: usize) -> NewtonMatrix {
        let mut m = NewtonMatrix::new(jac.nrows(), n);
        m.factor(jac, h * gamma);
        m
    }

    /// |x(1) − cos 1| for x'' = −x from (1, 0) in n fixed steps, with the stage solves on the
    /// whole system (`reduced` false) or on the speed alone.
    pub fn oscillator_error(tab: &Tableau, n: usize, reduced: bool) -> f64 {
        let jac = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let mut rhs = |_t: f64, y: &DVector<f64>, out: &mut DVector<f64>| out.gemv(1.0, &jac, y, 0.0);
        let h = 1.0 / n as f64;
        let lu = newton_matrix(&jac, h, tab.gamma, reduced as usize);
        assert_eq!(lu.is_reduced(), reduced);
        let mut y = DVector::from_vec(vec![1.0, 0.0]);
        let mut work = StepWork::new(2, tab.stages());
        for i in 0..n {
            let k1 = &jac * &y;
            y = step(tab, &mut rhs, i as f64 * h, &y, &k1, h, &lu, 1e-14, 0.0, &mut work).unwrap().y1;
        }
        (y[0] - 1f64.cos()).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::check::*;
    use super::*;

    #[test]
    fn order_conditions_hold() {
        let t = Tableau::esdirk32();
        rows_sum_to_c(&t);
        let r = residuals(&t, &t.b, 1.0);
        assert!(r[..4].iter().all(|x| x.abs() < 1e-14), "third order: {r:?}");
        // embedded: order 2, and not third order
        let r = residuals(&t, &t.b_hat, 1.0);
        assert!(r[..2].iter().all(|x| x.abs() < 1e-14), "second order: {r:?}");
        assert!(r[2].abs() > 1e-2);
        let r = stability_at(&t, -1e8);
        assert!(r.abs() < 1e-6, "R(-1e8) = {r}");
    }

    #[test]
    fn third_order_convergence_on_a_linear_oscillator() {
        let tab = Tableau::esdirk32();
        for reduced in [false, true] {
            let (e1, e2) = (oscillator_error(&tab, 40, reduced), oscillator_error(&tab, 80, reduced));
            let order = (e1 / e2).log2();
            assert!((order - 3.0).abs() < 0.15, "reduced {reduced}: observed order {order}");
        }
        // the reduced stage solves give the same steps, to round-off
        let (whole, reduced) = (oscillator_error(&tab, 80, false), oscillator_error(&tab, 80, true));
        assert!((whole - reduced).abs() < 1e-12, "{whole:e} against {reduced:e}");
    }
}
