//! The compiled model in reduced coordinates p (q = T p) and its laws in one
//! mode: which friction couplings stick or slip, which damper segment holds, and
//! where each free-play plate stands. Within a mode the equations are smooth.
//!
//! State y = [p, ṗ, z] with z the sources' internal states.

use std::sync::Arc;

use nalgebra::{DMatrix, DVector};

use crate::driveline::damper::DamperLaw;
use crate::slices::{axpy, dot};
use crate::sources::{Interp, NodeState, TorqueSource};
use crate::output::torque::ElementTorques;

/// A clutch's capacity [N·m]: constant, or tabulated in time (an engagement ramp, a
/// shift), interpolated linearly and held beyond the table's ends.
#[derive(Debug, Clone)]
pub enum Capacity {
    Constant(f64),
    Table(Interp),
}

impl Capacity {
    pub fn at(&self, t: f64) -> f64 {
        match self {
            Capacity::Constant(c) => *c,
            Capacity::Table(table) => table.eval(t).0,
        }
    }

    /// Instants where the capacity has a kink: steps end on them.
    pub fn knots(&self) -> Vec<f64> {
        match self {
            Capacity::Constant(_) => Vec::new(),
            Capacity::Table(table) => table.knots(),
        }
    }
}

impl From<f64> for Capacity {
    fn from(c: f64) -> Self {
        Capacity::Constant(c)
    }
}

impl From<Interp> for Capacity {
    fn from(table: Interp) -> Self {
        Capacity::Table(table)
    }
}

#[derive(Debug, Clone)]
pub enum CouplingKind {
    /// Clutch, brake or torque limiter with static and kinetic capacities.
    Clutch { capacity: Capacity, kinetic: Capacity },
    /// The friction elements of a damper, acting on its wind-up.
    Hysteresis { damper: usize },
}

/// A Coulomb friction coupling acting on the relative speed g·ṗ.
#[derive(Debug, Clone)]
pub struct Coupling {
    pub name: String,
    pub g: DVector<f64>,
    pub kind: CouplingKind,
    /// Node indices of its two sides (None: ground), for the full-coordinate balance.
    pub ends: [Option<usize>; 2],
}

#[derive(Debug, Clone)]
pub struct DamperPart {
    pub name: String,
    pub law: DamperLaw,
    /// Wind-up θ = g·p (spring side of the limiter minus output).
    pub g: DVector<f64>,
    /// Coupling of the friction elements (None: the damper has none).
    pub hysteresis: Option<usize>,
    pub limiter: Option<usize>,
    /// Node indices of the damper input (None: ground), of the limiter's plate and of the output.
    pub input: Option<usize>,
    pub plate: Option<usize>,
    pub output: Option<usize>,
}

impl DamperPart {
    /// The node the springs act on at the input side: the limiter's plate, else the input.
    pub fn spring_side(&self) -> Option<usize> {
        self.plate.or(self.input)
    }
}

#[derive(Debug, Clone)]
pub struct SourcePart {
    pub node: usize,
    pub row: DVector<f64>,
    /// Row of the node the source senses (its own unless told otherwise).
    pub sensor_row: DVector<f64>,
    pub source: Arc<dyn TorqueSource>,
    pub z_offset: usize,
}

/// Schur-complement eigenvalues below this fraction of the largest mark stuck couplings
/// that lock the same motion.
const DEPENDENT: f64 = 1e-10;

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Slip {
    Stuck,
    Forward,
    Backward,
}

impl Slip {
    pub fn label(self) -> &'static str {
        match self {
            Slip::Stuck => "stuck",
            Slip::Forward => "slip+",
            Slip::Backward => "slip-",
        }
    }
    pub fn code(self) -> i8 {
        match self {
            Slip::Stuck => 0,
            Slip::Forward => 1,
            Slip::Backward => -1,
        }
    }
}

/// Where a damper friction element's plate stands. `Engaged`: no free play.
/// `Free`: inside its clearance, centred at `centre` (in θ); `Upper`/`Lower`: pushed at an edge.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Play {
    Engaged,
    Free { centre: f64 },
    Upper,
    Lower,
}

impl Play {
    pub fn label(self) -> &'static str {
        match self {
            Play::Engaged => "engaged",
            Play::Free { .. } => "free",
            Play::Upper => "contact+",
            Play::Lower => "contact-",
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Mode {
    pub slip: Vec<Slip>,
    pub segment: Vec<usize>,
    pub play: Vec<Vec<Play>>,
}

/// Linear maps of one stuck set: accelerations a = accel·f, constraint
/// multipliers μ = multiplier·f (coupling torque τ = −μ), and the M-orthogonal
/// projection onto ṗ with zero relative speed in every stuck coupling.
///
/// When stuck couplings lock the same motion (two clutches in parallel) the
/// multipliers are undetermined along `dependent`, an orthonormal basis of the null
/// space of the Schur complement: `multiplier` then gives the minimum-norm
/// multipliers and `stuck_torques_from` moves them along `dependent` to the split
/// in proportion to capacity. The accelerations do not depend on the split.
#[derive(Debug, Clone)]
pub struct ModeOps {
    pub stuck: Vec<usize>,
    pub accel: DMatrix<f64>,
    pub multiplier: DMatrix<f64>,
    pub projection: DMatrix<f64>,
    pub dependent: Option<DMatrix<f64>>,
    /// `accel`'s nonzero entries, for the accelerations of the right-hand side and the samples.
    accel_sparse: Sparse,
}

impl ModeOps {
    fn new(stuck: Vec<usize>, accel: DMatrix<f64>, multiplier: DMatrix<f64>, projection: DMatrix<f64>, dependent: Option<DMatrix<f64>>) -> Self {
        let accel_sparse = Sparse::new(&accel);
        ModeOps { stuck, accel, multiplier, projection, dependent, accel_sparse }
    }

    /// a = accel·f over accel's nonzero entries: the dense product's values but for the sign
    /// of a zero sum, which the node accelerations (T·a, summed from +0) do not see.
    pub(crate) fn accel_into(&self, f: &[f64], a: &mut [f64]) {
        self.accel_sparse.mul(f, a);
    }
}

/// The nonzero entries of a matrix, column by column, for the products of the right-hand side
/// with the stiffness and damping matrices and a mode's accelerations, which a chain of
/// inertias fills sparsely. Skipping a zero entry leaves every sum bit for bit: a sum from +0
/// never becomes −0, so adding the ±0 product of a zero entry (with a finite state) does not
/// change it.
#[derive(Debug, Clone)]
struct Sparse {
    rows: usize,
    /// (row, column, value) in column order.
    entries: Vec<(usize, usize, f64)>,
}

impl Sparse {
    fn new(a: &DMatrix<f64>) -> Self {
        let mut entries = Vec::new();
        for j in 0..a.ncols() {
            for i in 0..a.nrows() {
                if a[(i, j)] != 0.0 {
                    entries.push((i, j, a[(i, j)]));
                }
            }
        }
        Sparse { rows: a.nrows(), entries }
    }

    /// out = A·x, each entry summed from +0 in column order.
    fn mul(&self, x: &[f64], out: &mut [f64]) {
        debug_assert_eq!(out.len(), self.rows);
        out.fill(0.0);
        for &(i, j, a) in &self.entries {
            out[i] += x[j] * a;
        }
    }
}

/// The stiffness and damping matrices over the union of their nonzero entries, column by
/// column, for K·p and C·v in one pass: each product is summed as `Sparse::mul` sums it (a
/// zero entry of one matrix where the other has a value adds a ±0 product, which leaves a sum
/// from +0 unchanged, as in `Sparse`).
#[derive(Debug, Clone)]
struct SparsePair {
    /// (row, column, stiffness, damping) in column order.
    entries: Vec<(usize, usize, f64, f64)>,
}

impl SparsePair {
    fn new(k: &DMatrix<f64>, c: &DMatrix<f64>) -> Self {
        let mut entries = Vec::new();
        for j in 0..k.ncols() {
            for i in 0..k.nrows() {
                if k[(i, j)] != 0.0 || c[(i, j)] != 0.0 {
                    entries.push((i, j, k[(i, j)], c[(i, j)]));
                }
            }
        }
        SparsePair { entries }
    }

    /// (kp, cv) = (K·p, C·v).
    fn mul(&self, p: &[f64], v: &[f64], kp: &mut [f64], cv: &mut [f64]) {
        kp.fill(0.0);
        cv.fill(0.0);
        for &(i, j, k, c) in &self.entries {
            kp[i] += p[j] * k;
            cv[i] += v[j] * c;
        }
    }
}

/// One row of `t` (a node in terms of p), over its nonzero entries: the node states of the
/// sources, each sum from +0 in index order (bit for bit the dense dot product, see `Sparse`).
#[derive(Debug, Clone)]
enum Row {
    /// A single entry 1: the node is one coordinate (1·x is x, so only the sum from +0 is left).
    Unit(usize),
    /// (coordinate, value) in index order.
    Sum(Vec<(usize, f64)>),
}

impl Row {
    fn new(r: &DVector<f64>) -> Self {
        let entries: Vec<(usize, f64)> = r.iter().enumerate().filter(|(_, &x)| x != 0.0).map(|(k, &x)| (k, x)).collect();
        match entries[..] {
            [(k, x)] if x == 1.0 => Row::Unit(k),
            _ => Row::Sum(entries),
        }
    }

    /// (r·p, r·v).
    #[inline(always)]
    fn apply(&self, p: &[f64], v: &[f64]) -> (f64, f64) {
        match self {
            Row::Unit(k) => (0.0 + p[*k], 0.0 + v[*k]),
            Row::Sum(entries) => entries.iter().fold((0.0, 0.0), |(a, w), &(k, r)| (a + r * p[k], w + r * v[k])),
        }
    }
}

/// A source's own row and its sensor's (None: it senses its own node, the same sums).
#[derive(Debug, Clone)]
struct SourceRows {
    own: Row,
    sensor: Option<Row>,
}

impl SourceRows {
    fn new(s: &SourcePart) -> Self {
        let same = s.row.iter().zip(&s.sensor_row).all(|(a, b)| a.to_bits() == b.to_bits());
        SourceRows { own: Row::new(&s.row), sensor: (!same).then(|| Row::new(&s.sensor_row)) }
    }

    #[inline(always)]
    fn state(&self, p: &[f64], v: &[f64]) -> NodeState {
        let (angle, speed) = self.own.apply(p, v);
        let (sensed_angle, sensed_speed) = self.sensor.as_ref().map_or((angle, speed), |r| r.apply(p, v));
        NodeState { angle, speed, sensed_angle, sensed_speed }
    }
}

/// Scratch vectors of one `rhs_into` call, kept by the caller across calls.
#[derive(Debug, Clone)]
pub struct RhsWork {
    f: DVector<f64>,
    scratch: DVector<f64>,
    /// The sources' node states of the forces, read again by the stateful sources' rates.
    states: Vec<NodeState>,
}

impl RhsWork {
    pub fn new(sys: &System) -> Self {
        let rest = NodeState::at(0.0, 0.0);
        RhsWork { f: DVector::zeros(sys.n()), scratch: DVector::zeros(sys.n()), states: vec![rest; sys.sources.len()] }
    }

    /// The generalized forces of the last `rhs_into` call with this scratch.
    pub(crate) fn forces(&self) -> &DVector<f64> {
        &self.f
    }
}

/// Scratch of one `jacobian_into` call, kept by the caller across calls.
#[derive(Debug, Clone)]
pub struct JacobianWork {
    dfdp: DMatrix<f64>,
    dfdv: DMatrix<f64>,
    dfdz: DMatrix<f64>,
    /// Per damper and per source, the coordinates its partials are summed over.
    damper_support: Vec<Vec<usize>>,
    source_support: Vec<Vec<usize>>,
}

impl JacobianWork {
    pub fn new(sys: &System) -> Self {
        let n = sys.n();
        JacobianWork {
            dfdp: DMatrix::zeros(n, n),
            dfdv: DMatrix::zeros(n, n),
            dfdz: DMatrix::zeros(n, sys.n_z),
            damper_support: sys.dampers.iter().map(|d| (0..n).filter(|&i| d.g[i] != 0.0).collect()).collect(),
            source_support: sys.sources.iter().map(|s| (0..n).filter(|&i| s.row[i] != 0.0 || s.sensor_row[i] != 0.0).collect()).collect(),
        }
    }
}

/// jac[n..2n, col0..col0 + B's columns] = accel·B, each entry summed over the nonzero B[k, j]
/// in order of k (most force partials of a chain are zero), at a constant size.
fn accel_times(accel: &DMatrix<f64>, b: &DMatrix<f64>, jac: &mut DMatrix<f64>, col0: usize) {
    let (n, cols, dim) = (accel.nrows(), b.ncols(), jac.nrows());
    let out = &mut jac.as_mut_slice()[col0 * dim..(col0 + cols) * dim];
    let (a, b) = (accel.as_slice(), b.as_slice());
    at_constant_size!(n, |n| accel_times_sized(a, b, out, n, dim));
}

#[inline(always)]
fn accel_times_sized(a: &[f64], b: &[f64], out: &mut [f64], n: usize, dim: usize) {
    if n == 0 {
        return;
    }
    for (bj, column) in b.chunks_exact(n).zip(out.chunks_exact_mut(dim)) {
        let oj = &mut column[n..2 * n];
        oj.fill(0.0);
        for (&bkj, ak) in bj.iter().zip(a.chunks_exact(n)) {
            if bkj != 0.0 {
                for (o, &aik) in oj.iter_mut().zip(ak) {
                    *o += aik * bkj;
                }
            }
        }
    }
}

#[cfg(test)]
mod jacobian_tests {
    use nalgebra::{DMatrix, DVector};

    use super::{Mode, ModeOps, Play, Slip, System};
    use crate::test_models::{chain7, servo_rig, two_inertias, variable_damper};

    /// The Jacobian as dense matrices form it: −K, minus each damper's rate·g gᵀ, plus each
    /// source's partials times r rᵀ and r sᵀ, each block then multiplied by accel.
    fn dense_jacobian(sys: &System, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps) -> DMatrix<f64> {
        let n = sys.n();
        let dim = sys.dim();
        let mut dfdp = -sys.stiffness.clone();
        let mut dfdv = -sys.damping.clone();
        for (d, part) in sys.dampers.iter().enumerate() {
            let seg = &part.law.segments[mode.segment[d]];
            let gg = &part.g * part.g.transpose();
            dfdp -= seg.rate * &gg;
            dfdv -= part.law.viscous * gg;
        }
        let mut dfdz = DMatrix::zeros(n, sys.n_z);
        let mut jac = DMatrix::zeros(dim, dim);
        for s in &sys.sources {
            let x = sys.node_state(s, y);
            let k = s.source.n_states();
            let o = 2 * n + s.z_offset;
            let z: Vec<f64> = y.as_slice()[o..o + k].to_vec();
            let (da, dv) = s.source.torque_partials(t, x, &z);
            let rr = &s.row * s.row.transpose();
            dfdp += da * &rr;
            dfdv += dv * rr;
            let (dsa, dsv) = s.source.sensed_partials(t, x, &z);
            if dsa != 0.0 || dsv != 0.0 {
                let rs = &s.row * s.sensor_row.transpose();
                dfdp += dsa * &rs;
                dfdv += dsv * rs;
            }
            if k > 0 {
                let sp = s.source.state_partials(t, x, &z);
                for i in 0..k {
                    dfdz.column_mut(s.z_offset + i).axpy(sp.dtorque_dz[i], &s.row, 1.0);
                    for c in 0..n {
                        jac[(o + i, c)] += sp.drate_dangle[i] * s.row[c] + sp.drate_dsensed_angle[i] * s.sensor_row[c];
                        jac[(o + i, n + c)] += sp.drate_dspeed[i] * s.row[c] + sp.drate_dsensed_speed[i] * s.sensor_row[c];
                    }
                    for m in 0..k {
                        jac[(o + i, o + m)] += sp.drate_dz[i * k + m];
                    }
                }
            }
        }
        for i in 0..n {
            jac[(i, n + i)] = 1.0;
        }
        jac.view_mut((n, 0), (n, n)).copy_from(&(&ops.accel * dfdp));
        jac.view_mut((n, n), (n, n)).copy_from(&(&ops.accel * dfdv));
        if sys.n_z > 0 {
            jac.view_mut((n, 2 * n), (n, sys.n_z)).copy_from(&(&ops.accel * dfdz));
        }
        jac
    }

    struct Rand(u64);
    impl Rand {
        /// Uniform in [0, 1).
        fn next(&mut self) -> f64 {
            self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn index(&mut self, len: usize) -> usize {
            ((self.next() * len as f64) as usize).min(len - 1)
        }
    }

    fn engine_start() -> System {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/benches/fixtures/engine_start_2p5s.json");
        let file: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
        let spec: crate::spec::Spec = serde_json::from_value(file["spec"].clone()).unwrap();
        spec.model().unwrap().compile().unwrap()
    }

    /// A random mode (every coupling stuck or slipping either way, any spring segment, any
    /// plate position) and a random state around the sources' initial states.
    fn random_case(sys: &System, rng: &mut Rand) -> (Mode, DVector<f64>) {
        let slips = [Slip::Stuck, Slip::Forward, Slip::Backward];
        let plays = [Play::Engaged, Play::Upper, Play::Lower, Play::Free { centre: 0.01 }];
        let mode = Mode {
            slip: sys.couplings.iter().map(|_| slips[rng.index(3)]).collect(),
            segment: sys.dampers.iter().map(|d| rng.index(d.law.segments.len())).collect(),
            play: sys.dampers.iter().map(|d| d.law.friction_torque.iter().map(|_| plays[rng.index(4)]).collect()).collect(),
        };
        let n = sys.n();
        let mut y = DVector::from_fn(sys.dim(), |i, _| if i < n { 0.4 * (rng.next() - 0.5) } else { 300.0 * (rng.next() - 0.5) });
        for s in &sys.sources {
            for (k, z0) in s.source.initial_states().into_iter().enumerate() {
                y[2 * n + s.z_offset + k] = z0 * (0.5 + rng.next()) + (rng.next() - 0.5);
            }
        }
        (mode, y)
    }

    /// `jacobian_into` against the dense sums on the test models in random modes and states,
    /// with one scratch reused throughout: equal to round-off (the products sum only the
    /// nonzero partials, in their own order), and `jacobian` is the same matrix. A wrong
    /// support or product would differ by the size of a term.
    #[test]
    fn the_jacobian_in_place_is_the_dense_one() {
        let bench = servo_rig(variable_damper(), 0.05, 2e4, vec![0.0, 1.0], vec![0.0, 0.3]);
        let systems = [two_inertias().compile().unwrap(), chain7().compile().unwrap(), bench.compile().unwrap(), engine_start()];
        assert!(systems[3].n_z > 0);
        let mut rng = Rand(7);
        for sys in &systems {
            let mut work = super::JacobianWork::new(sys);
            let mut jac = DMatrix::from_element(sys.dim(), sys.dim(), f64::NAN);
            for _ in 0..200 {
                let (mode, y) = random_case(sys, &mut rng);
                let ops = sys.mode_ops(&mode);
                let t = 2.5 * rng.next();
                let dense = dense_jacobian(sys, t, &y, &mode, &ops);
                assert!(dense.iter().all(|x| x.is_finite()));
                sys.jacobian_into(t, &y, &mode, &ops, &mut jac, &mut work);
                // Round-off of sums that cancel is relative to the matrix's size, not to the
                // entry's (an entry that should be 0 comes out as 1e-12 of terms of 1e4).
                let scale = dense.amax();
                for (j, (a, b)) in dense.column_iter().zip(jac.column_iter()).enumerate() {
                    let worst = (a - b).amax() / scale;
                    assert!(worst <= 1e-14, "column {j} differs by {worst:e} of the largest entry (n = {}) in {mode:?}", sys.n());
                }
                assert_eq!(sys.jacobian(t, &y, &mode, &ops), jac);
            }
        }
    }
}

#[derive(Debug, Clone)]
pub struct System {
    pub node_names: Vec<String>,
    pub t: DMatrix<f64>,
    pub mass: DMatrix<f64>,
    pub stiffness: DMatrix<f64>,
    pub damping: DMatrix<f64>,
    pub couplings: Vec<Coupling>,
    pub dampers: Vec<DamperPart>,
    pub sources: Vec<SourcePart>,
    pub n_z: usize,
    /// Instants where some source has a kink: steps end on them.
    pub breakpoints: Vec<f64>,
    /// What `ElementTorques` needs to report the torque each element carries.
    pub torques: ElementTorques,
    mass_inv: DMatrix<f64>,
    /// `t`'s nonzero entries, for the node columns of every output sample.
    t_sparse: Sparse,
    mass_sparse: Sparse,
    stiffness_sparse: Sparse,
    /// K and C together, for the forces.
    shaft_terms: SparsePair,
    /// Per source, its row and its sensor's over their nonzero entries.
    source_rows: Vec<SourceRows>,
}

impl System {
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        node_names: Vec<String>,
        t: DMatrix<f64>,
        mass: DMatrix<f64>,
        stiffness: DMatrix<f64>,
        damping: DMatrix<f64>,
        couplings: Vec<Coupling>,
        dampers: Vec<DamperPart>,
        sources: Vec<SourcePart>,
        n_z: usize,
        breakpoints: Vec<f64>,
        torques: ElementTorques,
    ) -> Self {
        let n = mass.nrows();
        let mass_inv = mass.clone().cholesky().map(|c| c.inverse()).unwrap_or_else(|| DMatrix::zeros(n, n));
        let (mass_sparse, stiffness_sparse, shaft_terms) = (Sparse::new(&mass), Sparse::new(&stiffness), SparsePair::new(&stiffness, &damping));
        let source_rows = sources.iter().map(SourceRows::new).collect();
        let t_sparse = Sparse::new(&t);
        System { node_names, t, mass, stiffness, damping, couplings, dampers, sources, n_z, breakpoints, torques, mass_inv, t_sparse, mass_sparse, stiffness_sparse, shaft_terms, source_rows }
    }

    /// The node values (angles, speeds or accelerations) of reduced ones: `t`·x.
    pub(crate) fn nodes_into(&self, x: &[f64], out: &mut [f64]) {
        self.t_sparse.mul(x, out);
    }

    /// Number of generalized coordinates.
    pub fn n(&self) -> usize {
        self.mass.nrows()
    }

    /// Length of the state vector [p, ṗ, z].
    pub fn dim(&self) -> usize {
        2 * self.n() + self.n_z
    }

    /// Friction capacities at time t (resisting forward motion, resisting backward motion).
    pub fn capacity(&self, mode: &Mode, j: usize, kinetic: bool, t: f64) -> (f64, f64) {
        match &self.couplings[j].kind {
            CouplingKind::Clutch { capacity, kinetic: sliding } => {
                let c = if kinetic { sliding.at(t) } else { capacity.at(t) };
                (c, c)
            }
            CouplingKind::Hysteresis { damper } => {
                let d = &self.dampers[*damper];
                let seg = &d.law.segments[mode.segment[*damper]];
                let (mut fwd, mut bwd) = (0.0, 0.0);
                for (e, &f) in d.law.friction_torque.iter().enumerate() {
                    if !seg.acting[e] {
                        continue;
                    }
                    match mode.play[*damper][e] {
                        Play::Engaged => {
                            fwd += f;
                            bwd += f;
                        }
                        Play::Upper => fwd += f,
                        Play::Lower => bwd += f,
                        Play::Free { .. } => {}
                    }
                }
                (fwd, bwd)
            }
        }
    }

    /// Torque τ a sliding coupling applies to its first side (zero when stuck: then it is −μ).
    pub fn sliding_torque(&self, mode: &Mode, j: usize, t: f64) -> f64 {
        let (fwd, bwd) = self.capacity(mode, j, true, t);
        match mode.slip[j] {
            Slip::Forward => -fwd,
            Slip::Backward => bwd,
            Slip::Stuck => 0.0,
        }
    }

    /// The state of source i's node and sensed node, over their rows' nonzero entries:
    /// `node_state` bit for bit (each sum from +0, see `Row`), for the right-hand side.
    #[inline(always)]
    fn node_state_of(&self, i: usize, y: &DVector<f64>) -> NodeState {
        let n = self.n();
        self.source_rows[i].state(&y.as_slice()[..n], &y.as_slice()[n..2 * n])
    }

    pub(crate) fn node_state(&self, s: &SourcePart, y: &DVector<f64>) -> NodeState {
        let n = self.n();
        let (p, v) = (&y.as_slice()[..n], &y.as_slice()[n..2 * n]);
        // The four products in one pass, each summed in index order as `dot` sums it.
        let mut x = NodeState { angle: 0.0, speed: 0.0, sensed_angle: 0.0, sensed_speed: 0.0 };
        for (((&r, &sr), &pi), &vi) in s.row.as_slice().iter().zip(s.sensor_row.as_slice()).zip(p).zip(v) {
            x.angle += r * pi;
            x.speed += r * vi;
            x.sensed_angle += sr * pi;
            x.sensed_speed += sr * vi;
        }
        x
    }

    /// Generalized forces f(t, y) in this mode, without the stuck couplings' torques.
    pub fn forces(&self, t: f64, y: &DVector<f64>, mode: &Mode) -> DVector<f64> {
        let mut f = DVector::zeros(self.n());
        self.forces_into(t, y, mode, &mut f, &mut DVector::zeros(self.n()));
        f
    }

    /// `forces` written into `f` (length n), with `work` (length n) as scratch: the
    /// integrator's stage solves call this with preallocated vectors, no heap traffic.
    pub fn forces_into(&self, t: f64, y: &DVector<f64>, mode: &Mode, f: &mut DVector<f64>, work: &mut DVector<f64>) {
        self.forces_and_sources_into(t, y, mode, f, work, &mut []);
    }

    /// `forces_into`, also keeping each source's torque (in `sources` order) in `source_torque`
    /// when it is that long: the output samples report them without evaluating them again.
    pub(crate) fn forces_and_sources_into(&self, t: f64, y: &DVector<f64>, mode: &Mode, f: &mut DVector<f64>, work: &mut DVector<f64>, source_torque: &mut [f64]) {
        self.forces_kept(t, y, mode, f, work, source_torque, &mut []);
    }

    /// `forces_and_sources_into`, also keeping each source's node state in `states` when it is
    /// that long (the right-hand side's source rates read them).
    #[allow(clippy::too_many_arguments)]
    fn forces_kept(&self, t: f64, y: &DVector<f64>, mode: &Mode, f: &mut DVector<f64>, work: &mut DVector<f64>, source_torque: &mut [f64], states: &mut [NodeState]) {
        at_constant_size!(self.n(), |n| self.forces_at_size(n, t, y, mode, f, work, source_torque, states))
    }

    /// `forces_kept` with the coordinates' count `n` a constant where `at_constant_size!` makes
    /// it one, so that the dense loops over the dampers', couplings' and sources' rows unroll
    /// (the arithmetic, and its order, are the same at every size).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn forces_at_size(&self, n: usize, t: f64, y: &DVector<f64>, mode: &Mode, f: &mut DVector<f64>, work: &mut DVector<f64>, source_torque: &mut [f64], states: &mut [NodeState]) {
        let (p, v) = (&y.as_slice()[..n], &y.as_slice()[n..2 * n]);
        let f = &mut f.as_mut_slice()[..n];
        let work = &mut work.as_mut_slice()[..n];
        self.shaft_terms.mul(p, v, f, work);
        for (fi, &wi) in f.iter_mut().zip(work.iter()) {
            *fi = -*fi - wi;
        }
        for (d, part) in self.dampers.iter().enumerate() {
            let g = &part.g.as_slice()[..n];
            let theta = dot(g, p);
            let rate = dot(g, v);
            let seg = &part.law.segments[mode.segment[d]];
            axpy(-(seg.spring_torque(theta) + part.law.viscous * rate), g, f);
        }
        for (j, c) in self.couplings.iter().enumerate() {
            if mode.slip[j] != Slip::Stuck {
                axpy(self.sliding_torque(mode, j, t), &c.g.as_slice()[..n], f);
            }
        }
        let (keep, keep_states) = (source_torque.len() == self.sources.len(), states.len() == self.sources.len());
        for (i, s) in self.sources.iter().enumerate() {
            let z = &y.as_slice()[2 * n + s.z_offset..2 * n + s.z_offset + s.source.n_states()];
            let x = self.node_state_of(i, y);
            if keep_states {
                states[i] = x;
            }
            let tau = s.source.torque(t, x, z);
            if keep {
                source_torque[i] = tau;
            }
            axpy(tau, &s.row.as_slice()[..n], f);
        }
    }

    /// dy/dt in this mode.
    pub fn rhs(&self, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps) -> DVector<f64> {
        let mut dy = DVector::zeros(self.dim());
        self.rhs_into(t, y, mode, ops, &mut dy, &mut RhsWork::new(self));
        dy
    }

    /// `rhs` written into `dy` (length dim), with preallocated scratch.
    pub fn rhs_into(&self, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps, dy: &mut DVector<f64>, work: &mut RhsWork) {
        let n = self.n();
        self.forces_kept(t, y, mode, &mut work.f, &mut work.scratch, &mut [], &mut work.states);
        dy.as_mut_slice()[..n].copy_from_slice(&y.as_slice()[n..2 * n]);
        ops.accel_into(work.f.as_slice(), &mut dy.as_mut_slice()[n..2 * n]);
        for (i, s) in self.sources.iter().enumerate() {
            let k = s.source.n_states();
            if k > 0 {
                let o = 2 * n + s.z_offset;
                s.source.state_rates(t, work.states[i], &y.as_slice()[o..o + k], &mut dy.as_mut_slice()[o..o + k]);
            }
        }
    }

    /// Analytic Jacobian ∂(dy/dt)/∂y in this mode (allocating; see `jacobian_into`).
    pub fn jacobian(&self, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(self.dim(), self.dim());
        self.jacobian_into(t, y, mode, ops, &mut jac, &mut JacobianWork::new(self));
        jac
    }

    /// `jacobian` written into `jac` (dim × dim), with scratch the caller keeps: the force
    /// partials are summed over each damper's and source's support only, and the products
    /// with `ops.accel` skip their zero terms (the dense sums to round-off).
    pub fn jacobian_into(&self, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps, jac: &mut DMatrix<f64>, work: &mut JacobianWork) {
        let n = self.n();
        let JacobianWork { dfdp, dfdv, dfdz, damper_support, source_support } = work;
        for (d, &k) in dfdp.as_mut_slice().iter_mut().zip(self.stiffness.as_slice()) {
            *d = -k;
        }
        for (d, &c) in dfdv.as_mut_slice().iter_mut().zip(self.damping.as_slice()) {
            *d = -c;
        }
        // Each entry takes its terms in the order of the dense sums: −K, the dampers, the
        // sources (own row, then sensed row), each term a coefficient times g_i·g_j.
        for ((d, part), support) in self.dampers.iter().enumerate().zip(damper_support.iter()) {
            let (rate, viscous, g) = (part.law.segments[mode.segment[d]].rate, part.law.viscous, part.g.as_slice());
            for &j in support {
                for &i in support {
                    let gg = g[i] * g[j];
                    dfdp[(i, j)] -= rate * gg;
                    dfdv[(i, j)] -= viscous * gg;
                }
            }
        }
        jac.as_mut_slice().fill(0.0);
        for (s, support) in self.sources.iter().zip(source_support.iter()) {
            let x = self.node_state(s, y);
            let k = s.source.n_states();
            let o = 2 * n + s.z_offset;
            let z = &y.as_slice()[o..o + k];
            let (row, sensor) = (s.row.as_slice(), s.sensor_row.as_slice());
            let (da, dv) = s.source.torque_partials(t, x, z);
            let (dsa, dsv) = s.source.sensed_partials(t, x, z);
            let sensed = dsa != 0.0 || dsv != 0.0;
            for &j in support {
                for &i in support {
                    let rr = row[i] * row[j];
                    dfdp[(i, j)] += da * rr;
                    dfdv[(i, j)] += dv * rr;
                    if sensed {
                        let rs = row[i] * sensor[j];
                        dfdp[(i, j)] += dsa * rs;
                        dfdv[(i, j)] += dsv * rs;
                    }
                }
            }
            if k > 0 {
                let sp = s.source.state_partials(t, x, z);
                for i in 0..k {
                    // Every coordinate: these n_z columns are few.
                    for (c, &r) in dfdz.column_mut(s.z_offset + i).iter_mut().zip(row) {
                        *c = sp.dtorque_dz[i] * r + 0.0;
                    }
                    // Outside the support each sum is a zero, and +0 plus a zero is +0.
                    for &c in support {
                        jac[(o + i, c)] += sp.drate_dangle[i] * row[c] + sp.drate_dsensed_angle[i] * sensor[c];
                        jac[(o + i, n + c)] += sp.drate_dspeed[i] * row[c] + sp.drate_dsensed_speed[i] * sensor[c];
                    }
                    for m in 0..k {
                        jac[(o + i, o + m)] += sp.drate_dz[i * k + m];
                    }
                }
            }
        }
        for i in 0..n {
            jac[(i, n + i)] = 1.0;
        }
        accel_times(&ops.accel, dfdp, jac, 0);
        accel_times(&ops.accel, dfdv, jac, n);
        accel_times(&ops.accel, dfdz, jac, 2 * n);
    }

    /// The linear maps of a stuck set (a KKT system solved by the Schur complement).
    pub fn mode_ops(&self, mode: &Mode) -> ModeOps {
        let n = self.n();
        let stuck: Vec<usize> = (0..self.couplings.len()).filter(|&j| mode.slip[j] == Slip::Stuck).collect();
        if stuck.is_empty() {
            return ModeOps::new(stuck, self.mass_inv.clone(), DMatrix::zeros(0, n), DMatrix::identity(n, n), None);
        }
        let mut g = DMatrix::zeros(n, stuck.len());
        for (k, &j) in stuck.iter().enumerate() {
            g.set_column(k, &self.couplings[j].g);
        }
        let y = &self.mass_inv * &g;
        let schur = g.transpose() * &y;
        // The stuck set is dependent when some coupling's relative motion is already fixed by the others.
        let eig = schur.clone().symmetric_eigen();
        let top = eig.eigenvalues.iter().fold(0.0f64, |m, &x| m.max(x.abs()));
        let tol = DEPENDENT * top;
        let independent = top > 0.0 && eig.eigenvalues.iter().all(|&l| l > tol);
        if let Some(chol) = schur.cholesky().filter(|_| independent) {
            let schur_inv = chol.inverse();
            let multiplier = &schur_inv * y.transpose();
            let accel = &self.mass_inv - &y * &multiplier;
            let projection = DMatrix::identity(n, n) - &y * &schur_inv * g.transpose();
            return ModeOps::new(stuck, accel, multiplier, projection, None);
        }
        // Pseudo-inverse on the range of the Schur complement; its null space spans the splits.
        let k = stuck.len();
        let mut pinv = DMatrix::zeros(k, k);
        let mut null = Vec::new();
        for (i, &lam) in eig.eigenvalues.iter().enumerate() {
            let v = eig.eigenvectors.column(i);
            if top > 0.0 && lam > tol {
                pinv += (v * v.transpose()) / lam;
            } else {
                null.push(v.into_owned());
            }
        }
        let multiplier = &pinv * y.transpose();
        let accel = &self.mass_inv - &y * &multiplier;
        let projection = DMatrix::identity(n, n) - &y * &pinv * g.transpose();
        ModeOps::new(stuck, accel, multiplier, projection, Some(DMatrix::from_columns(&null)))
    }

    /// Stick every sliding coupling whose relative motion the stuck ones already lock (a
    /// clutch in parallel with one that just stuck): it cannot go on slipping at zero slip
    /// speed. Its row g then lies in the span of the stuck rows, so the projection onto the
    /// stuck set annihilates it.
    pub fn stick_dependent(&self, mode: &mut Mode) {
        if mode.slip.iter().all(|&s| s == Slip::Stuck) {
            return;
        }
        let ops = self.mode_ops(mode);
        for (j, c) in self.couplings.iter().enumerate() {
            if mode.slip[j] != Slip::Stuck && (ops.projection.transpose() * &c.g).norm() <= 1e-9 * c.g.norm() {
                mode.slip[j] = Slip::Stuck;
            }
        }
    }

    /// Torques τ of the stuck couplings, in `ops.stuck` order.
    pub fn stuck_torques(&self, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps) -> DVector<f64> {
        self.stuck_torques_from(t, mode, ops, &self.forces(t, y, mode))
    }

    /// Torques τ of the stuck couplings from the forces f of `forces`. Couplings that lock the
    /// same motion share their torque in proportion to their static capacity at t: of all
    /// multipliers that hold the stuck set, the one of least Σ μₖ²/Cₖ (docs/numerics.md).
    pub fn stuck_torques_from(&self, t: f64, mode: &Mode, ops: &ModeOps, f: &DVector<f64>) -> DVector<f64> {
        let mu = &ops.multiplier * f;
        let Some(null) = &ops.dependent else {
            return -mu;
        };
        let caps: Vec<f64> = ops
            .stuck
            .iter()
            .map(|&j| {
                let (fwd, bwd) = self.capacity(mode, j, false, t);
                0.5 * (fwd + bwd)
            })
            .collect();
        // A coupling of zero capacity gets a vanishing share, and all of them alike an equal one.
        let floor = 1e-12 * caps.iter().fold(1.0f64, |m, &c| m.max(c));
        let d = DVector::from_iterator(caps.len(), caps.iter().map(|&c| 1.0 / c.max(floor)));
        let dn = DMatrix::from_fn(null.nrows(), null.ncols(), |i, k| d[i] * null[(i, k)]);
        let normal = null.transpose() * &dn;
        let shift = normal.cholesky().map(|c| c.solve(&(dn.transpose() * &mu))).unwrap_or_else(|| DVector::zeros(null.ncols()));
        -(mu - null * shift)
    }

    /// `stuck_torques_from` written into `out`, which keeps its storage while the stuck set's
    /// size holds: the samples and the event probes call it without allocating (a dependent
    /// stuck set, rare, still allocates for its split).
    pub(crate) fn stuck_torques_into(&self, t: f64, mode: &Mode, ops: &ModeOps, f: &DVector<f64>, out: &mut DVector<f64>) {
        if ops.dependent.is_some() {
            *out = self.stuck_torques_from(t, mode, ops, f);
            return;
        }
        if out.len() != ops.stuck.len() {
            *out = DVector::zeros(ops.stuck.len());
        }
        // −(multiplier·f), each entry formed as nalgebra's gemv forms it (the first column's
        // product, then a·x + y column by column), on plain slices.
        let (k, m, f) = (ops.stuck.len(), ops.multiplier.as_slice(), f.as_slice());
        for (i, o) in out.iter_mut().enumerate() {
            let mut s = m[i] * f[0];
            for (j, &fj) in f.iter().enumerate().skip(1) {
                s = m[i + j * k] * fj + s;
            }
            *o = -s;
        }
    }

    /// Torque τ coupling j applies to its first side at t, stuck or sliding.
    pub fn coupling_torque(&self, j: usize, mode: &Mode, ops: &ModeOps, stuck_tau: &DVector<f64>, t: f64) -> f64 {
        match ops.stuck.iter().position(|&k| k == j) {
            Some(k) => stuck_tau[k],
            None => self.sliding_torque(mode, j, t),
        }
    }

    pub fn kinetic_energy(&self, y: &DVector<f64>) -> f64 {
        self.kinetic_energy_with(y, &mut DVector::zeros(self.n()))
    }

    /// `kinetic_energy` with `work` (length n) as scratch, for the ledger at every sample. The
    /// product M·v over M's nonzero entries differs from nalgebra's only in the sign of a zero
    /// entry, which the dot product (summed from +0) does not see: the energy is bit for bit.
    pub(crate) fn kinetic_energy_with(&self, y: &DVector<f64>, work: &mut DVector<f64>) -> f64 {
        let n = self.n();
        let v = y.rows(n, n);
        self.mass_sparse.mul(v.as_slice(), work.as_mut_slice());
        0.5 * v.dot(work)
    }

    pub fn potential_energy(&self, y: &DVector<f64>, mode: &Mode) -> f64 {
        self.potential_energy_with(y, mode, &mut DVector::zeros(self.n()))
    }

    /// `potential_energy` with `work` (length n) as scratch (K·p as in `kinetic_energy_with`).
    pub(crate) fn potential_energy_with(&self, y: &DVector<f64>, mode: &Mode, work: &mut DVector<f64>) -> f64 {
        let n = self.n();
        let p = y.rows(0, n);
        self.stiffness_sparse.mul(p.as_slice(), work.as_mut_slice());
        let mut e = 0.5 * p.dot(work);
        for (d, part) in self.dampers.iter().enumerate() {
            e += part.law.segments[mode.segment[d]].spring_energy(part.g.dot(&p));
        }
        e
    }

    /// Power of sources, viscous dissipation and friction dissipation at (t, y).
    pub fn powers(&self, t: f64, y: &DVector<f64>, mode: &Mode) -> [f64; 3] {
        let n = self.n();
        let v = y.rows(n, n);
        let mut source = 0.0;
        for (i, s) in self.sources.iter().enumerate() {
            let x = self.node_state_of(i, y);
            let o = 2 * n + s.z_offset;
            let z = &y.as_slice()[o..o + s.source.n_states()];
            source += s.source.torque(t, x, z) * x.speed;
        }
        let mut viscous = v.dot(&(&self.damping * v));
        for part in &self.dampers {
            let r = part.g.dot(&v);
            viscous += part.law.viscous * r * r;
        }
        let mut friction = 0.0;
        for (j, c) in self.couplings.iter().enumerate() {
            if mode.slip[j] != Slip::Stuck {
                friction -= self.sliding_torque(mode, j, t) * c.g.dot(&v);
            }
        }
        [source, viscous, friction]
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::driveline::damper::Damper;
    use crate::driveline::model::Model;
    use crate::solver::simulate::{simulate, Options};
    use crate::sources::{Interp, Table};

    /// The right-hand side's node states over the rows' nonzero entries are the dense products
    /// bit for bit: a source on its own node, one on a planetary's sun sensing the carrier, and
    /// states with signed zeros and zero speeds.
    #[test]
    fn sparse_node_states_are_the_dense_ones_bit_for_bit() {
        use super::Row;
        use crate::sources::Constant;
        let mut m = Model::new();
        m.inertia("c", 0.02).inertia("s", 0.035).inertia("r", 0.05).planetary("pg", "s", "c", "r", 3.133);
        m.shaft("load", "r", "ground", 100.0, 0.3);
        m.torque("c", Arc::new(Constant(1.0))).torque_sensed("s", "c", Arc::new(Constant(2.0)));
        let mut two = crate::test_models::two_inertias();
        two.torque("engine", Arc::new(Constant(3.0)));
        for sys in [m.compile().unwrap(), two.compile().unwrap()] {
            let dim = sys.dim();
            let states = [
                nalgebra::DVector::from_fn(dim, |i, _| (i as f64 + 0.5).sin() * 10.0),
                nalgebra::DVector::from_fn(dim, |i, _| if i % 2 == 0 { -0.0 } else { 0.0 }),
                nalgebra::DVector::from_fn(dim, |i, _| if i < sys.n() { -1e-300 } else { -0.0 }),
            ];
            for y in &states {
                for (i, s) in sys.sources.iter().enumerate() {
                    let (a, b) = (sys.node_state_of(i, y), sys.node_state(s, y));
                    let bits = |x: crate::sources::NodeState| [x.angle, x.speed, x.sensed_angle, x.sensed_speed].map(f64::to_bits);
                    assert_eq!(bits(a), bits(b), "source {i} at {y:?}");
                }
            }
        }
        // the sun's source senses the carrier through a row of its own; a unit row is one coordinate
        let sys = m.compile().unwrap();
        assert!(sys.source_rows[1].sensor.is_some() && sys.source_rows[0].sensor.is_none());
        assert!(matches!(Row::new(&nalgebra::DVector::from_vec(vec![0.0, 1.0, -0.0])), Row::Unit(1)));
        assert!(matches!(Row::new(&nalgebra::DVector::from_vec(vec![0.0, 2.0])), Row::Sum(ref e) if e[..] == [(1, 2.0)]));
    }

    /// K·p and C·v in one pass over the union of their patterns are each matrix's own sparse
    /// product bit for bit, where the patterns differ too (an entry of K where C has none, and
    /// the other way round), with signed zeros in the state.
    #[test]
    fn the_paired_product_is_each_matrix_own_bit_for_bit() {
        use super::{Sparse, SparsePair};
        let k = nalgebra::DMatrix::from_row_slice(3, 3, &[2.0, -1.0, 0.0, -1.0, 2.5, 0.0, 0.0, 0.0, 0.0]);
        let c = nalgebra::DMatrix::from_row_slice(3, 3, &[0.0, 0.0, 0.0, 0.0, 0.3, -0.3, 0.0, -0.3, 0.3]);
        let pair = SparsePair::new(&k, &c);
        assert_eq!(pair.entries.len(), 7, "the union of 4 and 4 entries sharing one");
        for (p, v) in [([0.1, -0.2, 0.7], [3.0, -0.0, 0.0]), ([-0.0, 0.0, -0.0], [0.0, -0.0, -0.0]), ([1e-300, -1e300, 0.5], [-2.0, 1e-320, 7.0])] {
            let (mut kp, mut cv, mut kp1, mut cv1) = ([0.0; 3], [0.0; 3], [0.0; 3], [0.0; 3]);
            pair.mul(&p, &v, &mut kp, &mut cv);
            Sparse::new(&k).mul(&p, &mut kp1);
            Sparse::new(&c).mul(&v, &mut cv1);
            assert_eq!((kp.map(f64::to_bits), cv.map(f64::to_bits)), (kp1.map(f64::to_bits), cv1.map(f64::to_bits)), "{p:?} {v:?}");
        }
    }

    fn column(res: &crate::Trajectory, name: &str) -> Vec<f64> {
        let k = res.friction_names.iter().position(|n| n == name).unwrap();
        res.friction_torque.iter().skip(k).step_by(res.friction_names.len()).copied().collect()
    }

    /// Two clutches in parallel between J1 and J2, a ramped torque r·t on J1. Stuck, both
    /// nodes accelerate together and the clutches carry L = T·J2/(J1 + J2), split C1 : C2;
    /// both reach capacity together when L = C1 + C2, at t* = (C1 + C2)(J1 + J2)/(J2 r).
    /// Then each slips at its kinetic torque.
    #[test]
    fn parallel_clutches_split_in_proportion_to_capacity_and_break_away_together() {
        let (j1, j2, r) = (0.2, 0.3, 200.0);
        let (c1, k1, c2, k2) = (20.0, 15.0, 40.0, 30.0);
        let mut m = Model::new();
        m.inertia("n1", j1).inertia("n2", j2).clutch("c1", "n1", "n2", c1, k1).clutch("c2", "n1", "n2", c2, k2);
        m.torque("n1", Arc::new(Table::new("ramp", vec![0.0, 1.0], vec![0.0, r]).unwrap()));
        let res = simulate(&m.compile().unwrap(), &Options { t_end: 0.8, sample_rate: Some(1000.0), rtol: 1e-9, atol: 1e-12, ..Default::default() }).unwrap();
        let t_star = (c1 + c2) * (j1 + j2) / (j2 * r);
        let breakaways: Vec<_> = res.events.iter().filter(|e| e.before == "stuck").collect();
        assert_eq!(breakaways.len(), 2, "{:?}", res.events);
        for e in &breakaways {
            assert!((e.t - t_star).abs() < 1e-9, "{} breaks away at {} (hand: {t_star})", e.element, e.t);
            assert_eq!(e.after, "slip+");
        }
        let (tau1, tau2) = (column(&res, "c1"), column(&res, "c2"));
        for (i, &t) in res.t.iter().enumerate() {
            if t < t_star - 1e-3 {
                let load = r * t * j2 / (j1 + j2);
                assert!((tau1[i] - load * c1 / (c1 + c2)).abs() < 1e-9 * (c1 + c2), "t = {t}: {} vs {}", tau1[i], load * c1 / (c1 + c2));
                assert!((tau2[i] - load * c2 / (c1 + c2)).abs() < 1e-9 * (c1 + c2));
            } else if t > t_star + 1e-3 {
                assert_eq!((tau1[i], tau2[i]), (k1, k2));
            }
        }
        // slipping, J2 accelerates on the kinetic torques alone
        let a2 = res.accel_of("n2").unwrap();
        assert!((a2.last().unwrap() - (k1 + k2) / j2).abs() < 1e-9);
    }

    /// A lock-up clutch across a damper: both frictions stuck hold the same motion and
    /// share the torque in proportion to capacity (the damper's H/2), instead of failing.
    #[test]
    fn a_clutch_across_a_damper_shares_with_its_friction() {
        let (h, cap) = (10.0, 30.0);
        let mut m = Model::new();
        m.inertia("a", 0.2).inertia("b", 0.1).clutch("lockup", "a", "b", cap, cap).damper("d", "a", "b", Damper::linear(1000.0, h));
        m.torque("a", Arc::new(Table::new("ramp", vec![0.0, 1.0], vec![0.0, 30.0]).unwrap()));
        let res = simulate(&m.compile().unwrap(), &Options { t_end: 0.5, sample_rate: Some(100.0), ..Default::default() }).unwrap();
        let (clutch, friction) = (column(&res, "lockup"), column(&res, "d.hysteresis"));
        for (i, &t) in res.t.iter().enumerate().skip(1) {
            let load = 30.0 * t * 0.1 / 0.3;
            assert!((clutch[i] + friction[i] - load).abs() < 1e-9 * load, "t = {t}");
            assert!((clutch[i] / friction[i] - cap / (h / 2.0)).abs() < 1e-9, "t = {t}");
        }
        assert!(res.events.is_empty(), "{:?}", res.events);
    }

    /// A clutch whose capacity ramps from zero: slipping at zero torque (never a NaN) while
    /// the capacity is zero, then the kinetic torque 250·(t − 0.1) up to 50 N·m closes the
    /// speed difference ω0 at the rate K(t)(1/J1 + 1/J2): by hand, lock-up at 0.44 s.
    #[test]
    fn a_ramped_clutch_slips_at_zero_capacity_and_locks_when_the_speeds_meet() {
        let (j1, j2, w0) = (0.2, 0.3, 100.0);
        let ramp = Interp::new("c", "capacity", vec![0.0, 0.1, 0.3], vec![0.0, 0.0, 50.0]).unwrap();
        let mut m = Model::new();
        m.inertia("in", j1).inertia("out", j2).clutch("c", "in", "out", ramp.clone(), ramp);
        let opts = Options { t_end: 0.6, sample_rate: Some(1000.0), rtol: 1e-9, atol: 1e-12, initial: vec![("in".into(), 0.0, w0)], ..Default::default() };
        let res = simulate(&m.compile().unwrap(), &opts).unwrap();
        let tau = column(&res, "c");
        let (wi, wo) = (res.speed_of("in").unwrap(), res.speed_of("out").unwrap());
        for (i, &t) in res.t.iter().enumerate() {
            if t <= 0.1 {
                // the initial state's least-squares mapping leaves round-off only
                assert!(tau[i] == 0.0 && (wi[i] - w0).abs() < 1e-12 * w0 && wo[i].abs() < 1e-12 * w0, "t = {t}");
            }
        }
        let lock = res.events.iter().find(|e| e.after == "stuck").expect("it locks");
        assert!((lock.t - 0.44).abs() < 1e-9, "lock-up at {}", lock.t);
        let w_end = j1 * w0 / (j1 + j2);
        assert!((wi.last().unwrap() - w_end).abs() < 1e-9 && (wo.last().unwrap() - w_end).abs() < 1e-9);
        assert!(res.friction_torque.iter().chain(&res.accel).all(|x| x.is_finite()));
    }
}
