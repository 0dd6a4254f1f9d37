//! Putting a generated agglomerate into a scene: its primaries become spheres, its bonds solid
//! bonds of the model chosen for each bond class.

use crate::agglomerate::{Agglomerate, BondClass, PrimaryKind};
use crate::effects::Coating;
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

/// The `coating` effect: bonds with both centres at r ≥ R − t from the agglomerate's centre (R
/// = D/2, t = thickness · R) take a bond model with Young's modulus × stiffening.
struct CoatingShell {
    inner: f64,
    stiffening: f64,
}

impl CoatingShell {
    fn new(c: Coating, agg: &Agglomerate) -> Self {
        let big_r = 0.5 * agg.diameter;
        CoatingShell {
            inner: big_r - c.thickness * big_r,
            stiffening: c.stiffening,
        }
    }

    /// Whether primary `k` lies in the shell (generator positions are about the centre).
    fn holds(&self, agg: &Agglomerate, k: u32) -> bool {
        agg.positions[k as usize].length() >= self.inner
    }

    /// The stiffened twin of `model`, added to the scene on first use (and shared by every
    /// agglomerate of a bed).
    fn stiffened(&self, scene: &mut Scene, model: BondModelId) -> BondModelId {
        let mut stiff = scene.bond_models[model.index()];
        stiff.youngs *= self.stiffening;
        match scene.bond_models.iter().position(|m| *m == stiff) {
            Some(k) => BondModelId(k as u32),
            None => scene.add_bond_model(stiff),
        }
    }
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
    let shell = scene.effects.coating.map(|c| CoatingShell::new(c, agg));
    for &(i, j, class) in &agg.bonds {
        let mut model = match class {
            BondClass::Core => m.core_bond,
            BondClass::Coating => m.coating_bond,
        };
        if let Some(shell) = &shell {
            if shell.holds(agg, i) && shell.holds(agg, j) {
                model = shell.stiffened(scene, model);
            }
        }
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
