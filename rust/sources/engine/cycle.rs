//! The engine cycle, tabulated once per parameter set (memo.rs): slider-crank kinematics,
//! the cylinder pressure integrated over the closed part of the cycle, and the periodic
//! tables the torque reads.

use std::f64::consts::PI;
use std::sync::Arc;

use super::params::EngineParams;

pub(super) const FOUR_PI: f64 = 4.0 * PI;
/// Target table step; the actual count is the next multiple of lcm(4, z) above 4π/this.
const TABLE_STEP: f64 = 0.25 * PI / 180.0;
/// RK4 sub-steps per table step in the pressure integration.
const SUBSTEPS: usize = 4;

/// Slider-crank kinematics: piston travel from TDC and its first three derivatives in θ.
#[derive(Debug, Clone, Copy)]
pub struct SliderCrank {
    /// Crank radius r = S/2 [m].
    pub radius: f64,
    /// λ = r/l.
    pub lambda: f64,
}

impl SliderCrank {
    /// (x, dx/dθ, d²x/dθ², d³x/dθ³) at crank angle θ (0 = TDC).
    #[inline]
    pub fn eval(&self, theta: f64) -> (f64, f64, f64, f64) {
        let (r, lam) = (self.radius, self.lambda);
        let (u, c) = theta.sin_cos();
        let (s2, c2) = (2.0 * theta).sin_cos();
        let s = (1.0 - lam * lam * u * u).sqrt();
        let x = r * (1.0 - c) + r / lam * (1.0 - s);
        let x1 = r * u * (1.0 + lam * c / s);
        let s3 = s * s * s;
        let x2 = r * c + r * lam * (c2 / s + lam * lam * u * u * c * c / s3);
        let x3 = -r * u
            + r * lam
                * (-2.0 * s2 / s + 1.5 * lam * lam * s2 * c2 / s3 + 3.0 * lam.powi(4) * (u * c).powi(3) / (s3 * s * s));
        (x, x1, x2, x3)
    }
}

/// A periodic table over one engine cycle, C¹ cubic Hermite per interval, several channels.
#[derive(Clone)]
pub(super) struct CycleTable<const C: usize> {
    pub h: f64,
    pub n: usize,
    /// Per interval and channel, the cubic's coefficients in the local t ∈ [0, 1); shared by
    /// the clones (an Arc reads as fast as a Vec: the torque's one indirection stays one).
    coef: Arc<[[[f64; 4]; C]]>,
}

impl<const C: usize> CycleTable<C> {
    /// From node values and one-sided slopes (per unit angle): `dplus[i]` on the interval that
    /// starts at node i, `dminus[i]` on the one that ends there.
    fn new(h: f64, v: &[[f64; C]], dplus: &[[f64; C]], dminus: &[[f64; C]]) -> Self {
        let n = v.len();
        let coef = (0..n)
            .map(|i| {
                let j = (i + 1) % n;
                let mut seg = [[0.0; 4]; C];
                for ch in 0..C {
                    let (v0, v1) = (v[i][ch], v[j][ch]);
                    let (d0, d1) = (dplus[i][ch] * h, dminus[j][ch] * h);
                    seg[ch] = [v0, d0, 3.0 * (v1 - v0) - 2.0 * d0 - d1, 2.0 * (v0 - v1) + d0 + d1];
                }
                seg
            })
            .collect();
        CycleTable { h, n, coef }
    }

    /// The interval of angle `phi` (any real; wrapped to the period) and the local t in it.
    #[inline]
    fn locate(&self, phi: f64) -> (&[[f64; 4]; C], f64) {
        let x = phi / self.h;
        let nf = self.n as f64;
        let x = x - (x / nf).floor() * nf; // cheaper than rem_euclid
        let i = (x as usize).min(self.n - 1);
        (&self.coef[i], x - i as f64)
    }

    /// Values of all channels at angle `phi`: those of `eval`, without the slopes (the torque
    /// reads only the values).
    #[inline]
    pub fn value(&self, phi: f64) -> [f64; C] {
        let (seg, t) = self.locate(phi);
        let mut v = [0.0; C];
        for ch in 0..C {
            let [c0, c1, c2, c3] = seg[ch];
            v[ch] = c0 + t * (c1 + t * (c2 + t * c3));
        }
        v
    }

    /// Values and slopes of all channels at angle `phi` (any real; wrapped to the period).
    #[inline]
    pub fn eval(&self, phi: f64) -> ([f64; C], [f64; C]) {
        let (seg, t) = self.locate(phi);
        let mut v = [0.0; C];
        let mut d = [0.0; C];
        let inv_h = 1.0 / self.h;
        for ch in 0..C {
            let [c0, c1, c2, c3] = seg[ch];
            v[ch] = c0 + t * (c1 + t * (c2 + t * c3));
            d[ch] = (c1 + t * (2.0 * c2 + 3.0 * t * c3)) * inv_h;
        }
        (v, d)
    }
}

/// Smooth step 0 → 1 over [0, 1] (C¹): value and derivative in u.
#[inline]
pub(super) fn smoothstep(u: f64) -> (f64, f64) {
    if u <= 0.0 {
        (0.0, 0.0)
    } else if u >= 1.0 {
        (1.0, 0.0)
    } else {
        (u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u))
    }
}

fn gcd(a: usize, b: usize) -> usize {
    if b == 0 { a } else { gcd(b, a % b) }
}

/// What the tabulation gives the engine: its geometry, the tables and the cycle integrals.
/// A clone shares the tables.
#[derive(Clone)]
pub(super) struct Cycle {
    pub kin: SliderCrank,
    pub area: f64,
    pub v_clear: f64,
    pub v_swept: f64,
    /// Summed over cylinders: [gas torque of p_mot, gas torque per joule of heat, −Σ m x' x''].
    pub table: CycleTable<3>,
    /// One cylinder's closed part ψ ∈ [−π, π] (ψ = φ relative to firing TDC): [p_mot, p_u].
    pub closed: CycleTable<2>,
    pub closed_n: usize,
    /// Indicated work per cylinder per cycle per joule of heat, ∮p_u dV.
    pub work_per_joule: f64,
    pub mean_recip_inertia: f64,
    pub xb_evo: f64,
}

/// Every parameter the tabulation reads, and nothing else: the memo's key (rust/sources/engine/memo.rs).
#[derive(Debug, Clone, Copy)]
pub(super) struct CycleInputs {
    pub cylinders: usize,
    pub bore: f64,
    pub stroke: f64,
    pub conrod: f64,
    pub compression_ratio: f64,
    pub reciprocating_mass: f64,
    pub intake_pressure: f64,
    pub exhaust_pressure: f64,
    pub crankcase_pressure: f64,
    pub polytropic_compression: f64,
    pub polytropic_expansion: f64,
    pub wiebe_a: f64,
    pub wiebe_m: f64,
    pub combustion_start: f64,
    pub combustion_duration: f64,
}

impl CycleInputs {
    pub fn of(p: &EngineParams) -> Self {
        CycleInputs {
            cylinders: p.cylinders,
            bore: p.bore,
            stroke: p.stroke,
            conrod: p.conrod,
            compression_ratio: p.compression_ratio,
            reciprocating_mass: p.reciprocating_mass,
            intake_pressure: p.intake_pressure,
            exhaust_pressure: p.exhaust_pressure,
            crankcase_pressure: p.crankcase_pressure,
            polytropic_compression: p.polytropic_compression,
            polytropic_expansion: p.polytropic_expansion,
            wiebe_a: p.wiebe_a,
            wiebe_m: p.wiebe_m,
            combustion_start: p.combustion_start,
            combustion_duration: p.combustion_duration,
        }
    }

    /// The exact bits of every field (destructured, so a field added is a field keyed).
    fn bits(&self) -> [u64; 15] {
        let CycleInputs {
            cylinders,
            bore,
            stroke,
            conrod,
            compression_ratio,
            reciprocating_mass,
            intake_pressure,
            exhaust_pressure,
            crankcase_pressure,
            polytropic_compression,
            polytropic_expansion,
            wiebe_a,
            wiebe_m,
            combustion_start,
            combustion_duration,
        } = *self;
        [
            cylinders as u64,
            bore.to_bits(),
            stroke.to_bits(),
            conrod.to_bits(),
            compression_ratio.to_bits(),
            reciprocating_mass.to_bits(),
            intake_pressure.to_bits(),
            exhaust_pressure.to_bits(),
            crankcase_pressure.to_bits(),
            polytropic_compression.to_bits(),
            polytropic_expansion.to_bits(),
            wiebe_a.to_bits(),
            wiebe_m.to_bits(),
            combustion_start.to_bits(),
            combustion_duration.to_bits(),
        ]
    }
}

/// Equal when bit for bit equal: then the tabulation gives the same table.
impl PartialEq for CycleInputs {
    fn eq(&self, other: &Self) -> bool {
        self.bits() == other.bits()
    }
}

/// Integrate the pressure once over the cycle and tabulate the summed gas and inertia torque
/// (validated parameters; see the engine module documentation for the model).
pub(super) fn tabulate(p: &CycleInputs) -> Cycle {
    let z = p.cylinders;
    let r = 0.5 * p.stroke;
    let kin = SliderCrank { radius: r, lambda: r / p.conrod };
    let area = 0.25 * PI * p.bore * p.bore;
    let v_swept = area * p.stroke;
    let v_clear = v_swept / (p.compression_ratio - 1.0);
    let vol = |psi: f64| -> (f64, f64) {
        let (x, x1, _, _) = kin.eval(psi);
        (v_clear + area * x, area * x1)
    };

    // Grid: N nodes over 4π, N a multiple of 4 (TDC/BDC on nodes) and of z (firing phases).
    let base = 4 * z / gcd(4, z);
    let n = ((FOUR_PI / TABLE_STEP / base as f64).ceil() as usize).max(1) * base;
    let h = FOUR_PI / n as f64;
    let nq = n / 4; // nodes per stroke
    let nc = n / 2; // closed-part intervals, ψ from −π to π

    // Wiebe burn fraction and its rate.
    let (a, m1, th0, dth) = (p.wiebe_a, p.wiebe_m + 1.0, p.combustion_start, p.combustion_duration);
    let wiebe = |psi: f64| -> (f64, f64) {
        if psi <= th0 {
            return (0.0, 0.0);
        }
        let y = (psi - th0) / dth;
        let e = (-a * y.powf(m1)).exp();
        (1.0 - e, a * m1 / dth * y.powf(m1 - 1.0) * e)
    };
    let (nc_exp, ne_exp) = (p.polytropic_compression, p.polytropic_expansion);
    let rhs_u = |psi: f64, pu: f64| -> f64 {
        let (v, dv) = vol(psi);
        let (xb, dxb) = wiebe(psi);
        let nn = nc_exp + (ne_exp - nc_exp) * xb;
        (nn - 1.0) / v * dxb - nn * pu / v * dv
    };
    let v_bdc = v_clear + v_swept;
    let p_mot = |psi: f64| -> (f64, f64) {
        let (v, dv) = vol(psi);
        let pm = p.intake_pressure * (v_bdc / v).powf(nc_exp);
        (pm, -nc_exp * pm / v * dv)
    };

    // Closed part: node values and slopes of p_mot and p_u.
    let mut cv = vec![[0.0; 2]; nc + 1];
    let mut cd = vec![[0.0; 2]; nc + 1];
    let mut pu = 0.0;
    let rk4 = |mut s: f64, mut y: f64, e: f64| -> f64 {
        let hh = (e - s) / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            let k1 = rhs_u(s, y);
            let k2 = rhs_u(s + 0.5 * hh, y + 0.5 * hh * k1);
            let k3 = rhs_u(s + 0.5 * hh, y + 0.5 * hh * k2);
            let k4 = rhs_u(s + hh, y + hh * k3);
            y += hh / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
            s += hh;
        }
        y
    };
    for j in 0..=nc {
        let psi = -PI + j as f64 * h;
        if j > 0 {
            let prev = psi - h;
            pu = if prev < th0 && th0 < psi { rk4(th0, rk4(prev, pu, th0), psi) } else { rk4(prev, pu, psi) };
        }
        let (pm, dpm) = p_mot(psi);
        cv[j] = [pm, pu];
        cd[j] = [dpm, rhs_u(psi, pu)];
    }
    // A non-periodic table used only on [−π, π]: the wrap interval is never read.
    let closed = CycleTable::new(h, &cv, &cd, &cd);

    // One cylinder over its cycle φ ∈ [0, 4π): (p_mot, dp_mot, p_u, dp_u) on either side of node j.
    let side = |j: usize, right: bool| -> [f64; 4] {
        let region = if right { j / nq } else { ((j + n - 1) % n) / nq };
        match region {
            0 => {
                let jc = j + nq;
                [cv[jc][0], cd[jc][0], cv[jc][1], cd[jc][1]]
            }
            3 => {
                let jc = if j == 0 { n } else { j } - 3 * nq;
                [cv[jc][0], cd[jc][0], cv[jc][1], cd[jc][1]]
            }
            1 => [p.exhaust_pressure, 0.0, 0.0, 0.0],
            _ => [p.intake_pressure, 0.0, 0.0, 0.0],
        }
    };
    let pcc = p.crankcase_pressure;
    // Per cylinder: value, right slope, left slope of [gas torque of p_mot, of p_u].
    let mut g_v = vec![[0.0; 2]; n];
    let mut g_dp = vec![[0.0; 2]; n];
    let mut g_dm = vec![[0.0; 2]; n];
    for j in 0..n {
        let (_, x1, x2, _) = kin.eval(j as f64 * h);
        let rr = side(j, true);
        let ll = side(j, false);
        g_v[j] = [area * (rr[0] - pcc) * x1, area * rr[2] * x1];
        g_dp[j] = [area * (rr[1] * x1 + (rr[0] - pcc) * x2), area * (rr[3] * x1 + rr[2] * x2)];
        g_dm[j] = [area * (ll[1] * x1 + (ll[0] - pcc) * x2), area * (ll[3] * x1 + ll[2] * x2)];
    }
    // Sum over cylinders (firing phases k·N/z) and add the inertia shape −Σ m x' x''.
    let off = n / z;
    let mrec = p.reciprocating_mass;
    let mut t_v = vec![[0.0; 3]; n];
    let mut t_dp = vec![[0.0; 3]; n];
    let mut t_dm = vec![[0.0; 3]; n];
    for i in 0..n {
        for k in 0..z {
            let j = (i + n - k * off) % n;
            for ch in 0..2 {
                t_v[i][ch] += g_v[j][ch];
                t_dp[i][ch] += g_dp[j][ch];
                t_dm[i][ch] += g_dm[j][ch];
            }
            let (_, x1, x2, x3) = kin.eval(j as f64 * h);
            t_v[i][2] -= mrec * x1 * x2;
            t_dp[i][2] -= mrec * (x2 * x2 + x1 * x3);
        }
        t_dm[i][2] = t_dp[i][2];
    }
    let table = CycleTable::new(h, &t_v, &t_dp, &t_dm);

    // Indicated work per joule (Simpson over ψ of p_u dV/dψ; p_u = 0 on the open strokes).
    let mut w = 0.0;
    for j in 0..nc {
        let (a0, a1) = (-PI + j as f64 * h, -PI + (j + 1) as f64 * h);
        let mid = 0.5 * (a0 + a1);
        let f = |psi: f64| closed.eval(psi + PI).0[1] * vol(psi).1;
        w += h / 6.0 * (f(a0) + 4.0 * f(mid) + f(a1));
    }
    // Mean of m x'² over a revolution, per cylinder, times z.
    let nr = 4096;
    let mean_x1sq: f64 = (0..nr).map(|i| kin.eval(2.0 * PI * i as f64 / nr as f64).1.powi(2)).sum::<f64>() / nr as f64;

    Cycle {
        kin,
        area,
        v_clear,
        v_swept,
        table,
        closed,
        closed_n: nc,
        work_per_joule: w,
        mean_recip_inertia: z as f64 * mrec * mean_x1sq,
        xb_evo: wiebe(PI).0,
    }
}

#[cfg(test)]
impl<const C: usize> CycleTable<C> {
    fn bits(&self) -> impl Iterator<Item = u64> + '_ {
        [self.h.to_bits(), self.n as u64].into_iter().chain(self.coef.iter().flatten().flatten().map(|x| x.to_bits()))
    }
}

#[cfg(test)]
impl Cycle {
    /// Every number of the cycle as bits, to compare two tabulations exactly.
    pub fn bits(&self) -> Vec<u64> {
        let scalars = [self.kin.radius, self.kin.lambda, self.area, self.v_clear, self.v_swept, self.work_per_joule, self.mean_recip_inertia, self.xb_evo];
        let mut v: Vec<u64> = scalars.iter().map(|x| x.to_bits()).collect();
        v.push(self.closed_n as u64);
        v.extend(self.table.bits());
        v.extend(self.closed.bits());
        v
    }

    /// Whether the two hold the very same tables (not equal copies).
    pub fn shares_tables_with(&self, other: &Cycle) -> bool {
        Arc::ptr_eq(&self.table.coef, &other.table.coef) && Arc::ptr_eq(&self.closed.coef, &other.closed.coef)
    }
}

#[cfg(test)]
mod tests {
    use std::f64::consts::PI;

    use crate::sources::engine::{EngineParams, FourStrokeEngine};

    #[test]
    fn slider_crank_arm_zero_at_dead_centres_and_matches_fd() {
        let k = FourStrokeEngine::new("engine", EngineParams::diesel_2p3()).unwrap().slider_crank();
        for th in [0.0, PI, 2.0 * PI, 3.0 * PI] {
            assert!(k.eval(th).1.abs() < 1e-15, "arm at {th}: {}", k.eval(th).1);
        }
        assert!(k.eval(0.0).0.abs() < 1e-15);
        assert!((k.eval(PI).0 - 2.0 * k.radius).abs() < 1e-15, "x(BDC) = stroke");
        let hh = 1e-5;
        for i in 0..37 {
            let th = -3.0 + 0.17 * i as f64;
            let (_, x1, x2, x3) = k.eval(th);
            let fd = |j: usize| -> f64 {
                let a = k.eval(th + hh);
                let b = k.eval(th - hh);
                [a.0 - b.0, a.1 - b.1, a.2 - b.2][j] / (2.0 * hh)
            };
            assert!((fd(0) - x1).abs() < 1e-11, "x' at {th}");
            assert!((fd(1) - x2).abs() < 1e-11, "x'' at {th}");
            assert!((fd(2) - x3).abs() < 1e-10, "x''' at {th}");
        }
    }
}
