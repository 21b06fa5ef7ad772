//! ESDIRK4(3)6L[2]SA (Kennedy & Carpenter, "Diagonally Implicit Runge–Kutta Methods for
//! Ordinary Differential Equations. A Review", NASA/TM-2016-219173, §6.2, Table 16): an
//! L-stable, stiffly accurate, fourth-order ESDIRK with six stages (five implicit, γ = 1/4),
//! stage order 2, and an embedded third-order method. The coefficients, the embedded weights
//! and the dense output are the paper's data.
//!
//! Its dense output bᵢ(θ) is of fourth order at every θ in the step (the paper's quartic
//! interpolant; `dense_output_is_fourth_order` checks the eight conditions), so outputs and
//! event locations between the step ends keep the step's order, where the cubic Hermite
//! interpolant would be one order short.

use std::f64::consts::SQRT_2;

use crate::solver::esdirk::Tableau;

impl Tableau {
    pub fn esdirk43() -> Self {
        let (g, r2) = (0.25, SQRT_2);
        let c = vec![0.0, 2.0 * g, (2.0 - r2) / 4.0, 5.0 / 8.0, 26.0 / 25.0, 1.0];
        let a31 = (1.0 - r2) / 8.0;
        let a41 = (5.0 - 7.0 * r2) / 64.0;
        let a43 = 7.0 * (1.0 + r2) / 32.0;
        let a51 = (-13796.0 - 54539.0 * r2) / 125000.0;
        let a53 = (506605.0 + 132109.0 * r2) / 437500.0;
        let a54 = 166.0 * (-97.0 + 376.0 * r2) / 109375.0;
        let b1 = (1181.0 - 987.0 * r2) / 13782.0;
        let b3 = 47.0 * (-267.0 + 1783.0 * r2) / 273343.0;
        let b4 = -16.0 * (-22922.0 + 3525.0 * r2) / 571953.0;
        let b5 = -15625.0 * (97.0 + 376.0 * r2) / 90749876.0;
        let b = vec![b1, b1, b3, b4, b5, g];
        let a = vec![
            vec![0.0; 6],
            vec![g, g, 0.0, 0.0, 0.0, 0.0],
            vec![a31, a31, g, 0.0, 0.0, 0.0],
            vec![a41, a41, a43, g, 0.0, 0.0],
            vec![a51, a51, a53, a54, g, 0.0],
            b.clone(),
        ];
        let bh1 = -480923228411.0 / 4982971448372.0;
        let b_hat = vec![
            bh1,
            bh1,
            6709447293961.0 / 12833189095359.0,
            3513175791894.0 / 6748737351361.0,
            -498863281070.0 / 6042575550617.0,
            2077005547802.0 / 8945017530137.0,
        ];
        // bᵢ(θ) = Σⱼ dense[i][j]·θ^(j+1), j = 0..3
        let d1 = vec![
            11963910384665.0 / 12483345430363.0,
            -69996760330788.0 / 18526599551455.0,
            32473635429419.0 / 7030701510665.0,
            -14668528638623.0 / 8083464301755.0,
        ];
        let dense = vec![
            d1.clone(),
            d1,
            vec![
                -28603264624.0 / 1970169629981.0,
                102610171905103.0 / 26266659717953.0,
                -38866317253841.0 / 6249835826165.0,
                21103455885091.0 / 7774428730952.0,
            ],
            vec![
                -3524425447183.0 / 2683177070205.0,
                74957623907620.0 / 12279805097313.0,
                -26705717223886.0 / 4265677133337.0,
                30155591475533.0 / 15293695940061.0,
            ],
            vec![
                -17173522440186.0 / 10195024317061.0,
                113853199235633.0 / 9983266320290.0,
                -121105382143155.0 / 6658412667527.0,
                119853375102088.0 / 14336240079991.0,
            ],
            vec![
                27308879169709.0 / 13030500014233.0,
                -84229392543950.0 / 6077740599399.0,
                1102028547503824.0 / 51424476870755.0,
                -63602213973224.0 / 6753880425717.0,
            ],
        ];
        Tableau { gamma: g, a, b, b_hat, c, embedded_order: 3, dense: Some(dense) }
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{DMatrix, DVector};

    use crate::solver::esdirk::check::*;
    use crate::solver::esdirk::{dense, step, StepWork, Tableau};

    #[test]
    fn order_conditions_hold() {
        let t = Tableau::esdirk43();
        rows_sum_to_c(&t);
        let r = residuals(&t, &t.b, 1.0);
        assert!(r.iter().all(|x| x.abs() < 1e-14), "fourth order: {r:?}");
        // embedded: third order, and not fourth
        let r = residuals(&t, &t.b_hat, 1.0);
        assert!(r[..4].iter().all(|x| x.abs() < 1e-14), "third order: {r:?}");
        assert!(r[4].abs() > 1e-3, "{r:?}");
        for z in [-1e4, -1e8] {
            let r = stability_at(&t, z);
            assert!(r.abs() < 1e-3 * 1e4 / -z, "R({z}) = {r}");
        }
    }

    #[test]
    fn dense_output_is_fourth_order() {
        let t = Tableau::esdirk43();
        let p = t.dense.as_ref().unwrap();
        for theta in [0.1f64, 0.25, 0.5, 0.75, 0.9, 1.0] {
            let w: Vec<f64> = p.iter().map(|row| row.iter().enumerate().map(|(j, d)| d * theta.powi(j as i32 + 1)).sum()).collect();
            let r = residuals(&t, &w, theta);
            assert!(r.iter().all(|x| x.abs() < 1e-13), "θ = {theta}: {r:?}");
        }
        // and it ends on the step's own solution
        let w1: Vec<f64> = p.iter().map(|row| row.iter().sum()).collect();
        assert!(w1.iter().zip(&t.b).all(|(x, b)| (x - b).abs() < 1e-14));
    }

    #[test]
    fn fourth_order_convergence_on_a_linear_oscillator() {
        let tab = Tableau::esdirk43();
        for reduced in [false, true] {
            let (e1, e2) = (oscillator_error(&tab, 20, reduced), oscillator_error(&tab, 40, reduced));
            let order = (e1 / e2).log2();
            assert!((order - 4.0).abs() < 0.15, "reduced {reduced}: observed order {order}");
            // it beats the third-order method at the same step by far
            assert!(e2 < 0.1 * oscillator_error(&Tableau::esdirk32(), 40, reduced), "{e2}");
        }
    }

    /// The dense output between the ends of a step of size h is off by O(h⁵).
    #[test]
    fn dense_output_converges_at_fourth_order_inside_a_step() {
        let tab = Tableau::esdirk43();
        let jac = DMatrix::from_row_slice(2, 2, &[0.0, 1.0, -1.0, 0.0]);
        let error = |h: f64| {
            let mut rhs = |_t: f64, y: &DVector<f64>, out: &mut DVector<f64>| out.gemv(1.0, &jac, y, 0.0);
            let lu = newton_matrix(&jac, h, tab.gamma, 1);
            let y0 = DVector::from_vec(vec![1.0, 0.0]);
            let k1 = &jac * &y0;
            let mut work = StepWork::new(2, tab.stages());
            let res = step(&tab, &mut rhs, 0.0, &y0, &k1, h, &lu, 1e-14, 0.0, &mut work).unwrap();
            let f1 = &jac * &res.y1;
            let s = 0.37;
            let mut y = DVector::zeros(2);
            dense(&tab, &work, &y0, &k1, &res.y1, &f1, h, s, &mut y);
            (y[0] - (s * h).cos()).abs().max((y[1] + (s * h).sin()).abs())
        };
        let (e1, e2) = (error(0.2), error(0.1));
        let order = (e1 / e2).log2();
        assert!((order - 5.0).abs() < 0.3, "local order {order}");
    }
}
