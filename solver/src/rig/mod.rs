//! Test rigs that run inside the solver, so that many of them can advance as one batch:
//! placing agglomerates into a scene, and the single-particle compression test (rigs.md).

pub mod mpt;
pub mod paper;
pub mod place;
pub mod spt;
