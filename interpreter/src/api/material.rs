//! `material(name, #{ density, youngs, poisson })`: a material of particles or walls. A material is
//! a value; a scene takes it in (by name) the first time it is used there.

use crate::errors::{OrScript, ScriptResult};
use crate::options::OptionMap;
use dembpm_solver::scene::Material;
use rhai::plugin::*;
use rhai::{CustomType, Map, TypeBuilder};

#[derive(Clone, Debug, PartialEq)]
pub struct MaterialValue(pub Material);

fn text(m: &mut MaterialValue) -> String {
    let m = &m.0;
    format!(
        "material(\"{}\", density {}, youngs {}, poisson {})",
        m.name, m.density, m.youngs, m.poisson
    )
}

impl CustomType for MaterialValue {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("material")
            .on_print(text)
            .on_debug(text)
            .with_get("name", |m: &mut MaterialValue| m.0.name.clone())
            .with_get("density", |m: &mut MaterialValue| m.0.density)
            .with_get("youngs", |m: &mut MaterialValue| m.0.youngs)
            .with_get("poisson", |m: &mut MaterialValue| m.0.poisson);
    }
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn material(ctx: NativeCallContext, name: &str, opts: Map) -> ScriptResult<MaterialValue> {
        let o = OptionMap::new(ctx.engine(), "material", &opts, &["density", "youngs", "poisson"])?;
        let m = Material::new(
            name,
            o.number("density")?,
            o.number("youngs")?,
            o.number("poisson")?,
        );
        m.map(MaterialValue).or_script()
    }
}
