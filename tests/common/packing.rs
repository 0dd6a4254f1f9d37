//! Seeded random packings for neighbour-search and whole-scene tests.

use crate::rng::SplitMix64;
use dembpm_solver::DVec3;

/// How to draw a packing.
#[derive(Copy, Clone, Debug)]
pub struct PackingSpec {
    pub count: usize,
    /// Radii uniform in [r_min, r_max].
    pub r_min: f64,
    pub r_max: f64,
    /// Centres stay inside [lo + r, hi − r].
    pub lo: DVec3,
    pub hi: DVec3,
    /// Largest allowed overlap, as a fraction of the smaller radius of a pair.
    pub max_overlap: f64,
    /// Probability that a sphere is placed against an existing one (surface distance drawn around
    /// zero: touching, slightly overlapping or just apart) rather than anywhere in the box.
    pub clustered: f64,
}

/// Random sequential placement: each sphere is tried up to 50 times and dropped if it keeps
/// overlapping some neighbour by more than `max_overlap`. Returns (centre, radius) pairs.
pub fn random_packing(seed: u64, spec: &PackingSpec) -> Vec<(DVec3, f64)> {
    let mut rng = SplitMix64::new(seed);
    let mut out: Vec<(DVec3, f64)> = Vec::with_capacity(spec.count);
    let mut tries = 0usize;
    while out.len() < spec.count && tries < 50 * spec.count {
        tries += 1;
        let r = rng.range(spec.r_min, spec.r_max);
        let (lo, hi) = (spec.lo + DVec3::splat(r), spec.hi - DVec3::splat(r));
        let x = if !out.is_empty() && rng.uniform() < spec.clustered {
            let (xp, rp) = out[(rng.next_u64() % out.len() as u64) as usize];
            let surface = rng.range(-spec.max_overlap, 0.5 * spec.max_overlap) * r.min(rp);
            xp + rng.unit_vector() * (rp + r + surface)
        } else {
            rng.in_box(lo, hi)
        };
        if x.cmplt(lo).any() || x.cmpgt(hi).any() {
            continue;
        }
        let ok = out.iter().all(|&(xq, rq)| {
            let overlap = r + rq - (x - xq).length();
            overlap <= spec.max_overlap * r.min(rq)
        });
        if ok {
            out.push((x, r));
        }
    }
    out
}
