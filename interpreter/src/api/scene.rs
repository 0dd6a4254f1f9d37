//! `scene(#{ backend, seed, ... })`: a simulation. Scripts hold it through [`SceneRef`], a shared
//! handle, so that particle, wall and bond handles taken from it read and write the same scene.

use super::effects::read_effects;
use super::material::MaterialValue;
use super::vec3::Vec3;
use super::{agglomerate, bond, particle, wall};
use crate::backend::{self, BackendKind};
use crate::context::RunContext;
use crate::errors::{guarded, script_error, OrScript, ScriptResult};
use crate::frames;
use crate::options::OptionMap;
use crate::progress::Progress;
use dembpm_solver::checkpoint;
use dembpm_solver::effects::Effects;
use dembpm_solver::error::{in_range, positive};
use dembpm_solver::model::timestep;
use dembpm_solver::scene::{BondModel, BondModelId, Interaction, Material, MaterialId, Scene};
use rhai::plugin::*;
use rhai::{CustomType, Map, TypeBuilder, INT};
use std::path::Path;
use std::sync::{Arc, RwLock, RwLockReadGuard, RwLockWriteGuard};

pub struct SceneState {
    pub scene: Scene,
    pub backend: BackendKind,
}

impl SceneState {
    /// The scene's id of material `m`, adding it on first use. Two different materials under one
    /// name would silently replace each other in the solver's table, so that is refused.
    pub fn material_id(&mut self, m: &Material) -> ScriptResult<MaterialId> {
        if let Some(id) = self.scene.material_id(&m.name) {
            if &self.scene.materials[id.index()] != m {
                return Err(script_error(format!(
                    "material `{}` is already in this scene with other properties: give the new one another name",
                    m.name
                )));
            }
            return Ok(id);
        }
        Ok(self.scene.add_material(m.clone()))
    }

    /// The scene's id of bond model `m`, adding it on first use.
    pub fn bond_model_id(&mut self, m: &BondModel) -> BondModelId {
        match self.scene.bond_models.iter().position(|x| x == m) {
            Some(k) => BondModelId(k as u32),
            None => self.scene.add_bond_model(*m),
        }
    }
}

#[derive(Clone)]
pub struct SceneRef(Arc<RwLock<SceneState>>);

impl SceneRef {
    pub fn new(state: SceneState) -> Self {
        SceneRef(Arc::new(RwLock::new(state)))
    }

    // A panic caught inside a solver call leaves the lock poisoned; the scene data are still
    // there and the user was told, so later calls go on using them.
    pub fn read(&self) -> RwLockReadGuard<'_, SceneState> {
        self.0.read().unwrap_or_else(|e| e.into_inner())
    }

    pub fn write(&self) -> RwLockWriteGuard<'_, SceneState> {
        self.0.write().unwrap_or_else(|e| e.into_inner())
    }
}

fn text(s: &mut SceneRef) -> String {
    let st = s.read();
    let sc = &st.scene;
    format!(
        "scene({} particles, {} bonds, {} walls, t = {} s)",
        sc.particles.len(),
        sc.bonds.len(),
        sc.walls.len(),
        sc.time
    )
}

/// Reads `#{ restitution, sliding_friction, rolling_friction, yield_pressure }`; rigs read their
/// `contact` with it.
pub fn read_interaction(engine: &rhai::Engine, what: &str, opts: &Map) -> ScriptResult<Interaction> {
    let known = [
        "restitution",
        "sliding_friction",
        "rolling_friction",
        "yield_pressure",
    ];
    let o = OptionMap::new(engine, what, opts, &known)?;
    let restitution = o.number("restitution")?;
    let sliding = o.number("sliding_friction")?;
    let (rolling, yield_pressure) = (
        o.number_or("rolling_friction", 0.0)?,
        o.number_or("yield_pressure", 0.0)?,
    );
    Interaction::new(restitution, sliding, rolling)
        .and_then(|i| i.with_yield_pressure(yield_pressure))
        .or_script()
}

fn interaction(
    ctx: NativeCallContext,
    s: &mut SceneRef,
    a: MaterialValue,
    b: MaterialValue,
    opts: Map,
) -> ScriptResult<()> {
    let inter = read_interaction(ctx.engine(), "interaction", &opts)?;
    let mut st = s.write();
    let (a, b) = (st.material_id(&a.0)?, st.material_id(&b.0)?);
    st.scene.set_interaction(a, b, inter).or_script()
}

/// Particle-steps per solver call at most: a fraction of a second to a few seconds of work, so
/// that Ctrl-C, which is heard between calls, stops a long `step` soon.
const CALL_PARTICLE_STEPS: u64 = 250_000;

/// Steps per solver call for a scene of `particles`: long runs are cut into about a hundred calls
/// so that the progress bar moves, and into calls of at most CALL_PARTICLE_STEPS, but never into
/// calls so short (under 1000 steps) that the per-call checks would show.
fn chunk(steps: u64, particles: usize) -> u64 {
    let bounded = CALL_PARTICLE_STEPS / (particles.max(1) as u64);
    (steps / 100).min(bounded).max(1000)
}

fn step(s: &mut SceneRef, n: INT) -> ScriptResult<()> {
    let steps =
        u64::try_from(n).map_err(|_| script_error(format!("step: the step count must be >= 0, got {n}")))?;
    let mut st = s.write();
    if !st.scene.started {
        // A scene built by hand gets its effects when it starts (rigs apply them themselves).
        Effects::apply(&mut st.scene).or_script()?;
    }
    let mut progress = Progress::new("step", steps);
    let mut done = 0;
    while done < steps {
        let k = chunk(steps, st.scene.particles.len()).min(steps - done);
        let kind = st.backend;
        guarded(|| backend::with(kind, |b| backend::advance(b, &mut st.scene, k)).or_script())?;
        done += k;
        progress.set(done, String::new);
    }
    Ok(())
}

fn dt_report(s: &mut SceneRef) -> Map {
    let r = timestep::advise(&s.read().scene);
    let mut m = Map::new();
    m.insert("rayleigh".into(), r.rayleigh.into());
    m.insert("bond".into(), r.bond.map_or(Dynamic::UNIT, Dynamic::from));
    m.insert(
        "bond_damping".into(),
        r.bond_damping.map_or(Dynamic::UNIT, Dynamic::from),
    );
    m.insert("hertz".into(), r.hertz.map_or(Dynamic::UNIT, Dynamic::from));
    m.insert("critical".into(), r.critical.into());
    m.insert("limiting".into(), r.limiting.into());
    m
}

fn save_vtk(ctx: NativeCallContext, s: &mut SceneRef, path: &str) -> ScriptResult<()> {
    let st = s.read();
    RunContext::of(&ctx)
        .vtk_frame(Path::new(path), |series| frames::write(series, &st.scene))
        .map_err(script_error)
}

/// What a scene checkpoint holds: the scene and the backend it runs on, so that the continuation
/// runs where the original did.
#[derive(serde::Serialize, serde::Deserialize)]
struct SceneCheckpoint {
    scene: Scene,
    backend: BackendKind,
}

fn save_checkpoint(ctx: NativeCallContext, s: &mut SceneRef, path: &str) -> ScriptResult<()> {
    let run = RunContext::of(&ctx);
    let file = run.write_path("save_checkpoint", path)?;
    let st = s.read();
    let saved = SceneCheckpoint {
        scene: st.scene.clone(),
        backend: st.backend,
    };
    checkpoint::write(&file, "scene", "", &saved)
        .map_err(|e| script_error(format!("save_checkpoint: {e}")))?;
    run.wrote(&file);
    Ok(())
}

fn set_dt(s: &mut SceneRef, dt: f64) -> ScriptResult<()> {
    s.write().scene.options.dt = Some(positive("dt", dt).or_script()?);
    Ok(())
}

fn set_local_damping(s: &mut SceneRef, alpha: f64) -> ScriptResult<()> {
    s.write().scene.options.local_damping = in_range("local_damping", alpha, 0.0, 1.0).or_script()?;
    Ok(())
}

impl CustomType for SceneRef {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("scene")
            .on_print(text)
            .on_debug(text)
            .with_fn("interaction", interaction)
            .with_fn("add_sphere", particle::add_sphere)
            .with_fn("particle", particle::particle)
            .with_fn("add_plate", wall::add_plate)
            .with_fn("add_cylinder", wall::add_cylinder)
            .with_fn("add_bond", bond::add_bond)
            .with_fn("bond", bond::bond)
            .with_fn("intact_bonds", bond::intact_bonds)
            .with_fn("break_log", bond::break_log)
            .with_fn("add_agglomerate", agglomerate::add_agglomerate)
            .with_fn("critical_dt", |s: &mut SceneRef| {
                timestep::advise(&s.read().scene).critical
            })
            .with_fn("dt_report", dt_report)
            .with_fn("step", step)
            .with_fn("save_vtk", save_vtk)
            .with_fn("save_checkpoint", save_checkpoint)
            .with_get_set("dt", |s: &mut SceneRef| s.read().scene.dt().or_script(), set_dt)
            .with_get_set(
                "gravity",
                |s: &mut SceneRef| Vec3(s.read().scene.options.gravity),
                |s: &mut SceneRef, g: Vec3| s.write().scene.options.gravity = g.0,
            )
            .with_get_set(
                "local_damping",
                |s: &mut SceneRef| s.read().scene.options.local_damping,
                set_local_damping,
            )
            .with_get("time", |s: &mut SceneRef| s.read().scene.time)
            .with_get("steps", |s: &mut SceneRef| s.read().scene.steps as INT)
            .with_get("particle_count", |s: &mut SceneRef| {
                s.read().scene.particles.len() as INT
            })
            .with_get("bond_count", |s: &mut SceneRef| s.read().scene.bonds.len() as INT)
            .with_get("microcracks", |s: &mut SceneRef| {
                s.read().scene.bonds.microcracks as INT
            })
            .with_get("kinetic_energy", |s: &mut SceneRef| {
                s.read().scene.particles.kinetic_energy()
            })
            .with_get("seed", |s: &mut SceneRef| s.read().scene.options.seed as INT)
            .with_get("backend", |s: &mut SceneRef| -> ScriptResult<String> {
                backend::with(s.read().backend, |b| Ok(b.name())).or_script()
            });
    }
}

/// Reads `scene(#{...})` options into a scene state; also used by rigs that take a base scene.
pub fn new_scene(ctx: &NativeCallContext, opts: &Map) -> ScriptResult<SceneState> {
    let known = [
        "backend",
        "seed",
        "bonded_contact",
        "attractive_normal",
        "skin",
        "effects",
    ];
    let o = OptionMap::new(ctx.engine(), "scene", opts, &known)?;
    let run = RunContext::of(ctx);
    let backend = match o.text_opt("backend")? {
        Some(name) => name.parse::<BackendKind>().or_script()?,
        None => run.backend,
    };
    // Opened now, so that an unavailable backend is reported where the scene is made.
    backend::with(backend, |_| Ok(())).or_script()?;
    let mut scene = Scene::new();
    scene.options.seed = o.count_or("seed", 0)?;
    scene.options.bonded_contact = o.flag_or("bonded_contact", scene.options.bonded_contact)?;
    scene.options.attractive_normal = o.flag_or("attractive_normal", scene.options.attractive_normal)?;
    scene.options.skin = o.positive_opt("skin")?;
    if let Some(map) = o.map_opt("effects")? {
        scene.effects = read_effects(ctx.engine(), "scene", &map)?;
    }
    run.used_seed(scene.options.seed);
    Ok(SceneState { scene, backend })
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(name = "scene", return_raw)]
    pub fn scene_with(ctx: NativeCallContext, opts: Map) -> ScriptResult<SceneRef> {
        new_scene(&ctx, &opts).map(SceneRef::new)
    }

    #[rhai_fn(return_raw)]
    pub fn scene(ctx: NativeCallContext) -> ScriptResult<SceneRef> {
        new_scene(&ctx, &Map::new()).map(SceneRef::new)
    }

    /// The scene a `save_checkpoint` wrote, on the backend it ran on: stepping it goes on exactly
    /// as the saved scene would have.
    #[rhai_fn(return_raw)]
    pub fn load_checkpoint(ctx: NativeCallContext, path: &str) -> ScriptResult<SceneRef> {
        let (_, saved): (_, SceneCheckpoint) = checkpoint::read(Path::new(path), "scene")
            .map_err(|e| script_error(format!("load_checkpoint: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        backend::with(saved.backend, |_| Ok(())).or_script()?;
        Ok(SceneRef::new(SceneState {
            scene: saved.scene,
            backend: saved.backend,
        }))
    }
}
