//! WGSL sources and how they are put together. A module is the generated prelude (constants that
//! Rust owns, so no number is typed twice), the shared layout, every model function, then one pass.

use crate::model::bond_frame::ANTIPARALLEL;
use crate::model::bond_laws::BOND_LAWS;
use crate::model::counter_rng;
use crate::model::DAMPING_PREFACTOR;
use crate::scene::FailureMode;

/// Threads per workgroup of every kernel.
pub const WORKGROUP: u32 = 64;
/// Elements one workgroup of the prefix scan handles (each thread scans a run of four).
pub const SCAN_BLOCK: u32 = WORKGROUP * 4;
/// Particles whose wall slots one workgroup sums in the first level of the wall reduction.
pub const REDUCE_CHUNK: u32 = WORKGROUP * 8;
/// Workgroups per dispatch dimension that every WebGPU device allows; larger counts use a second
/// dimension and the kernels linearise the index.
pub const MAX_GROUPS_X: u32 = 65_535;
/// An index that names nothing.
pub const NONE: u32 = u32::MAX;

/// Health flags raised by the integration pass (the host turns them into health.rs messages).
pub const TROUBLE_NAN: u32 = 1;
pub const TROUBLE_SPEED: u32 = 2;
pub const TROUBLE_DOMAIN: u32 = 4;

/// `Particle::packed`: the material index below SCENE_SHIFT, the scene above it, FIXED_BIT.
pub const SCENE_SHIFT: u32 = 16;
pub const MATERIAL_MASK: u32 = (1 << SCENE_SHIFT) - 1;
pub const FIXED_BIT: u32 = 1 << 31;
/// Scenes a batch can hold, materials a scene can have (what `packed` has room for).
pub const MAX_SCENES: usize = 1 << (31 - SCENE_SHIFT);
pub const MAX_MATERIALS: usize = 1 << SCENE_SHIFT;

/// Contact slot codes (shaders/layout.wgsl): a wall candidate, touching in the last step, and the
/// partner particle or wall below.
pub const SLOT_WALL: u32 = 1 << 31;
pub const SLOT_TOUCH: u32 = 1 << 30;
pub const SLOT_INDEX: u32 = SLOT_TOUCH - 1;
/// Slots a wall candidate takes: its code and ξ, the force on the wall, the moment on the wall.
pub const WALL_SLOTS: u32 = 3;

/// `Bond::status`: the bond model below BOND_INTACT, and the two flags.
pub const BOND_INTACT: u32 = 1 << 30;
pub const BOND_EVALUATED: u32 = 1 << 31;
pub const BOND_MODEL: u32 = BOND_INTACT - 1;
/// Set in a `bond_list` entry when the particle is the bond's b end.
pub const BOND_SIDE_B: u32 = 1 << 31;

/// Wall kinds and motions in `Wall`.
pub const WALL_PLATE: u32 = 0;
pub const WALL_CYLINDER: u32 = 1;
pub const MOTION_PRESCRIBED: u32 = 0;
pub const MOTION_SERVO: u32 = 1;
pub const MOTION_SPRING: u32 = 2;

/// Failure modes by their code on the device (the index here).
pub const FAILURE_MODES: [FailureMode; 5] = [
    FailureMode::Tension,
    FailureMode::Shear,
    FailureMode::Bending,
    FailureMode::Torsion,
    FailureMode::Compression,
];

/// Model functions (shaders/model/<stem>.wgsl, twins of solver/src/model/<stem>.rs).
pub const MODELS: &[(&str, &str)] = &[
    (
        "hertz_mindlin",
        include_str!("../../../shaders/model/hertz_mindlin.wgsl"),
    ),
    (
        "wall_contact",
        include_str!("../../../shaders/model/wall_contact.wgsl"),
    ),
    (
        "counter_rng",
        include_str!("../../../shaders/model/counter_rng.wgsl"),
    ),
    (
        "bond_frame",
        include_str!("../../../shaders/model/bond_frame.wgsl"),
    ),
    (
        "bond_elastic",
        include_str!("../../../shaders/model/bond_elastic.wgsl"),
    ),
    (
        "bond_elastoplastic",
        include_str!("../../../shaders/model/bond_elastoplastic.wgsl"),
    ),
    (
        "bond_microcracking",
        include_str!("../../../shaders/model/bond_microcracking.wgsl"),
    ),
    (
        "bond_damping",
        include_str!("../../../shaders/model/bond_damping.wgsl"),
    ),
    ("bond_laws", include_str!("../../../shaders/model/bond_laws.wgsl")),
    ("bond_step", include_str!("../../../shaders/model/bond_step.wgsl")),
];

/// Structs shared by the passes (twin of layout.rs).
pub const LAYOUT: &str = include_str!("../../../shaders/layout.wgsl");

/// Passes: entry points and their bindings.
pub const PASSES: &[(&str, &str)] = &[
    (
        "neighbours",
        include_str!("../../../shaders/pass/neighbours.wgsl"),
    ),
    ("scan", include_str!("../../../shaders/pass/scan.wgsl")),
    ("contact", include_str!("../../../shaders/pass/contact.wgsl")),
    ("bond", include_str!("../../../shaders/pass/bond.wgsl")),
    ("integrate", include_str!("../../../shaders/pass/integrate.wgsl")),
    ("wall_sum", include_str!("../../../shaders/pass/wall_sum.wgsl")),
    ("step_end", include_str!("../../../shaders/pass/step_end.wgsl")),
];

/// The WGSL text of the constants above.
pub fn prelude() -> String {
    let u = |name: &str, v: u32| format!("const {name}: u32 = {v}u;\n");
    let f = |name: &str, v: f32| format!("const {name}: f32 = {v:?};\n");
    let mut s = String::from("// Generated from solver/src/gpu/shader.rs: do not edit.\n");
    s += &u("WG", WORKGROUP);
    s += &u("SCAN_BLOCK", SCAN_BLOCK);
    s += &u("REDUCE_CHUNK", REDUCE_CHUNK);
    s += &u("MAX_GROUPS_X", MAX_GROUPS_X);
    s += &u("NONE", NONE);
    s += &u("TROUBLE_NAN", TROUBLE_NAN);
    s += &u("TROUBLE_SPEED", TROUBLE_SPEED);
    s += &u("TROUBLE_DOMAIN", TROUBLE_DOMAIN);
    s += &u("SCENE_SHIFT", SCENE_SHIFT);
    s += &u("MATERIAL_MASK", MATERIAL_MASK);
    s += &u("FIXED_BIT", FIXED_BIT);
    s += &u("SLOT_WALL", SLOT_WALL);
    s += &u("SLOT_TOUCH", SLOT_TOUCH);
    s += &u("SLOT_INDEX", SLOT_INDEX);
    s += &u("WALL_SLOTS", WALL_SLOTS);
    s += &u("BOND_INTACT", BOND_INTACT);
    s += &u("BOND_EVALUATED", BOND_EVALUATED);
    s += &u("BOND_MODEL", BOND_MODEL);
    s += &u("BOND_SIDE_B", BOND_SIDE_B);
    s += &u("WALL_PLATE", WALL_PLATE);
    s += &u("WALL_CYLINDER", WALL_CYLINDER);
    s += &u("MOTION_PRESCRIBED", MOTION_PRESCRIBED);
    s += &u("MOTION_SERVO", MOTION_SERVO);
    s += &u("MOTION_SPRING", MOTION_SPRING);
    s += &f("DAMPING_PREFACTOR", DAMPING_PREFACTOR as f32);
    s += &f("F32_MAX", f32::MAX);
    s += &f("PI", std::f32::consts::PI);
    s += &f("ANTIPARALLEL", ANTIPARALLEL as f32);
    s += &u("PHILOX_M0", counter_rng::M0);
    s += &u("PHILOX_M1", counter_rng::M1);
    s += &u("PHILOX_W0", counter_rng::W0);
    s += &u("PHILOX_W1", counter_rng::W1);
    s += &u("PHILOX_ROUNDS", counter_rng::ROUNDS);
    // Bond law codes (model/bond_laws.rs): BOND_<NAME> is the law's index in the registry.
    for (code, law) in BOND_LAWS.iter().enumerate() {
        s += &u(&format!("BOND_{}", law.name.to_uppercase()), code as u32);
    }
    for (code, mode) in FAILURE_MODES.iter().enumerate() {
        s += &u(&format!("FAILURE_{}", mode.name().to_uppercase()), code as u32);
    }
    s
}

/// Prelude, layout and all models: what every module starts with.
pub fn library() -> String {
    let mut s = prelude();
    s += LAYOUT;
    for (_, src) in MODELS {
        s += src;
    }
    s
}

/// The complete module of one pass.
pub fn pass_module(pass: &str) -> Option<String> {
    PASSES
        .iter()
        .find(|(name, _)| *name == pass)
        .map(|(_, src)| library() + src)
}

#[cfg(test)]
mod tests {
    use super::*;
    use wgpu::naga;

    fn validate(name: &str, source: &str) -> (naga::Module, naga::valid::ModuleInfo) {
        let module = naga::front::wgsl::parse_str(source)
            .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        let info = naga::valid::Validator::new(
            naga::valid::ValidationFlags::all(),
            naga::valid::Capabilities::empty(),
        )
        .validate(&module)
        .unwrap_or_else(|e| panic!("{name}: {}", e.emit_to_string(source)));
        (module, info)
    }

    /// The WGSL dispatch has one `case` per registered law (the Rust `match` is exhaustive by the
    /// compiler), and no case for a code that is not registered.
    #[test]
    fn every_bond_law_has_its_wgsl_case() {
        let src = include_str!("../../../shaders/model/bond_laws.wgsl");
        let cases: Vec<&str> = src
            .lines()
            .filter_map(|l| l.trim().strip_prefix("case "))
            .map(|l| l.trim_end_matches([':', '{', ' ']))
            .collect();
        let laws: Vec<String> = BOND_LAWS
            .iter()
            .map(|l| format!("BOND_{}", l.name.to_uppercase()))
            .collect();
        assert_eq!(cases, laws);
        assert!(
            src.contains("default: {"),
            "the dispatch needs its failing default"
        );
        for law in &BOND_LAWS {
            assert!(
                src.contains(&format!("{}: ", law.name)),
                "BondModel has no field for law {}",
                law.name
            );
        }
    }

    #[test]
    fn every_module_validates_without_an_adapter() {
        validate("library", &library());
        for (name, _) in PASSES {
            validate(name, &pass_module(name).unwrap());
        }
    }
}
