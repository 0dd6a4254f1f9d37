//! Bond detection and overlap measurement on a finished packing.
//!
//! A bond joins every pair whose surface gap `distance − r_i − r_j` lies in the gap window of the
//! pair's bond class. The window reaches beyond touching neighbours on purpose: in a random
//! packing only about six neighbours actually touch, while a bonded agglomerate that behaves like
//! a continuous solid needs the next-nearest neighbours too (the source model has about 13 bonds
//! per primary). The lower end is slightly negative so that pairs left with a tiny residual overlap
//! after relaxation are still bonded.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::packing::CellGrid;
use super::{BondClass, PrimaryKind};

/// Closed interval of admissible surface gaps for a bond, in metres.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct GapWindow {
    /// Smallest gap (negative = overlap) that still gets a bond.
    pub min: f64,
    /// Largest gap that still gets a bond.
    pub max: f64,
}

impl GapWindow {
    pub const fn new(min: f64, max: f64) -> Self {
        GapWindow { min, max }
    }

    /// Whether `gap` lies in the window (both ends included).
    pub fn contains(&self, gap: f64) -> bool {
        gap >= self.min && gap <= self.max
    }
}

/// Bond class of a pair: only two Poraver (core) primaries make a core bond; any pair involving
/// wax is a coating bond, because the source model treats wax–wax and wax–Poraver bonds alike.
pub fn bond_class(a: PrimaryKind, b: PrimaryKind) -> BondClass {
    match (a, b) {
        (PrimaryKind::Core, PrimaryKind::Core) => BondClass::Core,
        _ => BondClass::Coating,
    }
}

fn half_width(positions: &[DVec3], radii: &[f64]) -> f64 {
    positions
        .iter()
        .zip(radii)
        .map(|(p, r)| p.abs().max_element() + r)
        .fold(0.0, f64::max)
}

/// All bonds of a packing, sorted by `(i, j)` with `i < j`. `window(class)` gives the gap window
/// of each class.
pub(crate) fn find_bonds(
    positions: &[DVec3],
    radii: &[f64],
    kinds: &[PrimaryKind],
    window: impl Fn(BondClass) -> GapWindow,
) -> Vec<(u32, u32, BondClass)> {
    if positions.is_empty() {
        return Vec::new();
    }
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    let reach = window(BondClass::Core)
        .max
        .max(window(BondClass::Coating).max)
        .max(0.0);
    let mut grid = CellGrid::new(half_width(positions, radii), 2.0 * r_max + reach);
    grid.rebuild(positions);
    let mut bonds = Vec::new();
    let mut buf = Vec::new();
    for i in 0..positions.len() {
        grid.neighbours(positions[i], &mut buf);
        for &j in &buf {
            let j = j as usize;
            if j <= i {
                continue;
            }
            let class = bond_class(kinds[i], kinds[j]);
            let gap = positions[i].distance(positions[j]) - radii[i] - radii[j];
            if window(class).contains(gap) {
                bonds.push((i as u32, j as u32, class));
            }
        }
    }
    bonds.sort_by_key(|&(i, j, _)| (i, j));
    bonds
}

/// Largest overlap of any pair divided by the smaller radius of that pair (0 when nothing
/// overlaps). This is the figure reported as `max_overlap_ratio`.
pub(crate) fn max_overlap_ratio(positions: &[DVec3], radii: &[f64]) -> f64 {
    if positions.is_empty() {
        return 0.0;
    }
    let r_max = radii.iter().copied().fold(0.0, f64::max);
    let mut grid = CellGrid::new(half_width(positions, radii), 2.0 * r_max);
    grid.rebuild(positions);
    let mut worst: f64 = 0.0;
    let mut buf = Vec::new();
    for i in 0..positions.len() {
        grid.neighbours(positions[i], &mut buf);
        for &j in &buf {
            let j = j as usize;
            if j > i {
                let overlap = radii[i] + radii[j] - positions[i].distance(positions[j]);
                worst = worst.max(overlap / radii[i].min(radii[j]));
            }
        }
    }
    worst
}
