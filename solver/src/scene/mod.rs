//! What a simulation is: plain data, no scratch space. Backends read and advance it.

pub mod bonds;
pub mod contacts;
pub mod ids;
pub mod interaction;
pub mod material;
mod memory;
pub mod options;
pub mod particles;
pub mod walls;

pub use bonds::{
    BondLaw, BondModel, Bonds, BreakRecord, CrackLimits, ElasticLimits, FailureMode, PlasticLimits,
};
pub use contacts::Contacts;
pub use ids::{BondId, BondModelId, MaterialId, ParticleId, WallId};
pub use interaction::{Interaction, PairConstants, PairTable};
pub use material::Material;
pub use options::Options;
pub use particles::Particles;
pub use walls::{Wall, WallMotion, WallShape};

use crate::effects::Effects;
use crate::error::{positive, SolverError};
use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Scene {
    pub materials: Vec<Material>,
    pub interactions: PairTable,
    pub particles: Particles,
    pub walls: Vec<Wall>,
    pub bond_models: Vec<BondModel>,
    pub bonds: Bonds,
    pub contacts: Contacts,
    pub options: Options,
    /// The effects of the effect library switched on (effects/mod.rs); rigs and the first advance
    /// apply them.
    pub effects: Effects,
    /// Simulated time [s].
    pub time: f64,
    pub steps: u64,
    /// Set after the leap-frog start (the first half kick).
    pub started: bool,
    /// The health-check domain derived from the scene at its first step (health::fixed_domain);
    /// cleared when particles or walls are added.
    pub derived_domain: Option<(DVec3, DVec3)>,
    /// Set while the newest particles, contacts and bonds are on a device and only the walls, the
    /// clock and the tallies of `Unsynced` came back (a lean advance, backend.rs); cleared when
    /// the rest is read back. Never saved: checkpoints and frames are taken from a synced scene.
    #[serde(skip)]
    pub unsynced: Option<Unsynced>,
}

/// What the host knows of a scene whose newest state is on a device.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Unsynced {
    /// Clock and step count when the host's particles and bonds were last current; the device's
    /// break records count their steps from there.
    pub time: f64,
    pub steps: u64,
    /// Bonds broken on the device since then, which the host's `intact` flags do not show yet.
    pub breaks: u64,
    /// The kinetic energy at the end of the last advance [J].
    pub kinetic_energy: f64,
}

impl Scene {
    pub fn new() -> Self {
        Self::default()
    }

    /// Total kinetic energy [J], also while the velocities are on a device.
    pub fn kinetic_energy(&self) -> f64 {
        self.unsynced
            .map_or_else(|| self.particles.kinetic_energy(), |u| u.kinetic_energy)
    }

    /// Intact bonds, counting those broken on a device and not read back yet as broken.
    pub fn intact_bonds(&self) -> usize {
        self.bonds.intact_count() - self.unsynced.map_or(0, |u| u.breaks as usize)
    }

    pub fn add_material(&mut self, material: Material) -> MaterialId {
        if let Some(k) = self.materials.iter().position(|m| m.name == material.name) {
            self.materials[k] = material;
            return MaterialId(k as u32);
        }
        self.materials.push(material);
        self.interactions.resize(self.materials.len());
        MaterialId(self.materials.len() as u32 - 1)
    }

    pub fn material_id(&self, name: &str) -> Option<MaterialId> {
        self.materials
            .iter()
            .position(|m| m.name == name)
            .map(|k| MaterialId(k as u32))
    }

    fn check_material(&self, m: MaterialId) -> Result<&Material, SolverError> {
        self.materials
            .get(m.index())
            .ok_or_else(|| SolverError::invalid("material", m.0, "no such material in this scene"))
    }

    pub fn set_interaction(
        &mut self,
        a: MaterialId,
        b: MaterialId,
        inter: Interaction,
    ) -> Result<(), SolverError> {
        self.check_material(a)?;
        self.check_material(b)?;
        self.interactions.set(a, b, inter);
        Ok(())
    }

    /// Adds a sphere at rest; the particle list changes, so contact lists are rebuilt.
    pub fn add_sphere(
        &mut self,
        position: DVec3,
        radius: f64,
        material: MaterialId,
    ) -> Result<ParticleId, SolverError> {
        positive("radius", radius)?;
        check_finite_vec("position", position)?;
        let density = self.check_material(material)?.density;
        let k = self.particles.push(position, radius, density, material);
        self.contacts.valid = false;
        self.derived_domain = None;
        Ok(ParticleId(k as u32))
    }

    pub fn add_wall(&mut self, shape: WallShape, material: MaterialId) -> Result<WallId, SolverError> {
        self.check_material(material)?;
        let shape = match shape {
            WallShape::Plate {
                point,
                normal,
                radius,
            } => {
                check_finite_vec("point", point)?;
                if let Some(r) = radius {
                    positive("radius", r)?;
                }
                WallShape::Plate {
                    point,
                    normal: unit("normal", normal)?,
                    radius,
                }
            }
            WallShape::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                check_finite_vec("base", base)?;
                WallShape::Cylinder {
                    base,
                    axis: unit("axis", axis)?,
                    radius: positive("radius", radius)?,
                    height: positive("height", height)?,
                }
            }
        };
        self.walls.push(Wall::new(shape, material));
        self.contacts.valid = false;
        self.derived_domain = None;
        Ok(WallId(self.walls.len() as u32 - 1))
    }

    pub fn add_bond_model(&mut self, model: BondModel) -> BondModelId {
        self.bond_models.push(model);
        BondModelId(self.bond_models.len() as u32 - 1)
    }

    /// Bonds two particles with a cylinder of diameter `diameter`; L₀ is their current distance.
    pub fn add_bond(
        &mut self,
        a: ParticleId,
        b: ParticleId,
        diameter: f64,
        model: BondModelId,
    ) -> Result<BondId, SolverError> {
        let n = self.particles.len();
        for (key, p) in [("a", a), ("b", b)] {
            if p.index() >= n {
                return Err(SolverError::invalid(key, p.0, "no such particle"));
            }
        }
        if a == b {
            return Err(SolverError::invalid(
                "b",
                b.0,
                "a bond needs two different particles",
            ));
        }
        if model.index() >= self.bond_models.len() {
            return Err(SolverError::invalid("model", model.0, "no such bond model"));
        }
        positive("diameter", diameter)?;
        // Store the lower index first so a bond's frame does not depend on argument order.
        let (a, b) = if a < b { (a, b) } else { (b, a) };
        let d = self.particles.position[b.index()] - self.particles.position[a.index()];
        let length = d.length();
        if length.is_nan() || length <= 0.0 {
            return Err(SolverError::invalid(
                "b",
                b.0,
                "bonded particles must not coincide",
            ));
        }
        let k = self.bonds.push(a.0, b.0, model, diameter, length, d / length);
        Ok(BondId(k as u32))
    }

    /// Time step in use; an error if none was set.
    pub fn dt(&self) -> Result<f64, SolverError> {
        match self.options.dt {
            Some(dt) if dt.is_finite() && dt > 0.0 => Ok(dt),
            Some(dt) => Err(SolverError::invalid("dt", dt, "must be a finite number > 0")),
            None => Err(SolverError::invalid(
                "dt",
                "unset",
                "set a time step, e.g. 0.1 * critical_dt()",
            )),
        }
    }

    /// Verlet skin in use.
    pub fn skin(&self) -> f64 {
        self.options.skin.unwrap_or_else(|| {
            let rmin = self.particles.min_radius();
            if rmin.is_finite() {
                0.2 * rmin
            } else {
                0.0
            }
        })
    }

    /// Contact constants of every material pair (None where no interaction was set).
    pub fn pair_constants(&self) -> Vec<Option<PairConstants>> {
        self.interactions.constants(&self.materials)
    }

    /// Checks that every pair of materials that can touch has an interaction.
    pub fn validate(&self) -> Result<(), SolverError> {
        self.dt()?;
        // Settings written directly into the scene: a NaN here would not stop the run but make it
        // silently wrong (a NaN skin, for one, never triggers a list rebuild).
        check_finite_vec("gravity", self.options.gravity)?;
        crate::error::non_negative("local_damping", self.options.local_damping)?;
        crate::error::non_negative("adhesion_force", self.options.adhesion_force)?;
        if let Some(s) = self.options.skin {
            crate::error::non_negative("skin", s)?;
        }
        for w in &self.walls {
            check_finite_vec("wall velocity", w.velocity)?;
            w.validate_motion()?;
        }
        // A pair of materials needs an interaction only if two of its particles can touch: one
        // of each, or two of the same (a lone sphere of a material needs no self-interaction).
        let n = self.materials.len();
        let mut count = vec![0usize; n];
        for m in &self.particles.material {
            count[m.index()] += 1;
        }
        let used: Vec<bool> = count.iter().map(|&c| c > 0).collect();
        let missing = |a: usize, b: usize| SolverError::MissingInteraction {
            a: self.materials[a].name.clone(),
            b: self.materials[b].name.clone(),
        };
        for a in 0..n {
            for b in a..n {
                let can_touch = if a == b { count[a] >= 2 } else { used[a] && used[b] };
                if can_touch
                    && self
                        .interactions
                        .get(MaterialId(a as u32), MaterialId(b as u32))
                        .is_none()
                {
                    return Err(missing(a, b));
                }
            }
            if used[a] {
                for w in &self.walls {
                    if self.interactions.get(MaterialId(a as u32), w.material).is_none() {
                        return Err(missing(a, w.material.index()));
                    }
                }
            }
        }
        Ok(())
    }
}

fn check_finite_vec(key: &str, v: DVec3) -> Result<DVec3, SolverError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(SolverError::invalid(key, v, "must be finite"))
    }
}

fn unit(key: &str, v: DVec3) -> Result<DVec3, SolverError> {
    let l = check_finite_vec(key, v)?.length();
    if l > 0.0 {
        Ok(v / l)
    } else {
        Err(SolverError::invalid(key, v, "must be a non-zero vector"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass_and_steel() -> (Scene, MaterialId, MaterialId) {
        let mut s = Scene::new();
        let glass = s.add_material(Material::new("glass", 2500.0, 50e9, 0.2).unwrap());
        let steel = s.add_material(Material::new("steel", 7850.0, 210e9, 0.3).unwrap());
        s.options.dt = Some(1e-7);
        (s, glass, steel)
    }

    fn missing_pair(s: &Scene) -> Option<(String, String)> {
        match s.validate() {
            Err(SolverError::MissingInteraction { a, b }) => Some((a, b)),
            Err(e) => panic!("unexpected error: {e}"),
            Ok(()) => None,
        }
    }

    #[test]
    fn only_materials_that_can_touch_need_an_interaction() {
        let (mut s, glass, steel) = glass_and_steel();
        let at = |x: f64| DVec3::new(x, 0.0, 0.0);
        // One sphere of each material: no self-interaction, but the pair between them.
        s.add_sphere(at(0.0), 1e-3, glass).unwrap();
        assert_eq!(missing_pair(&s), None, "a lone sphere needs no interaction");
        s.add_sphere(at(5e-3), 1e-3, steel).unwrap();
        assert_eq!(missing_pair(&s), Some(("glass".into(), "steel".into())));
        let inter = Interaction::new(0.5, 0.3, 0.0).unwrap();
        s.set_interaction(glass, steel, inter).unwrap();
        assert_eq!(missing_pair(&s), None);
        // A second glass sphere can touch the first.
        s.add_sphere(at(10e-3), 1e-3, glass).unwrap();
        assert_eq!(missing_pair(&s), Some(("glass".into(), "glass".into())));
        s.set_interaction(glass, glass, inter).unwrap();
        assert_eq!(missing_pair(&s), None);
        // Every particle material can touch every wall.
        let plate = WallShape::Plate {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            radius: None,
        };
        s.add_wall(plate, steel).unwrap();
        assert_eq!(missing_pair(&s), Some(("steel".into(), "steel".into())));
    }
}
