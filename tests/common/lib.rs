//! Shared helpers for the end-to-end and verification tests: seeded random numbers, the Hertz
//! reference formulas of validation.md, two-body impact scenes and their measurement, random
//! packings, single-particle tests on the paper's LF parameters.

pub mod hertz;
pub mod impact;
pub mod packing;
pub mod rng;
pub mod spt;
