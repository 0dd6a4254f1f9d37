//! Multi-particle compression: `run_mpt(opts)` — a bed of agglomerates in a cylinder, settled under
//! gravity and compressed by a punch. `agglomerate` is one agglomerate or a library of them; `bed`
//! names a file that keeps the settled bed for the next compression.

use super::{curve_of, prepare, Frames, SHARED_KEYS};
use crate::api::agglomerate::AgglomerateValue;
use crate::backend;
use crate::context::RunContext;
use crate::errors::{bare_message, guarded, script_error, OrScript, ScriptResult};
use crate::options::OptionMap;
use crate::progress::Progress;
use dembpm_solver::agglomerate::Agglomerate;
use dembpm_solver::checkpoint;
use dembpm_solver::rig::mpt::{MptBed, MptConfig, MptRun, MptSample};
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use rhai::plugin::*;
use rhai::{Map, INT};
use std::cell::RefCell;
use std::path::Path;
use std::time::{Duration, Instant};

const OWN_KEYS: [&str; 16] = [
    "wall_material",
    "count",
    "cylinder_diameter",
    "speed",
    "max_strain",
    "sample_strain",
    "dt_safety",
    "placement_gap",
    "settle_damping",
    "settle_energy",
    "settle_time",
    "settle_density_scale",
    "density_scale",
    "checkpoint",
    "checkpoint_every",
    "bed",
];

/// Wall time between two checkpoints of a compression unless `checkpoint_every` or
/// `--checkpoint-every` say otherwise.
const CHECKPOINT_EVERY_S: f64 = 600.0;

fn config(o: &OptionMap, seed: u64) -> ScriptResult<MptConfig> {
    let d = MptConfig::default();
    let count = o.count_or("count", d.count as u64)?;
    Ok(MptConfig {
        count: usize::try_from(count).unwrap_or(usize::MAX),
        cylinder_diameter: o.number_or("cylinder_diameter", d.cylinder_diameter)?,
        speed: o.number_or("speed", d.speed)?,
        max_strain: o.number_or("max_strain", d.max_strain)?,
        sample_strain: o.number_or("sample_strain", d.sample_strain)?,
        dt_safety: o.number_or("dt_safety", d.dt_safety)?,
        placement_gap: o.non_negative_or("placement_gap", d.placement_gap)?,
        settle_damping: o.non_negative_or("settle_damping", d.settle_damping)?,
        settle_energy: o.non_negative_or("settle_energy", d.settle_energy)?,
        settle_time: o.number_or("settle_time", d.settle_time)?,
        settle_density_scale: o.number_or("settle_density_scale", d.settle_density_scale)?,
        density_scale: o.number_or("density_scale", d.density_scale)?,
        seed,
    })
}

/// A curve of the samples against the strain.
fn samples_curve(run: &MptRun, y: impl Fn(&MptSample) -> f64, y_name: &str) -> Dynamic {
    let x = run.samples.iter().map(|s| s.strain).collect();
    curve_of(x, run.samples.iter().map(y).collect(), "strain", y_name)
}

fn result_map(run: &MptRun) -> Map {
    let mut m = Map::new();
    let mut put = |k: &str, v: Dynamic| {
        m.insert(k.into(), v);
    };
    put("curve", samples_curve(run, |s| s.stress, "stress_Pa"));
    put("punch_force", samples_curve(run, |s| s.punch_force, "force_N"));
    put("bottom_force", samples_curve(run, |s| s.bottom_force, "force_N"));
    put("wall_force", samples_curve(run, |s| s.wall_force, "force_N"));
    put("punch_work", samples_curve(run, |s| s.punch_work, "energy_J"));
    put(
        "microcrack_energy",
        samples_curve(run, |s| s.microcrack_energy, "energy_J"),
    );
    put(
        "broken_bonds",
        samples_curve(run, |s| s.broken_bonds as f64, "broken_bonds"),
    );
    // Only where the punch carries load: the number is undefined without a stress.
    let loaded: Vec<&MptSample> = run
        .samples
        .iter()
        .filter(|s| s.inertia_number.is_finite())
        .collect();
    put(
        "inertia_number",
        curve_of(
            loaded.iter().map(|s| s.strain).collect(),
            loaded.iter().map(|s| s.inertia_number).collect(),
            "strain",
            "inertia_number",
        ),
    );
    put("max_inertia_number", run.loaded_inertia_number().into());
    put(
        "warnings",
        Dynamic::from_array(run.warnings().into_iter().map(Dynamic::from).collect()),
    );
    put("bed_height", run.bed_height.into());
    put("particles", (run.scene.particles.len() as INT).into());
    put("bonds", (run.scene.bonds.len() as INT).into());
    put("steps", (run.scene.steps as INT).into());
    put("dt", run.scene.options.dt.unwrap_or(f64::NAN).into());
    let settling = run.settling();
    put("settle_time", settling.time.into());
    put("settle_energy", settling.energy.into());
    put("settled", settling.converged.into());
    m
}

/// `agglomerate` as given: one agglomerate, or a library (an array of them, each placed copy drawing
/// a member). Returns the options with the first member in the library's place, which is what the
/// shared `prepare` reads, and the members (none for a single agglomerate).
fn split_library(opts: &Map) -> ScriptResult<(Map, Vec<AgglomerateValue>)> {
    let Some(array) = opts
        .get("agglomerate")
        .and_then(|v| v.read_lock::<rhai::Array>().map(|a| a.clone()))
    else {
        return Ok((opts.clone(), Vec::new()));
    };
    let members = array
        .into_iter()
        .enumerate()
        .map(|(k, v)| {
            let name = v.type_name().to_string();
            v.try_cast::<AgglomerateValue>().ok_or_else(|| {
                script_error(format!(
                    "mpt: `agglomerate`[{k}] must be an agglomerate, got {name}"
                ))
            })
        })
        .collect::<ScriptResult<Vec<_>>>()?;
    let Some(first) = members.first() else {
        return Err(script_error(
            "mpt: `agglomerate` is an empty library: give one agglomerate or an array of them",
        ));
    };
    let mut opts = opts.clone();
    opts.insert("agglomerate".into(), Dynamic::from(first.clone()));
    Ok((opts, members))
}

/// The library's geometries, each with the size spread of the run's effects; every member must
/// map to the first member's materials and bonds, since a bed has one set of them.
fn library_geometry(
    members: Vec<AgglomerateValue>,
    first: &AgglomerateValue,
    cv: Option<f64>,
) -> ScriptResult<Vec<Agglomerate>> {
    let want = first.assignment()?;
    members
        .into_iter()
        .enumerate()
        .map(|(k, m)| {
            let m = match (k, cv) {
                // The rig's preparation made member 0 with the spread already: `first` is it.
                (0, _) => first.clone(),
                (_, Some(cv)) => m
                    .with_size_cv(cv)
                    .map_err(|e| script_error(format!("mpt: `agglomerate`[{k}]: {}", bare_message(&e))))?,
                (_, None) => m,
            };
            if m.assignment()? != want {
                return Err(script_error(format!(
                    "mpt: `agglomerate`[{k}] has other materials, bond models or bond diameter ratio than `agglomerate`[0]: the members of a library must share them"
                )));
            }
            Ok((*m.geometry).clone())
        })
        .collect()
}

/// The settled bed a `bed` file holds, if it was made from the same placed bed and settings.
fn saved_bed(path: &Path, fingerprint: &str) -> Result<MptBed, SolverError> {
    let (header, bed): (_, MptBed) = checkpoint::read(path, "mpt-bed")?;
    if header.fingerprint != fingerprint || bed.settling.is_none() {
        return Err(SolverError::invalid(
            "bed",
            path.display(),
            "holds a bed of other agglomerates or settings; remove it or choose another file",
        ));
    }
    eprintln!("mpt: the settled bed of {}", path.display());
    Ok(bed)
}

/// The compression a checkpoint holds, if it was made by a test of the same settings.
fn resumed(path: &Path, fingerprint: &str) -> Result<MptRun, SolverError> {
    let (header, run): (_, MptRun) = checkpoint::read(path, "mpt")?;
    if header.fingerprint != fingerprint {
        return Err(SolverError::invalid(
            "checkpoint",
            path.display(),
            "was written by a test with other settings or another bed; remove it or choose another file",
        ));
    }
    eprintln!(
        "mpt: going on from {} at strain {:.4} ({} samples)",
        path.display(),
        run.strain(),
        run.samples.len()
    );
    Ok(run)
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn run_mpt(ctx: NativeCallContext, opts: Map) -> ScriptResult<Map> {
        let known: Vec<&str> = SHARED_KEYS.iter().chain(&OWN_KEYS).copied().collect();
        let (opts, members) = split_library(&opts)?;
        let o = OptionMap::new(ctx.engine(), "mpt", &opts, &known)?;
        let p = prepare(&ctx, "mpt", &o, "wall_material")?;
        let config = config(&o, p.state.scene.options.seed)?;
        let cv = p
            .state
            .scene
            .effects
            .size_spread
            .map(|_| p.state.scene.effects.size_cv());
        let library = match members.is_empty() {
            true => vec![(*p.agglomerate.geometry).clone()],
            false => library_geometry(members, &p.agglomerate, cv)?,
        };
        let mut frames = Frames::read(&o, config.max_strain / 8.0)?;
        let run_ctx = RunContext::of(&ctx);
        let saved = match o.text_opt("checkpoint")? {
            Some(path) => Some(run_ctx.write_path("mpt", &path)?),
            None => None,
        };
        let bed_file = match o.text_opt("bed")? {
            Some(path) => Some(run_ctx.write_path("mpt", &path)?),
            None => None,
        };
        let default_every = run_ctx
            .checkpoint_every
            .get()
            .copied()
            .unwrap_or(CHECKPOINT_EVERY_S);
        let every = o.non_negative_or("checkpoint_every", default_every)?;
        let every = Duration::try_from_secs_f64(every).unwrap_or(Duration::MAX);
        let mut progress = Progress::new("mpt", 1000);
        let kind = p.state.backend;
        let work = |b: &mut dyn dembpm_solver::backend::Backend| -> Result<MptRun, SolverError> {
            // Settling, compressing and checkpointing take turns with the backend.
            let b = RefCell::new(b);
            let mut settle = |scene: &mut Scene, steps: u64| {
                let done = backend::advance_lean(*b.borrow_mut(), scene, steps);
                progress.set(0, || format!("settling, t = {:.2e} s", scene.time));
                done
            };
            let members: Vec<&Agglomerate> = library.iter().collect();
            let mut bed = MptBed::place(p.state.scene, &members, &p.materials, p.wall, &config)?;
            // The placed bed and the settings decide the whole run: a checkpoint of another is
            // refused. The settled bed depends on the settings of settling only. The placed
            // scene (gigabytes at full scale) is serialized for its hash once.
            let placed = checkpoint::fingerprint(&bed.scene);
            let fingerprint = checkpoint::fingerprint(&(&placed, &config));
            let bed_fingerprint = checkpoint::fingerprint(&(&placed, &config.bed_settings()));
            let mut run = match (&saved, &bed_file) {
                (Some(path), _) if path.exists() => {
                    // A full-scale bed takes gigabytes: gone before the checkpoint's copy comes.
                    drop(bed);
                    let run = resumed(path, &fingerprint)?;
                    if let Some(f) = frames.as_mut() {
                        f.resume(&run_ctx, run.scene.time)?;
                    }
                    run
                }
                (_, Some(path)) if path.exists() => {
                    drop(bed);
                    MptRun::compress(saved_bed(path, &bed_fingerprint)?, config)?
                }
                _ => {
                    let mut sync = |scene: &mut Scene| b.borrow_mut().sync(scene);
                    let settling = bed.settle(&config, &mut settle, &mut sync)?;
                    eprintln!(
                        "mpt: the bed settled for {:.3e} s of simulated time, {:.2e} J per agglomerate at the end",
                        settling.time, settling.energy
                    );
                    if let Some(path) = &bed_file {
                        checkpoint::write(path, "mpt-bed", &bed_fingerprint, &bed)?;
                        run_ctx.wrote(path);
                    }
                    MptRun::compress(bed, config)?
                }
            };
            let (punch, bed) = (run.punch.index(), run.bed_height);
            // Between frames and checkpoints a GPU reads back only what a sample needs, and while
            // the bed settles only its kinetic energy.
            let mut compress = |scene: &mut Scene, steps: u64| {
                let mut b = b.borrow_mut();
                backend::advance_lean(*b, scene, steps)?;
                // The punch moves along −z; its travel over the bed height is the strain.
                let strain = -scene.walls[punch].displacement.z / bed;
                match frames.as_mut() {
                    Some(f) if f.due(strain) => {
                        b.sync(scene)?;
                        f.write_if_due(&run_ctx, scene, strain)
                    }
                    _ => Ok(()),
                }
            };
            let mut report =
                |fraction: f64| progress.set((fraction * 1000.0) as u64, || "compressing".into());
            let mut last = Instant::now();
            let mut after_sample = |run: &mut MptRun| match &saved {
                Some(path) if last.elapsed() >= every || run.finished() => {
                    b.borrow_mut().sync(&mut run.scene)?;
                    checkpoint::write(path, "mpt", &fingerprint, &*run)?;
                    run_ctx.wrote(path);
                    last = Instant::now();
                    Ok(())
                }
                _ => Ok(()),
            };
            run.run(&mut compress, &mut report, &mut after_sample)?;
            b.borrow_mut().sync(&mut run.scene)?;
            Ok(run)
        };
        let run = guarded(|| backend::with(kind, work).or_script())?;
        Ok(result_map(&run))
    }
}
