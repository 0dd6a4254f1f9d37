//! The test rigs of the solver: single-particle compression (`run_spt`, `run_spt_batch`) and
//! multi-particle compression (`run_mpt`); the library module `rigs` wraps them. This file holds
//! what both read the same way: the agglomerate and wall material, the base scene, contacts,
//! backend, seed and VTK frames.

pub mod mpt;
pub mod spt;

use super::agglomerate::{scene_materials, AgglomerateValue};
use super::effects::{effects_json, read_effects};
use super::material::MaterialValue;
use super::scene::{read_interaction, SceneRef, SceneState};
use crate::backend::BackendKind;
use crate::context::RunContext;
use crate::curve::Curve;
use crate::errors::{bare_message, script_error, OrScript, ScriptResult};
use crate::frames;
use crate::options::OptionMap;
use dembpm_solver::rig::place::AgglomerateMaterials;
use dembpm_solver::scene::{MaterialId, Scene};
use dembpm_solver::SolverError;
use rhai::{Dynamic, NativeCallContext};
use std::path::PathBuf;

/// Keys every rig reads (besides its wall material and its own settings).
pub const SHARED_KEYS: [&str; 8] = [
    "agglomerate",
    "effects",
    "scene",
    "contact",
    "seed",
    "backend",
    "vtk",
    "vtk_every",
];

/// A rig's scene before the rig adds its walls: materials, interactions, options, and the ids
/// the agglomerate and the walls map to.
pub struct Prepared {
    pub state: SceneState,
    pub agglomerate: AgglomerateValue,
    pub materials: AgglomerateMaterials,
    pub wall: MaterialId,
}

/// The base scene: a copy of the given one (materials, interactions, options), or an empty one.
fn base(ctx: &NativeCallContext, what: &str, o: &OptionMap) -> ScriptResult<SceneState> {
    let Some(given) = o.object_opt::<SceneRef>("scene", "a scene")? else {
        return Ok(SceneState {
            scene: Scene::new(),
            backend: RunContext::of(ctx).backend,
        });
    };
    let st = given.read();
    if !st.scene.particles.is_empty() || !st.scene.walls.is_empty() {
        return Err(script_error(format!(
            "{what}: the base `scene` must hold only materials, interactions and options (it has particles or walls)"
        )));
    }
    Ok(SceneState {
        scene: st.scene.clone(),
        backend: st.backend,
    })
}

/// Sets `contact` for every pair of the rig's materials that has no interaction yet.
fn fill_contacts(what: &str, o: &OptionMap, scene: &mut Scene, ids: &[MaterialId]) -> ScriptResult<()> {
    let Some(map) = o.map_opt("contact")? else {
        return Ok(());
    };
    let contact = read_interaction(o.engine(), &format!("{what} contact"), &map)?;
    for &a in ids {
        for &b in ids {
            if scene.interactions.get(a, b).is_none() {
                scene.set_interaction(a, b, contact).or_script()?;
            }
        }
    }
    Ok(())
}

/// Reads the shared keys and the wall material under `wall_key`.
pub fn prepare(ctx: &NativeCallContext, what: &str, o: &OptionMap, wall_key: &str) -> ScriptResult<Prepared> {
    let mut agglomerate = o.object::<AgglomerateValue>("agglomerate", "an agglomerate")?;
    let wall = o.object::<MaterialValue>(wall_key, "a material")?;
    let mut state = base(ctx, what, o)?;
    if let Some(name) = o.text_opt("backend")? {
        state.backend = name.parse::<BackendKind>().or_script()?;
    }
    state.scene.options.seed = o.count_or("seed", state.scene.options.seed)?;
    RunContext::of(ctx).used_seed(state.scene.options.seed);
    // The rig's effects switch on over those of its base scene.
    if let Some(map) = o.map_opt("effects")? {
        let given = read_effects(o.engine(), what, &map)?;
        state.scene.effects = state.scene.effects.merged(&given);
    }
    RunContext::of(ctx).used_effects(&effects_json(&state.scene.effects));
    if state.scene.effects.size_spread.is_some() {
        agglomerate = agglomerate
            .with_size_cv(state.scene.effects.size_cv())
            .map_err(|e| script_error(format!("{what}: {}", bare_message(&e))))?;
    }
    let materials = scene_materials(&mut state, agglomerate.assignment()?)?;
    let wall = state.material_id(&wall.0)?;
    fill_contacts(
        what,
        o,
        &mut state.scene,
        &[materials.core, materials.coating, wall],
    )?;
    Ok(Prepared {
        state,
        agglomerate,
        materials,
        wall,
    })
}

/// VTK frames of a run: the path stem of the series, and how far the rig's measure of progress
/// (plate travel, strain) moves between frames.
pub struct Frames {
    stem: PathBuf,
    every: f64,
    next: f64,
}

impl Frames {
    /// `vtk` and `vtk_every` (default `default_every`), or none without `vtk`.
    pub fn read(o: &OptionMap, default_every: f64) -> ScriptResult<Option<Frames>> {
        let every = o.positive_or("vtk_every", default_every)?;
        Ok(o.text_opt("vtk")?.map(|stem| Frames {
            stem: stem.into(),
            every,
            next: 0.0,
        }))
    }

    /// Goes on with the series of a run resumed from a checkpoint at simulated time `time`: the
    /// frames written by then stay, and the next one is due where the run would have written it.
    pub fn resume(&mut self, run: &RunContext, time: f64) -> Result<(), SolverError> {
        let written = run.resume_vtk(&self.stem, time).map_err(SolverError::Io)?;
        self.next = written as f64 * self.every;
        Ok(())
    }

    /// Writes a frame whenever `progress` has passed the next frame position.
    /// A frame is due at `progress`.
    pub fn due(&self, progress: f64) -> bool {
        progress >= self.next
    }

    pub fn write_if_due(
        &mut self,
        run: &RunContext,
        scene: &Scene,
        progress: f64,
    ) -> Result<(), SolverError> {
        if !self.due(progress) {
            return Ok(());
        }
        self.next += self.every;
        run.vtk_frame(&self.stem, |series| frames::write(series, scene))
            .map_err(SolverError::Io)
    }
}

/// A curve of rig samples as a script value; a rig without samples gives `()`.
pub fn curve_of(x: Vec<f64>, y: Vec<f64>, x_name: &str, y_name: &str) -> Dynamic {
    Curve::named(x, y, x_name, y_name).map_or(Dynamic::UNIT, Dynamic::from)
}
