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

/// The value types of the surface, registered with their builders and known by their script
/// names (`curve`, `scene`, …) to the argument checks of library functions.
macro_rules! value_types {
    ($($t:ty),+) => {
        fn build_types(engine: &mut Engine) {
            $(engine.build_type::<$t>();)+
        }

        /// The script names of the value types.
        pub fn value_type_names(engine: &Engine) -> Vec<&str> {
            vec![$(engine.map_type_name(std::any::type_name::<$t>())),+]
        }
    };
}

value_types!(
    vec3::Vec3,
    material::MaterialValue,
    scene::SceneRef,
    particle::ParticleHandle,
    wall::WallHandle,
    bond::BondModelValue,
    bond::BondHandle,
    agglomerate::AgglomerateValue,
    crate::curve::Curve
);

pub fn register(engine: &mut Engine) {
    build_types(engine);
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
