//! How forces arise: one pure function per file, unit-tested against its closed form. Each has a
//! WGSL twin of the same stem under shaders/model/.

pub mod bond_damping;
pub mod bond_elastic;
pub mod bond_elastoplastic;
pub mod bond_frame;
pub mod bond_laws;
pub mod bond_microcracking;
pub mod bond_step;
pub mod counter_rng;
pub mod hertz_mindlin;
pub mod params;
pub mod restitution;
pub mod timestep;
pub mod wall_contact;

/// 2√(5/6): the damping prefactor of the Hertz–Mindlin law (physics.md §2).
pub const DAMPING_PREFACTOR: f64 = 1.825_741_858_350_553_8;
