//! Single-particle compression: `run_spt(opts)` and `run_spt_batch([opts])`.
//!
//! A batch is one call into the solver's `run_batch`, which advances all its runs sample by sample
//! through one backend call per interval: on the CPU the scenes of a batch advance in parallel.

use super::{curve_of, prepare, Frames, SHARED_KEYS};
use crate::backend::{self, BackendKind};
use crate::cluster;
use crate::context::RunContext;
use crate::errors::{bare_message, guarded, script_error, OrScript, ScriptResult};
use crate::interrupt;
use crate::options::{shown, OptionMap};
use crate::progress::Progress;
use dembpm_solver::output::csv::Table;
use dembpm_solver::rig::spt::{
    run_batch, SptConfig, SptFailure, SptOutcome, SptResult, SptRun, SptSample, StopReason,
};
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use rhai::plugin::*;
use rhai::{Array, Map, INT};

const OWN_KEYS: [&str; 9] = [
    "plate_material",
    "speed",
    "max_displacement",
    "stop_fraction",
    "sample_spacing",
    "dt_safety",
    "initial_gap",
    "density_scale",
    "break_drop",
];

struct Setup {
    run: SptRun,
    backend: BackendKind,
    frames: Option<Frames>,
}

fn config(o: &OptionMap) -> ScriptResult<SptConfig> {
    let d = SptConfig::default();
    Ok(SptConfig {
        speed: o.number_or("speed", d.speed)?,
        max_displacement: o.number_or("max_displacement", d.max_displacement)?,
        stop_fraction: o.number_or_none("stop_fraction", d.stop_fraction)?,
        sample_spacing: o.number_or("sample_spacing", d.sample_spacing)?,
        dt_safety: o.number_or("dt_safety", d.dt_safety)?,
        initial_gap: o.number_or("initial_gap", d.initial_gap)?,
        density_scale: o.number_or("density_scale", d.density_scale)?,
        break_drop: o.number_or("break_drop", d.break_drop)?,
    })
}

fn setup(ctx: &NativeCallContext, opts: &Map) -> ScriptResult<Setup> {
    let known: Vec<&str> = SHARED_KEYS.iter().chain(&OWN_KEYS).copied().collect();
    let o = OptionMap::new(ctx.engine(), "spt", opts, &known)?;
    let p = prepare(ctx, "spt", &o, "plate_material")?;
    let config = config(&o)?;
    let frames = Frames::read(&o, config.max_displacement / 8.0)?;
    let run = SptRun::new(
        p.state.scene,
        &p.agglomerate.geometry,
        &p.materials,
        p.wall,
        config,
    )
    .or_script()?;
    Ok(Setup {
        run,
        backend: p.state.backend,
        frames,
    })
}

fn run_all(ctx: &NativeCallContext, mut setups: Vec<Setup>) -> ScriptResult<Vec<SptOutcome>> {
    let kind = setups.first().map_or(RunContext::of(ctx).backend, |s| s.backend);
    if setups.iter().any(|s| s.backend != kind) {
        return Err(script_error(
            "spt_batch: all runs of a batch must use the same backend",
        ));
    }
    let run = RunContext::of(ctx);
    // Frames need to know which scene is which; only a batch of one keeps its scene in place.
    let mut frames = match setups.as_mut_slice() {
        [one] => one.frames.take().map(|f| (f, one.run.top.index())),
        _ => None,
    };
    let runs: Vec<SptRun> = setups.into_iter().map(|s| s.run).collect();
    let total_um = runs.iter().map(|r| r.config.max_displacement).fold(0.0, f64::max) * 1e6;
    let mut progress = Progress::new("spt", total_um.ceil() as u64);
    guarded(|| {
        let mut here = |mut share: Vec<SptRun>| {
            let count = share.len();
            let mut report = |done: usize, reached: f64| {
                progress.set((reached * 1e6) as u64, || format!("{done}/{count} runs done"));
            };
            let run = &run;
            let mut hook = frames.as_mut().map(|(f, top)| {
                // The upper plate moves along −z: its travel is the progress.
                move |scene: &Scene| f.write_if_due(run, scene, -scene.walls[*top].displacement.z)
            });
            let outcome = solve(
                kind,
                &mut share,
                hook.as_mut().map(|h| h as &mut FrameHook),
                &mut report,
            );
            if let ([one], true) = (share.as_slice(), interrupt::requested()) {
                save_interrupted(run, one)?;
            }
            outcome
        };
        cluster::spread(kind, runs, &mut here).or_script()
    })
}

/// The file a single test stopped by Ctrl-C leaves its samples in.
pub const INTERRUPTED_CURVE: &str = "spt_interrupted.csv";

/// Writes the samples of a single test stopped by Ctrl-C under the output folder, so that the
/// curve so far survives the interruption (a batch is part of a study that resumes instead).
fn save_interrupted(run: &RunContext, spt: &SptRun) -> Result<(), SolverError> {
    let failed = |e: dembpm_solver::output::OutputError| SolverError::Io(e.to_string());
    let mut table = Table::new(&["displacement_m", "force_N", "bottom_force_N", "intact_bonds"]);
    for s in &spt.samples {
        table
            .push(&[s.displacement, s.force, s.bottom_force, s.intact_bonds as f64])
            .map_err(failed)?;
    }
    let file = run.out_dir.join(INTERRUPTED_CURVE);
    table.write(&file).map_err(failed)?;
    run.wrote(&file);
    eprintln!(
        "spt: interrupted after {} samples; the curve so far is in {}",
        spt.samples.len(),
        file.display()
    );
    Ok(())
}

/// Called after every advance of a batch of one, with its scene.
pub type FrameHook<'a> = dyn FnMut(&Scene) -> Result<(), SolverError> + 'a;

/// Runs `runs` to their end on this process's backend of `kind`, one result per run; `report`
/// hears the finished runs and the largest displacement reached.
pub fn solve(
    kind: BackendKind,
    runs: &mut [SptRun],
    mut frames: Option<&mut FrameHook>,
    report: &mut dyn FnMut(usize, f64),
) -> Result<Vec<SptOutcome>, SolverError> {
    backend::with(kind, |backend| {
        let mut advance = |scenes: &mut [Scene], steps: u64| {
            let mut results = backend::advance_each(backend, scenes, steps);
            if let (Some(hook), [scene], [result]) = (frames.as_mut(), &*scenes, results.as_mut_slice()) {
                if result.is_ok() {
                    *result = hook(scene);
                }
            }
            results
        };
        let status = run_batch(runs, &mut advance, report);
        // Stopped runs are not failed ones: the whole batch ends with the interruption.
        interrupt::check()?;
        Ok(runs.iter().zip(status).map(|(r, s)| r.outcome(s)).collect())
    })
}

/// A curve of the samples against the displacement since first contact.
fn samples_curve(samples: &[SptSample], y: impl Fn(&SptSample) -> f64, y_name: &str) -> Dynamic {
    let x = samples.iter().map(|s| s.displacement).collect();
    curve_of(x, samples.iter().map(y).collect(), "displacement_m", y_name)
}

fn result_map(r: &SptResult) -> Map {
    let mut m = Map::new();
    let mut put = |k: &str, v: Dynamic| {
        m.insert(k.into(), v);
    };
    put("curve", samples_curve(&r.samples, |s| s.force, "force_N"));
    put(
        "bottom_curve",
        samples_curve(&r.samples, |s| s.bottom_force, "force_N"),
    );
    put(
        "intact_bonds",
        samples_curve(&r.samples, |s| s.intact_bonds as f64, "intact_bonds"),
    );
    put("breakage_force", r.breakage_force.into());
    put("breakage_displacement", r.breakage_displacement.into());
    put(
        "first_break_displacement",
        r.first_break_displacement.map_or(Dynamic::UNIT, Dynamic::from),
    );
    put("energy", r.energy_to_breakage.into());
    put("inertia_number", r.inertia_number.into());
    put("bonds_broken", (r.bonds_broken as INT).into());
    put("microcracks", (r.microcracks as INT).into());
    put("microcrack_energy", r.microcrack_energy.into());
    put("steps", (r.steps as INT).into());
    put("dt", r.dt.into());
    // The compliance effect's plate mass (rig/spt.rs plate_mass); () without the effect.
    put("plate_mass", r.plate_mass.map_or(Dynamic::UNIT, Dynamic::from));
    let stopped = match r.stopped_by {
        StopReason::MaxDisplacement => "max_displacement",
        StopReason::ForceDrop => "force_drop",
    };
    put("stopped_by", stopped.into());
    put(
        "warnings",
        r.warnings
            .iter()
            .map(|w| Dynamic::from(w.clone()))
            .collect::<Array>()
            .into(),
    );
    m
}

/// A failed run of a batch: its message, and the force curve up to the failure.
fn failure_map(f: &SptFailure) -> Map {
    let mut m = Map::new();
    m.insert("error".into(), f.error.to_string().into());
    m.insert("curve".into(), samples_curve(&f.samples, |s| s.force, "force_N"));
    m
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn run_spt(ctx: NativeCallContext, opts: Map) -> ScriptResult<Map> {
        let setups = vec![setup(&ctx, &opts)?];
        let result = run_all(&ctx, setups)?.pop().expect("one run in, one result out");
        result.map(|r| result_map(&r)).map_err(|f| f.error).or_script()
    }

    #[rhai_fn(return_raw)]
    pub fn run_spt_batch(ctx: NativeCallContext, list: Array) -> ScriptResult<Array> {
        let setups = list
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let opts = v.clone().try_cast::<Map>().ok_or_else(|| {
                    script_error(format!(
                        "spt_batch: run {k} must be an option map, got {}",
                        shown(ctx.engine(), v)
                    ))
                })?;
                setup(&ctx, &opts)
                    .map_err(|e| script_error(format!("spt_batch: run {k}: {}", bare_message(&e))))
            })
            .collect::<ScriptResult<Vec<_>>>()?;
        let results = run_all(&ctx, setups)?;
        Ok(results
            .iter()
            .map(|r| Dynamic::from(r.as_ref().map_or_else(failure_map, result_map)))
            .collect())
    }
}
