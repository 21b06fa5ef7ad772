//! # The model (sources)
//!
//! * Slider-crank [Heywood ch. 2, the crank–slider geometry s = a cos θ + (l² − a² sin² θ)^½]:
//!   piston travel from TDC x(θ) = r(1 − cos θ) + l(1 − √(1 − λ² sin² θ)), λ = r/l; the
//!   torque arm is the exact dx/dθ = r sin θ (1 + λ cos θ / √(1 − λ² sin² θ)). It is zero at
//!   TDC and BDC. Volume V = V_c + A·x, V_c = V_s/(ε − 1).
//! * Closed cycle, valve events simplified: **IVC at BDC (φ = 3π) and EVO at BDC (φ = π)**.
//!   The pressure is split into two parts, which makes the load a cheap run-time factor:
//!   `p = p_mot(φ) + Q·p_u(φ)` with Q the heat released per cylinder per cycle [J].
//!   - `p_mot`: the trapped charge at `intake_pressure` follows the compression polytrope
//!     p·V^n_c = const on both strokes (a reversible loop with zero net work). A motored
//!     engine's real loop losses (heat transfer, blow-by) and its pumping are in the
//!     friction term.
//!   - `p_u`: the pressure rise per joule of heat, from the single-zone first-law
//!     (heat-release) equation [Heywood ch. 9–10, with γ replaced by the polytropic n]:
//!     dp/dθ = (n − 1)/V · dQ/dθ − n·p/V · dV/dθ, p_u(IVC) = 0, where the exponent moves from
//!     the compression value to the expansion value as the charge burns,
//!     n(θ) = n_c + (n_e − n_c)·x_b(θ). Heat release follows the Wiebe function
//!     [Heywood ch. 9; Ghojel 2010]: x_b = 1 − exp(−a((θ − θ0)/Δθ)^(m+1)),
//!     not truncated (x_b(EVO) is reported by [`FourStrokeEngine::burned_fraction_at_evo`]).
//!     Because the equation is linear in p and in Q and n(θ) does not depend on Q, the
//!     superposition is exact for the heat-release part. The one approximation: the
//!     trapped charge itself re-expands with n_c, not n_e (for the preset's 1.32/1.30 the
//!     difference is 2 % of the expansion exponent minus one, a few joules per cycle).
//!   - Gas exchange: the exhaust stroke at `exhaust_pressure`, the intake stroke at
//!     `intake_pressure`: pumping as a constant pressure difference, work
//!     (p_int − p_exh)·V_s per cycle. The preset sets both to the same value, so its
//!     pumping is **folded into the friction term**.
//!   - The pressure jumps at EVO (blow-down at BDC) and at the valve events at TDC/BDC where
//!     dx/dθ = 0, so the gas torque stays continuous; its slope has a small kink there.
//!   - Gas torque per cylinder: (p − p_crankcase)·A·dx/dθ.
//! * The pressure is integrated ONCE at construction (RK4, four sub-steps per table step,
//!   split at the start of combustion) on a grid of about 0.25° crank angle. The gas torque
//!   of all cylinders, summed with their firing phases, and the inertia-torque shape are
//!   tabulated over 720° with exact slopes at the nodes (one-sided at the kinks) and read by
//!   cubic Hermite interpolation: one table lookup and about 20 multiplies per call,
//!   independent of the number of cylinders.
//! * Engines whose cycle parameters (every field the tabulation reads, bit for bit) are
//!   equal share one table: the tables of the last few parameter sets are kept
//!   ([`memo`](super::memo)). Only the first engine of a parameter set pays the tabulation
//!   (about 17 M instructions); a later one, such as the next case of a sweep over the
//!   damper, the load or the governor, costs a lookup.
//! * Reciprocating inertia (Lagrange's equation for the crank train with the kinematics
//!   above): with the oscillating mass m per cylinder the crank train has the angle-dependent
//!   inertia J(θ) = Σ m·x'(θ)², and the oscillating masses act on the crank with
//!   −J(θ)·θ̈ − ½J'(θ)·θ̇². **Only the speed²
//!   term −Σ m·x'·x''·ω² is modelled** (the classical first-, second- and higher-order
//!   inertia torque at the present speed). The α term is neglected: its mean part
//!   J̄ = [`FourStrokeEngine::mean_reciprocating_inertia`] belongs in the engine node's
//!   inertia (add it there, or know that the crank-train inertia includes it); its
//!   fluctuating part, a modulation of the node's inertia, is not modelled.
//! * Friction and pumping: −c₀·tanh(ω/ω_s) − c₁·ω (smooth through zero speed; stick-slip
//!   belongs in the couplings, not here).
//! * Ignition, latched: the engine control unit fuels once the crank speed has reached
//!   `ignition_speed` and keeps fuelling if the speed then dips (a started engine is not
//!   shut off by a slow combustion cycle). The latch is an internal state m, the highest
//!   speed reached, held by a fast peak follower ṁ = k_m·max(0, ω − m) (k_m =
//!   [`LATCH_RATE`]); the heat release is scaled by a C¹ ramp (smoothstep) of m from 0 at
//!   `ignition_speed` to 1 at `ignition_speed + ignition_band`, so the integrator needs no
//!   event and the fuelling never turns off again. m starts at 0 (an engine at rest); a
//!   run from a running speed latches within a millisecond. The helpers that take no
//!   latch state (z without it) use the present speed.
//! * Idle governor (optional): load = sat(u), u = load₀ + k_p·(ω* − ω) + z, with
//!   ż = s(ω)·k_i·(ω* − ω) + k_t·(sat(u) − u) (back-calculation anti-windup; integration is gated by the ignition
//!   ramp s). sat clamps to [0, max_load] with C¹ rounded corners. Gains are in load units
//!   (per rad/s and per rad); multiply by [`FourStrokeEngine::indicated_torque_per_load`]
//!   to read them as N·m·s/rad and N·m/rad.
//!
//! [Heywood] J. B. Heywood, *Internal Combustion Engine Fundamentals*, McGraw-Hill, 1988
//! (cited by chapter from the standard text, as in docs/parameters.md; pages not re-read).
//! [Ghojel 2010] J. I. Ghojel, "Review of the development and applications of the Wiebe
//! function", Int. J. Engine Research 11, 297, 2010.

use std::f64::consts::PI;
use std::fmt;

use super::cycle::{smoothstep, Cycle, CycleInputs, SliderCrank, FOUR_PI};
use super::memo::{CycleMemo, CYCLES};
use super::params::EngineParams;
use crate::error::ModelError;
use crate::sources::{NodeState, StatePartials, TorqueSource};

/// Rate k_m [1/s] of the ignition latch's peak follower: it follows a rising speed within
/// a few milliseconds, far faster than a combustion cycle at cranking speed.
pub const LATCH_RATE: f64 = 2000.0;
/// Width of the rounded corners of the governor's load clamp, as a fraction of max_load.
const SAT_ROUNDING: f64 = 0.02;


/// Clamp to [0, hi] with C¹ quadratic rounding of half-width w at both corners: value, slope.
#[inline]
fn soft_clamp(u: f64, hi: f64, w: f64) -> (f64, f64) {
    // Lower corner: 0 below −w, u above w, (u + w)²/(4w) between.
    let lower = |u: f64| -> (f64, f64) {
        if u <= -w {
            (0.0, 0.0)
        } else if u >= w {
            (u, 1.0)
        } else {
            ((u + w) * (u + w) / (4.0 * w), (u + w) / (2.0 * w))
        }
    };
    if u < 0.5 * hi {
        lower(u)
    } else {
        let (v, d) = lower(hi - u);
        (hi - v, d)
    }
}

/// A physical four-stroke engine on the crank angle; see the module documentation.
#[derive(Clone)]
pub struct FourStrokeEngine {
    params: EngineParams,
    /// Its tables shared by every engine of the same cycle parameters (see the memo).
    cycle: Cycle,
}

impl fmt::Debug for FourStrokeEngine {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("FourStrokeEngine")
            .field("params", &self.params)
            .field("table_nodes", &self.cycle.table.n)
            .field("work_per_joule", &self.cycle.work_per_joule)
            .finish()
    }
}

/// Working values at one instant, shared by torque, partials and state rates.
struct Op {
    /// Ignition ramp s, ds/dω and ds/dm (m the latch state).
    s: f64,
    ds: f64,
    dlatch: f64,
    /// Effective load L, ∂L/∂ω, ∂L/∂z, and the governor's u − sat(u) term pieces.
    load: f64,
    dload_dw: f64,
    dload_dz: f64,
    /// Governor: speed error, unclamped demand u and sat'(u).
    err: f64,
    u: f64,
    sat_slope: f64,
}

impl FourStrokeEngine {
    /// Validate `params` and tabulate the cycle, or share the table of an engine built
    /// recently with the same cycle parameters. `element` names the source in errors.
    pub fn new(element: &str, params: EngineParams) -> Result<Self, ModelError> {
        Self::build(element, params, &CYCLES)
    }

    /// `new` with the cycle from `memo`.
    pub(super) fn build(element: &str, params: EngineParams, memo: &CycleMemo) -> Result<Self, ModelError> {
        params.validate(element)?;
        Ok(FourStrokeEngine { cycle: memo.cycle(CycleInputs::of(&params)), params })
    }

    #[cfg(test)]
    pub(super) fn cycle(&self) -> &Cycle {
        &self.cycle
    }

    pub fn params(&self) -> &EngineParams {
        &self.params
    }
    pub fn slider_crank(&self) -> SliderCrank {
        self.cycle.kin
    }
    /// Piston area [m²].
    pub fn piston_area(&self) -> f64 {
        self.cycle.area
    }
    /// Swept and clearance volume per cylinder [m³].
    pub fn swept_volume(&self) -> f64 {
        self.cycle.v_swept
    }
    pub fn clearance_volume(&self) -> f64 {
        self.cycle.v_clear
    }
    /// Cylinder volume at the cylinder's own crank angle (0 = TDC) [m³].
    pub fn volume(&self, phi: f64) -> f64 {
        self.cycle.v_clear + self.cycle.area * self.cycle.kin.eval(phi).0
    }
    /// Number of table nodes over the 720° cycle.
    pub fn table_nodes(&self) -> usize {
        self.cycle.table.n
    }
    /// Burned fraction x_b at EVO (BDC); the rest of `fuel_heat` is never released.
    pub fn burned_fraction_at_evo(&self) -> f64 {
        self.cycle.xb_evo
    }
    /// Mean inertia Σ m·⟨x'²⟩ of the oscillating masses [kg·m²] (not in the torque; see the module doc).
    pub fn mean_reciprocating_inertia(&self) -> f64 {
        self.cycle.mean_recip_inertia
    }
    /// Indicated work per cylinder per cycle per joule of heat released (the closed-cycle
    /// indicated efficiency of the heat-release part) [J/J].
    pub fn indicated_work_per_joule(&self) -> f64 {
        self.cycle.work_per_joule
    }
    /// Indicated work per cylinder per cycle [J] at a heat release Q per cylinder per cycle:
    /// the heat part plus pumping (p_int − p_exh)·V_s (the motored closed loop does no work).
    pub fn indicated_work(&self, heat: f64) -> f64 {
        heat * self.cycle.work_per_joule + (self.params.intake_pressure - self.params.exhaust_pressure) * self.cycle.v_swept
    }
    /// Cycle-mean indicated torque per unit of load (fired, above the ignition band) [N·m]:
    /// z·fuel_heat·W_u/(4π). Converts governor gains from load units to torque units.
    pub fn indicated_torque_per_load(&self) -> f64 {
        self.params.cylinders as f64 * self.params.fuel_heat * self.cycle.work_per_joule / FOUR_PI
    }

    /// Pressure of one cylinder [Pa] at its own cycle angle φ (0 = its firing TDC), for a
    /// heat release `heat` [J] per cycle. On the open strokes: exhaust or intake pressure.
    pub fn cylinder_pressure_at_phase(&self, phi: f64, heat: f64) -> f64 {
        let phi = phi.rem_euclid(FOUR_PI);
        let psi = if phi <= PI { phi } else if phi >= 3.0 * PI { phi - FOUR_PI } else { f64::NAN };
        if psi.is_nan() {
            return if phi < 2.0 * PI { self.params.exhaust_pressure } else { self.params.intake_pressure };
        }
        let x = (psi + PI).clamp(0.0, self.cycle.closed_n as f64 * self.cycle.closed.h * (1.0 - 1e-15));
        let (v, _) = self.cycle.closed.eval(x);
        v[0] + heat * v[1]
    }

    /// Pressure of cylinder number `cylinder` (1-based) at engine angle θ.
    pub fn cylinder_pressure(&self, cylinder: usize, angle: f64, heat: f64) -> Option<f64> {
        let k = self.params.firing_order.iter().position(|&c| c == cylinder)?;
        Some(self.cylinder_pressure_at_phase(angle - k as f64 * FOUR_PI / self.params.cylinders as f64, heat))
    }

    /// Gas torque of all cylinders [N·m] at engine angle θ and heat release `heat` per
    /// cylinder per cycle, and its slope in θ.
    pub fn gas_torque(&self, angle: f64, heat: f64) -> (f64, f64) {
        let (v, d) = self.cycle.table.eval(angle);
        (v[0] + heat * v[1], d[0] + heat * d[1])
    }
    /// Reciprocating inertia torque −Σ m x' x'' ω² [N·m] (speed² term only).
    pub fn inertia_torque(&self, angle: f64, speed: f64) -> f64 {
        self.cycle.table.value(angle)[2] * speed * speed
    }
    /// Friction and pumping torque [N·m] and its slope in ω.
    pub fn friction_torque(&self, speed: f64) -> (f64, f64) {
        let p = &self.params;
        let ws = p.friction_smoothing_speed;
        let th = (speed / ws).tanh();
        (-p.friction_const * th - p.friction_viscous * speed, -p.friction_const / ws * (1.0 - th * th) - p.friction_viscous)
    }
    /// Ignition ramp s(ω) ∈ [0, 1].
    pub fn ignition(&self, speed: f64) -> f64 {
        self.op(speed, &[]).s
    }
    /// Effective load (after governor and clamp) at speed ω and governor state z.
    pub fn effective_load(&self, speed: f64, z: &[f64]) -> f64 {
        self.op(speed, z).load
    }
    /// Heat released per cylinder per cycle [J] at speed ω and governor state z.
    pub fn heat_release(&self, speed: f64, z: &[f64]) -> f64 {
        let o = self.op(speed, z);
        self.params.fuel_heat * o.s * o.load
    }

    /// Factor on the motored gas torque: 1 − δ until fuelling is latched (ramp s), then 1.
    #[inline]
    fn compression(&self, s: f64) -> f64 {
        1.0 - self.params.decompression * (1.0 - s)
    }

    /// Index of the latch state in z (after the governor's).
    fn latch_index(&self) -> usize {
        usize::from(self.params.governor.is_some())
    }

    /// (latched peak speed, whether it comes from the state): the state if z holds it, else
    /// the present speed.
    #[inline]
    fn peak(&self, speed: f64, z: &[f64]) -> (f64, bool) {
        match z.get(self.latch_index()) {
            Some(&m) => (m, true),
            None => (speed, false),
        }
    }

    #[inline]
    fn op(&self, speed: f64, z: &[f64]) -> Op {
        let p = &self.params;
        let (m, latched) = self.peak(speed, z);
        let (s, ds) = smoothstep((m - p.ignition_speed) / p.ignition_band);
        // ds: ∂s/∂ω when s follows the present speed, ∂s/∂m (in `dlatch`) when latched.
        let (ds, dlatch) = if latched { (0.0, ds / p.ignition_band) } else { (ds / p.ignition_band, 0.0) };
        match &p.governor {
            None => Op { s, ds, dlatch, load: p.load, dload_dw: 0.0, dload_dz: 0.0, err: 0.0, u: p.load, sat_slope: 1.0 },
            Some(g) => {
                let err = g.target_speed - speed;
                let zi = z.first().copied().unwrap_or(0.0);
                let u = p.load + g.kp * err + zi;
                let (load, sl) = soft_clamp(u, g.max_load, SAT_ROUNDING * g.max_load);
                Op { s, ds, dlatch, load, dload_dw: -g.kp * sl, dload_dz: sl, err, u, sat_slope: sl }
            }
        }
    }
}

impl TorqueSource for FourStrokeEngine {
    #[inline]
    fn torque(&self, _t: f64, x: NodeState, z: &[f64]) -> f64 {
        let o = self.op(x.speed, z);
        let v = self.cycle.table.value(x.angle);
        let q = self.params.fuel_heat * o.s * o.load;
        let w = x.speed;
        self.compression(o.s) * v[0] + q * v[1] + w * w * v[2] + self.friction_torque(w).0
    }

    fn torque_partials(&self, _t: f64, x: NodeState, z: &[f64]) -> (f64, f64) {
        let o = self.op(x.speed, z);
        let (v, d) = self.cycle.table.eval(x.angle);
        let fh = self.params.fuel_heat;
        let q = fh * o.s * o.load;
        let w = x.speed;
        let dq_dw = fh * (o.ds * o.load + o.s * o.dload_dw);
        let c = self.compression(o.s);
        let dc_dw = self.params.decompression * o.ds;
        (c * d[0] + q * d[1] + w * w * d[2], dc_dw * v[0] + dq_dw * v[1] + 2.0 * w * v[2] + self.friction_torque(w).1)
    }

    /// Governor integrator (if fitted), then the ignition latch.
    fn n_states(&self) -> usize {
        self.latch_index() + 1
    }
    fn initial_states(&self) -> Vec<f64> {
        let mut z: Vec<f64> = self.params.governor.iter().map(|g| g.initial_state).collect();
        z.push(0.0);
        z
    }
    fn state_rates(&self, _t: f64, x: NodeState, z: &[f64], out: &mut [f64]) {
        let o = self.op(x.speed, z);
        if let Some(g) = &self.params.governor {
            out[0] = o.s * g.ki * o.err + g.tracking_rate * (o.load - o.u);
        }
        let l = self.latch_index();
        out[l] = LATCH_RATE * (x.speed - z[l]).max(0.0);
    }
    fn state_partials(&self, _t: f64, x: NodeState, z: &[f64]) -> StatePartials {
        let mut sp = StatePartials::zeros(self.n_states());
        let o = self.op(x.speed, z);
        let v = self.cycle.table.value(x.angle);
        let fh = self.params.fuel_heat;
        let l = self.latch_index();
        let n = l + 1;
        if let Some(g) = &self.params.governor {
            sp.dtorque_dz[0] = fh * o.s * o.dload_dz * v[1];
            // d/dω of s·ki·(ω* − ω) + kt·(sat(u) − u), u = load₀ + kp(ω* − ω) + z.
            sp.drate_dspeed[0] = o.ds * g.ki * o.err - o.s * g.ki + g.tracking_rate * (o.sat_slope - 1.0) * (-g.kp);
            sp.drate_dz[0] = g.tracking_rate * (o.sat_slope - 1.0);
            sp.drate_dz[l] = o.dlatch * g.ki * o.err;
        }
        sp.dtorque_dz[l] = fh * o.dlatch * o.load * v[1] + self.params.decompression * o.dlatch * v[0];
        let rising = x.speed > z[l];
        sp.drate_dspeed[l] = if rising { LATCH_RATE } else { 0.0 };
        sp.drate_dz[l * n + l] = if rising { -LATCH_RATE } else { 0.0 };
        sp
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sources::engine::testing::{check_partials, cycle_mean, order_amplitude, st};

    fn preset() -> FourStrokeEngine {
        FourStrokeEngine::new("engine", EngineParams::diesel_2p3()).unwrap()
    }
    fn no_governor(load: f64) -> EngineParams {
        EngineParams { governor: None, load, ..EngineParams::diesel_2p3() }
    }
    /// ∮ p dV of one cylinder by the trapezoid rule over volume, from the pressure table.
    fn loop_work(e: &FourStrokeEngine, heat: f64, n: usize) -> f64 {
        let dphi = FOUR_PI / n as f64;
        let mut w = 0.0;
        for i in 0..n {
            let (a, b) = (i as f64 * dphi, (i + 1) as f64 * dphi);
            // The pressure jumps at BDC/TDC (nodes of this grid); take one-sided values just
            // inside the interval so no jump is straddled.
            let pa = e.cylinder_pressure_at_phase(a + 1e-9 * dphi, heat);
            let pb = e.cylinder_pressure_at_phase(b - 1e-9 * dphi, heat);
            w += 0.5 * (pa + pb) * (e.volume(b) - e.volume(a));
        }
        w
    }

    #[test]
    fn cycle_mean_gas_torque_equals_indicated_work() {
        for (load, pexh) in [(0.0, 1.0e5), (0.07, 1.0e5), (0.344, 1.1e5), (1.0, 1.0e5)] {
            let e = FourStrokeEngine::new("engine", EngineParams { exhaust_pressure: pexh, ..no_governor(load) }).unwrap();
            let q = load * e.params().fuel_heat;
            let mean = cycle_mean(400_000, |th| e.gas_torque(th, q).0);
            let w = loop_work(&e, q, 400_000);
            let expect = 4.0 * w / FOUR_PI;
            let scale = expect.abs().max(4.0 * e.indicated_work(1.0) / FOUR_PI);
            println!("load {load}: mean gas torque {mean:.9} N·m, 4∮p dV/4π {expect:.9} N·m, stored {:.9}", 4.0 * e.indicated_work(q) / FOUR_PI);
            assert!((mean - expect).abs() < 1e-6 * scale, "load {load}: {mean} vs {expect}");
            assert!((e.indicated_work(q) - w).abs() < 1e-6 * w.abs().max(1.0));
        }
        // The preset's governor gains are the documented 2 N·m·s/rad and 10 N·m/rad.
        let e = preset();
        let g = e.params().governor.clone().unwrap();
        let tpl = e.indicated_torque_per_load();
        assert!((g.kp * tpl - 2.0).abs() < 0.01 && (g.ki * tpl - 10.0).abs() < 0.03, "{} {}", g.kp * tpl, g.ki * tpl);
    }

    #[test]
    fn heat_part_closes_the_energy_balance_and_reaches_otto_efficiency() {
        // With n_c = n_e = n the single-zone equation is the first law with U = pV/(n − 1):
        // W_u = x_b(EVO) − p_u(EVO)·V(EVO)/(n − 1), exactly, for 1 J of heat.
        let n = 1.35;
        for (start, dur) in [(-2f64.to_radians(), 50f64.to_radians()), (-1f64.to_radians(), 2f64.to_radians())] {
            let e = FourStrokeEngine::new(
                "engine",
                EngineParams { polytropic_compression: n, polytropic_expansion: n, combustion_start: start, combustion_duration: dur, ..no_governor(0.5) },
            )
            .unwrap();
            let pu_evo = e.cylinder_pressure_at_phase(PI, 1.0) - e.cylinder_pressure_at_phase(PI, 0.0);
            let first_law = e.burned_fraction_at_evo() - pu_evo * e.volume(PI) / (n - 1.0);
            let w = e.indicated_work_per_joule();
            println!("duration {:.1}°: W_u {w:.9}, first law {first_law:.9}", dur.to_degrees());
            assert!((w - first_law).abs() < 1e-7, "{w} vs {first_law}");
            if dur < 0.1 {
                // A near-constant-volume burn at TDC approaches the Otto efficiency 1 − ε^(1−n).
                let otto = 1.0 - e.params().compression_ratio.powf(1.0 - n);
                assert!((w - otto).abs() < 0.005 * otto, "{w} vs Otto {otto}");
            }
        }
    }

    #[test]
    fn motored_pressure_and_motored_engine_absorbs_torque() {
        let e = FourStrokeEngine::new("engine", no_governor(0.0)).unwrap();
        let p = e.params();
        let peak = p.intake_pressure * p.compression_ratio.powf(p.polytropic_compression);
        assert!((e.cylinder_pressure_at_phase(0.0, 0.0) - peak).abs() < 1e-9 * peak, "motored TDC pressure");
        // Load 0 above ignition, and full load below the ignition speed: both motored.
        let below = FourStrokeEngine::new("engine", EngineParams { ignition_speed: 200.0, ..no_governor(1.0) }).unwrap();
        for (eng, w) in [(&e, 100.0), (&below, 100.0), (&below, 150.0)] {
            let mean = cycle_mean(200_000, |th| eng.torque(0.0, st(th, w), &[]));
            let gas = cycle_mean(200_000, |th| eng.gas_torque(th, 0.0).0);
            let fric = eng.friction_torque(w).0;
            let work = mean * FOUR_PI;
            println!("motored at {w} rad/s: mean torque {mean:.6} N·m, cycle work {work:.4} J, gas mean {gas:.2e}, friction {fric:.4}");
            assert!(mean < 0.0);
            assert!((mean - fric).abs() < 1e-6, "compression and expansion cancel: {mean} vs {fric}");
            assert!(gas.abs() < 1e-7);
        }
    }

    #[test]
    fn gas_torque_has_the_firing_period() {
        for z in [1usize, 3, 4, 6] {
            let pr = EngineParams { cylinders: z, firing_order: (1..=z).rev().collect(), ..no_governor(0.4) };
            let e = FourStrokeEngine::new("engine", pr).unwrap();
            let q = 0.4 * e.params().fuel_heat;
            let per = FOUR_PI / z as f64;
            let mut worst: f64 = 0.0;
            let mut big: f64 = 0.0;
            for i in 0..2000 {
                let th = 0.0123 + FOUR_PI * i as f64 / 2000.0;
                let (a, b) = (e.gas_torque(th, q).0, e.gas_torque(th + per, q).0);
                worst = worst.max((a - b).abs());
                big = big.max(a.abs());
            }
            assert!(worst < 1e-9 * big, "z = {z}: {worst}");
            // Not periodic with any shorter period for one cylinder (sanity of the test).
            if z == 1 {
                assert!((e.gas_torque(0.3, q).0 - e.gas_torque(0.3 + PI, q).0).abs() > 1.0);
            }
        }
        // Firing order changes which cylinder fires, not the summed torque.
        let a = FourStrokeEngine::new("e", no_governor(0.4)).unwrap();
        let b = FourStrokeEngine::new("e", EngineParams { firing_order: vec![1, 2, 4, 3], ..no_governor(0.4) }).unwrap();
        assert!((a.gas_torque(0.77, 1000.0).0 - b.gas_torque(0.77, 1000.0).0).abs() < 1e-9);
        // Cylinder 3 is second in 1-3-4-2: it is at its firing TDC at θ = π.
        let p3 = a.cylinder_pressure(3, PI, 0.0).unwrap();
        assert!((p3 - a.cylinder_pressure_at_phase(0.0, 0.0)).abs() < 1e-6);
        assert!(a.cylinder_pressure(5, 0.0, 0.0).is_none());
    }

    #[test]
    fn inertia_torque_zero_mean_and_order_two() {
        let e = preset();
        let w = 300.0;
        let mean = cycle_mean(100_000, |th| e.inertia_torque(th, w));
        let amps: Vec<f64> = (1..=8).map(|o| order_amplitude(100_000, o as f64, |th| e.inertia_torque(th, w))).collect();
        let k = e.slider_crank();
        let classical = 2.0 * e.params().reciprocating_mass * k.radius * k.radius * w * w; // 4·m·r²ω²/2
        println!("inertia torque at {w} rad/s: mean {mean:.2e}, orders 1..8 {amps:?}, classical order 2 {classical:.3}");
        assert!(mean.abs() < 1e-9 * classical);
        assert!(amps[0] < 1e-9 * classical && amps[2] < 1e-9 * classical, "odd orders cancel");
        assert!(amps.iter().enumerate().all(|(i, &a)| i == 1 || a < 0.3 * amps[1]), "order 2 dominates");
        assert!((amps[1] - classical).abs() < 0.02 * classical, "{} vs {classical}", amps[1]);
        // Half orders are absent: it repeats every revolution.
        assert!(order_amplitude(100_000, 0.5, |th| e.inertia_torque(th, w)) < 1e-9 * classical);
        // The mean inertia Σ m⟨x'²⟩ ≈ z·m·r²(1/2 + λ²/8).
        let approx = 4.0 * 1.15 * k.radius.powi(2) * (0.5 + k.lambda.powi(2) / 8.0);
        assert!((e.mean_reciprocating_inertia() - approx).abs() < 0.01 * approx);
    }

    #[test]
    fn fired_engine_orders_and_torque_level() {
        let e = FourStrokeEngine::new("engine", no_governor(0.344)).unwrap();
        let w = 157.1;
        let q = e.heat_release(w, &[]);
        let mean = cycle_mean(100_000, |th| e.torque(0.0, st(th, w), &[]));
        let a2 = order_amplitude(100_000, 2.0, |th| e.gas_torque(th, q).0);
        let a1 = order_amplitude(100_000, 1.0, |th| e.gas_torque(th, q).0);
        let a05 = order_amplitude(100_000, 0.5, |th| e.gas_torque(th, q).0);
        println!(
            "load 0.344 at 1500 r/min: heat {q:.1} J, W/Q {:.4}, brake mean {mean:.2} N·m, order 2 gas {a2:.1} N·m",
            e.indicated_work_per_joule()
        );
        assert!(a1 < 1e-9 * a2 && a05 < 1e-9 * a2, "a 4-cylinder's gas torque has only orders 2, 4 …");
        assert!(e.indicated_work_per_joule() > 0.3 && e.indicated_work_per_joule() < 0.7);
        assert!(mean > 0.0);
    }

    #[test]
    fn partials_match_finite_differences() {
        let e = preset();
        let ign = e.params().ignition_speed;
        for &w in &[0.3, 50.0, ign + 1.0, ign + 4.0, 104.0, 110.0, 300.0] {
            for &z in &[-0.05, 0.0, 0.03, 0.2, 1.5] {
                for i in 0..23 {
                    let th = 0.013 + 0.57 * i as f64;
                    check_partials(&e, st(th, w), &[z], 1e-6);
                    // State partials.
                    // latched slightly above and below the present speed
                    let zz = [z, w + if i % 2 == 0 { 0.7 } else { -0.7 }];
                    let sp = e.state_partials(0.0, st(th, w), &zz);
                    let num = {
                        let d = TorqueSource::state_partials(&NumericalStates(&e), 0.0, st(th, w), &zz);
                        d
                    };
                    assert!((sp.dtorque_dz[0] - num.dtorque_dz[0]).abs() < 1e-4 * (1.0 + num.dtorque_dz[0].abs()), "∂T/∂z {} vs {}", sp.dtorque_dz[0], num.dtorque_dz[0]);
                    assert!((sp.drate_dspeed[0] - num.drate_dspeed[0]).abs() < 1e-5 * (1.0 + num.drate_dspeed[0].abs()));
                    assert!((sp.drate_dz[0] - num.drate_dz[0]).abs() < 1e-4 * (1.0 + num.drate_dz[0].abs()));
                    assert!(num.drate_dangle[0].abs() < 1e-9);
                    for k in [1, 3] {
                        assert!((sp.drate_dz[k] - num.drate_dz[k]).abs() < 1e-4 * (1.0 + num.drate_dz[k].abs()), "∂ż/∂z[{k}]");
                    }
                    assert!((sp.dtorque_dz[1] - num.dtorque_dz[1]).abs() < 1e-4 * (1.0 + num.dtorque_dz[1].abs()), "∂T/∂m");
                    assert!((sp.drate_dspeed[1] - num.drate_dspeed[1]).abs() < 1e-3 * (1.0 + num.drate_dspeed[1].abs()), "∂ṁ/∂ω");
                }
            }
        }
    }

    /// Wraps a source to get the trait's default (numerical) state partials.
    #[derive(Debug)]
    struct NumericalStates<'a>(&'a FourStrokeEngine);
    impl TorqueSource for NumericalStates<'_> {
        fn torque(&self, t: f64, x: NodeState, z: &[f64]) -> f64 {
            self.0.torque(t, x, z)
        }
        fn n_states(&self) -> usize {
            self.0.n_states()
        }
        fn state_rates(&self, t: f64, x: NodeState, z: &[f64], out: &mut [f64]) {
            self.0.state_rates(t, x, z, out)
        }
    }

    #[test]
    fn governor_raises_load_below_idle_and_holds_idle() {
        let e = preset();
        let g = e.params().governor.clone().unwrap();
        assert!(e.effective_load(70.0, &[0.0]) > e.effective_load(83.78, &[0.0]));
        assert!(e.effective_load(200.0, &[0.0]) == 0.0, "clamped at zero above idle");
        assert!(e.effective_load(-1e4, &[5.0]) <= g.max_load);
        // Closed loop on the engine inertia alone (RK4, 20 µs): starts at 670 r/min, fires,
        // runs up and settles at the idle target.
        let j = 0.25 + e.mean_reciprocating_inertia();
        // State: angle, speed, governor integrator, ignition latch (starts at rest, latches at once).
        let z0 = e.initial_states();
        let mut y = [0.0, 70.0, z0[0], z0[1]];
        let dt = 2e-5;
        let f = |y: [f64; 4]| -> [f64; 4] {
            let mut r = [0.0; 2];
            e.state_rates(0.0, st(y[0], y[1]), &y[2..], &mut r);
            [y[1], e.torque(0.0, st(y[0], y[1]), &y[2..]) / j, r[0], r[1]]
        };
        let add = |a: [f64; 4], b: [f64; 4], h: f64| -> [f64; 4] { std::array::from_fn(|i| a[i] + h * b[i]) };
        let mut last = Vec::new();
        for step in 0..(4.0 / dt) as usize {
            let k1 = f(y);
            let k2 = f(add(y, k1, 0.5 * dt));
            let k3 = f(add(y, k2, 0.5 * dt));
            let k4 = f(add(y, k3, dt));
            y = std::array::from_fn(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
            if step as f64 * dt > 3.0 {
                last.push(y[1]);
            }
        }
        let z = y[2];
        let mean = last.iter().sum::<f64>() / last.len() as f64;
        let (lo, hi) = last.iter().fold((f64::MAX, f64::MIN), |(a, b), &v| (a.min(v), b.max(v)));
        println!("idle: mean {mean:.3} rad/s, fluctuation {lo:.2}..{hi:.2}, governor state {z:.4}, load {:.4}", e.effective_load(mean, &[z]));
        assert!((mean - g.target_speed).abs() < 0.5, "settles at idle: {mean}");
        assert!(hi - lo < 20.0);
    }

    #[test]
    fn ignition_latches_and_never_turns_off() {
        let e = preset();
        let ign = e.params().ignition_speed;
        // not latched yet: motored, whatever the governor asks
        assert_eq!(e.heat_release(ign - 10.0, &[0.1, ign - 1.0]), 0.0);
        // latched above the band: still fuelled after the speed has fallen well below ignition
        assert!(e.heat_release(ign - 30.0, &[0.1, ign + 6.0]) > 0.0);
        let mut r = [0.0; 2];
        e.state_rates(0.0, st(0.0, ign - 30.0), &[0.1, ign + 6.0], &mut r);
        assert_eq!(r[1], 0.0, "the latch never falls");
        e.state_rates(0.0, st(0.0, ign + 10.0), &[0.1, ign], &mut r);
        assert!((r[1] - LATCH_RATE * 10.0).abs() < 1e-9, "and follows a rising speed");
    }

    /// Cost per call; run with `cargo test --release engine::model::tests::cost -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn cost_per_torque_evaluation() {
        let e = preset();
        let n = 10_000_000;
        let t0 = std::time::Instant::now();
        let mut acc = 0.0;
        for i in 0..n {
            let x = st(0.001 * i as f64, 100.0 + (i % 100) as f64);
            acc += std::hint::black_box(&e).torque(0.0, x, &[0.01]);
        }
        let dt = t0.elapsed().as_secs_f64();
        let t1 = std::time::Instant::now();
        for i in 0..n {
            let x = st(0.001 * i as f64, 100.0 + (i % 100) as f64);
            acc += std::hint::black_box(&e).torque_partials(0.0, x, &[0.01]).0;
        }
        let dp = t1.elapsed().as_secs_f64();
        let b = std::time::Instant::now();
        let _ = FourStrokeEngine::new("engine", EngineParams::diesel_2p3()).unwrap();
        let build = b.elapsed().as_secs_f64();
        println!(
            "torque {:.1} ns/call, partials {:.1} ns/call, construction {:.2} ms ({} nodes), checksum {acc:.3}",
            dt / n as f64 * 1e9,
            dp / n as f64 * 1e9,
            build * 1e3,
            e.table_nodes()
        );
    }
}
