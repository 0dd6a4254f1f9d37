//! Bond models (`bond_model(name, #{...})`) and the bonds of a scene (`s.add_bond`, `s.bond(k)`,
//! `s.intact_bonds()`, `s.break_log()`).

use super::scene::SceneRef;
use super::vec3::Vec3;
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::OptionMap;
use dembpm_solver::model::bond_laws::BOND_LAWS;
use dembpm_solver::model::params::keys;
use dembpm_solver::scene::{BondModel, ParticleId};
use rhai::plugin::*;
use rhai::{Array, CustomType, Map, TypeBuilder, INT};

#[derive(Clone, Debug, PartialEq)]
pub struct BondModelValue(pub BondModel);

fn text(m: &mut BondModelValue) -> String {
    format!(
        "bond_model(\"{}\", youngs {}, poisson {})",
        m.0.law.name(),
        m.0.youngs,
        m.0.poisson
    )
}

impl CustomType for BondModelValue {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("bond_model")
            .on_print(text)
            .on_debug(text)
            .with_get("law", |m: &mut BondModelValue| m.0.law.name().to_string())
            .with_get("youngs", |m: &mut BondModelValue| m.0.youngs)
            .with_get("poisson", |m: &mut BondModelValue| m.0.poisson)
            .with_get("damping", |m: &mut BondModelValue| m.0.damping);
    }
}

/// A bond of a scene: reads go to the scene.
#[derive(Clone)]
pub struct BondHandle {
    scene: SceneRef,
    index: usize,
}

impl CustomType for BondHandle {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("bond")
            .on_print(|h: &mut BondHandle| format!("bond {}", h.index))
            .on_debug(|h: &mut BondHandle| format!("bond {}", h.index))
            .with_get("intact", |h: &mut BondHandle| {
                h.scene.read().scene.bonds.intact[h.index]
            })
            .with_get("force", |h: &mut BondHandle| {
                Vec3(h.scene.read().scene.bonds.force_on_a[h.index])
            })
            .with_get("a", |h: &mut BondHandle| {
                h.scene.read().scene.bonds.a[h.index] as INT
            })
            .with_get("b", |h: &mut BondHandle| {
                h.scene.read().scene.bonds.b[h.index] as INT
            });
    }
}

fn particle_index(key: &str, o: &OptionMap) -> ScriptResult<ParticleId> {
    let i = o.count(key)?;
    u32::try_from(i)
        .map(ParticleId)
        .map_err(|_| script_error(format!("add_bond: `{key}` = {i} is not a particle index")))
}

pub fn add_bond(ctx: NativeCallContext, s: &mut SceneRef, opts: Map) -> ScriptResult<INT> {
    let o = OptionMap::new(ctx.engine(), "add_bond", &opts, &["a", "b", "diameter", "model"])?;
    let (a, b) = (particle_index("a", &o)?, particle_index("b", &o)?);
    let diameter = o.number("diameter")?;
    let model = o.object::<BondModelValue>("model", "a bond_model")?.0;
    let mut state = s.write();
    let model = state.bond_model_id(&model);
    state
        .scene
        .add_bond(a, b, diameter, model)
        .map(|id| id.0 as INT)
        .or_script()
}

pub fn bond(s: &mut SceneRef, index: INT) -> ScriptResult<BondHandle> {
    let count = s.read().scene.bonds.len();
    match usize::try_from(index) {
        Ok(k) if k < count => Ok(BondHandle {
            scene: s.clone(),
            index: k,
        }),
        _ => Err(script_error(format!(
            "bond: no bond {index} (the scene has {count})"
        ))),
    }
}

pub fn intact_bonds(s: &mut SceneRef) -> INT {
    s.read().scene.bonds.intact_count() as INT
}

pub fn break_log(s: &mut SceneRef) -> Array {
    let state = s.read();
    let record = |r: &dembpm_solver::scene::BreakRecord| -> Dynamic {
        let mut m = Map::new();
        m.insert("time".into(), r.time.into());
        m.insert("step".into(), (r.step as INT).into());
        m.insert("bond".into(), (r.bond as INT).into());
        m.insert("a".into(), (r.a as INT).into());
        m.insert("b".into(), (r.b as INT).into());
        m.insert("midpoint".into(), Dynamic::from(Vec3(r.midpoint.into())));
        m.insert("mode".into(), r.mode.name().into());
        m.insert("ratio".into(), r.ratio.into());
        m.into()
    };
    state.scene.bonds.breaks.iter().map(record).collect()
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn bond_model(ctx: NativeCallContext, name: &str, opts: Map) -> ScriptResult<BondModelValue> {
        // Keys, defaults and checks come from the solver's registry (model/bond_laws.rs).
        let params = BondModel::params(name).map_err(|_| {
            script_error(format!(
                "bond_model: unknown model `{name}` (known models: {})",
                BOND_LAWS.map(|l| l.name).join(", ")
            ))
        })?;
        let o = OptionMap::new(ctx.engine(), "bond_model", &opts, &keys(&params))?;
        BondModel::from_inputs(name, &o.inputs(&params)?)
            .map(BondModelValue)
            .map_err(|e| script_error(format!("bond_model: {e}")))
    }
}
