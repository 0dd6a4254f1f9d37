//! Solid bonds between particles (physics.md §3) as column arrays, their models and the log of
//! breaks. The force laws live in model/bond_*.rs; this file only holds state.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::ids::BondModelId;

pub use crate::model::bond_elastic::ElasticLimits;
pub use crate::model::bond_elastoplastic::PlasticLimits;
pub use crate::model::bond_laws::BondLaw;
pub use crate::model::bond_microcracking::CrackLimits;

#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BondModel {
    pub youngs: f64,
    pub poisson: f64,
    pub law: BondLaw,
    /// Viscous bond damping ratio ζ (dimensionless, 0 = off): a dashpot at ζ times the critical
    /// value beside each bond spring, with the inertia of that spring's mode (model/bond_damping.rs).
    pub damping: f64,
}

impl BondModel {
    /// G_b = E_b / (2(1+ν_b))
    pub fn shear_modulus(&self) -> f64 {
        self.youngs / (2.0 * (1.0 + self.poisson))
    }
}

/// Which stress dominated when a bond broke.
#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum FailureMode {
    Tension,
    Shear,
    Bending,
    Torsion,
    Compression,
}

impl FailureMode {
    pub fn name(self) -> &'static str {
        match self {
            FailureMode::Tension => "tension",
            FailureMode::Shear => "shear",
            FailureMode::Bending => "bending",
            FailureMode::Torsion => "torsion",
            FailureMode::Compression => "compression",
        }
    }
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BreakRecord {
    /// Time and completed steps of the positions at which the bond was found failed (the start of
    /// the step whose bond pass broke it) [s].
    pub time: f64,
    pub step: u64,
    pub bond: u32,
    pub a: u32,
    pub b: u32,
    pub midpoint: [f64; 3],
    pub mode: FailureMode,
    /// The failing stress (or strain) over its limit, ≥ 1.
    pub ratio: f64,
}

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Bonds {
    pub a: Vec<u32>,
    pub b: Vec<u32>,
    pub model: Vec<BondModelId>,
    /// d_b [m]
    pub diameter: Vec<f64>,
    /// L₀: centre distance at creation [m]
    pub length0: Vec<f64>,
    pub intact: Vec<bool>,
    /// Bond axis n_b of the previous step (for the incremental frame rotation).
    pub axis: Vec<DVec3>,
    /// Shear displacement ξ_b [m].
    pub shear: Vec<DVec3>,
    /// Torsion moment vector (along the axis) [N·m].
    pub torsion: Vec<DVec3>,
    /// Bending moment vector (perpendicular to the axis) [N·m].
    pub bending: Vec<DVec3>,
    /// Plastic strain ε_p of the normal response.
    pub plastic_strain: Vec<f64>,
    /// Micro-crack events so far: the counter of the random stream of this bond.
    pub events: Vec<u32>,
    /// False until the bond's first step, which takes no spring increment: the velocities it sees
    /// moved the particles before the bond existed.
    pub evaluated: Vec<bool>,
    /// Results of the last force pass: force on particle a (b gets the opposite) and torques.
    pub force_on_a: Vec<DVec3>,
    pub torque_on_a: Vec<DVec3>,
    pub torque_on_b: Vec<DVec3>,
    /// Bonds of each particle in CSR form (gather of bond forces per particle).
    pub per_particle_offsets: Vec<u32>,
    pub per_particle: Vec<u32>,
    pub breaks: Vec<BreakRecord>,
    pub microcracks: u64,
    /// Elastic energy released by micro-cracks [J].
    pub microcrack_energy: f64,
}

impl Bonds {
    pub fn len(&self) -> usize {
        self.a.len()
    }

    pub fn is_empty(&self) -> bool {
        self.a.is_empty()
    }

    pub fn intact_count(&self) -> usize {
        self.intact.iter().filter(|&&x| x).count()
    }

    pub fn push(
        &mut self,
        a: u32,
        b: u32,
        model: BondModelId,
        diameter: f64,
        length0: f64,
        axis: DVec3,
    ) -> usize {
        self.a.push(a);
        self.b.push(b);
        self.model.push(model);
        self.diameter.push(diameter);
        self.length0.push(length0);
        self.intact.push(true);
        self.axis.push(axis);
        self.shear.push(DVec3::ZERO);
        self.torsion.push(DVec3::ZERO);
        self.bending.push(DVec3::ZERO);
        self.plastic_strain.push(0.0);
        self.events.push(0);
        self.evaluated.push(false);
        self.force_on_a.push(DVec3::ZERO);
        self.torque_on_a.push(DVec3::ZERO);
        self.torque_on_b.push(DVec3::ZERO);
        self.a.len() - 1
    }

    /// Rebuilds the per-particle index if bonds or particles were added since it was built
    /// (cheap to test, so the backends call it once per advance).
    pub fn ensure_index(&mut self, particles: usize) {
        if self.per_particle_offsets.len() != particles + 1 || self.per_particle.len() != 2 * self.len() {
            self.index_by_particle(particles);
        }
    }

    /// Rebuilds the per-particle CSR index; bonds of a particle in ascending bond order.
    fn index_by_particle(&mut self, particles: usize) {
        let mut counts = vec![0u32; particles + 1];
        for k in 0..self.len() {
            counts[self.a[k] as usize + 1] += 1;
            counts[self.b[k] as usize + 1] += 1;
        }
        for i in 0..particles {
            counts[i + 1] += counts[i];
        }
        let mut fill = counts.clone();
        let mut list = vec![0u32; 2 * self.len()];
        for k in 0..self.len() {
            for p in [self.a[k], self.b[k]] {
                list[fill[p as usize] as usize] = k as u32;
                fill[p as usize] += 1;
            }
        }
        self.per_particle_offsets = counts;
        self.per_particle = list;
    }

    /// The bonds of particle p (from the per-particle index).
    fn of_particle(&self, p: u32) -> impl Iterator<Item = usize> + '_ {
        let (lo, hi) = (
            self.per_particle_offsets[p as usize] as usize,
            self.per_particle_offsets[p as usize + 1] as usize,
        );
        self.per_particle[lo..hi].iter().map(|&k| k as usize)
    }

    fn joins(&self, k: usize, q: u32) -> bool {
        self.a[k] == q || self.b[k] == q
    }

    /// True if particles p and q share an intact bond.
    pub fn bonded(&self, p: u32, q: u32) -> bool {
        self.of_particle(p).any(|k| self.intact[k] && self.joins(k, q))
    }

    /// True if particles p and q were bonded and every bond between them broke: the pairs that
    /// adhere (the `adhesion` effect, model/hertz_mindlin.rs).
    pub fn broken_bond(&self, p: u32, q: u32) -> bool {
        let mut between = self.of_particle(p).filter(|&k| self.joins(k, q)).peekable();
        between.peek().is_some() && between.all(|k| !self.intact[k])
    }
}
