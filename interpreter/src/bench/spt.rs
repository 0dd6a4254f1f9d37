//! The `spt` and `batch` cases: the papers' single-particle compression test on one 2.28 mm
//! agglomerate to 0.4 mm, and K copies of it (different agglomerate seeds) as one batch; the
//! `spread` case: K small tests as one batch dealt out over MPI ranks.

use super::report::{machine, summary, Figures};
use super::BenchArgs;
use crate::api::rig::spt::solve;
use crate::backend::{self, BackendKind};
use crate::cluster;
use dembpm_solver::agglomerate::{generate_hf, generate_lf, Agglomerate, HfParams, LfParams};
use dembpm_solver::backend::Backend;
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::spt::{run_batch, SptConfig, SptRun};
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use std::time::Instant;

/// The papers' test to 0.4 mm, run to the end (no stop at the break).
fn paper_config() -> SptConfig {
    SptConfig {
        stop_fraction: None,
        ..Default::default()
    }
}

/// The papers' 2.28 mm agglomerate of `model`.
fn paper_agglomerate(model: PaperModel, seed: u64) -> Result<Agglomerate, String> {
    match model {
        PaperModel::Lf228 => generate_lf(&LfParams {
            seed,
            ..Default::default()
        }),
        _ => generate_hf(&HfParams {
            seed,
            ..Default::default()
        }),
    }
    .map_err(|e| e.to_string())
}

/// A test of `agg` with the materials and bonds of `model`.
fn build(model: PaperModel, seed: u64, agg: &Agglomerate, config: SptConfig) -> Result<SptRun, String> {
    let err = |e: SolverError| e.to_string();
    let (scene, materials, steel) = PaperParameters::of(model).scene(seed).map_err(err)?;
    SptRun::new(scene, agg, &materials, steel, config).map_err(err)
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
        let mut runs = vec![build(model, 1, &paper_agglomerate(model, 1)?, paper_config())?];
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
            .map(|i| {
                let seed = 1 + i as u64;
                build(
                    PaperModel::Lf228,
                    seed,
                    &paper_agglomerate(PaperModel::Lf228, seed)?,
                    paper_config(),
                )
            })
            .collect::<Result<Vec<_>, _>>()?;
        let t0 = Instant::now();
        run_on(&mut runs, backend.as_mut())?;
        walls.push(t0.elapsed().as_secs_f64());
        steps = runs.iter().map(|r| r.scene.steps).sum();
        np = runs.iter().map(|r| r.scene.particles.len()).sum();
    }
    let on = (backend.name(), backend.adapter(), threads);
    Ok(batch_figures(
        format!("batch-{k}"),
        on,
        k,
        np,
        steps,
        walls,
        serde_json::json!({}),
    ))
}

/// The figures of a batch of `k` scenes, `np` particles and `steps` scene-steps in all, timed
/// `walls`, on `(backend, adapter, threads)`; `extra` adds to the scene count and rate.
fn batch_figures(
    case: String,
    (backend, adapter, threads): (String, Option<String>, usize),
    k: usize,
    np: usize,
    steps: u64,
    walls: Vec<f64>,
    mut extra: serde_json::Value,
) -> Figures {
    let (med, min, max) = summary(walls);
    extra["scenes"] = k.into();
    extra["scene_steps_per_s"] = (steps as f64 / med).into();
    Figures {
        case,
        backend,
        adapter,
        threads,
        particles: np,
        steps,
        wall_s: med,
        wall_s_min: min,
        wall_s_max: max,
        particle_steps_per_s: Some(np as f64 / k as f64 * steps as f64 / med),
        machine: machine(),
        extra: Some(extra),
        ..Default::default()
    }
}

/// The spread case's test: a 1.2 mm LF agglomerate (some 70 primaries) at 0.5 m/s to 0.1 mm, the
/// size that calibrations and the discrepancy workflow run by the thousand.
const SMALL_DIAMETER: f64 = 1.2e-3;

fn small_config() -> SptConfig {
    SptConfig {
        speed: 0.5,
        max_displacement: 0.1e-3,
        ..paper_config()
    }
}

/// K small LF tests as one batch through the script path (`run_spt_batch`): under `mpirun` dealt
/// out over the ranks (cluster.rs), otherwise all on this process.
pub fn run_spread_case(args: &BenchArgs, k: usize) -> Result<Figures, String> {
    let name = args.backend.as_deref().unwrap_or("cpu");
    let kind: BackendKind = name.parse().map_err(|e: SolverError| e.to_string())?;
    let (backend_name, adapter) =
        backend::with(kind, |b| Ok((b.name(), b.adapter()))).map_err(|e| e.to_string())?;
    let mut walls = Vec::new();
    let (mut steps, mut np) = (0, 0);
    for _ in 0..args.repeats.max(1) {
        let runs = (0..k)
            .map(|i| {
                let seed = 1 + i as u64;
                let agg = generate_lf(&LfParams {
                    seed,
                    diameter: SMALL_DIAMETER,
                    ..Default::default()
                })
                .map_err(|e| e.to_string())?;
                build(PaperModel::Lf228, seed, &agg, small_config())
            })
            .collect::<Result<Vec<_>, _>>()?;
        np = runs.iter().map(|r| r.scene.particles.len()).sum();
        let t0 = Instant::now();
        let mut here = |mut share: Vec<SptRun>| solve(kind, &mut share, None, &mut |_, _| {});
        let results = cluster::spread(kind, runs, &mut here).map_err(|e| e.to_string())?;
        walls.push(t0.elapsed().as_secs_f64());
        steps = 0;
        for r in results {
            steps += r.map_err(|e| e.to_string())?.steps;
        }
    }
    let dealt = cluster::dealt().unwrap_or_else(|| vec![(k * args.repeats.max(1)) as u64]);
    let on = (backend_name, adapter, rayon::current_num_threads());
    let extra = serde_json::json!({ "ranks": dealt.len(), "runs_per_rank": dealt });
    Ok(batch_figures(
        format!("spread-{k}"),
        on,
        k,
        np,
        steps,
        walls,
        extra,
    ))
}
