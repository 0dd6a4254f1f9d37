//! Multi-particle compression test (rigs.md "MPT"): agglomerates placed at random without overlap
//! in a steel cylinder with a bottom plate, settled under gravity, then compressed by a punch at
//! constant speed. Stress = punch force / cross-section, strain = punch travel / initial bed height.

use super::place::{add_agglomerate, AgglomerateMaterials};
use crate::agglomerate::Agglomerate;
use crate::effects::Effects;
use crate::error::{positive, SolverError};
use crate::model::timestep;
use crate::scene::{MaterialId, Scene, WallId, WallShape};
use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MptConfig {
    pub count: usize,
    /// Inner cylinder diameter [m] (not given in the papers: 30 mm by default).
    pub cylinder_diameter: f64,
    /// Punch speed [m/s].
    pub speed: f64,
    /// Stop at this strain.
    pub max_strain: f64,
    /// Strain between two samples.
    pub sample_strain: f64,
    pub dt_safety: f64,
    /// Gap between neighbouring agglomerates' bounding spheres when placed, as a fraction of
    /// their diameter: small, so settling takes little simulated time.
    pub placement_gap: f64,
    /// Cundall damping during settling only (quasi-static preparation, physics.md §4).
    pub settle_damping: f64,
    /// Settling ends when the kinetic energy per agglomerate falls below this [J] …
    pub settle_energy: f64,
    /// … or after this simulated time [s].
    pub settle_time: f64,
    /// Density (mass) scaling of the compression, 1 = none: the settled bed's masses are
    /// multiplied by it, the time step grows by its square root. Quasi-static as long as the
    /// inertia number stays below QUASI_STATIC_LIMIT.
    pub density_scale: f64,
    pub seed: u64,
}

impl Default for MptConfig {
    fn default() -> Self {
        MptConfig {
            count: 50,
            cylinder_diameter: 30.0e-3,
            speed: 0.05,
            max_strain: 0.2,
            sample_strain: 0.002,
            dt_safety: 0.1,
            placement_gap: 0.05,
            settle_damping: 0.5,
            settle_energy: 1.0e-10,
            settle_time: 0.02,
            density_scale: 1.0,
            seed: 1,
        }
    }
}

impl MptConfig {
    pub fn validate(&self) -> Result<(), SolverError> {
        if self.count == 0 {
            return Err(SolverError::invalid("count", 0, "must be at least 1"));
        }
        positive("cylinder_diameter", self.cylinder_diameter)?;
        positive("speed", self.speed)?;
        positive("max_strain", self.max_strain)?;
        positive("sample_strain", self.sample_strain)?;
        positive("dt_safety", self.dt_safety)?;
        positive("settle_time", self.settle_time)?;
        positive("density_scale", self.density_scale)?;
        Ok(())
    }
}

#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MptSample {
    pub time: f64,
    pub strain: f64,
    /// Punch force / cylinder cross-section [Pa].
    pub stress: f64,
    pub punch_force: f64,
    /// Force on the bottom plate: the difference to the punch force is wall friction.
    pub bottom_force: f64,
    pub broken_bonds: usize,
    /// I = strain rate · mean primary diameter · √(density / stress), with the scaled density;
    /// NaN while the punch carries no load.
    pub inertia_number: f64,
}

/// Random non-overlapping centres for `count` spheres of radius `rb` in a cylinder of radius
/// `rc`, filled bottom-up in layers: a trial point is accepted if it keeps the gap to all placed
/// ones (checked against the previous and current layer only, which is all it can reach).
fn place_centres(count: usize, rb: f64, rc: f64, gap: f64, seed: u64) -> Result<Vec<DVec3>, SolverError> {
    let reach = rc - rb;
    if reach <= 0.0 {
        return Err(SolverError::invalid(
            "cylinder_diameter",
            2.0 * rc,
            "must exceed the agglomerate diameter",
        ));
    }
    let min_d = 2.0 * rb * (1.0 + gap);
    let mut rng = crate::agglomerate::Rng::new(seed);
    let mut placed: Vec<DVec3> = Vec::with_capacity(count);
    let mut z = rb * (1.0 + gap);
    let mut layer_start = 0;
    while placed.len() < count {
        let mut misses = 0;
        while misses < 400 && placed.len() < count {
            let (u, v) = (rng.next_f64(), rng.next_f64());
            let (r, phi) = (reach * u.sqrt(), 2.0 * std::f64::consts::PI * v);
            let p = DVec3::new(r * phi.cos(), r * phi.sin(), z);
            let lo = placed[..layer_start]
                .iter()
                .rposition(|q| q.z < z - 1.5 * min_d)
                .map_or(0, |k| k + 1);
            if placed[lo..].iter().all(|q| (*q - p).length() >= min_d) {
                placed.push(p);
                misses = 0;
            } else {
                misses += 1;
            }
        }
        layer_start = placed.len();
        z += min_d * 0.87;
    }
    Ok(placed)
}

/// A rotation uniformly distributed over SO(3) from three uniform numbers (Shoemake 1992).
fn uniform_rotation(u: [f64; 3]) -> DQuat {
    let tau = 2.0 * std::f64::consts::PI;
    let (a, b) = ((1.0 - u[0]).sqrt(), u[0].sqrt());
    DQuat::from_xyzw(
        a * (tau * u[1]).sin(),
        a * (tau * u[1]).cos(),
        b * (tau * u[2]).sin(),
        b * (tau * u[2]).cos(),
    )
}

/// A compression under way: everything a checkpoint must hold to go on where it stopped.
#[derive(Serialize, Deserialize)]
pub struct MptRun {
    pub scene: Scene,
    pub config: MptConfig,
    pub punch: WallId,
    pub bottom: WallId,
    pub samples: Vec<MptSample>,
    pub bed_height: f64,
    area: f64,
    initial_bonds: usize,
    /// Mean primary diameter [m] and (scaled) particle density [kg/m³] of the inertia number.
    primary_diameter: f64,
    density: f64,
}

/// A bed as placed, before it settles: the agglomerates at random in the cylinder on the bottom
/// plate, the punch above them, gravity and Δt set.
pub struct MptBed {
    pub scene: Scene,
    pub bottom: WallId,
    pub punch: WallId,
    /// Height of the punch [m].
    pub punch_height: f64,
}

impl MptRun {
    /// Places the bed without settling it (what `new` starts from).
    pub fn place(
        mut base: Scene,
        agg: &Agglomerate,
        materials: &AgglomerateMaterials,
        wall_material: MaterialId,
        config: &MptConfig,
    ) -> Result<MptBed, SolverError> {
        config.validate()?;
        let rb = agg.bounding_radius();
        let rc = 0.5 * config.cylinder_diameter;
        let centres = place_centres(config.count, rb, rc, config.placement_gap, config.seed)?;
        let mut rng = crate::agglomerate::Rng::new(config.seed ^ 0x5eed);
        for c in &centres {
            let q = uniform_rotation([rng.next_f64(), rng.next_f64(), rng.next_f64()]);
            add_agglomerate(&mut base, &agg.rotated(q), *c, materials)?;
        }
        let top = centres.iter().map(|c| c.z).fold(0.0, f64::max) + 2.0 * rb;
        let bottom = base.add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal: DVec3::Z,
                radius: None,
            },
            wall_material,
        )?;
        base.add_wall(
            WallShape::Cylinder {
                base: DVec3::ZERO,
                axis: DVec3::Z,
                radius: rc,
                height: 2.0 * top,
            },
            wall_material,
        )?;
        let punch = base.add_wall(
            WallShape::Plate {
                point: DVec3::new(0.0, 0.0, 2.0 * top),
                normal: -DVec3::Z,
                radius: None,
            },
            wall_material,
        )?;
        if base.options.gravity == DVec3::ZERO {
            base.options.gravity = DVec3::new(0.0, 0.0, -9.81);
        }
        // Effects first: bond damping enters the time-step advisor.
        if base.effects.compliance.is_some() {
            // No machine spring on the punch yet: ignoring the effect would silently run
            // another model than the one asked for.
            return Err(SolverError::invalid(
                "effects",
                "compliance",
                "the compliance effect acts on the SPT plate only; the MPT rig does not model it",
            ));
        }
        Effects::apply(&mut base)?;
        base.options.dt = Some(config.dt_safety * timestep::advise(&base).critical);
        Ok(MptBed {
            scene: base,
            bottom,
            punch,
            punch_height: 2.0 * top,
        })
    }

    /// Places, settles and prepares the bed; the punch is ready to move. `advance` runs steps on
    /// the chosen backend.
    pub fn new(
        base: Scene,
        agg: &Agglomerate,
        materials: &AgglomerateMaterials,
        wall_material: MaterialId,
        config: MptConfig,
        advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
    ) -> Result<Self, SolverError> {
        let bed = Self::place(base, agg, materials, wall_material, &config)?;
        Self::settled(bed, config, advance)
    }

    /// Settles a placed bed and prepares it for compression.
    pub fn settled(
        bed: MptBed,
        config: MptConfig,
        advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
    ) -> Result<Self, SolverError> {
        let MptBed {
            scene: mut base,
            bottom,
            punch,
            punch_height,
        } = bed;
        let rc = 0.5 * config.cylinder_diameter;
        settle(&mut base, &config, advance)?;
        let bed_height = (0..base.particles.len())
            .map(|i| base.particles.position[i].z + base.particles.radius[i])
            .fold(0.0, f64::max);
        let punch_wall = &mut base.walls[punch.index()];
        punch_wall.translate(DVec3::new(0.0, 0.0, bed_height - punch_height));
        punch_wall.displacement = DVec3::ZERO;
        punch_wall.velocity = DVec3::new(0.0, 0.0, -config.speed);
        base.contacts.valid = false;
        // Scaled after settling, so that scaled and unscaled compressions start from one bed.
        if config.density_scale != 1.0 {
            let f = config.density_scale;
            base.materials.iter_mut().for_each(|m| m.density *= f);
            base.particles.mass.iter_mut().for_each(|m| *m *= f);
            base.particles.inertia.iter_mut().for_each(|i| *i *= f);
            base.options.dt = Some(config.dt_safety * timestep::advise(&base).critical);
        }
        let n = base.particles.len().max(1) as f64;
        let primary_diameter = base.particles.radius.iter().map(|r| 2.0 * r).sum::<f64>() / n;
        let volume: f64 = base
            .particles
            .radius
            .iter()
            .map(|r| 4.0 / 3.0 * std::f64::consts::PI * r.powi(3))
            .sum();
        let density = base.particles.mass.iter().sum::<f64>() / volume.max(f64::MIN_POSITIVE);
        Ok(MptRun {
            initial_bonds: base.bonds.intact_count(),
            scene: base,
            config,
            punch,
            bottom,
            samples: Vec::new(),
            bed_height,
            area: std::f64::consts::PI * rc * rc,
            primary_diameter,
            density,
        })
    }

    pub fn strain(&self) -> f64 {
        -self.scene.walls[self.punch.index()].displacement.z / self.bed_height
    }

    pub fn finished(&self) -> bool {
        self.strain() >= self.config.max_strain
    }

    /// Steps between samples.
    pub fn sample_steps(&self) -> u64 {
        let dt = self.scene.options.dt.unwrap_or(1.0);
        ((self.config.sample_strain * self.bed_height / (self.config.speed * dt)).round() as u64).max(1)
    }

    pub fn sample(&mut self) {
        let punch_force = self.scene.walls[self.punch.index()].normal_force();
        let stress = punch_force / self.area;
        let rate = self.config.speed / self.bed_height;
        let inertia_number = if stress > 0.0 {
            rate * self.primary_diameter * (self.density / stress).sqrt()
        } else {
            f64::NAN
        };
        self.samples.push(MptSample {
            time: self.scene.time,
            strain: self.strain(),
            stress,
            punch_force,
            bottom_force: self.scene.walls[self.bottom.index()].normal_force(),
            broken_bonds: self.initial_bonds - self.scene.bonds.intact_count(),
            inertia_number,
        });
    }

    /// The largest inertia number over the samples that carry at least a tenth of the peak
    /// stress (the loaded part of the curve: at first contact the stress, and with it the number's
    /// denominator, is near zero), or NaN without load.
    pub fn loaded_inertia_number(&self) -> f64 {
        let peak = self.samples.iter().map(|s| s.stress).fold(0.0, f64::max);
        self.samples
            .iter()
            .filter(|s| peak > 0.0 && s.stress >= 0.1 * peak)
            .map(|s| s.inertia_number)
            .fold(f64::NAN, f64::max)
    }

    /// What the user should know about the run: an inertia number above the quasi-static limit.
    pub fn warnings(&self) -> Vec<String> {
        let i = self.loaded_inertia_number();
        if i > super::spt::QUASI_STATIC_LIMIT {
            vec![format!(
                "inertia number {i:.2e} exceeds {:.0e}: the compression is not quasi-static; lower the punch speed or the density_scale",
                super::spt::QUASI_STATIC_LIMIT
            )]
        } else {
            Vec::new()
        }
    }

    /// Compresses to the configured strain, sampling as it goes; `after_sample` sees the run after
    /// each sample (where a checkpoint is taken). A run restored from a checkpoint goes on from
    /// its last sample.
    pub fn run(
        &mut self,
        advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
        progress: &mut dyn FnMut(f64),
        after_sample: &mut dyn FnMut(&Self) -> Result<(), SolverError>,
    ) -> Result<(), SolverError> {
        if self.samples.is_empty() {
            self.sample();
        }
        while !self.finished() {
            let steps = self.sample_steps();
            advance(&mut self.scene, steps)?;
            self.sample();
            progress(self.strain() / self.config.max_strain);
            after_sample(self)?;
        }
        Ok(())
    }
}

/// Lets the bed fall into place under gravity with local damping, then removes the damping.
fn settle(
    scene: &mut Scene,
    config: &MptConfig,
    advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
) -> Result<(), SolverError> {
    let saved = scene.options.local_damping;
    scene.options.local_damping = config.settle_damping;
    let dt = scene.dt()?;
    let chunk = ((1.0e-4 / dt) as u64).max(1);
    let threshold = config.settle_energy * config.count as f64;
    while scene.time < config.settle_time {
        advance(scene, chunk)?;
        if scene.particles.kinetic_energy() < threshold {
            break;
        }
    }
    scene.options.local_damping = saved;
    Ok(())
}
