//! The `mpt-scale` case (rigs.md "Full scale"): a multi-particle bed of 2306 agglomerates
//! (`--count` for smaller ones) of the LF or HF 2.28 mm model, placed in the MPT cylinder as the rig
//! places it but not settled. Figures: particles, bonds, the memory the solver holds (host: the
//! scene's columns; device: the buffers allocated on the adapter) and seconds per step, on the CPU
//! backend and on a GPU adapter if there is one (a software one counts).
//!
//! Each backend first runs `--warm` steps (default 1), which build the contact lists and, on a GPU,
//! upload the scene; then each of `--repeats` advances of `--timed` steps (default 3) is timed. A
//! GPU advance ends with reading the whole state back, which `s_per_step` includes; one more
//! advance of twice the steps gives the cost of a step alone (`s_per_step_marginal`) and of the
//! rest of an advance.

use super::report::{machine, summary, Figures};
use super::BenchArgs;
use dembpm_solver::agglomerate::{generate_hf, generate_lf, HfParams, LfParams};
use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::gpu::{AdapterPreference, GpuBackend};
use dembpm_solver::rig::mpt::{MptConfig, MptRun};
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::scene::Scene;
use std::time::Instant;

/// The papers' mean agglomerate count of the multi-particle test.
const FULL_COUNT: usize = 2306;

fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The placed bed and the seconds it took to build.
fn bed(model: PaperModel, count: usize) -> Result<(Scene, f64), String> {
    let t0 = Instant::now();
    let agg = match model {
        PaperModel::Lf228 => generate_lf(&LfParams {
            seed: 1,
            ..Default::default()
        }),
        _ => generate_hf(&HfParams {
            seed: 1,
            ..Default::default()
        }),
    }
    .map_err(err)?;
    let (scene, materials, steel) = PaperParameters::of(model).scene(1).map_err(err)?;
    let config = MptConfig {
        count,
        ..Default::default()
    };
    let bed = MptRun::place(scene, &agg, &materials, steel, &config).map_err(err)?;
    Ok((bed.scene, t0.elapsed().as_secs_f64()))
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

/// One line per backend for the bed of `model`. The backends advance the same scene one after
/// the other (a second copy of a full-scale bed would double the host memory).
pub fn run(args: &BenchArgs, model: PaperModel) -> Result<Vec<Figures>, String> {
    let count = args.count.unwrap_or(FULL_COUNT);
    let name = if model == PaperModel::Lf228 { "lf" } else { "hf" };
    let (mut scene, setup_s) = bed(model, count)?;
    let (np, nb) = (scene.particles.len(), scene.bonds.len());
    let bytes_placed = scene.host_bytes();
    let (warm, timed) = (args.warm.unwrap_or(1), args.timed.unwrap_or(3).max(1));
    let mut out = Vec::new();
    for (mut backend, threads) in backends(args)? {
        let t0 = Instant::now();
        backend.advance(&mut scene, warm).map_err(err)?;
        let first_s = t0.elapsed().as_secs_f64();
        let mut walls = Vec::new();
        for _ in 0..args.repeats.max(1) {
            let t = Instant::now();
            backend.advance(&mut scene, timed).map_err(err)?;
            walls.push(t.elapsed().as_secs_f64());
        }
        let (med, min, max) = summary(walls);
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
                "warm_steps": warm,
                "warm_s": first_s,
                "setup_s": setup_s,
                "bytes_host_placed": bytes_placed,
                "bytes_device_per_particle": gpu.then(|| backend.device_bytes() as f64 / np.max(1) as f64),
                "dt_s": scene.options.dt,
            })),
        });
    }
    Ok(out)
}
