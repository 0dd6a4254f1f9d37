//! Putting a generated agglomerate into a scene: its primaries become spheres, its bonds solid
//! bonds of the model chosen for each bond class.

use crate::agglomerate::{Agglomerate, BondClass, PrimaryKind};
use crate::error::{positive, SolverError};
use crate::scene::{BondModelId, MaterialId, ParticleId, Scene};
use glam::DVec3;
use std::ops::Range;

/// Which materials and bond models the classes of an agglomerate map to.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct AgglomerateMaterials {
    /// Material of the core (Poraver) primaries.
    pub core: MaterialId,
    /// Material of the coating (wax) primaries; unused by LF agglomerates.
    pub coating: MaterialId,
    pub core_bond: BondModelId,
    pub coating_bond: BondModelId,
    /// Bond diameter d_b as a fraction of the smaller primary diameter of the pair.
    pub bond_diameter_ratio: f64,
}

/// Adds the agglomerate with its centre at `center`; returns the range of new particle indices.
pub fn add_agglomerate(
    scene: &mut Scene,
    agg: &Agglomerate,
    center: DVec3,
    m: &AgglomerateMaterials,
) -> Result<Range<usize>, SolverError> {
    positive("bond_diameter_ratio", m.bond_diameter_ratio)?;
    let first = scene.particles.len();
    for k in 0..agg.particle_count() {
        let material = match agg.kinds[k] {
            PrimaryKind::Core => m.core,
            PrimaryKind::Coating => m.coating,
        };
        scene.add_sphere(center + agg.positions[k], agg.radii[k], material)?;
    }
    for &(i, j, class) in &agg.bonds {
        let model = match class {
            BondClass::Core => m.core_bond,
            BondClass::Coating => m.coating_bond,
        };
        let d = 2.0 * agg.radii[i as usize].min(agg.radii[j as usize]) * m.bond_diameter_ratio;
        scene.add_bond(
            ParticleId((first + i as usize) as u32),
            ParticleId((first + j as usize) as u32),
            d,
            model,
        )?;
    }
    Ok(first..scene.particles.len())
}
