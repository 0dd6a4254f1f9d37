//! Single-particle compression test (rigs.md "SPT"): one agglomerate rests on a fixed lower plate;
//! the upper plate moves down at constant speed. Samples: displacement from first contact, plate
//! force, intact bonds, micro-cracks. Results: breakage force (the peak before the main drop) and
//! displacement, first-break displacement, energy to breakage, inertia number.
//!
//! With the compliance effect the upper plate hangs on the machine's spring k_m from a crosshead
//! that moves at the test speed; the displacement recorded is then crosshead travel, the force the
//! force on the plate. The plate's mass m_p ([`plate_mass`]) is a numerical choice.

use super::place::{add_agglomerate, AgglomerateMaterials};
use crate::agglomerate::Agglomerate;
use crate::effects::Effects;
use crate::error::{non_negative, positive, SolverError};
use crate::model::timestep;
use crate::scene::{MaterialId, Scene, WallId, WallShape};
use glam::DVec3;
use serde::{Deserialize, Serialize};

/// Above this inertia number the test is no longer quasi-static (rigs.md).
pub const QUASI_STATIC_LIMIT: f64 = 1.0e-3;

/// The compliance effect asks the plate's inertia force to stay below this fraction of the force.
pub const PLATE_INERTIA_LIMIT: f64 = 0.01;

/// The least number of steps in a period of the plate on its spring and the contacts it touches.
pub const PLATE_PERIOD_STEPS: f64 = 20.0;

/// The mass m_p of a plate on a spring `stiffness` (k_m) pressing an agglomerate of diameter `d`
/// whose stiffest primaries have Young's modulus `youngs`, at crosshead speed `speed`, time step `dt`
/// and sample spacing `spacing`: the largest of two bounds, so that the plate moves as slowly as
/// the inertia limit allows (the snap after a drop is then the least violent).
///
/// - Inertia: on a quasi-static loading the plate trails the crosshead by F/k_m, so its inertia
///   force is m_p v² F''/k_m. At first contact F grows as a Hertz contact, F ∝ x^{3/2}, where
///   F''/F = 3/(4x²) is largest; m_p = 0.01 · k_m s² / (0.75 v²) puts that ratio at 1 % one sample
///   spacing s after contact, and below it (∝ 1/x²) from there on. The run measures it.
/// - Period: 2π √(m_p / (k_m + k_c)) ≥ 20 Δt, with k_c = E·D as the stiffness of the contacts
///   (an upper bound: a solid sphere of that modulus pressed to a depth below D is softer, and a
///   bonded agglomerate softer still).
pub fn plate_mass(stiffness: f64, youngs: f64, d: f64, speed: f64, dt: f64, spacing: f64) -> f64 {
    let hertz_curvature = 1.5 * 0.5;
    let inertia = PLATE_INERTIA_LIMIT * stiffness * spacing * spacing / (hertz_curvature * speed * speed);
    let period = PLATE_PERIOD_STEPS * dt / (2.0 * std::f64::consts::PI);
    let stable = (stiffness + youngs * d) * period * period;
    inertia.max(stable)
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SptConfig {
    /// Upper plate speed [m/s].
    pub speed: f64,
    /// Stop at this plate displacement from first contact [m].
    pub max_displacement: f64,
    /// Stop once the force, after its peak and after a bond broke, falls below this fraction of
    /// the peak (the papers stop below 1 N of ≈ 13 N: 0.08). `None`: run to `max_displacement`.
    pub stop_fraction: Option<f64>,
    /// Plate travel between two samples [m].
    pub sample_spacing: f64,
    /// Δt as a fraction of the critical time step.
    pub dt_safety: f64,
    /// Gap between the upper plate and the agglomerate at the start, as a fraction of D.
    pub initial_gap: f64,
    /// Density scaling factor for quasi-static runs (1 = none; must be asked for explicitly).
    pub density_scale: f64,
    /// The main break is the first drop of the force by this fraction of the peak before it.
    pub break_drop: f64,
}

impl Default for SptConfig {
    fn default() -> Self {
        SptConfig {
            speed: 0.05,
            max_displacement: 0.4e-3,
            stop_fraction: Some(0.08),
            sample_spacing: 1.0e-6,
            dt_safety: 0.1,
            initial_gap: 0.002,
            density_scale: 1.0,
            break_drop: 0.15,
        }
    }
}

impl SptConfig {
    pub fn validate(&self) -> Result<(), SolverError> {
        positive("speed", self.speed)?;
        positive("max_displacement", self.max_displacement)?;
        positive("sample_spacing", self.sample_spacing)?;
        // The rig stops on a sample: without one before max_displacement it would never stop.
        if self.sample_spacing > self.max_displacement {
            return Err(SolverError::invalid(
                "sample_spacing",
                self.sample_spacing,
                &format!("must not exceed max_displacement ({} m)", self.max_displacement),
            ));
        }
        positive("dt_safety", self.dt_safety)?;
        if self.dt_safety > 1.0 {
            return Err(SolverError::invalid(
                "dt_safety",
                self.dt_safety,
                "must be at most 1",
            ));
        }
        non_negative("initial_gap", self.initial_gap)?;
        positive("density_scale", self.density_scale)?;
        if !(self.break_drop > 0.0 && self.break_drop < 1.0) {
            return Err(SolverError::invalid(
                "break_drop",
                self.break_drop,
                "must lie in (0, 1)",
            ));
        }
        if let Some(f) = self.stop_fraction {
            if !(f > 0.0 && f < 1.0) {
                return Err(SolverError::invalid("stop_fraction", f, "must lie in (0, 1)"));
            }
        }
        Ok(())
    }
}

#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SptSample {
    pub time: f64,
    /// Plate displacement since first contact [m].
    pub displacement: f64,
    /// Compressive force on the upper plate [N].
    pub force: f64,
    /// Compressive force on the lower plate [N].
    pub bottom_force: f64,
    pub intact_bonds: usize,
    pub microcracks: u64,
}

#[derive(Copy, Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum StopReason {
    MaxDisplacement,
    ForceDrop,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SptResult {
    pub samples: Vec<SptSample>,
    pub breakage_force: f64,
    pub breakage_displacement: f64,
    /// Displacement at the first broken bond (None if none broke).
    pub first_break_displacement: Option<f64>,
    /// ∫F dx up to the breakage displacement [J] (trapezoidal over the samples).
    pub energy_to_breakage: f64,
    /// I = γ̇ d √(ρ/p) with γ̇ = v/D, d the mean primary diameter, p = F_break / (πD²/4).
    pub inertia_number: f64,
    pub bonds_broken: usize,
    pub microcracks: u64,
    pub microcrack_energy: f64,
    pub steps: u64,
    pub dt: f64,
    pub stopped_by: StopReason,
    /// m_p of the plate on the machine's spring (compliance effect); `None` without it.
    pub plate_mass: Option<f64>,
    pub warnings: Vec<String>,
}

/// A run that failed (a blow-up, a run past its limits): why, and its samples up to the failure,
/// so that a comparison can still use the travel it reached.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SptFailure {
    pub error: SolverError,
    pub samples: Vec<SptSample>,
}

impl std::fmt::Display for SptFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        self.error.fmt(f)
    }
}

/// What one run of a batch gives: its result, or its failure.
pub type SptOutcome = Result<SptResult, SptFailure>;

/// A running SPT: the scene plus what the rig tracks between samples.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SptRun {
    pub scene: Scene,
    pub config: SptConfig,
    pub top: WallId,
    pub bottom: WallId,
    pub samples: Vec<SptSample>,
    /// Steps between samples.
    pub sample_steps: u64,
    /// Steps advanced since the last sample: each run samples on its own schedule, so its curve
    /// does not depend on the runs it is batched with.
    since_sample: u64,
    diameter: f64,
    primary_diameter: f64,
    density: f64,
    initial_bonds: usize,
    contact_travel: Option<f64>,
    first_break: Option<f64>,
    stopped: Option<StopReason>,
    /// m_p with the compliance effect, and the plate's speed at each sample.
    plate_mass: Option<f64>,
    plate_speeds: Vec<f64>,
}

impl SptRun {
    /// Builds the rig around `agg`. `base` holds the materials, interactions and bond models (and
    /// options such as the seed); the rig adds the agglomerate, both plates and the time step.
    pub fn new(
        mut base: Scene,
        agg: &Agglomerate,
        materials: &AgglomerateMaterials,
        plate_material: MaterialId,
        config: SptConfig,
    ) -> Result<Self, SolverError> {
        config.validate()?;
        if config.density_scale != 1.0 {
            for m in base.materials.iter_mut() {
                m.density *= config.density_scale;
            }
        }
        let bottom_z = agg
            .positions
            .iter()
            .zip(&agg.radii)
            .map(|(p, r)| p.z - r)
            .fold(f64::INFINITY, f64::min);
        let top_z = agg
            .positions
            .iter()
            .zip(&agg.radii)
            .map(|(p, r)| p.z + r)
            .fold(f64::NEG_INFINITY, f64::max);
        let range = add_agglomerate(&mut base, agg, DVec3::new(0.0, 0.0, -bottom_z), materials)?;
        let height = top_z - bottom_z;
        let bottom = base.add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal: DVec3::Z,
                radius: None,
            },
            plate_material,
        )?;
        let top_point = DVec3::new(0.0, 0.0, height + config.initial_gap * agg.diameter);
        let top = base.add_wall(
            WallShape::Plate {
                point: top_point,
                normal: -DVec3::Z,
                radius: None,
            },
            plate_material,
        )?;
        base.walls[top.index()].velocity = DVec3::new(0.0, 0.0, -config.speed);
        // Fragments fly off sideways after the break (at up to a few m/s, tens of diameters over
        // a test): the health domain reaches 50 diameters out and up, but only one diameter below
        // the lower plate, where a particle can only arrive by passing through it.
        if base.options.domain.is_none() {
            let reach = 50.0 * agg.diameter;
            base.options.domain = Some((
                DVec3::new(-reach, -reach, -agg.diameter),
                DVec3::new(reach, reach, top_point.z + reach),
            ));
        }
        // Effects first: bond damping enters the time-step advisor.
        Effects::apply(&mut base)?;
        let advice = timestep::advise(&base);
        let dt = config.dt_safety * advice.critical;
        // The impact-speed bound of the advisor shrinks the step towards 0 as the plate speed
        // grows: at an absurd speed the speed, not the step, is what the user set wrong.
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(SolverError::invalid(
                "speed",
                config.speed,
                &format!("gives no usable time step ({dt} s); compression tests run below a few m/s"),
            ));
        }
        base.options.dt = Some(dt);
        let plate_mass = match base.effects.compliance {
            Some(c) => {
                let youngs = range
                    .clone()
                    .map(|i| base.materials[base.particles.material[i].index()].youngs)
                    .fold(0.0, f64::max);
                let m = plate_mass(
                    c.stiffness,
                    youngs,
                    agg.diameter,
                    config.speed,
                    dt,
                    config.sample_spacing,
                );
                base.walls[top.index()].hang_on_spring(c.stiffness, m, config.speed)?;
                Some(m)
            }
            None => None,
        };
        let sample_steps = ((config.sample_spacing / (config.speed * dt)).round() as u64).max(1);
        let n = range.len().max(1) as f64;
        let primary_diameter = range.clone().map(|i| 2.0 * base.particles.radius[i]).sum::<f64>() / n;
        let density = base.materials[materials.core.index()].density;
        Ok(SptRun {
            initial_bonds: base.bonds.len(),
            scene: base,
            config,
            top,
            bottom,
            samples: Vec::new(),
            sample_steps,
            since_sample: 0,
            diameter: agg.diameter,
            primary_diameter,
            density,
            contact_travel: None,
            first_break: None,
            stopped: None,
            plate_mass,
            plate_speeds: Vec::new(),
        })
    }

    pub fn finished(&self) -> bool {
        self.stopped.is_some()
    }

    /// Crosshead travel: the plate's own travel unless it hangs on the machine's spring.
    fn travel(&self) -> f64 {
        self.scene.walls[self.top.index()].crosshead_travel()
    }

    /// Records a sample after the scene advanced by `sample_steps`, and decides whether to stop.
    pub fn sample(&mut self) {
        let force = self.scene.walls[self.top.index()].normal_force();
        let travel = self.travel();
        if self.contact_travel.is_none() {
            if force <= 0.0 {
                // Approach before first contact; stop anyway if the plate passed the whole height.
                if travel > self.config.max_displacement + self.diameter {
                    self.stopped = Some(StopReason::MaxDisplacement);
                }
                return;
            }
            // First contact happened during the last interval: take its start as the origin.
            let interval = self.sample_steps as f64 * self.config.speed * self.scene.dt().unwrap_or(0.0);
            self.contact_travel = Some((travel - interval).max(0.0));
            let origin = self.make_sample(0.0, 0.0);
            self.samples.push(origin);
        }
        let displacement = travel - self.contact_travel.unwrap_or(0.0);
        let sample = self.make_sample(displacement, force);
        if self.first_break.is_none() && sample.intact_bonds < self.initial_bonds {
            self.first_break = Some(displacement);
        }
        self.samples.push(sample);
        let peak = self.samples.iter().map(|s| s.force).fold(0.0, f64::max);
        if displacement >= self.config.max_displacement {
            self.stopped = Some(StopReason::MaxDisplacement);
        } else if let Some(frac) = self.config.stop_fraction {
            if self.first_break.is_some() && peak > 0.0 && force < frac * peak {
                self.stopped = Some(StopReason::ForceDrop);
            }
        }
    }

    fn make_sample(&mut self, displacement: f64, force: f64) -> SptSample {
        if self.plate_mass.is_some() {
            let top = &self.scene.walls[self.top.index()];
            self.plate_speeds.push(-top.velocity.z);
        }
        SptSample {
            time: self.scene.time,
            displacement,
            force,
            bottom_force: self.scene.walls[self.bottom.index()].normal_force(),
            intact_bonds: self.scene.bonds.intact_count(),
            microcracks: self.scene.bonds.microcracks,
        }
    }

    /// The derived results of rigs.md from the samples so far.
    /// The outcome of this run once `run_batch` gave it `status`.
    pub fn outcome(&self, status: Result<(), SolverError>) -> SptOutcome {
        match status {
            Ok(()) => Ok(self.result()),
            Err(error) => Err(SptFailure {
                error,
                samples: self.samples.clone(),
            }),
        }
    }

    pub fn result(&self) -> SptResult {
        let s = &self.samples;
        let (k_peak, peak) = breakage_peak(s, self.config.break_drop);
        let breakage_displacement = s.get(k_peak).map_or(0.0, |x| x.displacement);
        let energy = s[..(k_peak + 1).min(s.len())]
            .windows(2)
            .map(|w| 0.5 * (w[0].force + w[1].force) * (w[1].displacement - w[0].displacement))
            .sum();
        let pressure = peak / (std::f64::consts::PI * self.diameter * self.diameter / 4.0);
        let inertia_number = if pressure > 0.0 {
            self.config.speed / self.diameter * self.primary_diameter * (self.density / pressure).sqrt()
        } else {
            f64::NAN
        };
        let mut warnings = Vec::new();
        if inertia_number > QUASI_STATIC_LIMIT {
            warnings.push(format!(
                "inertia number {inertia_number:.2e} exceeds {QUASI_STATIC_LIMIT:.0e}: the test is not quasi-static; lower the plate speed"
            ));
        }
        if self.first_break.is_none() {
            warnings.push("no bond broke: the breakage force is the largest force reached".into());
        }
        if let Some(m) = self.plate_mass {
            let worst = plate_inertia(s, &self.plate_speeds, m, k_peak);
            if worst > PLATE_INERTIA_LIMIT {
                warnings.push(format!(
                    "the plate's inertia force (m_p = {m:.3e} kg) reached {:.1} % of the force before the breakage peak (limit {:.0} %): lower the plate speed or raise the machine stiffness",
                    100.0 * worst,
                    100.0 * PLATE_INERTIA_LIMIT
                ));
            }
        }
        SptResult {
            samples: s.clone(),
            breakage_force: peak,
            breakage_displacement,
            first_break_displacement: self.first_break,
            energy_to_breakage: energy,
            inertia_number,
            bonds_broken: self.initial_bonds - self.scene.bonds.intact_count(),
            microcracks: self.scene.bonds.microcracks,
            microcrack_energy: self.scene.bonds.microcrack_energy,
            steps: self.scene.steps,
            dt: self.scene.options.dt.unwrap_or(f64::NAN),
            stopped_by: self.stopped.unwrap_or(StopReason::MaxDisplacement),
            plate_mass: self.plate_mass,
            warnings,
        }
    }
}

/// The breakage peak (rigs.md: "the peak before the main drop"): the largest force reached before
/// the force first falls by `drop` of it. Crushed fragments between the plates can carry load
/// again later; those later peaks depend on how the fragments rearrange (and on the plate speed),
/// the first structural failure does not. A drop counts only once a bond has broken (the first
/// contacts settling are no break). Without such a drop: the largest force.
pub fn breakage_peak(s: &[SptSample], drop: f64) -> (usize, f64) {
    let initial = s.first().map_or(0, |x| x.intact_bonds);
    let mut best = (0, 0.0);
    for (k, x) in s.iter().enumerate() {
        if x.force > best.1 {
            best = (k, x.force);
        } else if x.force < (1.0 - drop) * best.1 && x.intact_bonds < initial {
            return best;
        }
    }
    best
}

/// The largest ratio of the plate's mean inertia force between two samples, m_p |Δv|/Δt, to the
/// force at the later one, over the loading up to sample `k_peak`. Contact began somewhere in the
/// interval before sample 1 (sample 0 only marks its start), so sample 1 lies up to one spacing
/// past contact, where the force starts from zero and any deceleration of the plate exceeds 1 %
/// of it ([`plate_mass`] puts the limit one spacing after contact): the check starts with the
/// interval from sample 2 to 3. After the peak the plate snaps forward at drops: that is the
/// effect's signature, a dynamic event by nature.
fn plate_inertia(s: &[SptSample], speeds: &[f64], mass: f64, k_peak: usize) -> f64 {
    (3..=k_peak.min(s.len().saturating_sub(1)))
        .filter(|&k| s[k].force > 0.0)
        .map(|k| mass * (speeds[k] - speeds[k - 1]).abs() / (s[k].time - s[k - 1].time) / s[k].force)
        .fold(0.0, f64::max)
}

/// Advances a batch of scenes by a number of steps, one result per scene.
pub type AdvanceBatch<'a> = dyn FnMut(&mut [Scene], u64) -> Vec<Result<(), SolverError>> + 'a;

/// Advances a set of runs sample by sample until all have stopped. `advance` moves a batch of
/// scenes by a number of steps and answers per scene (one GPU submission, or CPU threads); a run
/// whose scene fails stops with that error while the others go on. `progress` hears the number
/// of finished runs and the largest displacement reached.
pub fn run_batch(
    runs: &mut [SptRun],
    advance: &mut AdvanceBatch,
    progress: &mut dyn FnMut(usize, f64),
) -> Vec<Result<(), SolverError>> {
    let mut status: Vec<Result<(), SolverError>> = runs.iter().map(|_| Ok(())).collect();
    loop {
        let active: Vec<usize> = (0..runs.len())
            .filter(|&k| !runs[k].finished() && status[k].is_ok())
            .collect();
        if active.is_empty() {
            return status;
        }
        // Advance to the next sample of whichever run is due first.
        let steps = active
            .iter()
            .map(|&k| runs[k].sample_steps - runs[k].since_sample)
            .min()
            .unwrap_or(1);
        let mut scenes: Vec<Scene> = active
            .iter()
            .map(|&k| std::mem::take(&mut runs[k].scene))
            .collect();
        let results = advance(&mut scenes, steps);
        for ((&k, scene), res) in active.iter().zip(scenes).zip(results) {
            let run = &mut runs[k];
            run.scene = scene;
            match res {
                Ok(()) => {
                    run.since_sample += steps;
                    if run.since_sample >= run.sample_steps {
                        run.since_sample = 0;
                        run.sample();
                    }
                }
                Err(e) => status[k] = Err(e),
            }
        }
        let done = (0..runs.len())
            .filter(|&k| runs[k].finished() || status[k].is_err())
            .count();
        let reached = runs
            .iter()
            .filter_map(|r| r.samples.last())
            .map(|s| s.displacement)
            .fold(0.0, f64::max);
        progress(done, reached);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Samples with the given forces; bonds start breaking at sample `first_break`.
    fn samples(forces: &[f64], first_break: usize) -> Vec<SptSample> {
        forces
            .iter()
            .enumerate()
            .map(|(k, &f)| SptSample {
                time: k as f64,
                displacement: k as f64 * 1e-6,
                force: f,
                bottom_force: f,
                intact_bonds: if k < first_break { 100 } else { 99 },
                microcracks: 0,
            })
            .collect()
    }

    #[test]
    fn breakage_peak_is_the_peak_before_the_first_large_drop() {
        // A micro-crack dip of 10 % is not the main break; the 50 % drop after 8 N is, even though
        // the fragments later carry 9 N.
        let s = samples(&[0.0, 2.0, 4.0, 3.6, 6.0, 8.0, 4.0, 9.0, 1.0], 3);
        assert_eq!(breakage_peak(&s, 0.15), (5, 8.0));
        // A drop before any bond broke (contacts settling) is not the break.
        let s = samples(&[0.0, 2.0, 1.0, 3.0, 6.0, 2.0], 4);
        assert_eq!(breakage_peak(&s, 0.15), (4, 6.0));
        // Without a large drop the largest force counts.
        let s = samples(&[0.0, 1.0, 2.0, 1.9, 3.0], 0);
        assert_eq!(breakage_peak(&s, 0.15), (4, 3.0));
    }
}
