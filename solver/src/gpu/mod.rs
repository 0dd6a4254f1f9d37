//! The GPU backend: the CPU backend's stage order as WGSL compute passes, in f32 on the device.
//!
//! An advance uploads the scenes once (or not at all when the device still holds them unchanged,
//! see fingerprint.rs), records all its steps into a few command buffers, and reads back only at
//! the end: positions, velocities, forces, wall forces and travel, and the contact lists with
//! their history in the CPU's format, so either backend can continue from the other's state. A
//! lean advance (`advance_lean`, the MPT rig's between frames) reads back only the walls, the
//! bond tallies and the kinetic energy, and leaves the rest on the device until `sync`.
//!
//! Precision: positions are scene-local, stored as i32 quanta of about r_min/65536 plus an f32
//! offset (shaders/layout.wgsl), so x += v·Δt keeps small steps and nearby positions subtract
//! exactly in their integer part; bond stretches come from exact integer squares (bond.wgsl);
//! velocities, forces, springs and stresses are f32. What remains is f32 round-off in the force
//! laws (≤ 1e-5 relative per evaluation, tests/agree_*.rs) and in an overlap, which is a
//! difference of lengths of the size of the radii: its relative error is about 4ε₃₂·R/δ
//! (ε₃₂ = 2⁻²⁴), so 5e-5 at the peak of a 0.1 m sphere that overlaps by 5e-4 of its radius and far
//! less for grains. tests/gpu_validation.rs measures the errors against the CPU backend.
//!
//! Device memory (shaders/README.md "Memory"): about 126 B per particle, 40 B per contact
//! candidate pair and 60 B per wall candidate (1.2 × the candidates at upload, more when a build
//! needs them), 104 B per bond; `device_bytes` sums what is allocated. Arrays larger than the
//! adapter binds at once are bound in chunks (pack.rs, `Plan`; shaders/README.md).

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

pub use device::{list_adapters, set_adapter_slot, AdapterPreference, AdapterSummary, GpuDevice};

use crate::error::SolverError;
use crate::health;
use crate::neighbours;
use crate::scene::Scene;
use fingerprint::fingerprint;
use kernels::Kernels;
use rayon::prelude::*;
use state::DeviceState;
use std::time::Instant;

/// Where the time of the last advance went [s]. `device` runs from recording the steps to the
/// moment the device reports them done; everything else is the host's share between steps.
#[derive(Copy, Clone, Debug, Default, PartialEq, serde::Serialize)]
pub struct AdvanceTimes {
    pub device: f64,
    /// Building and filling the device state when the host changed the scenes.
    pub upload: f64,
    /// Copying the state back from the device.
    pub read: f64,
    /// Turning it into the host's f64 columns and lists.
    pub convert: f64,
    /// The fingerprints that tell whether the host changed the scenes.
    pub fingerprint: f64,
    /// The host's health check of the state read back.
    pub check: f64,
}

impl AdvanceTimes {
    /// The host's share: everything but the device's.
    pub fn host(&self) -> f64 {
        self.upload + self.read + self.convert + self.fingerprint + self.check
    }
}

/// Adds the seconds `f` takes to `total`.
fn timed<T>(total: &mut f64, f: impl FnOnce() -> T) -> T {
    let start = Instant::now();
    let out = f();
    *total += start.elapsed().as_secs_f64();
    out
}

/// Advances scenes on one GPU device. Keeps the last batch resident between advances.
pub struct GpuBackend {
    gpu: GpuDevice,
    kernels: Kernels,
    state: Option<DeviceState>,
    /// What the chunk plan may use: the adapter's limits, or less (`cap_binding`).
    limits: pack::Limits,
    times: AdvanceTimes,
}

impl GpuBackend {
    /// Opens the best adapter `preference` admits and compiles every kernel.
    pub fn new(preference: AdapterPreference) -> Result<Self, SolverError> {
        let gpu = GpuDevice::open(preference)?;
        let kernels = Kernels::new(&gpu)?;
        let limits = pack::Limits::of(&gpu.limits);
        Ok(GpuBackend {
            gpu,
            kernels,
            state: None,
            limits,
            times: AdvanceTimes::default(),
        })
    }

    /// Where the time of the last advance went.
    pub fn last_times(&self) -> AdvanceTimes {
        self.times
    }

    /// Plans chunks as if one binding held at most `bytes`, so that a small scene is cut into
    /// chunks the way a large one is on a small adapter (tests of the chunked path).
    pub fn cap_binding(&mut self, bytes: u64) {
        self.limits.binding = self.limits.binding.min(bytes);
        self.state = None;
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
        self.advance_reading(scenes, steps, false)
    }

    /// Runs `steps` steps of `scene` and reads back only its walls, clock, bond tallies and kinetic
    /// energy (Scene::unsynced): what a rig samples between frames. At the papers' scale the whole
    /// state is some hundred bytes per bond and particle; this is the walls, four bytes per bond
    /// and 24 per particle.
    /// The rest comes back with `sync`, with the next plain advance, or at once when the device
    /// reports trouble or its lists outgrow their buffers. The host must not change the scene
    /// before then: the next advance refuses a scene changed while unsynced.
    pub fn advance_lean(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        self.advance_reading(std::slice::from_mut(scene), steps, true)
    }

    /// Reads back what lean advances left on the device: `scene` then holds the device's state.
    pub fn sync(&mut self, scene: &mut Scene) -> Result<(), SolverError> {
        if scene.unsynced.is_none() {
            return Ok(());
        }
        let now = fingerprints(std::slice::from_ref(scene));
        let state = match self.state.as_mut() {
            Some(state) if state.fingerprints == now => state,
            _ => return Err(lost_state()),
        };
        let live = state.read_progress(&self.gpu)?.chunk_slots;
        let mut t = AdvanceTimes::default();
        state.write_back(&self.gpu, std::slice::from_mut(scene), &[false], &live, &mut t)?;
        state.fingerprints = timed(&mut t.fingerprint, || fingerprints(std::slice::from_ref(scene)));
        self.times = t;
        Ok(())
    }

    /// `advance_batch`, reading back all of the state, or for `lean` what `advance_lean` says.
    fn advance_reading(&mut self, scenes: &mut [Scene], steps: u64, lean: bool) -> Result<(), SolverError> {
        for scene in scenes.iter() {
            scene.validate()?;
        }
        let domains: Vec<_> = scenes.iter_mut().map(health::fixed_domain).collect();
        let mut halted = vec![false; scenes.len()];
        let mut left = vec![steps; scenes.len()];
        self.times = AdvanceTimes::default();
        while steps > 0 && left.iter().zip(&halted).any(|(&l, &h)| l > 0 && !h) {
            self.upload(scenes)?;
            let mut t = self.times;
            let state = self.state.as_ref().expect("uploaded");
            let refs: Vec<&Scene> = scenes.iter().collect();
            timed(&mut t.upload, || state.send_settings(&self.gpu, &refs, &halted));
            let todo = left
                .iter()
                .zip(&halted)
                .filter(|(_, &h)| !h)
                .map(|(&l, _)| l)
                .max()
                .unwrap_or(0);
            // Reading the progress waits for the steps to finish.
            let state::Progress {
                control,
                status,
                trouble,
                chunk_slots,
            } = timed(&mut t.device, || {
                state.run(&self.gpu, todo)?;
                state.read_progress(&self.gpu)
            })?;
            // Trouble, a wall that is not finite and a paused list build need the whole state on
            // the host; so does a run of lean advances whose steps would overflow the device's
            // u32 step counters.
            let lean = lean
                && control.paused == 0
                && trouble.iter().all(|t| t[0] == 0)
                && status.iter().all(|s| s.halted == 0)
                && scenes.iter().all(|s| {
                    let since = s.unsynced.map_or(0, |u| s.steps - u.steps);
                    since + todo < u32::MAX as u64
                });
            let finite = state.read_walls(&self.gpu, scenes, &halted, &mut t)?;
            if lean && finite {
                state.read_tallies(&self.gpu, scenes, &halted, &mut t)?;
            } else {
                state.write_back(&self.gpu, scenes, &halted, &chunk_slots, &mut t)?;
            }
            // A build renews the lists of every scene of the batch.
            let builds = (control.builds - state.builds_seen) as u64;
            for (k, scene) in scenes.iter_mut().enumerate() {
                if halted[k] {
                    continue;
                }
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
            if !(lean && finite) {
                // A lean read-back leaves the mirrored columns as they were.
                state.fingerprints = timed(&mut t.fingerprint, || fingerprints(scenes));
            }
            self.times = t;
            if control.paused != 0 {
                // A chunk's new list outgrew its buffer: build the lists on the host from this
                // step's positions (the build the device could not finish) and upload again with
                // room to spare.
                for scene in scenes.iter_mut() {
                    scene.contacts.valid = false;
                }
                self.state = None;
            }
        }
        let many = scenes.len() > 1;
        let start = Instant::now();
        // The device checked the particles of an unsynced scene and its read-back the walls.
        let checked: Vec<_> = scenes
            .iter()
            .zip(&domains)
            .map(|(s, d)| match s.unsynced {
                Some(_) => Ok(()),
                None => health::check(s, d),
            })
            .collect();
        self.times.check += start.elapsed().as_secs_f64();
        for (k, (scene, checked)) in scenes.iter_mut().zip(checked).enumerate() {
            if let Err(e) = checked {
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
    fn upload(&mut self, scenes: &mut [Scene]) -> Result<(), SolverError> {
        let now = timed(&mut self.times.fingerprint, || fingerprints(scenes));
        if self.state.as_ref().is_some_and(|s| s.fingerprints == now) {
            return Ok(());
        }
        if scenes.iter().any(|s| s.unsynced.is_some()) {
            // Its host columns are older than the device's: uploading them would go back in time.
            return Err(lost_state());
        }
        let start = Instant::now();
        self.state = None;
        for scene in scenes.iter_mut() {
            let n = scene.particles.len();
            scene.bonds.ensure_index(n);
            let c = &scene.contacts;
            if !c.valid || c.built_at.len() != n || c.walls_built_at.len() != scene.walls.len() {
                let skin = scene.skin();
                neighbours::rebuild(&mut scene.contacts, &scene.particles, &scene.walls, skin);
            }
        }
        let refs: Vec<&Scene> = scenes.iter().collect();
        let spans = pack::spans(&refs);
        for (scene, span) in refs.iter().zip(&spans) {
            pack::check_grid(scene, span)?;
        }
        pack::check_counts(&refs, &spans)?;
        let mut state = DeviceState::new(&self.gpu, &self.kernels, &refs, spans, &self.limits)?;
        self.times.upload += start.elapsed().as_secs_f64();
        state.fingerprints = timed(&mut self.times.fingerprint, || fingerprints(scenes));
        self.state = Some(state);
        Ok(())
    }
}

/// The fingerprint of every scene of a batch, the scenes in parallel.
fn fingerprints(scenes: &[Scene]) -> Vec<u64> {
    scenes.par_iter().map(fingerprint).collect()
}

/// A scene whose newest state was on the device, changed on the host or gone from the device.
fn lost_state() -> SolverError {
    SolverError::Gpu(
        "a scene advanced lean (its particles and bonds still on the device) was changed on the host or left the device before it was synced".into(),
    )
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{
        BondLaw, BondModel, CrackLimits, ElasticLimits, Interaction, Material, ParticleId, WallShape,
    };
    use glam::DVec3;

    /// A bonded block of 12 × 12 × 6 touching spheres in a cylinder on a plate, a lid pressing down,
    /// and random velocities that make the lists rebuild within the run.
    fn bonded_block() -> Scene {
        let mut s = Scene::new();
        let m = s.add_material(Material::new("grain", 2500.0, 1e8, 0.3).unwrap());
        s.set_interaction(m, m, Interaction::new(0.5, 0.5, 0.0).unwrap())
            .unwrap();
        let model = s.add_bond_model(BondModel {
            youngs: 1e8,
            poisson: 0.3,
            law: BondLaw::Elastic(ElasticLimits {
                tensile_strength: 1e12,
                shear_strength: 1e12,
            }),
            damping: 0.0,
        });
        let (n, a, r) = (12, 1.98e-3, 1e-3);
        let id = |i: usize, j: usize, k: usize| ParticleId(((k * n + j) * n + i) as u32);
        let mut rng = crate::agglomerate::Rng::new(3);
        for k in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    let x = DVec3::new(i as f64, j as f64, k as f64 + 0.5) * a;
                    let p = s.add_sphere(x, r, m).unwrap();
                    let mut u = || 4.0 * rng.next_f64() - 2.0;
                    s.particles.velocity[p.index()] = DVec3::new(u(), u(), u());
                }
            }
        }
        for k in 0..6 {
            for j in 0..n {
                for i in 0..n {
                    for (ok, other) in [
                        (i + 1 < n, (i + 1, j, k)),
                        (j + 1 < n, (i, j + 1, k)),
                        (k + 1 < 6, (i, j, k + 1)),
                    ] {
                        if ok {
                            s.add_bond(id(i, j, k), id(other.0, other.1, other.2), r, model)
                                .unwrap();
                        }
                    }
                }
            }
        }
        let centre = DVec3::new(5.5 * a, 5.5 * a, 0.0);
        s.add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal: DVec3::Z,
                radius: None,
            },
            m,
        )
        .unwrap();
        s.add_wall(
            WallShape::Cylinder {
                base: centre,
                axis: DVec3::Z,
                radius: 8.0 * a,
                height: 8.0 * a,
            },
            m,
        )
        .unwrap();
        let lid = s
            .add_wall(
                WallShape::Plate {
                    point: DVec3::new(0.0, 0.0, 6.0 * a),
                    normal: -DVec3::Z,
                    radius: None,
                },
                m,
            )
            .unwrap();
        s.walls[lid.index()].velocity = DVec3::new(0.0, 0.0, -0.5);
        s.options.gravity = DVec3::new(0.0, 0.0, -9.81);
        s.options.dt = Some(1e-6);
        s
    }

    /// A GPU backend, or None (the test is skipped) where there is no adapter, unless
    /// DEMBPM_REQUIRE_GPU=1 asks for the GPU tests to be real.
    fn gpu_or_skip() -> Option<GpuBackend> {
        match GpuBackend::new(AdapterPreference::Any) {
            Ok(g) => Some(g),
            Err(e) if std::env::var("DEMBPM_REQUIRE_GPU").is_ok_and(|v| v == "1") => panic!("no GPU: {e}"),
            Err(e) => {
                println!("skipped, no GPU ({e})");
                None
            }
        }
    }

    /// `bonded_block` with micro-cracking bonds that crack and break within a few advances.
    fn cracking_block() -> Scene {
        let mut s = bonded_block();
        s.bond_models[0].law = BondLaw::Microcracking(CrackLimits {
            yield_stress: 0.5e6,
            compression_ratio: 1.0,
            shear_yield_stress: f64::INFINITY,
            weakening: 0.9,
            breakage_strain: 0.01,
            plastic_fraction: 0.0,
        });
        s
    }

    /// Lean advances leave the device's run as it was: between syncs the walls, the intact bonds
    /// and the released energy are those plain advances read back, and after `sync` the whole
    /// scene is theirs, break log included, bit for bit.
    #[test]
    fn lean_advances_read_what_a_sample_needs_and_sync_the_rest() {
        let (Some(mut plain), Some(mut lean)) = (gpu_or_skip(), gpu_or_skip()) else {
            return;
        };
        let mut a = cracking_block();
        let mut b = a.clone();
        for _ in 0..4 {
            plain.advance(&mut a, 40).unwrap();
            lean.advance_lean(&mut b, 40).unwrap();
            assert!(b.unsynced.is_some(), "the lean advance read everything back");
            assert_eq!((a.time, a.steps), (b.time, b.steps));
            for (wa, wb) in a.walls.iter().zip(&b.walls) {
                assert_eq!((wa.force, wa.displacement), (wb.force, wb.displacement));
            }
            assert_eq!(a.intact_bonds(), b.intact_bonds());
            assert_eq!(a.bonds.microcrack_energy, b.bonds.microcrack_energy);
            assert_eq!(a.kinetic_energy(), b.kinetic_energy());
            assert_ne!(
                b.kinetic_energy(),
                b.particles.kinetic_energy(),
                "from the device's velocities"
            );
        }
        println!(
            "broken {} of {}, {} micro-cracks, {:.3e} J released",
            a.bonds.breaks.len(),
            a.bonds.len(),
            a.bonds.microcracks,
            a.bonds.microcrack_energy
        );
        assert!(
            b.bonds.intact_count() > b.intact_bonds(),
            "no bond broke between syncs"
        );
        assert!(a.bonds.microcrack_energy > 0.0);
        lean.sync(&mut b).unwrap();
        assert!(b.unsynced.is_none());
        assert_eq!(a.particles.position, b.particles.position);
        assert_eq!(a.particles.velocity, b.particles.velocity);
        for (wa, wb) in a.walls.iter().zip(&b.walls) {
            assert_eq!(
                (wa.reference_point(), wa.displacement),
                (wb.reference_point(), wb.displacement)
            );
        }
        assert_eq!(a.contacts.walls_built_at, b.contacts.walls_built_at);
        assert_eq!(a.contacts.pairs.j, b.contacts.pairs.j);
        assert_eq!(a.bonds.intact, b.bonds.intact);
        // A broken bond's springs are the last ones the host read: they are never used again.
        let springs = |s: &Scene| -> Vec<(DVec3, DVec3, DVec3)> {
            let b = &s.bonds;
            (0..b.len())
                .filter(|&k| b.intact[k])
                .map(|k| (b.shear[k], b.torsion[k], b.bending[k]))
                .collect()
        };
        assert_eq!(springs(&a), springs(&b));
        assert_eq!(a.bonds.breaks, b.bonds.breaks);
        assert_eq!(a.bonds.microcracks, b.bonds.microcracks);
        assert_eq!(a.bonds.microcrack_energy, b.bonds.microcrack_energy);
        // The synced scene goes on on the device as the plain one does.
        plain.advance(&mut a, 40).unwrap();
        lean.advance(&mut b, 40).unwrap();
        assert_eq!(a.particles.position, b.particles.position);
        assert_eq!(a.bonds.breaks, b.bonds.breaks);

        // A scene changed on the host while its newest state is on the device is refused.
        lean.advance_lean(&mut b, 10).unwrap();
        b.particles.velocity[0] += DVec3::X;
        let e = lean.advance(&mut b, 10).unwrap_err().to_string();
        assert!(e.contains("before it was synced"), "{e}");
    }

    /// The split of an advance covers its time once: device and host phases add up to nearly
    /// the whole advance and never to more.
    #[test]
    fn advance_times_account_for_the_advance() {
        let Some(mut gpu) = gpu_or_skip() else {
            return;
        };
        let mut scene = bonded_block();
        let mut split = |scene: &mut Scene| {
            let start = Instant::now();
            gpu.advance(scene, 200).unwrap();
            (start.elapsed().as_secs_f64(), gpu.last_times())
        };
        for _ in 0..2 {
            let (wall, t) = split(&mut scene);
            let total = t.device + t.host();
            println!("{t:?} of {wall} s");
            assert!(total <= wall && total >= 0.8 * wall, "{total} s of {wall} s");
            assert!(t.read > 0.0 && t.convert > 0.0 && t.fingerprint > 0.0);
        }
    }

    /// The chunked path (several slot buffers, bond windows, bond runs, wall blocks per chunk)
    /// computes what one chunk does: the same particles, bit for bit.
    #[test]
    fn chunks_change_nothing_but_the_order_of_wall_sums() {
        let gpu = |cap: Option<u64>| {
            let mut g = gpu_or_skip()?;
            if let Some(bytes) = cap {
                g.cap_binding(bytes);
            }
            Some(g)
        };
        let (Some(mut one), Some(mut many)) = (gpu(None), gpu(Some(32 << 10))) else {
            return;
        };
        let base = bonded_block();
        let (mut a, mut b) = (base.clone(), base);
        for _ in 0..4 {
            one.advance(&mut a, 40).unwrap();
            many.advance(&mut b, 40).unwrap();
        }
        let plan = |g: &GpuBackend| {
            g.state
                .as_ref()
                .map(|s| (s.plan.chunks.len(), s.plan.bond_chunks.len()))
                .unwrap()
        };
        println!(
            "chunks and bond chunks: one {:?}, many {:?}; builds {}",
            plan(&one),
            plan(&many),
            a.contacts.builds
        );
        assert_eq!(plan(&one), (1, 1));
        assert!(plan(&many).0 > 2 && plan(&many).1 > 2, "{:?}", plan(&many));
        assert!(a.contacts.builds > 1, "the lists were rebuilt on the device");
        assert_eq!(a.particles.position, b.particles.position);
        assert_eq!(a.particles.angular_velocity, b.particles.angular_velocity);
        assert_eq!(a.contacts.pairs.j, b.contacts.pairs.j);
        assert_eq!(a.contacts.walls.wall, b.contacts.walls.wall);
        for (wa, wb) in a.walls.iter().zip(&b.walls) {
            assert!(
                (wa.force - wb.force).length() <= 1e-5 * wa.force.length(),
                "{} vs {}",
                wa.force,
                wb.force
            );
        }
        assert!(
            a.walls.iter().all(|w| w.force.length() > 0.0),
            "every wall is touched"
        );
    }
}
