//! Contact candidates and their history (physics.md §2 "History", §5).
//!
//! Pairs are stored as a half Verlet list in CSR form: the slots of particle i (as the lower index)
//! are `offsets[i]..offsets[i+1]`, partners ascending. Forces are computed per slot and then
//! gathered per particle over its own slots and its `reverse` slots in a fixed order, which makes
//! the result independent of the thread count (no racy accumulation) and needs no float atomics.

use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PairList {
    /// CSR offsets by lower particle index, len = particles + 1.
    pub offsets: Vec<u32>,
    pub i: Vec<u32>,
    pub j: Vec<u32>,
    /// Tangential spring ξ of each slot (zero while not touching).
    pub tangential: Vec<DVec3>,
    /// Largest overlap δ_max of each slot's contact, kept where the pair can yield (zero while not
    /// touching and for pairs without a yield pressure; model/hertz_mindlin.rs).
    pub max_overlap: Vec<f64>,
    /// Slots in which a particle is the upper index `j`, in CSR form.
    pub reverse_offsets: Vec<u32>,
    pub reverse_slots: Vec<u32>,
    /// Results of the last force pass, per slot, for the upper particle `j` (the lower one sums
    /// its side in the pass itself).
    pub force_on_j: Vec<DVec3>,
    pub torque_on_j: Vec<DVec3>,
    pub touching: Vec<bool>,
}

impl PairList {
    pub fn len(&self) -> usize {
        self.i.len()
    }

    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Number of pairs in contact after the last force pass.
    pub fn contact_count(&self) -> usize {
        self.touching.iter().filter(|&&t| t).count()
    }
}

/// Particle–wall candidates, sorted by particle then wall, with the same CSR gather by particle.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct WallList {
    pub offsets: Vec<u32>,
    pub particle: Vec<u32>,
    pub wall: Vec<u32>,
    pub tangential: Vec<DVec3>,
    /// δ_max per slot, as in `PairList`.
    pub max_overlap: Vec<f64>,
    /// Force on the wall and its moment about the wall's reference point, per slot.
    pub force_on_wall: Vec<DVec3>,
    pub moment_on_wall: Vec<DVec3>,
    pub torque_on_particle: Vec<DVec3>,
    pub touching: Vec<bool>,
}

impl WallList {
    pub fn len(&self) -> usize {
        self.particle.len()
    }

    pub fn is_empty(&self) -> bool {
        self.particle.is_empty()
    }
}

/// All contact state of a scene plus what the rebuild criterion needs.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Contacts {
    pub pairs: PairList,
    pub walls: WallList,
    /// Particle positions at the last build.
    pub built_at: Vec<DVec3>,
    /// Wall displacements at the last build.
    pub walls_built_at: Vec<DVec3>,
    /// True once a list exists for the current particle set.
    pub valid: bool,
    /// Number of list builds so far (reported by benchmarks).
    pub builds: u64,
    /// Largest overlap of any contact since the last health check, as a fraction of the smaller
    /// radius of the pair (of the particle's radius at a wall). Kept because an overlap that
    /// launches particles is gone by the time the check sees them fly: the check names it.
    pub peak_overlap: f64,
}
