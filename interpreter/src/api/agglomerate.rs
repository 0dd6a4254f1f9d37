//! Agglomerates: `agglomerate_lf(#{...})`, `agglomerate_hf(#{...})`, `load_agglomerate(path)`,
//! `agg.save(path)` and `s.add_agglomerate(agg, #{ position })`.
//!
//! The option maps mirror the solver's `LfParams` / `HfParams` (defaults from there) plus the
//! materials and bond models the primaries and bond classes become in a scene. The geometry is
//! shared, not copied, when a script hands an agglomerate around.

use super::bond::BondModelValue;
use super::material::MaterialValue;
use super::scene::SceneRef;
use crate::context::RunContext;
use crate::errors::{guarded, script_error, OrScript, ScriptResult};
use crate::options::OptionMap;
use dembpm_solver::agglomerate::{
    generate_hf, generate_lf, Agglomerate, AgglomerateModel, GapWindow, HfParams, LfParams,
};
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::place::{self, AgglomerateMaterials};
use dembpm_solver::scene::{BondModel, Material};
use dembpm_solver::DVec3;
use rhai::plugin::*;
use rhai::{CustomType, Map, TypeBuilder, INT};
use std::path::Path;
use std::sync::Arc;

/// What the primaries and bond classes become in a scene.
#[derive(Clone, Debug, PartialEq)]
pub struct Assignment {
    pub core: Material,
    pub coating: Material,
    pub core_bond: BondModel,
    pub coating_bond: BondModel,
    pub bond_diameter_ratio: f64,
}

/// How a generated agglomerate was made, so that a rig's `size_spread` effect can make it again
/// with spread primaries (same seed, same everything else).
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Recipe {
    Lf(LfParams),
    Hf(HfParams),
}

impl Recipe {
    fn size_cv(&self) -> f64 {
        match self {
            Recipe::Lf(p) => p.size_cv,
            Recipe::Hf(p) => p.size_cv,
        }
    }

    fn generate(&self) -> ScriptResult<Agglomerate> {
        guarded(|| match self {
            Recipe::Lf(p) => generate_lf(p).or_script(),
            Recipe::Hf(p) => generate_hf(p).or_script(),
        })
    }
}

#[derive(Clone, Debug)]
pub struct AgglomerateValue {
    pub geometry: Arc<Agglomerate>,
    pub assignment: Option<Assignment>,
    /// None for an agglomerate loaded from a file.
    pub recipe: Option<Recipe>,
}

impl AgglomerateValue {
    /// This agglomerate with primary diameters of coefficient of variation `cv` (the
    /// `size_spread` effect): generated again from its recipe unless it already has that spread.
    pub fn with_size_cv(self, cv: f64) -> ScriptResult<AgglomerateValue> {
        let Some(recipe) = self.recipe else {
            return Err(script_error(
                "the size_spread effect makes the agglomerate again with spread primaries: it needs one made by agglomerate_lf or agglomerate_hf, not one loaded from a file",
            ));
        };
        if recipe.size_cv() == cv {
            return Ok(self);
        }
        let recipe = match recipe {
            Recipe::Lf(p) => Recipe::Lf(LfParams { size_cv: cv, ..p }),
            Recipe::Hf(p) => Recipe::Hf(HfParams { size_cv: cv, ..p }),
        };
        Ok(AgglomerateValue {
            geometry: Arc::new(recipe.generate()?),
            recipe: Some(recipe),
            ..self
        })
    }

    pub fn assignment(&self) -> ScriptResult<&Assignment> {
        self.assignment.as_ref().ok_or_else(|| {
            script_error(
                "this agglomerate has no materials: load it with load_agglomerate(path, #{ material, bond })",
            )
        })
    }
}

/// The scene ids of an assignment, adding materials and bond models on first use.
pub fn scene_materials(
    st: &mut super::scene::SceneState,
    a: &Assignment,
) -> ScriptResult<AgglomerateMaterials> {
    Ok(AgglomerateMaterials {
        core: st.material_id(&a.core)?,
        coating: st.material_id(&a.coating)?,
        core_bond: st.bond_model_id(&a.core_bond),
        coating_bond: st.bond_model_id(&a.coating_bond),
        bond_diameter_ratio: a.bond_diameter_ratio,
    })
}

const LF_ASSIGNMENT: [&str; 3] = ["material", "bond", "bond_diameter_ratio"];
const HF_ASSIGNMENT: [&str; 5] = [
    "material",
    "bond",
    "coating_material",
    "coating_bond",
    "bond_diameter_ratio",
];

fn assignment_keys(model: AgglomerateModel) -> &'static [&'static str] {
    match model {
        AgglomerateModel::Lf => &LF_ASSIGNMENT,
        AgglomerateModel::Hf => &HF_ASSIGNMENT,
    }
}

fn read_assignment(o: &OptionMap, model: AgglomerateModel) -> ScriptResult<Assignment> {
    let core = o.object::<MaterialValue>("material", "a material")?.0;
    let core_bond = o.object::<BondModelValue>("bond", "a bond_model")?.0;
    let (coating, coating_bond) = match model {
        // LF has no coating: its slots repeat the core so that the scene needs nothing extra.
        AgglomerateModel::Lf => (core.clone(), core_bond),
        AgglomerateModel::Hf => (
            o.object::<MaterialValue>("coating_material", "a material")?.0,
            o.object::<BondModelValue>("coating_bond", "a bond_model")?.0,
        ),
    };
    // Not in the papers: the project's documented choice (docs/parameters.md), from its one place.
    let default_ratio = PaperParameters::of(PaperModel::Lf228).bond_diameter_ratio;
    let bond_diameter_ratio = o.positive_or("bond_diameter_ratio", default_ratio)?;
    Ok(Assignment {
        core,
        coating,
        core_bond,
        coating_bond,
        bond_diameter_ratio,
    })
}

fn gap_window(o: &OptionMap, key: &str, default: GapWindow) -> ScriptResult<GapWindow> {
    let Some(map) = o.map_opt(key)? else {
        return Ok(default);
    };
    let w = OptionMap::new(o.engine(), key, &map, &["min", "max"])?;
    Ok(GapWindow::new(
        w.number_or("min", default.min)?,
        w.number_or("max", default.max)?,
    ))
}

const LF_KEYS: [&str; 7] = [
    "diameter",
    "primary_diameter",
    "fill_protrusion",
    "bond_gap_window",
    "overlap_tolerance",
    "size_cv",
    "seed",
];
const HF_KEYS: [&str; 9] = [
    "diameter",
    "primary_diameter",
    "coating_primary_diameter",
    "coating_thickness",
    "core_bond_gap_window",
    "coating_bond_gap_window",
    "overlap_tolerance",
    "size_cv",
    "seed",
];

fn known(geometry: &[&'static str], model: AgglomerateModel) -> Vec<&'static str> {
    geometry.iter().chain(assignment_keys(model)).copied().collect()
}

fn read_lf(o: &OptionMap) -> ScriptResult<LfParams> {
    let d = LfParams::default();
    Ok(LfParams {
        diameter: o.number_or("diameter", d.diameter)?,
        primary_diameter: o.number_or("primary_diameter", d.primary_diameter)?,
        fill_protrusion: o.number_or("fill_protrusion", d.fill_protrusion)?,
        bond_gap_window: gap_window(o, "bond_gap_window", d.bond_gap_window)?,
        overlap_tolerance: o.number_or("overlap_tolerance", d.overlap_tolerance)?,
        size_cv: o.number_or("size_cv", d.size_cv)?,
        seed: o.count_or("seed", d.seed)?,
    })
}

fn read_hf(o: &OptionMap) -> ScriptResult<HfParams> {
    let d = HfParams::default();
    Ok(HfParams {
        diameter: o.number_or("diameter", d.diameter)?,
        primary_diameter: o.number_or("primary_diameter", d.primary_diameter)?,
        coating_primary_diameter: o.number_or("coating_primary_diameter", d.coating_primary_diameter)?,
        coating_thickness: o.number_or("coating_thickness", d.coating_thickness)?,
        core_bond_gap_window: gap_window(o, "core_bond_gap_window", d.core_bond_gap_window)?,
        coating_bond_gap_window: gap_window(o, "coating_bond_gap_window", d.coating_bond_gap_window)?,
        overlap_tolerance: o.number_or("overlap_tolerance", d.overlap_tolerance)?,
        size_cv: o.number_or("size_cv", d.size_cv)?,
        seed: o.count_or("seed", d.seed)?,
    })
}

fn model_name(model: AgglomerateModel) -> &'static str {
    match model {
        AgglomerateModel::Lf => "lf",
        AgglomerateModel::Hf => "hf",
    }
}

fn text(a: &mut AgglomerateValue) -> String {
    let g = &a.geometry;
    format!(
        "agglomerate_{}({} primaries, {} bonds, D = {} m)",
        model_name(g.model),
        g.particle_count(),
        g.bond_count(),
        g.diameter
    )
}

fn save(ctx: NativeCallContext, a: &mut AgglomerateValue, path: &str) -> ScriptResult<()> {
    let run = RunContext::of(&ctx);
    let file = run.write_path("save", path)?;
    a.geometry
        .save(&file)
        .map_err(|e| script_error(format!("save: {e}")))?;
    run.wrote(&file);
    Ok(())
}

impl CustomType for AgglomerateValue {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("agglomerate")
            .on_print(text)
            .on_debug(text)
            .with_get("particle_count", |a: &mut AgglomerateValue| {
                a.geometry.particle_count() as INT
            })
            .with_get("bond_count", |a: &mut AgglomerateValue| {
                a.geometry.bond_count() as INT
            })
            .with_get("diameter", |a: &mut AgglomerateValue| a.geometry.diameter)
            .with_get("bounding_radius", |a: &mut AgglomerateValue| {
                a.geometry.bounding_radius()
            })
            .with_get("max_overlap_ratio", |a: &mut AgglomerateValue| {
                a.geometry.max_overlap_ratio
            })
            .with_get("model", |a: &mut AgglomerateValue| {
                model_name(a.geometry.model).to_string()
            })
            .with_get("seed", |a: &mut AgglomerateValue| a.geometry.seed as INT)
            .with_fn("save", save);
    }
}

pub fn add_agglomerate(
    ctx: NativeCallContext,
    s: &mut SceneRef,
    agg: AgglomerateValue,
    opts: Map,
) -> ScriptResult<std::ops::Range<INT>> {
    let o = OptionMap::new(ctx.engine(), "add_agglomerate", &opts, &["position"])?;
    let center = o.vec3_or("position", DVec3::ZERO)?;
    let assignment = agg.assignment()?;
    let mut st = s.write();
    let materials = scene_materials(&mut st, assignment)?;
    let range = place::add_agglomerate(&mut st.scene, &agg.geometry, center, &materials).or_script()?;
    Ok(range.start as INT..range.end as INT)
}

fn assigned(geometry: Agglomerate, assignment: Assignment, recipe: Option<Recipe>) -> AgglomerateValue {
    AgglomerateValue {
        geometry: Arc::new(geometry),
        assignment: Some(assignment),
        recipe,
    }
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn agglomerate_lf(ctx: NativeCallContext, opts: Map) -> ScriptResult<AgglomerateValue> {
        let known = known(&LF_KEYS, AgglomerateModel::Lf);
        let o = OptionMap::new(ctx.engine(), "agglomerate_lf", &opts, &known)?;
        let (params, assignment) = (read_lf(&o)?, read_assignment(&o, AgglomerateModel::Lf)?);
        RunContext::of(&ctx).used_seed(params.seed);
        let recipe = Recipe::Lf(params);
        recipe.generate().map(|g| assigned(g, assignment, Some(recipe)))
    }

    #[rhai_fn(return_raw)]
    pub fn agglomerate_hf(ctx: NativeCallContext, opts: Map) -> ScriptResult<AgglomerateValue> {
        let known = known(&HF_KEYS, AgglomerateModel::Hf);
        let o = OptionMap::new(ctx.engine(), "agglomerate_hf", &opts, &known)?;
        let (params, assignment) = (read_hf(&o)?, read_assignment(&o, AgglomerateModel::Hf)?);
        RunContext::of(&ctx).used_seed(params.seed);
        let recipe = Recipe::Hf(params);
        recipe.generate().map(|g| assigned(g, assignment, Some(recipe)))
    }

    #[rhai_fn(name = "load_agglomerate", return_raw)]
    pub fn load_agglomerate_with(
        ctx: NativeCallContext,
        path: &str,
        opts: Map,
    ) -> ScriptResult<AgglomerateValue> {
        let geometry = Agglomerate::load(path).map_err(|e| script_error(format!("load_agglomerate: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        let o = OptionMap::new(
            ctx.engine(),
            "load_agglomerate",
            &opts,
            assignment_keys(geometry.model),
        )?;
        let assignment = read_assignment(&o, geometry.model)?;
        Ok(assigned(geometry, assignment, None))
    }

    #[rhai_fn(return_raw)]
    pub fn load_agglomerate(ctx: NativeCallContext, path: &str) -> ScriptResult<AgglomerateValue> {
        let geometry = Agglomerate::load(path).map_err(|e| script_error(format!("load_agglomerate: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        Ok(AgglomerateValue {
            geometry: Arc::new(geometry),
            assignment: None,
            recipe: None,
        })
    }
}
