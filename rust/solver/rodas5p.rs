//! Rodas5P (G. Steinebach, "Construction of Rosenbrock–Wanner method Rodas5P and numerical
//! benchmarks within the Julia Differential Equations package", BIT Numer. Math. 63, 27, 2023,
//! doi:10.1007/s10543-023-00967-x): a Rosenbrock–Wanner method of order 5 with eight stages,
//! an embedded method of order 4, stiffly accurate and L-stable, with a dense output of order 4
//! (its error inside a step O(h⁵), the step's own O(h⁶)). The
//! coefficients (γ, aᵢⱼ, cᵢⱼ, the stage times, the γᵢ of ∂f/∂t and the interpolation weights
//! hᵢⱼ) are the paper's, as tabulated in SciML/OrdinaryDiffEq.jl (`Rodas5PTableau`).
//!
//! A Rosenbrock method solves one linear system per stage with the matrix of the step's start,
//! no Newton iteration. In the form of Hairer & Wanner (Solving ODEs II, §IV.7, (7.25)), with
//! J = ∂f/∂y(t₀, y₀) exact,
//!
//!   (I/(hγ) − J) uᵢ = f(t₀ + αᵢh, y₀ + Σⱼ<ᵢ aᵢⱼuⱼ) + Σⱼ<ᵢ (cᵢⱼ/h) uⱼ + γᵢ h ∂f/∂t,
//!
//! and, stiffly accurate, y₁ is the last stage's argument plus u₈ while the embedded solution is
//! that argument alone: the error estimate is u₈. The matrix is (I − hγJ)/(hγ), so the
//! factorization of I − hγJ the ESDIRK methods use serves here too.
//!
//! ∂f/∂t is a forward difference, as Hairer's RODAS code takes it, here between two
//! evaluations just inside the step (at t₀ + δ and t₀ + 2δ, δ = √ε·max(|t₀|, h)), which also
//! give f at the start as the limit from the right: a step that starts on a source breakpoint
//! integrates the law after it. The difference's error, about √ε of f's change over a step,
//! enters y₁ through h²·γᵢ and stays some eight orders below the step's own increment.

use nalgebra::DVector;

use crate::solver::esdirk::{error_norm, Rhs};
use crate::solver::linear::NewtonMatrix;

/// Stages.
const S: usize = 8;

/// The method's coefficients in the form of Hairer & Wanner (7.25).
#[derive(Debug, Clone)]
pub struct Rodas5P {
    pub gamma: f64,
    /// Stage arguments y₀ + Σⱼ aᵢⱼuⱼ (strictly lower).
    pub a: [[f64; S]; S],
    /// The cᵢⱼ/h·uⱼ terms of each stage's right-hand side (strictly lower).
    pub c: [[f64; S]; S],
    /// Stage times αᵢ as fractions of h.
    pub alpha: [f64; S],
    /// Weights γᵢ of h·∂f/∂t.
    pub d: [f64; S],
    /// Dense output: the vectors Σⱼ hq[j]·uⱼ, q = 1, 2, 3, of the interpolant.
    pub h: [[f64; S]; 3],
}

/// The result of one step.
pub struct StepResult {
    pub y1: DVector<f64>,
    /// The embedded estimate in the weighted norm (≤ 1 accepts the step).
    pub error: f64,
    pub rhs_evaluations: usize,
}

impl Rodas5P {
    pub fn new() -> Self {
        let gamma = 0.21193756319429014;
        let mut a = [[0.0; S]; S];
        a[1][0] = 3.0;
        a[2][..2].copy_from_slice(&[2.849394379747939, 0.45842242204463923]);
        a[3][..3].copy_from_slice(&[-6.954028509809101, 2.489845061869568, -10.358996098473584]);
        a[4][..4].copy_from_slice(&[2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641]);
        a[5][..5].copy_from_slice(&[-7.502846399306121, 2.561846144803919, -11.627539656261098, -0.18268767659942256, 0.030198172008377946]);
        // Stiffly accurate: stages 7 and 8 start from stage 6's solution, y₀ + Σ a₆ⱼuⱼ + u₆,
        // and from the embedded solution, that plus u₇.
        a[6] = a[5];
        a[6][5] = 1.0;
        a[7] = a[6];
        a[7][6] = 1.0;
        let mut c = [[0.0; S]; S];
        c[1][0] = -14.155112264123755;
        c[2][..2].copy_from_slice(&[-17.97296035885952, -2.859693295451294]);
        c[3][..3].copy_from_slice(&[147.12150275711716, -1.41221402718213, 71.68940251302358]);
        c[4][..4].copy_from_slice(&[165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306]);
        c[5][..5].copy_from_slice(&[24.854864614690072, -3.0009227002832186, 47.4931110020768, 5.5814197821558125, -0.6610691825249471]);
        c[6][..6].copy_from_slice(&[30.91273214028599, -3.1208243349937974, 77.79954646070892, 34.28646028294783, -19.097331116725623, -28.087943162872662]);
        c[7][..7].copy_from_slice(&[
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ]);
        let alpha = [0.0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716, 0.4288403609558664, 1.0, 1.0, 1.0];
        let d = [gamma, -0.42387512638858027, -0.3384627126235924, 1.8046452872882734, 2.325825639765069, 0.0, 0.0, 0.0];
        let h = [
            [
                25.948786856663858,
                -2.5579724845846235,
                10.433815404888879,
                -2.3679251022685204,
                0.524948541321073,
                1.1241088310450404,
                0.4272876194431874,
                -0.17202221070155493,
            ],
            [
                -9.91568850695171,
                -0.9689944594115154,
                3.0438037242978453,
                -24.495224566215796,
                20.176138334709044,
                15.98066361424651,
                -6.789040303419874,
                -6.710236069923372,
            ],
            [
                11.419903575922262,
                2.8879645146136994,
                72.92137995996029,
                80.12511834622643,
                -52.072871366152654,
                -59.78993625266729,
                -0.15582684282751913,
                4.883087185713722,
            ],
        ];
        Rodas5P { gamma, a, c, alpha, d, h }
    }
}

impl Default for Rodas5P {
    fn default() -> Self {
        Self::new()
    }
}

/// The vectors of one step, allocated once per run; after a step it holds the dense output.
pub struct Work {
    u: Vec<DVector<f64>>,
    arg: DVector<f64>,
    f0: DVector<f64>,
    ft: DVector<f64>,
    scale: DVector<f64>,
    /// Σⱼ h_qj uⱼ of the last step, q = 1, 2, 3.
    dense: [DVector<f64>; 3],
}

impl Work {
    pub fn new(dim: usize) -> Self {
        let z = || DVector::zeros(dim);
        Work { u: (0..S).map(|_| z()).collect(), arg: z(), f0: z(), ft: z(), scale: z(), dense: [z(), z(), z()] }
    }
}

/// One step from (t0, y0), given the factorization of I − hγJ with the exact Jacobian J at
/// (t0, y0). `rhs(t, y, out)` writes f(t, y) into `out`; it is evaluated only inside
/// (t0, t0 + h]. Returns `None` when a linear solve fails.
#[allow(clippy::too_many_arguments)]
pub fn step(tab: &Rodas5P, rhs: &mut Rhs<'_>, t0: f64, y0: &DVector<f64>, h: f64, lu: &NewtonMatrix, atol: f64, rtol: f64, w: &mut Work) -> Option<StepResult> {
    let Work { u, arg, f0, ft, scale, dense } = w;
    // f and ∂f/∂t at the start from two evaluations just inside the step, at t0 + δ and
    // t0 + 2δ: a step that starts on a source breakpoint follows the law on its right, which
    // an evaluation at t0 itself need not give (a table takes the segment before a knot, and a
    // forward difference from there would see the jump as a slope of jump/δ).
    let delta = (f64::EPSILON.sqrt() * t0.abs().max(h)).min(0.25 * h);
    let (t1, t2) = (t0 + delta, t0 + 2.0 * delta);
    rhs(t1, y0, f0);
    rhs(t2, y0, ft);
    // ft = (f(t2) − f(t1))/(t2 − t1), then f0 = f(t1) − (t1 − t0)·ft (both differences exact)
    ft.axpy(-1.0, f0, 1.0);
    *ft /= t2 - t1;
    f0.axpy(-(t1 - t0), ft, 1.0);
    let mut evals = 2;
    let hg = h * tab.gamma;
    for i in 0..S {
        let (done, rest) = u.split_at_mut(i);
        let ui = &mut rest[0];
        if i == 0 {
            ui.copy_from(f0);
        } else {
            arg.copy_from(y0);
            for (j, uj) in done.iter().enumerate() {
                if tab.a[i][j] != 0.0 {
                    arg.axpy(tab.a[i][j], uj, 1.0);
                }
            }
            rhs(t0 + tab.alpha[i] * h, arg, ui);
            evals += 1;
            for (j, uj) in done.iter().enumerate() {
                ui.axpy(tab.c[i][j] / h, uj, 1.0);
            }
        }
        if tab.d[i] != 0.0 {
            ui.axpy(h * tab.d[i], ft, 1.0);
        }
        // (I/(hγ) − J)⁻¹ = hγ (I − hγJ)⁻¹
        *ui *= hg;
        if !lu.solve_mut(ui) {
            return None;
        }
    }
    // y₁ = (the last stage's argument) + u₈; `arg` holds that argument.
    let mut y1 = arg.clone();
    y1 += &u[S - 1];
    if y1.iter().any(|x| !x.is_finite()) {
        return None;
    }
    scale.zip_zip_apply(y0, &y1, |s, a, b| *s = atol + rtol * a.abs().max(b.abs()));
    let error = error_norm(&u[S - 1], scale);
    for (q, out) in dense.iter_mut().enumerate() {
        out.fill(0.0);
        for (j, uj) in u.iter().enumerate() {
            out.axpy(tab.h[q][j], uj, 1.0);
        }
    }
    Some(StepResult { y1, error, rhs_evaluations: evals })
}

/// The state at t0 + s·h inside the step just taken with `w`:
/// (1 − s)·y₀ + s·(y₁ + (1 − s)·(d₁ + s·(d₂ + s·d₃))), into `y`.
pub fn dense(w: &Work, y0: &DVector<f64>, y1: &DVector<f64>, s: f64, y: &mut DVector<f64>) {
    let [d1, d2, d3] = &w.dense;
    let r = 1.0 - s;
    let n = y.len();
    let (y0, y1, d1, d2, d3) = (&y0.as_slice()[..n], &y1.as_slice()[..n], &d1.as_slice()[..n], &d2.as_slice()[..n], &d3.as_slice()[..n]);
    for (i, yi) in y.as_mut_slice().iter_mut().enumerate() {
        *yi = r * y0[i] + s * (y1[i] + r * (d1[i] + s * (d2[i] + s * d3[i])));
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use super::*;
    use crate::solver::esdirk::check::newton_matrix;

    /// The method in the generalized form of Hairer & Wanner (7.4): stage arguments through
    /// α (strictly lower), the Jacobian terms through β = α + Γ (Γ lower with γ on its diagonal),
    /// and the weights of y₁, the embedded solution and the dense output on the kᵢ = Σⱼ Γ⁻¹ᵢⱼuⱼ.
    struct General {
        alpha: DMatrix<f64>,
        beta: DMatrix<f64>,
        gamma_mat: DMatrix<f64>,
        tab: Rodas5P,
    }

    impl General {
        fn new() -> Self {
            let tab = Rodas5P::new();
            let a = DMatrix::from_fn(S, S, |i, j| tab.a[i][j]);
            let c = DMatrix::from_fn(S, S, |i, j| tab.c[i][j]);
            // Γ⁻¹ = I/γ − C
            let gamma_mat = (DMatrix::identity(S, S) / tab.gamma - c).try_inverse().unwrap();
            let alpha = &a * &gamma_mat;
            let beta = &alpha + &gamma_mat;
            General { alpha, beta, gamma_mat, tab }
        }

        /// u-weights m of y₀ + Σ mⱼuⱼ to k-weights b = Γᵀm.
        fn weights(&self, m: &[f64]) -> DVector<f64> {
            self.gamma_mat.transpose() * DVector::from_row_slice(m)
        }

        fn b(&self) -> DVector<f64> {
            let mut m = self.tab.a[S - 1];
            m[S - 1] = 1.0;
            self.weights(&m)
        }

        fn b_hat(&self) -> DVector<f64> {
            self.weights(&self.tab.a[S - 1])
        }

        /// The dense output's weights at θ.
        fn b_theta(&self, theta: f64) -> DVector<f64> {
            let mut m = self.tab.a[S - 1];
            m[S - 1] = 1.0;
            let h = &self.tab.h;
            let w: Vec<f64> = (0..S).map(|j| theta * m[j] + theta * (1.0 - theta) * (h[0][j] + theta * (h[1][j] + theta * h[2][j]))).collect();
            self.weights(&w)
        }
    }

    /// A rooted tree: its order and its subtrees (indices into the list of smaller trees).
    struct Tree {
        order: usize,
        children: Vec<usize>,
    }

    /// Every rooted tree up to `max` vertices, by order.
    fn trees(max: usize) -> Vec<Tree> {
        fn multisets(list: &[Tree], left: usize, below: usize, cur: &mut Vec<usize>, out: &mut Vec<Vec<usize>>) {
            if left == 0 {
                out.push(cur.clone());
                return;
            }
            for k in 0..below {
                if list[k].order <= left {
                    cur.push(k);
                    multisets(list, left - list[k].order, k + 1, cur, out);
                    cur.pop();
                }
            }
        }
        let mut list = vec![Tree { order: 1, children: vec![] }];
        for n in 2..=max {
            let mut out = Vec::new();
            let known = list.len();
            multisets(&list, n - 1, known, &mut Vec::new(), &mut out);
            list.extend(out.into_iter().map(|children| Tree { order: n, children }));
        }
        list
    }

    /// γ(t), the tree's density: the product of the orders of all its subtrees.
    fn density(list: &[Tree], t: usize) -> f64 {
        list[t].order as f64 * list[t].children.iter().map(|&c| density(list, c)).product::<f64>()
    }

    /// The elementary weight vector Φ(t) over the stages: a vertex with one son takes that son
    /// through β (f′ sees the Jacobian terms), one with several through α (f⁽ᵐ⁾ sees α only).
    fn phi(g: &General, list: &[Tree], t: usize) -> DVector<f64> {
        let ch = &list[t].children;
        match ch.len() {
            0 => DVector::from_element(S, 1.0),
            1 => &g.beta * phi(g, list, ch[0]),
            _ => ch.iter().fold(DVector::from_element(S, 1.0), |acc, &c| acc.component_mul(&(&g.alpha * phi(g, list, c)))),
        }
    }

    /// Residuals b·Φ(t) − θ^ρ(t)/γ(t) of every tree up to order 5, with their orders.
    fn residuals(g: &General, b: &DVector<f64>, theta: f64) -> Vec<(usize, f64)> {
        let list = trees(5);
        (0..list.len()).map(|t| (list[t].order, b.dot(&phi(g, &list, t)) - theta.powi(list[t].order as i32) / density(&list, t))).collect()
    }

    #[test]
    fn there_are_seventeen_trees_up_to_order_five() {
        let list = trees(5);
        let per_order: Vec<usize> = (1..=5).map(|n| list.iter().filter(|t| t.order == n).count()).collect();
        assert_eq!(per_order, vec![1, 1, 2, 4, 9]);
        // the densities of the order-4 trees: τ⁴ bushy 4, [[τ],τ] 8, [[τ,τ]] 12, chain 24
        let mut d4: Vec<f64> = (0..list.len()).filter(|&t| list[t].order == 4).map(|t| density(&list, t)).collect();
        d4.sort_by(f64::total_cmp);
        assert_eq!(d4, vec![4.0, 8.0, 12.0, 24.0]);
    }

    #[test]
    fn the_stage_times_and_time_weights_are_consistent() {
        let g = General::new();
        for i in 0..S {
            let alpha_i: f64 = g.alpha.row(i).sum();
            assert!((alpha_i - g.tab.alpha[i]).abs() < 1e-13, "α{i}: {alpha_i} against {}", g.tab.alpha[i]);
            // γᵢ = γ + Σⱼ<ᵢ γᵢⱼ, the row sums of Γ: what the autonomous form asks of ∂f/∂t
            let gamma_i: f64 = g.gamma_mat.row(i).sum();
            assert!((gamma_i - g.tab.d[i]).abs() < 1e-13, "γ{i}: {gamma_i} against {}", g.tab.d[i]);
        }
    }

    #[test]
    fn order_conditions_hold_to_order_five() {
        let g = General::new();
        for (order, r) in residuals(&g, &g.b(), 1.0) {
            assert!(r.abs() < 1e-13, "order {order}: residual {r}");
        }
        // the embedded solution: order 4, and not order 5
        let r = residuals(&g, &g.b_hat(), 1.0);
        for &(order, x) in r.iter().filter(|(o, _)| *o <= 4) {
            assert!(x.abs() < 1e-13, "embedded, order {order}: residual {x}");
        }
        let worst5 = r.iter().filter(|(o, _)| *o == 5).map(|(_, x)| x.abs()).fold(0.0, f64::max);
        assert!(worst5 > 1e-4, "the embedded method is of order 5 too: {worst5}");
        // the chain (linear) conditions hold to order 6 and not 7: R(z) = eᶻ + O(z⁷)
        let (b, mut v) = (g.b(), DVector::from_element(S, 1.0));
        let mut chain = Vec::new();
        for k in 1..=6 {
            v = &g.beta * v;
            let factorial: f64 = (1..=k + 1).map(|x| x as f64).product();
            chain.push(b.dot(&v) * factorial - 1.0);
        }
        assert!(chain[..5].iter().all(|x| x.abs() < 1e-11), "{chain:?}");
        assert!(chain[5].abs() > 1e-2, "{chain:?}");
    }

    /// y′ = Ay with A = [[σ, −ω], [ω, σ]] (eigenvalues σ ± iω) in one step of size 1:
    /// the growth |y₁|/|y₀| is |R(σ + iω)|.
    fn growth(sigma: f64, omega: f64) -> f64 {
        let tab = Rodas5P::new();
        let jac = DMatrix::from_row_slice(2, 2, &[sigma, -omega, omega, sigma]);
        let mut rhs = |_t: f64, y: &DVector<f64>, out: &mut DVector<f64>| out.gemv(1.0, &jac, y, 0.0);
        let y0 = DVector::from_vec(vec![1.0, 0.0]);
        let lu = newton_matrix(&jac, 1.0, tab.gamma, 0);
        let mut w = Work::new(2);
        step(&tab, &mut rhs, 0.0, &y0, 1.0, &lu, 1.0, 0.0, &mut w).unwrap().y1.norm()
    }

    /// A step that starts on a jump of f in t follows the law on the jump's right: y′ = 0 up to
    /// t = 0 and y′ = 1 + t after it, from y(0) = 0, gives y(h) = h + h²/2.
    #[test]
    fn a_step_from_a_breakpoint_integrates_the_law_after_it() {
        let tab = Rodas5P::new();
        let mut rhs = |t: f64, _y: &DVector<f64>, out: &mut DVector<f64>| out[0] = if t > 0.0 { 1.0 + t } else { 0.0 };
        let jac = DMatrix::zeros(1, 1);
        for h in [1e-6, 1e-2, 0.5] {
            let lu = newton_matrix(&jac, h, tab.gamma, 0);
            let mut w = Work::new(1);
            let res = step(&tab, &mut rhs, 0.0, &DVector::zeros(1), h, &lu, 1e-9, 1e-9, &mut w).unwrap();
            let exact = h + 0.5 * h * h;
            assert!((res.y1[0] - exact).abs() < 1e-9 * exact, "h = {h}: {} against {exact}", res.y1[0]);
            assert!(res.error < 1.0, "h = {h}: estimate {}", res.error);
            let mut y = DVector::zeros(1);
            dense(&w, &DVector::zeros(1), &res.y1, 0.5, &mut y);
            let mid = y[0];
            let exact = 0.5 * h + 0.125 * h * h;
            assert!((mid - exact).abs() < 1e-9 * exact, "h = {h}: dense {mid} against {exact}");
        }
    }

    #[test]
    fn l_stable() {
        // R(−∞) = 0: the stiff limit is damped, not passed on
        for z in [-1e4, -1e6, -1e8] {
            let r = growth(z, 0.0);
            assert!(r < 1e-2 * 1e4 / -z, "|R({z})| = {r}");
        }
        // A-stable: no growth anywhere on the imaginary axis or to its left
        for omega in [0.1, 0.5, 1.0, 2.0, 5.0, 10.0, 30.0, 100.0, 1e3, 1e5] {
            for sigma in [0.0, -0.1, -1.0, -10.0] {
                let r = growth(sigma, omega);
                assert!(r <= 1.0 + 1e-12, "|R({sigma} + {omega}i)| = {r}");
            }
        }
    }

    /// Fixed steps of `n` per unit time on y′ = f(t, y) from y(0) over [0, t_end];
    /// returns the final state.
    fn integrate(f: &dyn Fn(f64, &DVector<f64>) -> DVector<f64>, jac: &dyn Fn(f64, &DVector<f64>) -> DMatrix<f64>, y0: DVector<f64>, t_end: f64, n: usize) -> DVector<f64> {
        let tab = Rodas5P::new();
        let h = t_end / n as f64;
        let mut y = y0;
        let mut w = Work::new(y.len());
        let mut rhs = |t: f64, y: &DVector<f64>, out: &mut DVector<f64>| out.copy_from(&f(t, y));
        // the two-dimensional problems are x″ = g(t, x, x′): their solves on x′ alone
        let positions = y.len() / 2;
        for k in 0..n {
            let t = k as f64 * h;
            let lu = newton_matrix(&jac(t, &y), h, tab.gamma, positions);
            assert_eq!(lu.is_reduced(), positions > 0);
            y = step(&tab, &mut rhs, t, &y, h, &lu, 1.0, 0.0, &mut w).unwrap().y1;
        }
        y
    }

    /// A test problem: f(t, y) and its Jacobian.
    type Problem = (Box<dyn Fn(f64, &DVector<f64>) -> DVector<f64>>, Box<dyn Fn(f64, &DVector<f64>) -> DMatrix<f64>>);

    fn oscillator() -> Problem {
        let a = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let b = a.clone();
        (Box::new(move |_t: f64, y: &DVector<f64>| &a * y), Box::new(move |_t: f64, _y: &DVector<f64>| b.clone()))
    }

    /// x″ = −x − x³ + cos 2t from (1, 0): nonlinear and non-autonomous.
    fn duffing() -> Problem {
        (
            Box::new(|t: f64, y: &DVector<f64>| DVector::from_vec(vec![y[1], -y[0] - y[0].powi(3) + (2.0 * t).cos()])),
            Box::new(|_t: f64, y: &DVector<f64>| DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0 - 3.0 * y[0] * y[0], 0.0])),
        )
    }

    /// On a linear problem only the chain trees count, and Rodas5P satisfies the order-6 chain
    /// condition too (`order_conditions_hold_to_order_five` checks it): its stability function
    /// matches eᶻ to O(z⁷), so the global error falls at the sixth order here.
    #[test]
    fn sixth_order_convergence_on_a_linear_oscillator() {
        let (f, jac) = oscillator();
        let t_end = 10.0;
        let error = |n: usize| {
            let y = integrate(&f, &jac, DVector::from_vec(vec![1.0, 0.0]), t_end, n);
            (y[0] - t_end.cos()).abs().max((y[1] + t_end.sin()).abs())
        };
        let (e1, e2, e3) = (error(50), error(100), error(200));
        let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
        assert!((p1 - 6.0).abs() < 0.25 && (p2 - 6.0).abs() < 0.25, "observed orders {p1}, {p2} (errors {e1:e} {e2:e} {e3:e})");
    }

    /// Nonlinear and non-autonomous (the forward-difference ∂f/∂t in play): fifth order,
    /// against a run with 25 times the steps (its own error some 10⁷ times smaller).
    #[test]
    fn fifth_order_convergence_on_a_forced_duffing_oscillator() {
        let (f, jac) = duffing();
        let y0 = DVector::from_vec(vec![1.0, 0.0]);
        let reference = integrate(&f, &jac, y0.clone(), 10.0, 40_000);
        let error = |n: usize| (integrate(&f, &jac, y0.clone(), 10.0, n) - &reference).amax();
        let (e1, e2, e3) = (error(400), error(800), error(1600));
        let (p1, p2) = ((e1 / e2).log2(), (e2 / e3).log2());
        assert!((p1 - 5.0).abs() < 0.4 && (p2 - 5.0).abs() < 0.3 && p2 < p1, "observed orders {p1}, {p2} (errors {e1:e} {e2:e} {e3:e})");
    }

    /// One step of size h on the Duffing oscillator from (1, 0): the true local error (against
    /// 200 steps of h/200), the embedded estimate (unscaled: atol 1, rtol 0) and the dense
    /// output's error at s (against 200 steps to s·h).
    fn one_step(h: f64, s: f64) -> (f64, f64, f64) {
        let tab = Rodas5P::new();
        let (f, jac) = duffing();
        let mut rhs = |t: f64, y: &DVector<f64>, out: &mut DVector<f64>| out.copy_from(&f(t, y));
        let y0 = DVector::from_vec(vec![1.0, 0.0]);
        let lu = newton_matrix(&jac(0.0, &y0), h, tab.gamma, 1);
        let mut w = Work::new(2);
        let res = step(&tab, &mut rhs, 0.0, &y0, h, &lu, 1.0, 0.0, &mut w).unwrap();
        let local = (&res.y1 - integrate(&f, &jac, y0.clone(), h, 200)).amax();
        let mut y = DVector::zeros(2);
        dense(&w, &y0, &res.y1, s, &mut y);
        let dense_error = (y - integrate(&f, &jac, y0.clone(), s * h, 200)).amax();
        // error_norm is an RMS over the two components
        (local, res.error * 2f64.sqrt(), dense_error)
    }

    #[test]
    fn the_embedded_estimate_is_of_order_five_per_step() {
        // the embedded method is of order 4: its difference from y₁ is O(h⁵), while y₁'s own
        // local error is O(h⁶), below the estimate
        let (l1, e1, _) = one_step(0.1, 0.5);
        let (l2, e2, _) = one_step(0.05, 0.5);
        let p = (e1 / e2).log2();
        assert!((p - 5.0).abs() < 0.2, "estimate order {p} ({e1:e}, {e2:e})");
        let q = (l1 / l2).log2();
        assert!((q - 6.0).abs() < 0.25, "local order {q} ({l1:e}, {l2:e})");
        assert!(l2 < 0.1 * e2, "the estimate does not bound the local error: {l2:e} against {e2:e}");
    }

    #[test]
    fn the_dense_output_is_of_order_four() {
        let g = General::new();
        for theta in [0.1, 0.25, 0.37, 0.5, 0.75, 0.9] {
            let b = g.b_theta(theta);
            for (order, r) in residuals(&g, &b, theta) {
                if order <= 4 {
                    assert!(r.abs() < 1e-12, "θ = {theta}, order {order}: residual {r}");
                }
            }
        }
        // it ends on the step's own solution
        assert!((g.b_theta(1.0) - g.b()).amax() < 1e-13);
        // inside a step of size h its error is O(h⁵)
        for s in [0.2, 0.37, 0.8] {
            let (_, _, d1) = one_step(0.05, s);
            let (_, _, d2) = one_step(0.025, s);
            let p = (d1 / d2).log2();
            assert!((p - 5.0).abs() < 0.2, "s = {s}: dense output local order {p} ({d1:e}, {d2:e})");
        }
    }

    /// Prothero–Robinson, y′ = λ(y − cos t) − sin t from y(0) = 1: the solution is cos t for
    /// every λ; the error at t = 1.5 after n steps.
    fn prothero_robinson_error(lambda: f64, n: usize) -> f64 {
        let f = move |t: f64, y: &DVector<f64>| DVector::from_element(1, lambda * (y[0] - t.cos()) - t.sin());
        let jac = move |_t: f64, _y: &DVector<f64>| DMatrix::from_element(1, 1, lambda);
        (integrate(&f, &jac, DVector::from_element(1, 1.0), 1.5, n)[0] - 1.5f64.cos()).abs()
    }

    /// Where hλ ≪ −1 a method whose stages are less accurate than its order loses order, down to
    /// its stage order or below (Hairer & Wanner II, §IV.15). Rodas5P keeps the error falling
    /// at about h³·⁴ and shrinking like 1/|λ| in the stiff limit; in the transition (hλ from −1
    /// to −100) it falls at h³ or faster. Measured (n = 10, 20, 40): λ = −10⁴: 3.2e-10, 2.8e-11,
    /// 2.7e-12; λ = −10²: 5.6e-9, 7.0e-10, 4.1e-11; λ = −1 (not stiff): 1.3e-9, 3.8e-11, 1.1e-12.
    #[test]
    fn no_order_collapse_on_the_stiff_prothero_robinson_problem() {
        let ns = [10, 20, 40, 80];
        for lambda in [-10.0, -1e2, -1e3, -1e4, -1e6, -1e8] {
            let e: Vec<f64> = ns.iter().map(|&n| prothero_robinson_error(lambda, n)).collect();
            assert!(e[0] < 1e-8, "λ = {lambda}: error {e:?}");
            for k in 0..ns.len() - 1 {
                // down to a floor of a few 1e-12, where round-off and the differenced ∂f/∂t
                // (its relative error √ε, times |∂f/∂t| ~ |λ|) take over
                if e[k + 1] > 3e-12 {
                    let p = (e[k] / e[k + 1]).log2();
                    assert!(p > 2.5, "λ = {lambda}, n = {}: order {p} ({e:?})", ns[k + 1]);
                }
            }
        }
        // the stiff limit: order above 3 and the error ∝ 1/|λ|
        for lambda in [-1e4, -1e6, -1e8] {
            let e: Vec<f64> = ns[..3].iter().map(|&n| prothero_robinson_error(lambda, n)).collect();
            let p = (e[0] / e[2]).log2() / 2.0;
            assert!(p > 3.1, "λ = {lambda}: order {p} ({e:?})");
            let scaled = e[0] * -lambda;
            assert!((scaled / (prothero_robinson_error(-1e4, 10) * 1e4) - 1.0).abs() < 0.1, "λ = {lambda}: |λ|·error {scaled:e}");
        }
    }
}
