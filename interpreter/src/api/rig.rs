//! The single-particle compression rig of the solver: `run_spt(opts)` and `run_spt_batch([opts])`
//! (the shared library's `rigs::spt` and `rigs::spt_batch` wrap them).
//!
//! A batch is one call into the solver's `run_batch`, which advances all its runs sample by sample
//! through one backend call per interval: on the CPU the scenes of a batch advance in parallel.

use super::agglomerate::{scene_materials, AgglomerateValue};
use super::material::MaterialValue;
use super::scene::{read_interaction, SceneRef, SceneState};
use crate::backend::{self, BackendKind};
use crate::context::RunContext;
use crate::curve::Curve;
use crate::errors::{guarded, script_error, OrScript, ScriptResult};
use crate::frames;
use crate::options::{shown, OptionMap};
use crate::progress::Progress;
use dembpm_solver::rig::spt::{run_batch, SptConfig, SptResult, SptRun, StopReason};
use dembpm_solver::scene::{MaterialId, Scene};
use dembpm_solver::SolverError;
use rhai::plugin::*;
use rhai::{Array, Map, INT};
use std::path::PathBuf;

const KNOWN: [&str; 15] = [
    "agglomerate",
    "plate_material",
    "scene",
    "contact",
    "speed",
    "max_displacement",
    "stop_fraction",
    "sample_spacing",
    "dt_safety",
    "initial_gap",
    "density_scale",
    "seed",
    "backend",
    "vtk",
    "vtk_every",
];

/// VTK frames of a run: the path stem of the series and the plate travel between frames.
struct Frames {
    stem: PathBuf,
    every: f64,
    next: f64,
}

struct Setup {
    run: SptRun,
    backend: BackendKind,
    frames: Option<Frames>,
}

/// The base scene: a copy of the given one (materials, interactions, options), or an empty one.
fn base(ctx: &NativeCallContext, o: &OptionMap) -> ScriptResult<SceneState> {
    let Some(given) = o.object_opt::<SceneRef>("scene", "a scene")? else {
        return Ok(SceneState { scene: Scene::new(), backend: RunContext::of(ctx).backend });
    };
    let st = given.read();
    if !st.scene.particles.is_empty() || !st.scene.walls.is_empty() {
        return Err(script_error(
            "spt: the base `scene` must hold only materials, interactions and options (it has particles or walls)",
        ));
    }
    Ok(SceneState { scene: st.scene.clone(), backend: st.backend })
}

/// Sets `contact` for every pair of the rig's materials that has no interaction yet.
fn fill_contacts(ctx: &NativeCallContext, o: &OptionMap, scene: &mut Scene, ids: &[MaterialId]) -> ScriptResult<()> {
    let Some(map) = o.map_opt("contact")? else { return Ok(()) };
    let contact = read_interaction(ctx.engine(), "spt contact", &map)?;
    for &a in ids {
        for &b in ids {
            if scene.interactions.get(a, b).is_none() {
                scene.set_interaction(a, b, contact).or_script()?;
            }
        }
    }
    Ok(())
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
    })
}

fn setup(ctx: &NativeCallContext, opts: &Map) -> ScriptResult<Setup> {
    let o = OptionMap::new(ctx.engine(), "spt", opts, &KNOWN)?;
    let agg = o.object::<AgglomerateValue>("agglomerate", "an agglomerate")?;
    let plate = o.object::<MaterialValue>("plate_material", "a material")?;
    let mut st = base(ctx, &o)?;
    if let Some(name) = o.text_opt("backend")? {
        st.backend = BackendKind::parse(&name).or_script()?;
    }
    st.scene.options.seed = o.count_or("seed", st.scene.options.seed)?;
    RunContext::of(ctx).used_seed(st.scene.options.seed);
    let materials = scene_materials(&mut st, agg.assignment()?)?;
    let plate = st.material_id(&plate.0)?;
    fill_contacts(ctx, &o, &mut st.scene, &[materials.core, materials.coating, plate])?;
    let config = config(&o)?;
    let every = o.positive_or("vtk_every", config.max_displacement / 8.0)?;
    let frames = o.text_opt("vtk")?.map(|stem| Frames { stem: stem.into(), every, next: 0.0 });
    let run = SptRun::new(st.scene, &agg.geometry, &materials, plate, config).or_script()?;
    Ok(Setup { run, backend: st.backend, frames })
}

/// Plate travel of a run's scene: the upper plate moves along −z.
fn travel(scene: &Scene, top: usize) -> f64 {
    -scene.walls[top].displacement.z
}

/// Writes a frame whenever the plate has travelled past the next frame position.
fn frame_if_due(run: &RunContext, f: &mut Frames, scene: &Scene, top: usize) -> Result<(), SolverError> {
    if travel(scene, top) < f.next {
        return Ok(());
    }
    f.next += f.every;
    run.vtk_frame(&f.stem, |series| frames::write(series, scene)).map_err(SolverError::Io)
}

fn run_all(ctx: &NativeCallContext, mut setups: Vec<Setup>) -> ScriptResult<Vec<Result<SptResult, SolverError>>> {
    let kind = setups.first().map_or(RunContext::of(ctx).backend, |s| s.backend);
    if setups.iter().any(|s| s.backend != kind) {
        return Err(script_error("spt_batch: all runs of a batch must use the same backend"));
    }
    let backend = backend::select(kind).or_script()?;
    let run = RunContext::of(ctx);
    // Frames need to know which scene is which; only a batch of one keeps its scene in place.
    let mut frames = match setups.as_mut_slice() {
        [one] => one.frames.take().map(|f| (f, one.run.top.index())),
        _ => None,
    };
    let mut runs: Vec<SptRun> = setups.into_iter().map(|s| s.run).collect();
    let count = runs.len();
    let total_um = runs.iter().map(|r| r.config.max_displacement).fold(0.0, f64::max) * 1e6;
    let mut progress = Progress::new("spt", total_um.ceil() as u64);
    let status = guarded(|| {
        let mut advance = |scenes: &mut [Scene], steps: u64| {
            let mut results = backend.advance_batch(scenes, steps);
            if let (Some((f, top)), [scene], [result]) = (frames.as_mut(), &*scenes, results.as_mut_slice()) {
                if result.is_ok() {
                    *result = frame_if_due(&run, f, scene, *top);
                }
            }
            results
        };
        let mut report = |done: usize, reached: f64| {
            progress.set((reached * 1e6) as u64, || format!("{done}/{count} runs done"));
        };
        Ok(run_batch(&mut runs, &mut advance, &mut report))
    })?;
    Ok(runs.iter().zip(status).map(|(r, s)| s.map(|()| r.result())).collect())
}

fn curve_of(result: &SptResult, y: impl Fn(&dembpm_solver::rig::spt::SptSample) -> f64, y_name: &str) -> Dynamic {
    let x = result.samples.iter().map(|s| s.displacement).collect();
    let y = result.samples.iter().map(y).collect();
    // An SPT stopped before first contact has no samples; an empty curve cannot exist.
    Curve::named(x, y, "displacement_m", y_name).map_or(Dynamic::UNIT, Dynamic::from)
}

fn result_map(r: &SptResult) -> Map {
    let mut m = Map::new();
    let mut put = |k: &str, v: Dynamic| {
        m.insert(k.into(), v);
    };
    put("curve", curve_of(r, |s| s.force, "force_N"));
    put("bottom_curve", curve_of(r, |s| s.bottom_force, "force_N"));
    put("intact_bonds", curve_of(r, |s| s.intact_bonds as f64, "intact_bonds"));
    put("breakage_force", r.breakage_force.into());
    put("breakage_displacement", r.breakage_displacement.into());
    put("first_break_displacement", r.first_break_displacement.map_or(Dynamic::UNIT, Dynamic::from));
    put("energy", r.energy_to_breakage.into());
    put("inertia_number", r.inertia_number.into());
    put("bonds_broken", (r.bonds_broken as INT).into());
    put("microcracks", (r.microcracks as INT).into());
    put("microcrack_energy", r.microcrack_energy.into());
    put("steps", (r.steps as INT).into());
    put("dt", r.dt.into());
    let stopped = match r.stopped_by {
        StopReason::MaxDisplacement => "max_displacement",
        StopReason::ForceDrop => "force_drop",
    };
    put("stopped_by", stopped.into());
    put("warnings", r.warnings.iter().map(|w| Dynamic::from(w.clone())).collect::<Array>().into());
    m
}

fn error_map(e: &SolverError) -> Map {
    let mut m = Map::new();
    m.insert("error".into(), e.to_string().into());
    m
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn run_spt(ctx: NativeCallContext, opts: Map) -> ScriptResult<Map> {
        let setups = vec![setup(&ctx, &opts)?];
        let result = run_all(&ctx, setups)?.pop().expect("one run in, one result out");
        result.map(|r| result_map(&r)).or_script()
    }

    #[rhai_fn(return_raw)]
    pub fn run_spt_batch(ctx: NativeCallContext, list: Array) -> ScriptResult<Array> {
        let setups = list
            .iter()
            .enumerate()
            .map(|(k, v)| {
                let opts = v.clone().try_cast::<Map>().ok_or_else(|| {
                    script_error(format!("spt_batch: run {k} must be an option map, got {}", shown(ctx.engine(), v)))
                })?;
                setup(&ctx, &opts).map_err(|e| script_error(format!("spt_batch: run {k}: {}", bare(&e))))
            })
            .collect::<ScriptResult<Vec<_>>>()?;
        let results = run_all(&ctx, setups)?;
        Ok(results.iter().map(|r| Dynamic::from(r.as_ref().map_or_else(error_map, result_map))).collect())
    }
}

/// A binding error's text without Rhai's decoration, to prefix it with the batch index.
fn bare(e: &rhai::EvalAltResult) -> String {
    match e {
        rhai::EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        other => other.to_string(),
    }
}
