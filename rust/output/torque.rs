//! The torque each element carries: shafts, dampers and clutches from their own
//! laws, rigid gears and planetary sets from their constraint reactions.
//!
//! The reduced equations hide the reactions λ of the rigid constraints A·q̇ = 0.
//! They come back from the equations of motion in full coordinates,
//! M q̈ = F + Aᵀλ: with q̈ = T·p̈ and every element's torque F on the nodes,
//! λ = (A Aᵀ)⁻¹ A (M q̈ − F), exact because Tᵀ(M q̈ − F) = 0 puts the residual in
//! the range of Aᵀ.

use nalgebra::{DMatrix, DVector};

use crate::output::sink::{clear, Outputs};
use crate::driveline::system::{Mode, ModeOps, System};

/// A shaft in full coordinates (None: ground).
#[derive(Debug, Clone)]
pub struct ShaftPart {
    pub a: Option<usize>,
    pub b: Option<usize>,
    pub stiffness: f64,
    pub damping: f64,
}

/// Where an element's torque comes from.
#[derive(Debug, Clone, Copy)]
pub enum Carrier {
    Shaft(usize),
    /// A gear or planetary set: its row of the rigid constraints.
    Constraint(usize),
    Coupling(usize),
    Damper(usize),
}

/// The elements whose torque a result reports, in the model's order, and what the
/// constraint reactions need: node inertias, the shafts and the map (A Aᵀ)⁻¹ A.
#[derive(Debug, Clone, Default)]
pub struct ElementTorques {
    pub names: Vec<String>,
    pub carriers: Vec<Carrier>,
    pub inertia: Vec<f64>,
    pub shafts: Vec<ShaftPart>,
    pub reaction: DMatrix<f64>,
}

/// The shafts' torques, the full-coordinate forces, the equations' residual and the reactions
/// of one sample, kept by a recorder across its samples: the element torques allocate nothing
/// per sample.
pub(crate) struct ReactionWork {
    shaft: Vec<f64>,
    f: Vec<f64>,
    residual: Vec<f64>,
    lambda: Vec<f64>,
}

impl ReactionWork {
    pub(crate) fn new(torques: &ElementTorques) -> Self {
        let (rows, nodes) = torques.reaction.shape();
        ReactionWork { shaft: vec![0.0; torques.shafts.len()], f: vec![0.0; nodes], residual: vec![0.0; nodes], lambda: vec![0.0; rows] }
    }
}

fn at(x: &[f64], i: Option<usize>) -> f64 {
    i.map_or(0.0, |i| x[i])
}

fn add(f: &mut [f64], i: Option<usize>, x: f64) {
    if let Some(i) = i {
        f[i] += x;
    }
}

impl ElementTorques {
    /// The reaction map of the full-rank constraint rows A (constraints × nodes).
    pub fn reaction_map(a: &DMatrix<f64>) -> DMatrix<f64> {
        if a.nrows() == 0 {
            return DMatrix::zeros(0, a.ncols());
        }
        let gram = a * a.transpose();
        match gram.cholesky() {
            Some(c) => c.solve(a),
            None => DMatrix::zeros(a.nrows(), a.ncols()),
        }
    }

    fn shaft_torque(s: &ShaftPart, q: &[f64], w: &[f64]) -> f64 {
        s.stiffness * (at(q, s.a) - at(q, s.b)) + s.damping * (at(w, s.a) - at(w, s.b))
    }

    /// Every element's torque at a sample into `out` (one per name), from the sample's outputs:
    /// the node angles, speeds and accelerations, the damper and coupling torques and the
    /// sources' torques. Sign: the torque the element passes from its first node to its second
    /// (a gear's at its a side, a planetary set's at its sun).
    pub(crate) fn evaluate(&self, sys: &System, o: &Outputs, work: &mut ReactionWork, out: &mut [f64]) {
        let (q, w) = (o.angle.as_slice(), o.speed.as_slice());
        for (x, s) in work.shaft.iter_mut().zip(&self.shafts) {
            *x = Self::shaft_torque(s, q, w);
        }
        if self.reaction.nrows() > 0 {
            // A coupling's torque on its first side is minus the torque it transmits.
            let coupling = o.friction_torque.iter().map(|&x| -x);
            self.scatter(sys, &work.shaft, &o.damper_elastic, coupling, &o.each_source, &mut work.f);
            for ((r, &inertia), (&a, &f)) in work.residual.iter_mut().zip(&self.inertia).zip(o.accel.as_slice().iter().zip(&work.f)) {
                *r = inertia * a - f;
            }
            self.reactions(&work.residual, &mut work.lambda);
        }
        for (x, c) in out.iter_mut().zip(&self.carriers) {
            *x = match *c {
                Carrier::Shaft(i) => work.shaft[i],
                Carrier::Constraint(i) => -work.lambda[i],
                Carrier::Coupling(j) => o.friction_torque[j],
                Carrier::Damper(d) => o.damper_torque[d],
            };
        }
    }

    /// The generalized force F of every element on the nodes, in full coordinates.
    #[allow(clippy::too_many_arguments)]
    pub fn full_forces(&self, sys: &System, t: f64, y: &DVector<f64>, mode: &Mode, ops: &ModeOps, stuck_tau: &DVector<f64>, q: &DVector<f64>, w: &DVector<f64>) -> DVector<f64> {
        let n = sys.n();
        let (p, v) = (y.rows(0, n), y.rows(n, n));
        let each: Vec<f64> = sys
            .sources
            .iter()
            .map(|s| {
                let o = 2 * n + s.z_offset;
                s.source.torque(t, sys.node_state(s, y), &y.as_slice()[o..o + s.source.n_states()])
            })
            .collect();
        let shafts: Vec<f64> = self.shafts.iter().map(|s| Self::shaft_torque(s, q.as_slice(), w.as_slice())).collect();
        let dampers: Vec<f64> = (sys.dampers.iter().enumerate())
            .map(|(d, part)| part.law.segments[mode.segment[d]].spring_torque(part.g.dot(&p)) + part.law.viscous * part.g.dot(&v))
            .collect();
        let couplings = (0..sys.couplings.len()).map(|j| sys.coupling_torque(j, mode, ops, stuck_tau, t));
        let mut f = DVector::zeros(q.len());
        self.scatter(sys, &shafts, &dampers, couplings, &each, f.as_mut_slice());
        f
    }

    /// The full-coordinate forces (one per node) into `f` from the elements' torques: each
    /// shaft's, each damper's spring and viscous torque, each coupling's on its first side and
    /// each source's (in `System::sources` order).
    fn scatter(&self, sys: &System, shafts: &[f64], dampers: &[f64], couplings: impl Iterator<Item = f64>, each_source: &[f64], f: &mut [f64]) {
        clear(f);
        for (s, &tau) in self.shafts.iter().zip(shafts) {
            add(f, s.a, -tau);
            add(f, s.b, tau);
        }
        for (part, &tau) in sys.dampers.iter().zip(dampers) {
            add(f, part.spring_side(), -tau);
            add(f, part.output, tau);
        }
        for (c, tau) in sys.couplings.iter().zip(couplings) {
            add(f, c.ends[0], tau);
            add(f, c.ends[1], -tau);
        }
        for (s, &tau) in sys.sources.iter().zip(each_source) {
            f[s.node] += tau;
        }
    }

    /// The constraint reactions λ = reaction·residual, each entry formed as nalgebra's gemv
    /// forms it (the first column's product, then a·x + y column by column), on plain slices.
    fn reactions(&self, residual: &[f64], lambda: &mut [f64]) {
        let (rows, m) = (self.reaction.nrows(), self.reaction.as_slice());
        for (i, l) in lambda.iter_mut().enumerate() {
            let mut s = m[i] * residual[0];
            for (j, &r) in residual.iter().enumerate().skip(1) {
                s = m[i + j * rows] * r + s;
            }
            *l = s;
        }
    }
}

#[cfg(test)]
mod tests {
    use std::sync::Arc;

    use crate::driveline::model::Model;
    use crate::solver::simulate::{simulate, Options};
    use crate::sources::Constant;

    /// The scattered forces project onto the reduced ones: Tᵀ F = f, stuck torques included.
    #[test]
    fn full_forces_project_onto_the_reduced_forces() {
        let m = crate::test_models::braked_planetary();
        let sys = m.compile().unwrap();
        let mut y = nalgebra::DVector::zeros(sys.dim());
        for i in 0..sys.n() {
            y[i] = 0.01 * (i as f64 + 1.0);
            y[sys.n() + i] = -0.3 * i as f64;
        }
        let mode = crate::driveline::system::Mode { slip: vec![crate::driveline::system::Slip::Stuck, crate::driveline::system::Slip::Forward], segment: vec![0], play: vec![vec![crate::driveline::system::Play::Engaged]] };
        let ops = sys.mode_ops(&mode);
        let f = sys.forces(0.0, &y, &mode);
        let tau = sys.stuck_torques_from(0.0, &mode, &ops, &f);
        let (q, w) = (&sys.t * y.rows(0, sys.n()), &sys.t * y.rows(sys.n(), sys.n()));
        let full = sys.torques.full_forces(&sys, 0.0, &y, &mode, &ops, &tau, &q, &w);
        let mut reduced = f.clone();
        for (k, &j) in ops.stuck.iter().enumerate() {
            reduced.axpy(tau[k], &sys.couplings[j].g, 1.0);
        }
        let projected = sys.t.transpose() * full;
        assert!((projected - reduced).amax() < 1e-12, "Tᵀ F differs from the reduced forces");
    }

    /// A gear between two inertias under a torque: the reaction is the torque that
    /// accelerates the driven side, seen from the driving side.
    #[test]
    fn gear_reaction_is_the_torque_balance_of_its_sides() {
        let (ja, jb, r, torque) = (0.3, 2.0, 4.0, 12.0);
        let mut m = Model::new();
        m.inertia("a", ja).inertia("b", jb).gear("g", "a", "b", r).torque("a", Arc::new(Constant(torque)));
        let res = simulate(&m.compile().unwrap(), &Options { t_end: 0.1, sample_rate: Some(100.0), ..Default::default() }).unwrap();
        // ω_a = r ω_b: (ja + jb/r²) α_a = T, the gear takes T − ja α_a at a and gives r times that to b.
        let alpha_a = torque / (ja + jb / (r * r));
        let carried = torque - ja * alpha_a;
        let gear = res.torque_of("g").unwrap();
        assert!(gear.iter().all(|&x| (x - carried).abs() < 1e-9 * torque), "{:?} vs {carried}", &gear[..3]);
        let alpha_b = res.accel_of("b").unwrap();
        assert!(gear.iter().zip(&alpha_b).all(|(g, ab)| (r * g - jb * ab).abs() < 1e-9 * torque));
    }
}
