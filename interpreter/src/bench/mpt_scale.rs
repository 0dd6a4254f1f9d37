//! The `mpt-scale` case (rigs.md "Full scale"): a multi-particle bed of 2306 agglomerates
//! (`--count` for smaller ones) of the LF or HF model, drawn from a library of the papers' fraction
//! as scripts/mpt.rhai builds it (five diameter bins over 2.0–2.5 mm, two seeds each) and placed
//! in the MPT cylinder as the rig places it, but not settled. Figures: particles, bonds, the memory the solver holds (host: the
//! scene's columns; device: the buffers allocated on the adapter) and seconds per step, on the CPU
//! backend and on a GPU adapter if there is one (a software one counts).
//!
//! Each backend first runs `--warm` steps (default 1), which build the contact lists and, on a GPU,
//! upload the scene; then each of `--repeats` advances of `--timed` steps (default 3) is timed. A
//! GPU advance ends with reading the whole state back, which `s_per_step` includes; one more
//! advance of twice the steps gives the cost of a step alone (`s_per_step_marginal`) and of the
//! rest of an advance.
//!
//! Projections: the settling, as the fall of the placed column's top to the projected bed height
//! under gravity slowed by the settling damping (a lower bound: the bed must then come to rest),
//! unscaled and with the settling's density scaling × 100; the steps to 20 % strain at the rig's default punch speed (0.05 m/s) over a bed
//! height projected from a packing fraction (SETTLED_PACKING), and the hours they take at the
//! measured seconds per step, unscaled and with density scaling × 100 (a step √100 = 10 times
//! as long).

use super::report::{machine, summary, Figures};
use super::BenchArgs;
use dembpm_solver::agglomerate::{generate_hf, generate_lf, HfParams, LfParams};
use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::gpu::{AdapterPreference, AdvanceTimes, GpuBackend};
use dembpm_solver::rig::mpt::{MptBed, MptConfig};
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::scene::Scene;
use std::time::Instant;

/// The papers' mean agglomerate count of the multi-particle test.
const FULL_COUNT: usize = 2306;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// Packing fraction of the agglomerates' bounding spheres in the settled bed, for the projected
/// bed height: an assumption (random close packing of spheres is about 0.64; loose random packing
/// 0.55–0.6), stated with the figures.
const SETTLED_PACKING: f64 = 0.6;

/// The strain the papers' bed was compressed to.
const FINAL_STRAIN: f64 = 0.2;

/// The library's diameter bins (centres over the papers' 2.0–2.5 mm fraction) and seeds per bin.
const BINS: [f64; 5] = [2.05e-3, 2.15e-3, 2.25e-3, 2.35e-3, 2.45e-3];
const PER_BIN: u64 = 2;

/// A placed bed and what building it took.
struct Placed {
    scene: Scene,
    library_s: f64,
    place_s: f64,
    /// The settled bed height it projects to, and the height of the placed column's top [m].
    bed_height: f64,
    top: f64,
}

fn bed(model: PaperModel, count: usize) -> Result<Placed, String> {
    let t0 = Instant::now();
    let members: Vec<(f64, u64)> = (0..BINS.len() as u64)
        .flat_map(|b| (0..PER_BIN).map(move |k| (BINS[b as usize], 1 + b * PER_BIN + k)))
        .collect();
    let library = members
        .iter()
        .map(|&(diameter, seed)| match model {
            PaperModel::Lf228 => generate_lf(&LfParams {
                diameter,
                seed,
                ..Default::default()
            }),
            _ => generate_hf(&HfParams {
                diameter,
                seed,
                ..Default::default()
            }),
        })
        .collect::<Result<Vec<_>, _>>()
        .map_err(err)?;
    let library_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let (scene, materials, steel) = PaperParameters::of(model).scene(1).map_err(err)?;
    let config = MptConfig {
        count,
        ..Default::default()
    };
    let refs: Vec<_> = library.iter().collect();
    let bed = MptBed::place(scene, &refs, &materials, steel, &config).map_err(err)?;
    let place_s = t1.elapsed().as_secs_f64();
    let mean_volume = library
        .iter()
        .map(|a| 4.0 / 3.0 * std::f64::consts::PI * a.bounding_radius().powi(3))
        .sum::<f64>()
        / library.len() as f64;
    let area = std::f64::consts::PI * (0.5 * config.cylinder_diameter).powi(2);
    let p = &bed.scene.particles;
    let top = (0..p.len())
        .map(|i| p.position[i].z + p.radius[i])
        .fold(0.0, f64::max);
    Ok(Placed {
        library_s,
        place_s,
        bed_height: count as f64 * mean_volume / (SETTLED_PACKING * area),
        top,
        scene: bed.scene,
    })
}

/// A backend with the worker threads it reports.
type Timed = (Box<dyn Backend>, usize);

/// The backends to time: `--backend` if given, else the CPU and any GPU adapter.
fn backends(args: &BenchArgs) -> Result<Vec<Timed>, String> {
    if args.backend.is_some() {
        return Ok(vec![args.backend()?]);
    }
    let cpu = CpuBackend::new(args.threads).map_err(err)?;
    let threads = cpu.threads();
    let mut out: Vec<Timed> = vec![(Box::new(cpu), threads)];
    match GpuBackend::new(AdapterPreference::Any) {
        Ok(gpu) => out.push((Box::new(gpu), 1)),
        Err(e) => eprintln!("mpt-scale: no GPU adapter, the CPU only ({e})"),
    }
    Ok(out)
}

/// Of timed advances, the one with the median host share: its split between device and host.
fn median_split(mut phases: Vec<AdvanceTimes>) -> Option<serde_json::Value> {
    phases.sort_by(|a, b| (a.host() / a.device).total_cmp(&(b.host() / b.device)));
    phases.get(phases.len() / 2).map(|t| {
        serde_json::json!({"host_s": t.host(), "device_s": t.device, "host_share_of_device": t.host() / t.device,
                           "phases_s": t})
    })
}

/// One line per backend for the bed of `model`. The backends advance the same scene one after
/// the other (a second copy of a full-scale bed would double the host memory).
pub fn run(args: &BenchArgs, model: PaperModel) -> Result<Vec<Figures>, String> {
    let count = args.count.unwrap_or(FULL_COUNT);
    let name = if model == PaperModel::Lf228 { "lf" } else { "hf" };
    let Placed {
        mut scene,
        library_s,
        place_s,
        bed_height,
        top,
    } = bed(model, count)?;
    let settle = MptConfig::default().settle_damping;
    let fall_s = (2.0 * (top - bed_height).max(0.0) / (9.81 * (1.0 - settle))).sqrt();
    // Steps to FINAL_STRAIN at the rig's default punch speed; density scaling × f lengthens the
    // step by √f.
    let dt = scene.options.dt.unwrap_or(f64::NAN);
    let steps_to_end = FINAL_STRAIN * bed_height / (MptConfig::default().speed * dt);
    let (np, nb) = (scene.particles.len(), scene.bonds.len());
    let bytes_placed = scene.host_bytes();
    let (warm, timed) = (args.warm.unwrap_or(1), args.timed.unwrap_or(3).max(1));
    let mut out = Vec::new();
    for (mut backend, threads) in backends(args)? {
        let t0 = Instant::now();
        backend.advance(&mut scene, warm).map_err(err)?;
        let first_s = t0.elapsed().as_secs_f64();
        let mut walls = Vec::new();
        let mut phases = Vec::new();
        for _ in 0..args.repeats.max(1) {
            let t = Instant::now();
            backend.advance(&mut scene, timed).map_err(err)?;
            walls.push(t.elapsed().as_secs_f64());
            phases.extend(backend.last_times());
        }
        let (med, min, max) = summary(walls);
        let split = median_split(phases);
        // The same advances as the MPT rig makes them between frames: walls and tallies only.
        let mut lean = Vec::new();
        for _ in 0..args.repeats.max(1) {
            backend.advance_lean(&mut scene, timed).map_err(err)?;
            lean.extend(backend.last_times());
        }
        backend.sync(&mut scene).map_err(err)?;
        let lean_split = median_split(lean);
        // An advance of twice the steps separates the cost of a step from that of an advance
        // (on a GPU: the upload check and the read-back of the whole state).
        let t = Instant::now();
        backend.advance(&mut scene, 2 * timed).map_err(err)?;
        let marginal = ((t.elapsed().as_secs_f64() - med) / timed as f64).max(0.0);
        let gpu = backend.name() == "gpu";
        out.push(Figures {
            case: format!("mpt-scale-{name}"),
            backend: backend.name(),
            adapter: backend.adapter(),
            threads,
            particles: np,
            bonds: Some(nb),
            contacts_per_particle: Some(2.0 * scene.contacts.pairs.contact_count() as f64 / np.max(1) as f64),
            steps: timed,
            wall_s: med,
            wall_s_min: min,
            wall_s_max: max,
            particle_steps_per_s: Some(np as f64 * timed as f64 / med),
            bond_steps_per_s: Some(nb as f64 * timed as f64 / med),
            bytes_host: Some(scene.host_bytes()),
            bytes_device: gpu.then(|| backend.device_bytes() as usize),
            machine: machine(),
            extra: Some(serde_json::json!({
                "agglomerates": count,
                "s_per_step": med / timed as f64,
                "s_per_step_marginal": marginal,
                "s_per_advance_overhead": (med - marginal * timed as f64).max(0.0),
                "advance_split": split,
                "lean_advance_split": lean_split,
                "warm_steps": warm,
                "warm_s": first_s,
                "setup_s": library_s + place_s,
                "library_s": library_s,
                "library_members": BINS.len() as u64 * PER_BIN,
                "place_s": place_s,
                "placed_top_m": top,
                "settle_fall_s_projected": fall_s,
                "settle_steps_projected": fall_s / dt,
                "projected_h_settle": fall_s / dt * med / timed as f64 / 3600.0,
                "projected_h_settle_density_scale_100": fall_s / dt / 10.0 * med / timed as f64 / 3600.0,
                "bytes_host_placed": bytes_placed,
                "bytes_device_per_particle": gpu.then(|| backend.device_bytes() as f64 / np.max(1) as f64),
                "dt_s": scene.options.dt,
                "bed_height_projected_m": bed_height,
                "steps_to_20_percent_strain": steps_to_end,
                "projected_h_to_20_percent": steps_to_end * med / timed as f64 / 3600.0,
                "projected_h_to_20_percent_density_scale_100": steps_to_end / 10.0 * med / timed as f64 / 3600.0,
            })),
        });
    }
    Ok(out)
}
