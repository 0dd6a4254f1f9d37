//! The GPU backend: the CPU backend's stage order as WGSL compute passes, in f32 on the device.
//!
//! An advance uploads the scenes once (or not at all when the device still holds them unchanged,
//! see fingerprint.rs), records all its steps into a few command buffers, and reads back only at
//! the end: positions, velocities, forces, wall forces and travel, and the contact lists with
//! their history in the CPU's format, so either backend can continue from the other's state.
//!
//! Precision: positions are scene-local, stored as i32 quanta of about r_min/65536 plus an f32
//! offset (shaders/layout.wgsl), so x += v·Δt keeps small steps and nearby positions subtract
//! exactly in their integer part; bond stretches come from exact integer squares (bond.wgsl);
//! velocities, forces, springs and stresses are f32. What remains is f32 round-off in the force
//! laws (≤ 1e-5 relative per evaluation, tests/model_agreement.rs) and in an overlap, which is a
//! difference of lengths of the size of the radii: its relative error is about 4ε₃₂·R/δ
//! (ε₃₂ = 2⁻²⁴), so 5e-5 at the peak of a 0.1 m sphere that overlaps by 5e-4 of its radius and far
//! less for grains. tests/gpu_validation.rs measures the errors against the CPU backend.
//!
//! Device memory: ≈ 230 B per particle, 68 B per particle and wall (every particle has a slot per
//! wall of its scene), 96 B per pair slot (1.5 × the pairs at upload + 1024 slots; more when a
//! build needs them) and 216 B per bond; `device_bytes` sums what is allocated.

pub mod buffers;
pub mod device;
mod fingerprint;
pub mod kernels;
pub mod layout;
mod pack;
pub mod probe;
mod scan;
pub mod shader;
mod state;

pub use device::{list_adapters, AdapterPreference, AdapterSummary, GpuDevice};

use crate::error::SolverError;
use crate::health;
use crate::neighbours;
use crate::scene::Scene;
use fingerprint::fingerprint;
use kernels::Kernels;
use state::{capacity_for, DeviceState};

/// Advances scenes on one GPU device. Keeps the last batch resident between advances.
pub struct GpuBackend {
    gpu: GpuDevice,
    kernels: Kernels,
    state: Option<DeviceState>,
}

impl GpuBackend {
    /// Opens the best adapter `preference` admits and compiles every kernel.
    pub fn new(preference: AdapterPreference) -> Result<Self, SolverError> {
        let gpu = GpuDevice::open(preference)?;
        let kernels = Kernels::new(&gpu)?;
        Ok(GpuBackend {
            gpu,
            kernels,
            state: None,
        })
    }

    pub fn adapter(&self) -> &AdapterSummary {
        &self.gpu.adapter
    }

    /// Bytes of device memory the resident scenes occupy (sum of buffer sizes).
    pub fn device_bytes(&self) -> u64 {
        self.state.as_ref().map_or(0, DeviceState::bytes)
    }

    /// Runs `steps` steps of `scene`.
    pub fn advance(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        self.advance_batch(std::slice::from_mut(scene), steps)
    }

    /// Runs `steps` steps of every scene in one set of dispatches. The scenes never interact. On a
    /// blow-up the error names the first failing scene (for batches of more than one); the other
    /// scenes have advanced all steps.
    pub fn advance_batch(&mut self, scenes: &mut [Scene], steps: u64) -> Result<(), SolverError> {
        for scene in scenes.iter() {
            scene.validate()?;
        }
        let domains: Vec<_> = scenes.iter().map(health::domain).collect();
        let mut halted = vec![false; scenes.len()];
        let mut left = vec![steps; scenes.len()];
        let mut capacity = None;
        while steps > 0 && left.iter().zip(&halted).any(|(&l, &h)| l > 0 && !h) {
            self.upload(scenes, capacity.take())?;
            let state = self.state.as_ref().expect("uploaded");
            let refs: Vec<&Scene> = scenes.iter().collect();
            state.send_settings(&self.gpu, &refs, &halted);
            let todo = left
                .iter()
                .zip(&halted)
                .filter(|(_, &h)| !h)
                .map(|(&l, _)| l)
                .max()
                .unwrap_or(0);
            state.run(&self.gpu, todo)?;
            let state::Progress {
                control,
                status,
                trouble,
            } = state.read_progress(&self.gpu)?;
            let back = state.read_state(&self.gpu, control.pairs as usize)?;
            // A build renews the lists of every scene of the batch.
            let builds = (control.builds - state.builds_seen) as u64;
            for (k, scene) in scenes.iter_mut().enumerate() {
                if halted[k] {
                    continue;
                }
                back.unpack(scene, &state.spans[k]);
                scene.contacts.builds += builds;
                scene.started = status[k].started != 0;
                let dt = scene.dt()?;
                for _ in 0..status[k].steps {
                    scene.time += dt;
                }
                scene.steps += status[k].steps as u64;
                left[k] -= status[k].steps as u64;
                halted[k] = status[k].halted != 0 || trouble[k][0] != 0;
            }
            let state = self.state.as_mut().expect("uploaded");
            state.builds_seen = control.builds;
            state.fingerprints = scenes.iter().map(fingerprint).collect();
            if control.paused != 0 {
                // The lists outgrew their slots: go on from this step with room to spare.
                capacity = Some(capacity_for(control.needed as usize));
                self.state = None;
            }
        }
        let many = scenes.len() > 1;
        for (k, scene) in scenes.iter_mut().enumerate() {
            if let Err(e) = health::check(scene, &domains[k]) {
                return Err(name_scene(e, k, many));
            }
            scene.contacts.peak_overlap = 0.0;
            if halted[k] {
                // The device saw trouble that the f64 view of the same state does not confirm.
                return Err(name_scene(
                    SolverError::BlowUp {
                        step: scene.steps,
                        time: scene.time,
                        what: "a particle failed the device's f32 health check (non-finite value, runaway speed or outside the domain)".into(),
                        cause: "unknown: the state read back is within the limits in f64; rerun on the CPU backend to see the cause".into(),
                    },
                    k,
                    many,
                ));
            }
        }
        Ok(())
    }

    /// Makes the device hold `scenes`: keeps the resident state if nothing changed on the host.
    fn upload(&mut self, scenes: &mut [Scene], capacity: Option<usize>) -> Result<(), SolverError> {
        let same = self.state.as_ref().is_some_and(|s| {
            capacity.is_none()
                && s.fingerprints.len() == scenes.len()
                && s.fingerprints
                    .iter()
                    .zip(scenes.iter())
                    .all(|(f, sc)| *f == fingerprint(sc))
        });
        if same {
            return Ok(());
        }
        self.state = None;
        let mut pairs = 0;
        for scene in scenes.iter_mut() {
            let n = scene.particles.len();
            if scene.bonds.per_particle_offsets.len() != n + 1
                || scene.bonds.per_particle.len() != 2 * scene.bonds.len()
            {
                scene.bonds.index_by_particle(n);
            }
            let c = &scene.contacts;
            if !c.valid || c.built_at.len() != n || c.walls_built_at.len() != scene.walls.len() {
                let skin = scene.skin();
                neighbours::rebuild(&mut scene.contacts, &scene.particles, &scene.walls, skin);
            }
            pairs += scene.contacts.pairs.len();
        }
        let refs: Vec<&Scene> = scenes.iter().collect();
        let spans = pack::spans(&refs);
        for (scene, span) in refs.iter().zip(&spans) {
            pack::check_grid(scene, span)?;
        }
        let capacity = capacity.unwrap_or_else(|| capacity_for(pairs));
        let mut state = DeviceState::new(&self.gpu, &self.kernels, &refs, spans, capacity)?;
        state.fingerprints = scenes.iter().map(fingerprint).collect();
        self.state = Some(state);
        Ok(())
    }
}

/// Prefixes a blow-up with the scene's place in the batch.
fn name_scene(e: SolverError, k: usize, many: bool) -> SolverError {
    match e {
        SolverError::BlowUp {
            step,
            time,
            what,
            cause,
        } if many => SolverError::BlowUp {
            step,
            time,
            what: format!("scene {k} of the batch: {what}"),
            cause,
        },
        e => e,
    }
}
