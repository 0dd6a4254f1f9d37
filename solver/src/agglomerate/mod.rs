//! Bonded agglomerates: the particle models of the source papers.
//!
//! One real (coated) Poraver granule is represented by a cluster of spherical *primaries* joined by
//! bonds. Two fidelities exist:
//!
//! * **LF** ([`generate_lf`]): Poraver primaries only, densely packed in a sphere of diameter D and
//!   bonded to every neighbour within a gap window (one bond class, [`BondClass::Core`]);
//! * **HF** ([`generate_hf`]): the same kind of Poraver core, wrapped in a shell of small wax
//!   primaries. Poraver–Poraver bonds are [`BondClass::Core`]; wax–wax and wax–Poraver bonds are
//!   one class, [`BondClass::Coating`], because the paper models them alike.
//!
//! Generation is seeded and bit-for-bit deterministic, and a generated agglomerate can be saved to
//! and loaded from a versioned JSON file (see [`file`]) so that a bed of many copies does not need
//! to re-pack anything. This module is pure data plus geometry; it depends on nothing else in the
//! solver, and turning an [`Agglomerate`] into scene particles and bonds is left to the caller
//! (typically after [`Agglomerate::rotated`] and a translation to the target position).

mod bonding;
pub mod file;
mod packing;
mod presets;
mod rng;
#[cfg(test)]
mod tests;

use std::path::PathBuf;

use glam::{DQuat, DVec3};
use serde::{Deserialize, Serialize};

pub use bonding::{bond_class, GapWindow};
pub use file::{FORMAT_NAME, FORMAT_VERSION};
pub use presets::{
    generate_hf, generate_lf, HfParams, LfParams, DEFAULT_OVERLAP_TOLERANCE, HF_COATING_BOND_GAP_WINDOW,
    LF_BOND_GAP_WINDOW, MAX_PRIMARIES, PAPER_DIAMETER, PORAVER_PRIMARY_DIAMETER, WAX_PRIMARY_DIAMETER,
};
/// The packing generator, reused by rigs that place agglomerates at random.
pub(crate) use rng::Rng;

/// Which of the two models an agglomerate follows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum AgglomerateModel {
    /// Low fidelity: Poraver primaries only.
    Lf,
    /// High fidelity: Poraver core plus wax coating.
    Hf,
}

/// Material of a primary.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PrimaryKind {
    /// Poraver (expanded glass) primary of the core.
    Core,
    /// Wax primary of the coating shell.
    Coating,
}

/// Bond class, each with its own material parameters in a simulation.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BondClass {
    /// Poraver–Poraver.
    Core,
    /// Wax–wax and wax–Poraver.
    Coating,
}

/// A generated (or loaded) agglomerate. Lengths are in metres; positions are relative to the
/// agglomerate centre. `positions`, `radii` and `kinds` have one entry per primary, in the same
/// order; bonds refer to primaries by index with `i < j`, sorted by `(i, j)`.
#[derive(Clone, Debug, PartialEq)]
pub struct Agglomerate {
    pub model: AgglomerateModel,
    /// Nominal outer diameter D [m].
    pub diameter: f64,
    /// Seed the agglomerate was generated with.
    pub seed: u64,
    pub positions: Vec<DVec3>,
    pub radii: Vec<f64>,
    pub kinds: Vec<PrimaryKind>,
    pub bonds: Vec<(u32, u32, BondClass)>,
    /// Largest initial overlap of any primary pair divided by the smaller radius of the pair.
    pub max_overlap_ratio: f64,
}

impl Agglomerate {
    pub fn particle_count(&self) -> usize {
        self.positions.len()
    }

    pub fn bond_count(&self) -> usize {
        self.bonds.len()
    }

    /// Number of primaries of one kind.
    pub fn count_of_kind(&self, kind: PrimaryKind) -> usize {
        self.kinds.iter().filter(|&&k| k == kind).count()
    }

    /// Number of bonds of one class.
    pub fn count_of_class(&self, class: BondClass) -> usize {
        self.bonds.iter().filter(|b| b.2 == class).count()
    }

    /// Radius of the smallest origin-centred sphere containing every primary completely. It can
    /// exceed D/2 when primaries are allowed to protrude (see [`LfParams::fill_protrusion`]), so use
    /// this, not D/2, when spacing copies in a bed.
    pub fn bounding_radius(&self) -> f64 {
        self.positions
            .iter()
            .zip(&self.radii)
            .map(|(p, r)| p.length() + r)
            .fold(0.0, f64::max)
    }

    /// A copy rotated about the agglomerate centre. The quaternion is normalised first, so any
    /// non-zero quaternion is accepted; bonds, radii and kinds are unchanged.
    pub fn rotated(&self, rotation: DQuat) -> Agglomerate {
        let q = rotation.normalize();
        Agglomerate {
            positions: self.positions.iter().map(|&p| q * p).collect(),
            ..self.clone()
        }
    }

    /// Recomputes the largest overlap ratio from the geometry (the stored `max_overlap_ratio`
    /// is this value at generation time).
    pub fn measure_max_overlap_ratio(&self) -> f64 {
        bonding::max_overlap_ratio(&self.positions, &self.radii)
    }

    /// Checks internal consistency: equal array lengths, finite positions, positive radii, bond
    /// indices in range with `i < j`, no duplicate bonds. Loading runs this on every file.
    pub fn validate(&self) -> Result<(), AgglomerateError> {
        let n = self.positions.len();
        let bad = |msg: String| Err(AgglomerateError::InvalidData(msg));
        if self.radii.len() != n || self.kinds.len() != n {
            return bad(format!(
                "{} positions, {} radii and {} kinds: the lengths must be equal",
                n,
                self.radii.len(),
                self.kinds.len()
            ));
        }
        if !(self.diameter.is_finite() && self.diameter > 0.0) {
            return bad(format!("diameter {} must be finite and positive", self.diameter));
        }
        if let Some(i) = self.positions.iter().position(|p| !p.is_finite()) {
            return bad(format!("position {i} is not finite"));
        }
        if let Some(i) = self.radii.iter().position(|r| !(r.is_finite() && *r > 0.0)) {
            return bad(format!(
                "radius {i} = {} must be finite and positive",
                self.radii[i]
            ));
        }
        for (b, &(i, j, _)) in self.bonds.iter().enumerate() {
            if i >= j || j as usize >= n {
                return bad(format!("bond {b} = ({i}, {j}) needs i < j < {n}"));
            }
        }
        let mut pairs: Vec<(u32, u32)> = self.bonds.iter().map(|b| (b.0, b.1)).collect();
        pairs.sort_unstable();
        if let Some(w) = pairs.windows(2).find(|w| w[0] == w[1]) {
            return bad(format!("bond ({}, {}) appears twice", w[0].0, w[0].1));
        }
        Ok(())
    }
}

/// Errors of agglomerate generation and file input/output.
#[derive(Debug, thiserror::Error)]
pub enum AgglomerateError {
    #[error("invalid agglomerate parameter `{name}` = {value:e}: {reason}")]
    InvalidParameter {
        name: &'static str,
        value: f64,
        reason: String,
    },
    #[error("packing did not relax below the overlap tolerance {tolerance} (reached {max_overlap_ratio:.4} after {sweeps} sweeps)")]
    PackingFailed {
        max_overlap_ratio: f64,
        tolerance: f64,
        sweeps: usize,
    },
    #[error("cannot access agglomerate file `{}`: {source}", path.display())]
    Io { path: PathBuf, source: std::io::Error },
    #[error("agglomerate data from {origin} is not valid JSON of the expected layout: {source}")]
    Json {
        origin: String,
        source: serde_json::Error,
    },
    #[error(
        "agglomerate data from {origin} has format `{found}`, expected `{}`",
        FORMAT_NAME
    )]
    WrongFormat { origin: String, found: String },
    #[error(
        "agglomerate data from {origin} has version {found}; this build reads version {} only",
        FORMAT_VERSION
    )]
    UnsupportedVersion { origin: String, found: u64 },
    #[error("inconsistent agglomerate data: {0}")]
    InvalidData(String),
}
