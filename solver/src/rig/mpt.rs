//! Multi-particle compression test (rigs.md "MPT"): agglomerates placed at random without overlap
//! in a steel cylinder with a bottom plate, settled under gravity, then compressed by a punch at
//! constant speed. Stress = punch force / cross-section, strain = punch travel / initial bed height.
//!
//! The bed is built from a library of agglomerates (for instance a few of each diameter bin of a
//! sieve fraction): every placed copy is a randomly rotated member drawn from it. A settled bed
//! (`MptBed` after `settle`) can be saved and compressed many times.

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
    /// Settling ends when, past the peak of the pour, the kinetic energy per agglomerate stays
    /// below this [J] for as long as a primary takes to fall through its radius (0: never early) …
    pub settle_energy: f64,
    /// … or after this simulated time [s].
    pub settle_time: f64,
    /// Density scaling while the bed settles, 1 = none. The fall takes the same simulated time
    /// on √f times fewer, longer steps; the bed's weight grows f times, which is harmless while it
    /// stays far below the forces that break bonds. The masses are restored exactly afterwards.
    pub settle_density_scale: f64,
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
            settle_density_scale: 1.0,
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
        positive("settle_density_scale", self.settle_density_scale)?;
        Ok(())
    }

    /// The settings a bed depends on, the compression's reset to their defaults: two
    /// compressions of one bed at other speeds or strains share its fingerprint.
    pub fn bed_settings(&self) -> MptConfig {
        let d = MptConfig::default();
        MptConfig {
            speed: d.speed,
            max_strain: d.max_strain,
            sample_strain: d.sample_strain,
            density_scale: d.density_scale,
            ..self.clone()
        }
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
    /// The axial force the cylinder wall carries (friction of the bed on it, positive downward).
    pub wall_force: f64,
    pub broken_bonds: usize,
    /// Work done by the punch since the compression began [J] (trapezoid rule over the samples).
    pub punch_work: f64,
    /// Energy dissipated by micro-cracks since the compression began [J].
    pub microcrack_energy: f64,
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
    pub cylinder: WallId,
    pub samples: Vec<MptSample>,
    pub bed_height: f64,
    area: f64,
    initial_bonds: usize,
    initial_microcrack_energy: f64,
    /// Mean primary diameter [m] and (scaled) particle density [kg/m³] of the inertia number.
    primary_diameter: f64,
    density: f64,
    settling: Settling,
}

/// How the settling of a bed ended.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settling {
    /// Simulated time it took [s].
    pub time: f64,
    /// Kinetic energy per agglomerate at its end [J].
    pub energy: f64,
    /// The largest kinetic energy per agglomerate while the bed fell [J].
    pub peak: f64,
    /// Whether the energy criterion ended it (false: `settle_time` ran out first).
    pub converged: bool,
}

/// A bed: the agglomerates in the cylinder on the bottom plate, the punch above them, gravity and
/// Δt set; as placed until `settle` has run.
#[derive(Serialize, Deserialize)]
pub struct MptBed {
    pub scene: Scene,
    pub bottom: WallId,
    pub cylinder: WallId,
    pub punch: WallId,
    /// Height of the punch [m].
    pub punch_height: f64,
    /// How settling ended; None while the bed is as placed.
    pub settling: Option<Settling>,
}

impl MptBed {
    /// Places `config.count` randomly rotated copies of members of `library` (each drawn at
    /// random) at random without overlap, bottom-up in the cylinder, which rises to twice the
    /// column's height so that nothing can leave it while the bed falls.
    pub fn place(
        mut base: Scene,
        library: &[&Agglomerate],
        materials: &AgglomerateMaterials,
        wall_material: MaterialId,
        config: &MptConfig,
    ) -> Result<MptBed, SolverError> {
        config.validate()?;
        if library.is_empty() {
            return Err(SolverError::invalid(
                "agglomerate",
                "[]",
                "the library holds no agglomerate",
            ));
        }
        // Spaced for the largest member: smaller ones only have more room to fall into.
        let rb = library.iter().map(|a| a.bounding_radius()).fold(0.0, f64::max);
        let rc = 0.5 * config.cylinder_diameter;
        let centres = place_centres(config.count, rb, rc, config.placement_gap, config.seed)?;
        let mut rng = crate::agglomerate::Rng::new(config.seed ^ 0x5eed);
        for c in &centres {
            let q = uniform_rotation([rng.next_f64(), rng.next_f64(), rng.next_f64()]);
            // A library of one draws nothing, so that its beds are those of a single agglomerate.
            let member = match library.len() {
                1 => 0,
                n => (rng.next_f64() * n as f64) as usize % n,
            };
            add_agglomerate(&mut base, &library[member].rotated(q), *c, materials)?;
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
        let cylinder = base.add_wall(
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
            cylinder,
            punch,
            punch_height: 2.0 * top,
            settling: None,
        })
    }

    /// Lets the bed fall into place under gravity with local damping, then removes the damping.
    /// `advance` runs steps on the chosen backend, needing to bring back no more than the kinetic
    /// energy (Backend::advance_lean); `sync` then brings back the rest.
    pub fn settle(
        &mut self,
        config: &MptConfig,
        advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
        sync: &mut dyn FnMut(&mut Scene) -> Result<(), SolverError>,
    ) -> Result<Settling, SolverError> {
        let scene = &mut self.scene;
        let saved = scene.options.local_damping;
        scene.options.local_damping = config.settle_damping;
        // Kept only when scaled: at the papers' scale the copy is some 80 MB.
        let unscaled = (config.settle_density_scale != 1.0).then(|| Masses::of(scene));
        scale_density(scene, config.settle_density_scale, config.dt_safety);
        let dt = scene.dt()?;
        let chunk = ((1.0e-4 / dt) as u64).max(1);
        // Energies as the unscaled bed would have them at the same speeds.
        let count = config.count.max(1) as f64 * config.settle_density_scale;
        // A lull is not rest (an agglomerate tipping over an edge starts slowly): the criterion
        // must hold for as long as the smallest primary takes to fall through its own radius from
        // rest, at the acceleration the damping leaves.
        let r_min = scene
            .particles
            .radius
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let g = scene.options.gravity.length() * (1.0 - config.settle_damping).max(0.0);
        let hold = if g > 0.0 && r_min.is_finite() {
            (2.0 * r_min / g).sqrt()
        } else {
            0.0
        };
        let (start, mut peak, mut quiet_since) = (scene.time, 0.0_f64, None);
        let settling = loop {
            advance(scene, chunk)?;
            let energy = scene.kinetic_energy();
            peak = peak.max(energy);
            // A bed placed at rest has almost no kinetic energy before it falls: the criterion
            // counts only once the pour is past its peak.
            let quiet = energy < 0.5 * peak && energy < config.settle_energy * count;
            quiet_since = if quiet {
                quiet_since.or(Some(scene.time))
            } else {
                None
            };
            let converged = quiet_since.is_some_and(|t| scene.time - t >= hold);
            let time = scene.time - start;
            if converged || time >= config.settle_time {
                break Settling {
                    time,
                    energy: energy / count,
                    peak: peak / count,
                    converged,
                };
            }
        };
        sync(scene)?;
        scene.options.local_damping = saved;
        if let Some(unscaled) = unscaled {
            unscaled.restore(scene);
        }
        self.settling = Some(settling);
        Ok(settling)
    }
}

impl MptRun {
    /// Prepares a settled bed for compression: the punch on its top, the masses scaled.
    pub fn compress(bed: MptBed, config: MptConfig) -> Result<Self, SolverError> {
        let MptBed {
            scene: mut base,
            bottom,
            cylinder,
            punch,
            punch_height,
            settling,
        } = bed;
        let Some(settling) = settling else {
            return Err(SolverError::invalid(
                "bed",
                "as placed",
                "a bed must settle before it is compressed",
            ));
        };
        let rc = 0.5 * config.cylinder_diameter;
        let bed_height = (0..base.particles.len())
            .map(|i| base.particles.position[i].z + base.particles.radius[i])
            .fold(0.0, f64::max);
        let punch_wall = &mut base.walls[punch.index()];
        punch_wall.translate(DVec3::new(0.0, 0.0, bed_height - punch_height));
        punch_wall.displacement = DVec3::ZERO;
        punch_wall.velocity = DVec3::new(0.0, 0.0, -config.speed);
        base.contacts.valid = false;
        // Scaled after settling, so that scaled and unscaled compressions start from one bed.
        scale_density(&mut base, config.density_scale, config.dt_safety);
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
            initial_microcrack_energy: base.bonds.microcrack_energy,
            scene: base,
            config,
            punch,
            bottom,
            cylinder,
            samples: Vec::new(),
            bed_height,
            area: std::f64::consts::PI * rc * rc,
            primary_diameter,
            density,
            settling,
        })
    }

    /// How the bed's settling ended.
    pub fn settling(&self) -> Settling {
        self.settling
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
        let strain = self.strain();
        let punch_work = self.samples.last().map_or(0.0, |last| {
            let travel = (strain - last.strain) * self.bed_height;
            last.punch_work + 0.5 * (last.punch_force + punch_force) * travel
        });
        self.samples.push(MptSample {
            time: self.scene.time,
            strain,
            stress,
            punch_force,
            bottom_force: self.scene.walls[self.bottom.index()].normal_force(),
            wall_force: -self.scene.walls[self.cylinder.index()].force.z,
            broken_bonds: self.initial_bonds - self.scene.intact_bonds(),
            punch_work,
            microcrack_energy: self.scene.bonds.microcrack_energy - self.initial_microcrack_energy,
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

    /// What the user should know about the run: a bed that had not come to rest when settling
    /// ended, an inertia number above the quasi-static limit.
    pub fn warnings(&self) -> Vec<String> {
        let mut warnings = Vec::new();
        let s = self.settling;
        if !s.converged && self.config.settle_energy > 0.0 {
            warnings.push(format!(
                "the bed had not settled after settle_time = {:.3e} s: kinetic energy {:.2e} J per agglomerate where settled means below half the pour's peak ({:.2e} J) and below settle_energy = {:.2e} J; raise settle_time",
                self.config.settle_time, s.energy, s.peak, self.config.settle_energy
            ));
        }
        let i = self.loaded_inertia_number();
        if i > super::spt::QUASI_STATIC_LIMIT {
            warnings.push(format!(
                "inertia number {i:.2e} exceeds {:.0e}: the compression is not quasi-static; lower the punch speed or the density_scale",
                super::spt::QUASI_STATIC_LIMIT
            ));
        }
        warnings
    }

    /// Compresses to the configured strain, sampling as it goes; `after_sample` sees the run after
    /// each sample (where a checkpoint is taken). A run restored from a checkpoint goes on from
    /// its last sample.
    pub fn run(
        &mut self,
        advance: &mut dyn FnMut(&mut Scene, u64) -> Result<(), SolverError>,
        progress: &mut dyn FnMut(f64),
        after_sample: &mut dyn FnMut(&mut Self) -> Result<(), SolverError>,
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

/// Multiplies every mass, moment of inertia and material density by `f` (density scaling) and
/// sets the step the scaled scene allows.
fn scale_density(scene: &mut Scene, f: f64, dt_safety: f64) {
    if f == 1.0 {
        return;
    }
    scene.materials.iter_mut().for_each(|m| m.density *= f);
    scene.particles.mass.iter_mut().for_each(|m| *m *= f);
    scene.particles.inertia.iter_mut().for_each(|i| *i *= f);
    scene.options.dt = Some(dt_safety * timestep::advise(scene).critical);
}

/// The masses, inertias, densities and step of a scene, kept to undo a density scaling exactly
/// (multiplying back would leave rounding differences).
struct Masses {
    mass: Vec<f64>,
    inertia: Vec<f64>,
    density: Vec<f64>,
    dt: Option<f64>,
}

impl Masses {
    fn of(scene: &Scene) -> Self {
        Masses {
            mass: scene.particles.mass.clone(),
            inertia: scene.particles.inertia.clone(),
            density: scene.materials.iter().map(|m| m.density).collect(),
            dt: scene.options.dt,
        }
    }

    fn restore(self, scene: &mut Scene) {
        scene.particles.mass = self.mass;
        scene.particles.inertia = self.inertia;
        for (m, d) in scene.materials.iter_mut().zip(self.density) {
            m.density = d;
        }
        scene.options.dt = self.dt;
    }
}
