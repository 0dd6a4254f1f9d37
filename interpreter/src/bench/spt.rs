//! The `spt` and `batch` cases: the papers' single-particle compression test on one 2.28 mm
//! agglomerate to 0.4 mm, and K copies of it (different agglomerate seeds) as one batch.

use super::report::{machine, summary, Figures};
use super::BenchArgs;
use dembpm_solver::agglomerate::{generate_hf, generate_lf, HfParams, LfParams};
use dembpm_solver::backend::Backend;
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::spt::{run_batch, SptConfig, SptRun};
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use std::time::Instant;

fn build(model: PaperModel, seed: u64) -> Result<SptRun, String> {
    let err = |e: SolverError| e.to_string();
    let agg = match model {
        PaperModel::Lf228 => generate_lf(&LfParams {
            seed,
            ..Default::default()
        }),
        _ => generate_hf(&HfParams {
            seed,
            ..Default::default()
        }),
    }
    .map_err(|e| e.to_string())?;
    let (scene, materials, steel) = PaperParameters::of(model).scene(seed).map_err(err)?;
    let config = SptConfig {
        stop_fraction: None,
        ..Default::default()
    };
    SptRun::new(scene, &agg, &materials, steel, config).map_err(err)
}

/// Runs the batch as one: on the CPU the scenes advance in parallel, one thread each; on a GPU in
/// one set of dispatches.
fn run_on(runs: &mut [SptRun], backend: &mut dyn Backend) -> Result<(), String> {
    let mut advance = |scenes: &mut [Scene], steps: u64| -> Vec<Result<(), SolverError>> {
        let mut out: Vec<Result<(), SolverError>> = scenes.iter().map(|_| Ok(())).collect();
        if let Err(e) = backend.advance_batch(scenes, steps) {
            out[0] = Err(e);
        }
        out
    };
    for r in run_batch(runs, &mut advance, &mut |_, _| {}) {
        r.map_err(|e| e.to_string())?;
    }
    Ok(())
}

pub fn run_single(args: &BenchArgs, model: PaperModel) -> Result<Figures, String> {
    let (mut backend, threads) = args.backend()?;
    let mut walls = Vec::new();
    let mut last = None;
    for _ in 0..args.repeats.max(1) {
        let mut runs = vec![build(model, 1)?];
        let t0 = Instant::now();
        run_on(&mut runs, backend.as_mut())?;
        walls.push(t0.elapsed().as_secs_f64());
        last = runs.pop();
    }
    let run = last.expect("at least one repeat");
    let r = run.result();
    let (med, min, max) = summary(walls);
    let (np, nb) = (run.scene.particles.len(), run.scene.bonds.len());
    Ok(Figures {
        case: format!("spt-{}", if model == PaperModel::Lf228 { "lf" } else { "hf" }),
        backend: backend.name(),
        adapter: backend.adapter(),
        threads,
        particles: np,
        bonds: Some(nb),
        steps: r.steps,
        wall_s: med,
        wall_s_min: min,
        wall_s_max: max,
        particle_steps_per_s: Some(np as f64 * r.steps as f64 / med),
        bond_steps_per_s: Some(nb as f64 * r.steps as f64 / med),
        bytes_host: Some(run.scene.host_bytes()),
        machine: machine(),
        extra: Some(serde_json::json!({
            "dt_s": r.dt,
            "breakage_force_N": r.breakage_force,
            "breakage_displacement_m": r.breakage_displacement,
            "bonds_broken": r.bonds_broken,
            "microcracks": r.microcracks,
            "inertia_number": r.inertia_number,
        })),
        ..Default::default()
    })
}

/// K LF scenes as one batch vs one scene alone: throughput ratio.
pub fn run_batch_case(args: &BenchArgs, k: usize) -> Result<Figures, String> {
    let (mut backend, threads) = args.backend()?;
    let mut walls = Vec::new();
    let mut steps = 0;
    let mut np = 0;
    for _ in 0..args.repeats.max(1) {
        let mut runs = (0..k)
            .map(|i| build(PaperModel::Lf228, 1 + i as u64))
            .collect::<Result<Vec<_>, _>>()?;
        let t0 = Instant::now();
        run_on(&mut runs, backend.as_mut())?;
        walls.push(t0.elapsed().as_secs_f64());
        steps = runs.iter().map(|r| r.scene.steps).sum();
        np = runs.iter().map(|r| r.scene.particles.len()).sum();
    }
    let (med, min, max) = summary(walls);
    Ok(Figures {
        case: format!("batch-{k}"),
        backend: backend.name(),
        adapter: backend.adapter(),
        threads,
        particles: np,
        steps,
        wall_s: med,
        wall_s_min: min,
        wall_s_max: max,
        particle_steps_per_s: Some(np as f64 / k as f64 * steps as f64 / med),
        machine: machine(),
        extra: Some(serde_json::json!({ "scenes": k, "scene_steps_per_s": steps as f64 / med })),
        ..Default::default()
    })
}
