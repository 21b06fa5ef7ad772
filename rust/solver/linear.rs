//! The linear system of every stage solve, I − cJ (c = hγ), factorized once and solved in place.
//!
//! A driveline's state is y = (p, v, z): n coordinates, their speeds and the sources' states,
//! and p′ = v exactly, so its Jacobian is
//!
//!   J = [0 I 0; Ap Av Az; Gp Gv Gz].
//!
//! The first block row of (I − cJ)Δ = r reads Δp = r_p + cΔv; putting that into the others
//! leaves a system in (Δv, Δz) alone,
//!
//!   [I − cAv − c²Ap, −cAz; −cGv − c²Gp, I − cGz] (Δv, Δz) = (r_v + cAp r_p, r_z + cGp r_p),
//!
//! of size n + n_z instead of 2n + n_z: the same solution, with no approximation. The reduction
//! is made only where the Jacobian's first n rows are exactly [0 I 0] (checked at every
//! factorization); any other Jacobian is factorized whole, which is the same code with no
//! coordinate eliminated.

use nalgebra::{DMatrix, DVector};

/// I − cJ, factorized by Gaussian elimination with partial pivoting, into buffers kept for the
/// run: neither a factorization nor a solve allocates.
pub struct NewtonMatrix {
    /// The coordinates the caller declares to have p′ = v (the first n of the state).
    declared: usize,
    /// The coordinates eliminated in the present factorization: `declared`, or 0 when J did
    /// not have the structure.
    reduced: usize,
    /// The factorized system's size, dim − reduced.
    m: usize,
    c: f64,
    /// L (unit diagonal, below) and U (on and above) of the m × m system, column-major.
    lu: Vec<f64>,
    /// The row swapped with row k at elimination step k.
    pivots: Vec<usize>,
    /// c·J's rows after the first `reduced` in its first `reduced` columns, (m × reduced,
    /// column-major): the c(Ap; Gp) that carries r_p into the reduced right-hand side.
    coupling: Vec<f64>,
    singular: bool,
}

impl NewtonMatrix {
    /// Buffers for a state of length `dim` whose first `n` coordinates have p′ = v (the n
    /// after them their speeds); `n` = 0 declares no such structure.
    pub fn new(dim: usize, n: usize) -> Self {
        assert!(2 * n <= dim, "{n} coordinates and their speeds do not fit a state of {dim}");
        NewtonMatrix { declared: n, reduced: 0, m: 0, c: 0.0, lu: vec![0.0; dim * dim], pivots: vec![0; dim], coupling: vec![0.0; dim * n], singular: true }
    }

    /// Factorize I − cJ for the Jacobian `jac` (dim × dim).
    pub fn factor(&mut self, jac: &DMatrix<f64>, c: f64) {
        let dim = jac.nrows();
        assert!(jac.ncols() == dim && self.pivots.len() == dim, "a {}×{} Jacobian for a Newton matrix of {}", dim, jac.ncols(), self.pivots.len());
        let k = if has_structure(jac, self.declared) { self.declared } else { 0 };
        (self.reduced, self.m, self.c) = (k, dim - k, c);
        at_constant_size!(self.m, |m| self.factor_sized(m, jac));
    }

    #[inline(always)]
    fn factor_sized(&mut self, m: usize, jac: &DMatrix<f64>) {
        let (k, c) = (self.reduced, self.c);
        let dim = m + k;
        let j = jac.as_slice();
        let (a, b) = (&mut self.lu[..m * m], &mut self.coupling[..m * k]);
        // The reduced matrix I − c·J[k.., k..] − c²·[J[k.., ..k] 0] (k = 0: I − cJ), by columns.
        for (col, a_col) in a.chunks_exact_mut(m).enumerate() {
            for (x, &jx) in a_col.iter_mut().zip(&j[(k + col) * dim + k..(k + col + 1) * dim]) {
                *x = -c * jx;
            }
            a_col[col] += 1.0;
        }
        for col in 0..k {
            let (a_col, b_col) = (&mut a[col * m..(col + 1) * m], &mut b[col * m..(col + 1) * m]);
            for ((x, y), &jx) in a_col.iter_mut().zip(b_col.iter_mut()).zip(&j[col * dim + k..(col + 1) * dim]) {
                let cj = c * jx;
                *y = cj;
                *x -= c * cj;
            }
        }
        self.singular = !lu_in_place(a, m, &mut self.pivots[..m]);
    }

    /// Whether the present factorization is of the reduced system.
    pub fn is_reduced(&self) -> bool {
        self.reduced > 0
    }

    /// r ← (I − cJ)⁻¹ r; false when the matrix is singular.
    pub fn solve_mut(&self, r: &mut DVector<f64>) -> bool {
        if self.singular {
            return false;
        }
        // The size as a constant for the small systems of a driveline, so that every loop of
        // the solve is unrolled (at these sizes the loops' own overhead is most of the work).
        at_constant_size!(self.m, |m| self.solve_sized(m, r));
        true
    }

    #[inline(always)]
    fn solve_sized(&self, m: usize, r: &mut DVector<f64>) {
        let (k, c) = (self.reduced, self.c);
        let (rp, x) = r.as_mut_slice().split_at_mut(k);
        let x = &mut x[..m];
        // (r_v, r_z) + c(Ap; Gp) r_p
        for (&p, column) in rp.iter().zip(self.coupling.chunks_exact(m)) {
            for (xi, &b) in x.iter_mut().zip(column) {
                *xi += b * p;
            }
        }
        lu_solve(&self.lu[..m * m], m, &self.pivots[..m], x);
        // Δp = r_p + cΔv
        for (p, &v) in rp.iter_mut().zip(x.iter()) {
            *p += c * v;
        }
    }
}

/// Whether the first n rows of `jac` are exactly [0 I 0] (row i: 1 in column n + i, else 0).
fn has_structure(jac: &DMatrix<f64>, n: usize) -> bool {
    let dim = jac.nrows();
    jac.as_slice().chunks_exact(dim).enumerate().all(|(j, col)| col[..n].iter().enumerate().all(|(i, &x)| x == if j == n + i { 1.0 } else { 0.0 }))
}

/// LU factorization with partial pivoting of the m × m column-major `a` in place (L's unit
/// diagonal implied); false when a pivot is zero (the matrix is singular).
#[inline(always)]
fn lu_in_place(a: &mut [f64], m: usize, pivots: &mut [usize]) -> bool {
    let mut regular = true;
    for k in 0..m {
        let col = &a[k * m..(k + 1) * m];
        let p = (k..m).fold(k, |best, i| if col[i].abs() > col[best].abs() { i } else { best });
        pivots[k] = p;
        if p != k {
            for j in 0..m {
                a.swap(j * m + k, j * m + p);
            }
        }
        let d = a[k * m + k];
        if d == 0.0 || !d.is_finite() {
            regular = false;
            continue;
        }
        let (left, right) = a.split_at_mut((k + 1) * m);
        let lk = &mut left[k * m + k + 1..(k + 1) * m];
        for l in lk.iter_mut() {
            *l /= d;
        }
        for j in 0..m - k - 1 {
            let cj = &mut right[j * m..(j + 1) * m];
            let u = cj[k];
            if u != 0.0 {
                for (x, &l) in cj[k + 1..].iter_mut().zip(lk.iter()) {
                    *x -= l * u;
                }
            }
        }
    }
    regular
}

/// x ← A⁻¹x from `lu_in_place`'s factors.
#[inline(always)]
fn lu_solve(lu: &[f64], m: usize, pivots: &[usize], x: &mut [f64]) {
    for (k, &p) in pivots.iter().enumerate() {
        x.swap(k, p);
    }
    for k in 0..m {
        let xk = x[k];
        for (xi, &l) in x[k + 1..].iter_mut().zip(&lu[k * m + k + 1..(k + 1) * m]) {
            *xi -= l * xk;
        }
    }
    for k in (0..m).rev() {
        x[k] /= lu[k * m + k];
        let xk = x[k];
        for (xi, &u) in x[..k].iter_mut().zip(&lu[k * m..k * m + k]) {
            *xi -= u * xk;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::test_models::Xorshift as Rand;

    /// A Jacobian of the mechanical structure: [0 I 0; Ap Av Az; Gp Gv Gz] with random blocks.
    fn structured(n: usize, nz: usize, rng: &mut Rand) -> DMatrix<f64> {
        let dim = 2 * n + nz;
        let mut j = DMatrix::from_fn(dim, dim, |_, _| 10.0 * rng.uniform());
        j.rows_mut(0, n).fill(0.0);
        for i in 0..n {
            j[(i, n + i)] = 1.0;
        }
        j
    }

    /// The solve against nalgebra's dense LU of I − cJ, relative to the solution's size.
    fn against_dense(jac: &DMatrix<f64>, c: f64, newton: &mut NewtonMatrix, rng: &mut Rand) -> f64 {
        let dim = jac.nrows();
        newton.factor(jac, c);
        let r = DVector::from_fn(dim, |_, _| rng.uniform());
        let exact = (DMatrix::identity(dim, dim) - c * jac).lu().solve(&r).unwrap();
        let mut x = r.clone();
        assert!(newton.solve_mut(&mut x));
        (x - &exact).amax() / exact.amax()
    }

    #[test]
    fn the_reduced_solve_is_the_dense_one() {
        let mut rng = Rand(0x9e3779b97f4a7c15);
        // sizes of the reduced system 1 to 10 (each its own unrolled code) and 12, 15 (the general one)
        for (n, nz) in [(1, 0), (2, 0), (1, 2), (3, 1), (5, 0), (3, 3), (6, 1), (6, 2), (8, 1), (4, 6), (7, 5), (12, 3)] {
            let mut newton = NewtonMatrix::new(2 * n + nz, n);
            for _ in 0..20 {
                let jac = structured(n, nz, &mut rng);
                // c from small (I − cJ near I) to large (c²Ap dominating)
                let c = 10f64.powf(-4.0 + 5.0 * (rng.uniform() + 1.0) / 2.0);
                let err = against_dense(&jac, c, &mut newton, &mut rng);
                assert!(newton.is_reduced());
                assert!(err < 1e-12, "n = {n}, n_z = {nz}, c = {c:e}: relative difference {err:e}");
            }
        }
    }

    #[test]
    fn a_jacobian_without_the_structure_is_solved_whole() {
        let mut rng = Rand(12345);
        let (n, nz) = (3, 1);
        let mut newton = NewtonMatrix::new(2 * n + nz, n);
        // one stray entry in the position rows, a speed coupling that is not 1, or none at all
        let mut stray = structured(n, nz, &mut rng);
        stray[(1, 0)] = 1e-300;
        let mut scaled = structured(n, nz, &mut rng);
        scaled[(2, n + 2)] = 1.0 + f64::EPSILON;
        let big = DMatrix::from_fn(13, 13, |_, _| rng.uniform());
        for jac in [stray, scaled, DMatrix::from_fn(2 * n + nz, 2 * n + nz, |_, _| rng.uniform())] {
            let err = against_dense(&jac, 0.3, &mut newton, &mut rng);
            assert!(!newton.is_reduced());
            assert!(err < 1e-12, "relative difference {err:e}");
        }
        // and back to the reduction when the structure holds again
        let err = against_dense(&structured(n, nz, &mut rng), 0.3, &mut newton, &mut rng);
        assert!(newton.is_reduced() && err < 1e-12);
        // no structure declared: always whole
        let mut dense = NewtonMatrix::new(2 * n + nz, 0);
        let err = against_dense(&structured(n, nz, &mut rng), 0.3, &mut dense, &mut rng);
        assert!(!dense.is_reduced() && err < 1e-12);
        // and above the unrolled sizes
        let mut dense = NewtonMatrix::new(13, 0);
        let err = against_dense(&big, 0.3, &mut dense, &mut rng);
        assert!(!dense.is_reduced() && err < 1e-12, "{err:e}");
    }

    #[test]
    fn a_singular_matrix_is_reported() {
        // I − cJ = 0 for J = I/c
        let mut newton = NewtonMatrix::new(2, 0);
        newton.factor(&DMatrix::identity(2, 2), 1.0);
        assert!(!newton.solve_mut(&mut DVector::from_element(2, 1.0)));
        // reduced: J = [0 1; a 0] with c²a = 1 makes I − c²Ap = 0
        let mut newton = NewtonMatrix::new(2, 1);
        newton.factor(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, 4.0, 0.0]), 0.5);
        assert!(newton.is_reduced());
        assert!(!newton.solve_mut(&mut DVector::from_element(2, 1.0)));
        // a regular one after it solves again
        newton.factor(&DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -4.0, 0.0]), 0.5);
        let mut x = DVector::from_vec(vec![1.0, 2.0]);
        assert!(newton.solve_mut(&mut x));
        // (I − cJ) x = r: x_p − 0.5 x_v = 1, 2 x_p + x_v = 2
        assert!((x[0] - 1.0).abs() < 1e-15 && x[1].abs() < 1e-15, "{x}");
    }
}
