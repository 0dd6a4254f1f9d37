//! dembpm-solver: discrete element (DEM) and bonded particle (BPM) physics with a CPU and a GPU
//! backend. No scripting lives here; the interpreter crate is a thin layer over this one.
//!
//! Layout: [`scene`] is the plain data that is the truth of a simulation, [`model`] holds one pure
//! function per force law, [`neighbours`] builds the contact candidate lists, [`cpu`] advances a
//! scene, [`health`] stops runs that blow up.

pub mod agglomerate;
pub mod backend;
pub mod checkpoint;
pub mod cpu;
pub mod effects;
pub mod error;
pub mod gpu;
pub mod health;
pub mod model;
pub mod neighbours;
pub mod output;
pub mod rig;
pub mod scene;

pub use error::SolverError;
pub use glam::DVec3;
