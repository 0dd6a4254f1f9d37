//! Dense random packing of spheres inside a spherical band, with optional fixed obstacles. The
//! spheres are equal, or their radii follow a log-normal law (the `size_spread` effect).
//!
//! The number of primaries in an agglomerate is not an input: it is whatever a dense random
//! packing holds. To find it without knowing it in advance the packer **over-fills, relaxes and
//! prunes**:
//!
//! 1. place more centres than can possibly fit (uniformly at random in the allowed band, never
//!    inside a fixed obstacle), so the initial state is strongly overlapped; with a size spread
//!    each sphere draws its radius first, and the over-fill counts the mean sphere volume;
//! 2. relax overlaps by Gauss–Seidel push-apart sweeps: every overlapping pair is separated along
//!    its centre line by its overlap times a mild over-relaxation factor (shared equally between
//!    two mobile spheres, taken entirely by the mobile one against a fixed obstacle), and each
//!    centre is then projected back into its band. This is gradient descent on the harmonic
//!    overlap energy, so an over-filled packing converges to a uniformly compressed, jammed state;
//! 3. once the energy stops falling, remove the most compressed spheres (largest sum of overlaps,
//!    per unit radius when sizes are spread) — a number proportional to the remaining mean
//!    overlap, i.e. to the estimated excess density — and relax again;
//! 4. stop when the largest overlap, as a fraction of the smaller radius of the pair (capped at
//!    the median radius, see [`PackSpec::tolerance`]), is at most the tolerance, then polish with a
//!    few more sweeps.
//!
//! Spheres removed in step 3 take their drawn radii with them: for equal and spread sizes alike,
//! the count is whatever the over-filled, pruned packing holds.
//!
//! Because pruning only starts after relaxation stalls, the final packing sits just below the
//! jamming density of the chosen boundary, which is what "dense random packing" means here.
//! Pairs come from Verlet lists built on a uniform cell grid, so a sweep is O(N). Everything is
//! serial and in index order: for the same input and seed the output is bit-identical.

use glam::DVec3;

use super::rng::Rng;

/// Uniform cell grid over the cube `[-half, half]³`, built by counting sort.
///
/// With a cell edge of at least the largest interaction distance, all partners of a point lie in
/// the 27 cells around it. Points outside the cube are clamped into the border cells, which keeps
/// the search correct (just slower) for the rare centre that strays slightly outside.
pub(crate) struct CellGrid {
    half: f64,
    cell: f64,
    n: usize,
    start: Vec<u32>,
    items: Vec<u32>,
    slot: Vec<u32>,
}

/// Upper bound on cells per axis, so that a tiny primary in a huge sphere cannot ask for an
/// absurd amount of memory; the search stays correct with coarser cells, only slower.
const MAX_CELLS_PER_AXIS: usize = 128;

impl CellGrid {
    pub(crate) fn new(half: f64, min_cell: f64) -> Self {
        let n = ((2.0 * half / min_cell).floor() as usize).clamp(1, MAX_CELLS_PER_AXIS);
        let cell = 2.0 * half / n as f64;
        CellGrid {
            half,
            cell,
            n,
            start: vec![0; n * n * n + 1],
            items: Vec::new(),
            slot: Vec::new(),
        }
    }

    fn axis(&self, x: f64) -> usize {
        let c = ((x + self.half) / self.cell).floor();
        if c.is_nan() || c < 0.0 {
            0
        } else {
            (c as usize).min(self.n - 1)
        }
    }

    pub(crate) fn cell_index(&self, p: DVec3) -> usize {
        (self.axis(p.z) * self.n + self.axis(p.y)) * self.n + self.axis(p.x)
    }

    pub(crate) fn rebuild(&mut self, points: &[DVec3]) {
        self.start.iter_mut().for_each(|s| *s = 0);
        self.slot.clear();
        for &p in points {
            let c = self.cell_index(p);
            self.slot.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..self.n * self.n * self.n {
            self.start[c + 1] += self.start[c];
        }
        self.items.clear();
        self.items.resize(points.len(), 0);
        let mut fill = self.start.clone();
        for (i, &c) in self.slot.iter().enumerate() {
            let c = c as usize;
            self.items[fill[c] as usize] = i as u32;
            fill[c] += 1;
        }
    }

    /// Appends to `out` every stored index in the 27 cells around `p`.
    pub(crate) fn neighbours(&self, p: DVec3, out: &mut Vec<u32>) {
        out.clear();
        let (cx, cy, cz) = (self.axis(p.x), self.axis(p.y), self.axis(p.z));
        let span = |c: usize| c.saturating_sub(1)..=(c + 1).min(self.n - 1);
        for z in span(cz) {
            for y in span(cy) {
                let row = (z * self.n + y) * self.n;
                let (x0, x1) = (cx.saturating_sub(1), (cx + 1).min(self.n - 1));
                let (a, b) = (self.start[row + x0] as usize, self.start[row + x1 + 1] as usize);
                out.extend_from_slice(&self.items[a..b]);
            }
        }
    }
}

/// Where the centre of a mobile sphere of radius r may lie:
/// `max(inner − inset·r, 0) ≤ |x| ≤ outer − inset·r`, with `inset` in [0, 1].
#[derive(Clone, Copy, Debug)]
pub(crate) struct Band {
    pub inner: f64,
    pub outer: f64,
    pub inset: f64,
}

impl Band {
    /// `[inner, outer]` distance of the centre of a sphere of radius `r` from the origin.
    fn at(&self, r: f64) -> (f64, f64) {
        (
            (self.inner - self.inset * r).max(0.0),
            self.outer - self.inset * r,
        )
    }
}

/// Log-normal radii are drawn from a standard normal truncated to |z| ≤ this: the largest sphere
/// is then known in advance (cell grids, parameter checks), and the ±3 σ tails left out (0.27 %
/// of the draws) would only add primaries so small that they set the time step.
pub(crate) const Z_MAX: f64 = 3.0;

/// What to pack: mobile spheres in a radial band, around fixed obstacles.
pub(crate) struct PackSpec<'a> {
    /// Radius of the mobile spheres; with a size spread, their median radius.
    pub radius: f64,
    /// σ of ln(radius): 0 packs equal spheres, otherwise each sphere gets radius·exp(σ z), z
    /// standard normal truncated to |z| ≤ [`Z_MAX`], drawn from the packing generator.
    pub sigma: f64,
    pub band: Band,
    /// Fixed obstacle centres and radii (e.g. the finished core when packing the coating).
    pub fixed: &'a [DVec3],
    pub fixed_radii: &'a [f64],
    /// Largest accepted overlap divided by the smaller radius of the pair, capped at `radius`:
    /// the overlap of two spheres larger than the median is bounded by the same absolute
    /// `tolerance × radius` as that of two median ones, which the bond windows' lower ends admit.
    pub tolerance: f64,
}

impl PackSpec<'_> {
    /// Upper bound of the mobile radii.
    fn largest_radius(&self) -> f64 {
        self.radius * (Z_MAX * self.sigma).exp()
    }

    /// Length an overlap of mobile spheres of radii `a` and `b` is measured against.
    fn scale(&self, a: f64, b: f64) -> f64 {
        a.min(b).min(self.radius)
    }
}

/// Result of a packing run: centres and radii of the mobile spheres.
pub(crate) struct PackOutcome {
    pub positions: Vec<DVec3>,
    pub radii: Vec<f64>,
}

/// Solid fraction (of the free volume reachable by the spheres) used for the initial over-fill.
/// Random close packing of equal spheres is about 0.64 in bulk and clearly lower in the thin,
/// wall-dominated regions of an agglomerate, so this over-fills (by about 20 % for the LF sphere and
/// 45 % for the thin HF coating shell) without wasting too many sweeps on pruning.
const OVERFILL_FRACTION: f64 = 0.68;
/// Random probes used to estimate the free volume around fixed obstacles.
const FREE_VOLUME_PROBES: usize = 4096;
/// Sweeps per relaxation block; stall detection compares energies between blocks.
const BLOCK: usize = 10;
/// A block that lowers the overlap energy by less than this factor counts as stalled (jammed).
const STALL_RATIO: f64 = 0.95;
/// Extra sweeps after convergence to push the overlaps further below the tolerance.
const POLISH_SWEEPS: usize = 300;
/// Over-relaxation factor of the push-apart step: pushing 30 % past contact speeds up the slow
/// relaxation near jamming (fewer sweeps, slightly denser packings) without making it oscillate.
const OMEGA: f64 = 1.3;
/// Safety limit on the total number of sweeps.
const MAX_SWEEPS: usize = 200_000;

#[derive(Default, Clone, Copy)]
struct SweepStats {
    max_ratio: f64,
    energy: f64,
    sum_ratio: f64,
    pairs: usize,
}

/// Push-apart relaxation state: the spec, cell grids and Verlet lists. Cells are sized for the
/// largest mobile radius.
///
/// The lists hold, for each mobile sphere `i`, the mobile partners `j > i` closer than
/// `r_i + r_j + skin` and the fixed partners closer than `r_i + r_k + skin`, measured when the
/// lists were built. As long as no sphere has moved more than `skin / 2` since then, every overlapping pair is
/// in the lists, so a sweep touches only about a dozen candidates per sphere instead of everything
/// in the surrounding 27 cells. Near jamming the spheres barely move and the lists live for many
/// sweeps.
struct Relaxer<'a> {
    spec: &'a PackSpec<'a>,
    grid: CellGrid,
    fixed_grid: CellGrid,
    buf: Vec<u32>,
    skin: f64,
    pair_start: Vec<u32>,
    pair_j: Vec<u32>,
    fix_start: Vec<u32>,
    fix_k: Vec<u32>,
    anchor: Vec<DVec3>,
    lists_valid: bool,
}

/// Verlet skin as a fraction of the (median) mobile radius.
const SKIN_FRACTION: f64 = 0.3;

impl<'a> Relaxer<'a> {
    fn new(spec: &'a PackSpec<'a>) -> Self {
        let r = spec.largest_radius();
        let rf_max = spec.fixed_radii.iter().copied().fold(0.0, f64::max);
        let skin = SKIN_FRACTION * spec.radius;
        // The outer end of the band plus the radius grows with the radius (inset ≤ 1).
        let half = spec.band.at(r).1 + r;
        let fixed_half = half.max(spec.fixed.iter().map(|p| p.length()).fold(0.0, f64::max) + rf_max);
        let mut fixed_grid = CellGrid::new(fixed_half, r + rf_max.max(r) + skin);
        fixed_grid.rebuild(spec.fixed);
        Relaxer {
            spec,
            grid: CellGrid::new(half, 2.0 * r + skin),
            fixed_grid,
            buf: Vec::new(),
            skin,
            pair_start: Vec::new(),
            pair_j: Vec::new(),
            fix_start: Vec::new(),
            fix_k: Vec::new(),
            anchor: Vec::new(),
            lists_valid: false,
        }
    }

    /// Forces a rebuild before the next sweep (needed after spheres were removed).
    fn invalidate(&mut self) {
        self.lists_valid = false;
    }

    fn ensure_lists(&mut self, pos: &[DVec3], radii: &[f64]) {
        if self.lists_valid && self.anchor.len() == pos.len() {
            let limit = 0.25 * self.skin * self.skin; // (skin / 2)²
            let moved = pos
                .iter()
                .zip(&self.anchor)
                .any(|(p, a)| p.distance_squared(*a) > limit);
            if !moved {
                return;
            }
        }
        self.grid.rebuild(pos);
        self.pair_start.clear();
        self.pair_j.clear();
        self.fix_start.clear();
        self.fix_k.clear();
        let mut buf = std::mem::take(&mut self.buf);
        for i in 0..pos.len() {
            self.pair_start.push(self.pair_j.len() as u32);
            self.grid.neighbours(pos[i], &mut buf);
            buf.sort_unstable();
            for &j in &buf {
                let reach = radii[i] + radii[j as usize] + self.skin;
                if j as usize > i && pos[i].distance_squared(pos[j as usize]) < reach * reach {
                    self.pair_j.push(j);
                }
            }
            self.fix_start.push(self.fix_k.len() as u32);
            if !self.spec.fixed.is_empty() {
                self.fixed_grid.neighbours(pos[i], &mut buf);
                buf.sort_unstable();
                for &k in &buf {
                    let c = radii[i] + self.spec.fixed_radii[k as usize] + self.skin;
                    if pos[i].distance_squared(self.spec.fixed[k as usize]) < c * c {
                        self.fix_k.push(k);
                    }
                }
            }
        }
        self.pair_start.push(self.pair_j.len() as u32);
        self.fix_start.push(self.fix_k.len() as u32);
        self.buf = buf;
        self.anchor.clear();
        self.anchor.extend_from_slice(pos);
        self.lists_valid = true;
    }

    fn clamp_to_band(&self, p: DVec3, r: f64) -> DVec3 {
        let (inner, outer) = self.spec.band.at(r);
        let l = p.length();
        if l > outer {
            p * (outer / l)
        } else if l < inner {
            if l > 0.0 {
                p * (inner / l)
            } else {
                DVec3::Z * inner
            }
        } else {
            p
        }
    }

    /// One Gauss–Seidel sweep. Statistics are taken from the overlaps met before correcting them.
    /// When `score` is given, each sphere accumulates the overlap ratios of its contacts.
    fn sweep(&mut self, pos: &mut [DVec3], radii: &[f64], mut score: Option<&mut [f64]>) -> SweepStats {
        self.ensure_lists(pos, radii);
        let mut st = SweepStats::default();
        if let Some(s) = score.as_deref_mut() {
            s.iter_mut().for_each(|v| *v = 0.0);
        }
        let record = |st: &mut SweepStats, ratio: f64| {
            st.max_ratio = st.max_ratio.max(ratio);
            st.energy += ratio * ratio;
            st.sum_ratio += ratio;
            st.pairs += 1;
        };
        for i in 0..pos.len() {
            let r = radii[i];
            let (a, b) = (self.pair_start[i] as usize, self.pair_start[i + 1] as usize);
            for &j in &self.pair_j[a..b] {
                let j = j as usize;
                let contact = r + radii[j];
                let d = pos[i] - pos[j];
                let d2 = d.length_squared();
                if d2 >= contact * contact {
                    continue;
                }
                let dist = d2.sqrt();
                let overlap = contact - dist;
                // Coincident centres have no separation direction; any fixed axis will do, the
                // next sweeps sort out the rest.
                let n = if dist > 1e-12 * contact {
                    d / dist
                } else {
                    DVec3::X
                };
                let corr = n * (0.5 * OMEGA * overlap);
                pos[i] += corr;
                pos[j] -= corr;
                let ratio = overlap / self.spec.scale(r, radii[j]);
                record(&mut st, ratio);
                if let Some(s) = score.as_deref_mut() {
                    s[i] += ratio;
                    s[j] += ratio;
                }
            }
            let (a, b) = (self.fix_start[i] as usize, self.fix_start[i + 1] as usize);
            for &k in &self.fix_k[a..b] {
                let k = k as usize;
                let rk = self.spec.fixed_radii[k];
                let c = r + rk;
                let d = pos[i] - self.spec.fixed[k];
                let d2 = d.length_squared();
                if d2 >= c * c {
                    continue;
                }
                let dist = d2.sqrt();
                let overlap = c - dist;
                let n = if dist > 1e-12 * c { d / dist } else { DVec3::X };
                pos[i] += n * (OMEGA * overlap);
                let ratio = overlap / self.spec.scale(r, rk);
                record(&mut st, ratio);
                if let Some(s) = score.as_deref_mut() {
                    s[i] += ratio;
                }
            }
            pos[i] = self.clamp_to_band(pos[i], r);
        }
        st
    }

    /// Exact largest overlap ratio of the current state (mobile–mobile and mobile–fixed), without
    /// moving anything. Valid lists contain every overlapping pair, so they suffice.
    fn measure(&mut self, pos: &[DVec3], radii: &[f64]) -> f64 {
        self.ensure_lists(pos, radii);
        let mut worst: f64 = 0.0;
        for i in 0..pos.len() {
            let r = radii[i];
            let (a, b) = (self.pair_start[i] as usize, self.pair_start[i + 1] as usize);
            for &j in &self.pair_j[a..b] {
                let rj = radii[j as usize];
                worst = worst.max((r + rj - pos[i].distance(pos[j as usize])) / self.spec.scale(r, rj));
            }
            let (a, b) = (self.fix_start[i] as usize, self.fix_start[i + 1] as usize);
            for &k in &self.fix_k[a..b] {
                let rk = self.spec.fixed_radii[k as usize];
                worst = worst
                    .max((r + rk - pos[i].distance(self.spec.fixed[k as usize])) / self.spec.scale(r, rk));
            }
        }
        worst
    }

    fn inside_fixed(&mut self, p: DVec3) -> bool {
        if self.spec.fixed.is_empty() {
            return false;
        }
        let mut buf = std::mem::take(&mut self.buf);
        self.fixed_grid.neighbours(p, &mut buf);
        let hit = buf.iter().any(|&k| {
            let k = k as usize;
            p.distance_squared(self.spec.fixed[k]) < self.spec.fixed_radii[k].powi(2)
        });
        self.buf = buf;
        hit
    }
}

/// Error raised when the relaxation exceeds its sweep budget (not expected for sane inputs).
#[derive(Debug)]
pub(crate) struct PackingStalled {
    pub max_overlap_ratio: f64,
    pub sweeps: usize,
}

/// Keeps the entries of `v` whose `keep` flag is set.
fn retain_kept<T>(v: &mut Vec<T>, keep: &[bool]) {
    let mut flags = keep.iter();
    v.retain(|_| *flags.next().expect("one flag per entry"));
}

/// Packs spheres as described in the module documentation.
pub(crate) fn pack(spec: &PackSpec<'_>, rng: &mut Rng) -> Result<PackOutcome, PackingStalled> {
    let r = spec.radius;
    let (inner, outer) = spec.band.at(r);
    let mut relax = Relaxer::new(spec);

    // Volume the mobile spheres can occupy: the band widened by one radius on each side, less the
    // part taken by fixed obstacles (estimated from a fixed number of random probes, which keeps
    // the estimate deterministic).
    let (lo, hi) = ((inner - r).max(0.0), outer + r);
    let region = 4.0 / 3.0 * std::f64::consts::PI * (hi.powi(3) - lo.powi(3));
    let free_fraction = if spec.fixed.is_empty() {
        1.0
    } else {
        let free = (0..FREE_VOLUME_PROBES)
            .filter(|_| !relax.inside_fixed(rng.in_shell(lo, hi)))
            .count();
        free as f64 / FREE_VOLUME_PROBES as f64
    };
    // Mean sphere volume: E[exp(3σz)] = exp(4.5 σ²) for a log-normal radius. The truncation,
    // which lowers it by 0.8 % at cv = 0.2 and 5.7 % at cv = 0.5, is left out: it only makes the
    // over-fill that much smaller, and the over-fill has a wider margin.
    let sphere = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3) * (4.5 * spec.sigma * spec.sigma).exp();
    let n0 = ((OVERFILL_FRACTION * free_fraction * region / sphere).ceil() as usize).max(1);

    // Equal spheres draw no radius, so their random stream is that of positions alone.
    let mut spheres = Vec::with_capacity(n0);
    while spheres.len() < n0 {
        let ri = if spec.sigma > 0.0 {
            let z = loop {
                let z = rng.normal();
                if z.abs() <= Z_MAX {
                    break z;
                }
            };
            r * (spec.sigma * z).exp()
        } else {
            r
        };
        let (a, b) = spec.band.at(ri);
        let p = loop {
            let p = rng.in_shell(a, b);
            if !relax.inside_fixed(p) {
                break p;
            }
        };
        spheres.push((p, ri));
    }

    // Visit the spheres in cell order: neighbours in space are then neighbours in memory.
    spheres.sort_by_cached_key(|s| relax.grid.cell_index(s.0));
    let (mut pos, mut radii): (Vec<DVec3>, Vec<f64>) = spheres.into_iter().unzip();

    let mut score = vec![0.0; pos.len()];
    let mut sweeps = 0usize;
    'outer: loop {
        // Relax until converged or stalled.
        let mut prev_energy = f64::INFINITY;
        let mut last = SweepStats::default();
        loop {
            for s in 0..BLOCK {
                let want_score = s + 1 == BLOCK;
                let score = if want_score { Some(&mut score[..]) } else { None };
                last = relax.sweep(&mut pos, &radii, score);
                sweeps += 1;
                if last.max_ratio <= spec.tolerance && relax.measure(&pos, &radii) <= spec.tolerance {
                    break 'outer;
                }
            }
            if sweeps > MAX_SWEEPS {
                return Err(PackingStalled {
                    max_overlap_ratio: relax.measure(&pos, &radii),
                    sweeps,
                });
            }
            if last.energy > STALL_RATIO * prev_energy {
                break;
            }
            prev_energy = last.energy;
        }
        // Jammed: remove the most compressed spheres. A uniform contact overlap δ/d corresponds to
        // roughly 3·δ/d excess solid fraction; remove half of that estimate per round (at least one,
        // at most a tenth) so the packing is approached from above without overshooting.
        let n = pos.len();
        let mean_ratio = if last.pairs > 0 {
            last.sum_ratio / last.pairs as f64
        } else {
            0.0
        };
        let k = ((0.75 * mean_ratio * n as f64).ceil() as usize).clamp(1, (n / 10).max(1));
        let mut order: Vec<usize> = (0..n).collect();
        // A sphere's summed overlaps grow with its size (more and deeper contacts), so spread
        // sizes are ranked per unit radius: ranked by the plain sum, the pruning removed mostly
        // large spheres and the kept median fell about 4 % below d (LF, D = 4 d, cv = 0.2).
        if spec.sigma > 0.0 {
            for (s, ri) in score.iter_mut().zip(&radii) {
                *s *= r / ri;
            }
        }
        order.sort_by(|&a, &b| score[b].total_cmp(&score[a]).then(a.cmp(&b)));
        let mut keep = vec![true; n];
        for &i in &order[..k.min(n)] {
            keep[i] = false;
        }
        retain_kept(&mut pos, &keep);
        retain_kept(&mut radii, &keep);
        score.truncate(pos.len());
        relax.invalidate();
    }

    // Polish: more sweeps lower most residual overlaps well below the tolerance. Spheres wedged in
    // a locally jammed spot keep theirs, so the result is only kept if it did not get worse, which
    // keeps the tolerance guaranteed.
    let before = relax.measure(&pos, &radii);
    let saved = pos.clone();
    for _ in 0..POLISH_SWEEPS {
        let st = relax.sweep(&mut pos, &radii, None);
        if st.max_ratio <= 0.1 * spec.tolerance {
            break;
        }
    }
    if relax.measure(&pos, &radii) > before {
        pos = saved;
    }
    Ok(PackOutcome {
        positions: pos,
        radii,
    })
}
