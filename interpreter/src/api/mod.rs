//! The script surface, one file per object family (docs/scripting.md is its reference). Value
//! types are registered with their `CustomType` builders, free functions as exported modules.

pub mod agglomerate;
pub mod bond;
pub mod curve;
pub mod effects;
pub mod io;
pub mod material;
pub mod particle;
pub mod plot;
pub mod rig;
pub mod run;
pub mod scene;
pub mod units;
pub mod vec3;
pub mod wall;

use rhai::{exported_module, Engine};

pub fn register(engine: &mut Engine) {
    engine
        .build_type::<vec3::Vec3>()
        .build_type::<material::MaterialValue>()
        .build_type::<scene::SceneRef>()
        .build_type::<particle::ParticleHandle>()
        .build_type::<wall::WallHandle>()
        .build_type::<bond::BondModelValue>()
        .build_type::<bond::BondHandle>()
        .build_type::<agglomerate::AgglomerateValue>()
        .build_type::<crate::curve::Curve>();
    for module in [
        exported_module!(vec3::functions),
        exported_module!(material::functions),
        exported_module!(scene::functions),
        exported_module!(bond::functions),
        exported_module!(agglomerate::functions),
        exported_module!(curve::functions),
        exported_module!(plot::functions),
        exported_module!(rig::spt::functions),
        exported_module!(rig::mpt::functions),
        exported_module!(run::functions),
        exported_module!(io::functions),
        units::module(),
    ] {
        engine.register_global_module(module.into());
    }
    engine.register_fn("effect_names", effects::effect_names);
}
