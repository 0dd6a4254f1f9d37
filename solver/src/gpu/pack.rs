//! Scenes to device arrays and back. K scenes are concatenated: the particles, walls, materials and
//! bonds of scene s follow those of scene s − 1, and its `SceneParams` hold the offsets. Positions
//! become scene-local (minus the scene's origin, the centre of its particles' bounding box at
//! upload) and are stored on a grid of quanta plus an f32 offset (layout.wgsl).
//!
//! The batch's particles are cut into chunks (`Plan`): runs of consecutive particles whose
//! contact slots fill one buffer and whose bonds lie in one window of the bond arrays, each no
//! larger than the adapter binds at once. Device lists are full (each particle holds its partners
//! in both directions and its wall candidates, layout.wgsl); the host's are the CPU's half list
//! with its reverse index and a separate wall list. Both directions convert here.

use super::layout::{
    bits3, floats3, from_grid, from_v3, to_grid, v3, vec4, Bond, BondChunk, BondHistory, BondModel, BondOut,
    Chunk, PairConstants, Particle, Position, ReduceBlock, SceneParams, Wall,
};
use super::shader::{
    BOND_EVALUATED, BOND_INTACT, BOND_MODEL, BOND_SIDE_B, FAILURE_MODES, FIXED_BIT, MAX_MATERIALS,
    MAX_SCENES, MOTION_PRESCRIBED, MOTION_SERVO, MOTION_SPRING, REDUCE_CHUNK, SCENE_SHIFT, SLOT_INDEX,
    SLOT_TOUCH, SLOT_WALL, WALL_CYLINDER, WALL_PLATE, WALL_SLOTS,
};
use crate::error::SolverError;
use crate::health;
use crate::scene::contacts::{PairList, WallList};
use crate::scene::{BreakRecord, Scene, WallMotion, WallShape};
use glam::DVec3;
use std::ops::Range;

/// Bytes of one contact slot.
pub const SLOT_BYTES: u64 = 16;
/// The most bytes of one chunk's slots. The list build writes a chunk's new slots to a scratch
/// buffer of this size before copying them over the old ones, so smaller chunks cost less scratch
/// and more dispatches.
pub const MAX_REGION_BYTES: u64 = 64 << 20;
/// The largest element of the arrays bound in bond windows (`BondHistory`).
const WINDOW_ELEMENT: u64 = std::mem::size_of::<BondHistory>() as u64;

/// Slots of a chunk's list for `needed` slots: room to grow before the device must pause.
pub fn capacity_for(needed: usize) -> usize {
    needed + needed / 5 + 256
}

/// Where one scene sits in the concatenated arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Span {
    pub origin: DVec3,
    /// Quantum h of the position grid [m].
    pub quantum: f64,
    pub particle_base: usize,
    pub particles: usize,
    pub wall_base: usize,
    pub walls: usize,
    pub material_base: usize,
    pub materials: usize,
    pub bond_base: usize,
    pub bonds: usize,
    pub bond_model_base: usize,
    pub bond_models: usize,
}

impl Span {
    fn particle_range(&self) -> Range<usize> {
        self.particle_base..self.particle_base + self.particles
    }

    fn bond_range(&self) -> Range<usize> {
        self.bond_base..self.bond_base + self.bonds
    }
}

/// Lays out `scenes` one after another.
pub fn spans(scenes: &[&Scene]) -> Vec<Span> {
    let mut out: Vec<Span> = Vec::with_capacity(scenes.len());
    let mut next = Span::default();
    for scene in scenes {
        let span = Span {
            origin: origin(scene),
            quantum: quantum(scene),
            particles: scene.particles.len(),
            walls: scene.walls.len(),
            materials: scene.materials.len(),
            bonds: scene.bonds.len(),
            bond_models: scene.bond_models.len(),
            ..next.clone()
        };
        next = Span {
            particle_base: span.particle_base + span.particles,
            wall_base: span.wall_base + span.walls,
            material_base: span.material_base + span.materials,
            bond_base: span.bond_base + span.bonds,
            bond_model_base: span.bond_model_base + span.bond_models,
            ..Span::default()
        };
        out.push(span);
    }
    out
}

/// Totals over all spans.
pub fn totals(spans: &[Span]) -> Span {
    let mut t = Span::default();
    for s in spans {
        t.particles += s.particles;
        t.walls += s.walls;
        t.materials += s.materials;
        t.bonds += s.bonds;
        t.bond_models += s.bond_models;
    }
    t
}

/// Centre of the particles' bounding box.
fn origin(scene: &Scene) -> DVec3 {
    let x = &scene.particles.position;
    if x.is_empty() {
        return DVec3::ZERO;
    }
    let (lo, hi) = x
        .iter()
        .fold((x[0], x[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
    0.5 * (lo + hi)
}

/// h = 2^(⌊log₂ r_min⌋ − 16): a step's rounding error is then below 2⁻⁴¹ r_min (stiff bonds see
/// position noise as strain, k_n times it), and i32 quanta reach 2¹⁵ r_min from the origin.
fn quantum(scene: &Scene) -> f64 {
    let r_min = scene.particles.min_radius();
    if r_min.is_finite() {
        2f64.powi(r_min.log2().floor() as i32 - 16)
    } else {
        1.0
    }
}

/// Checks that every position of the scene fits the i32 grid.
pub fn check_grid(scene: &Scene, span: &Span) -> Result<(), SolverError> {
    let limit = 2f64.powi(30) * span.quantum;
    match scene.particles.position.iter().position(|x| (*x - span.origin).abs().max_element() >= limit) {
        None => Ok(()),
        Some(i) => Err(SolverError::Gpu(format!(
            "particle {i} lies {:.3e} m from its scene's centre, beyond the {limit:.3e} m the device's position grid reaches \
             (2^30 quanta of 1/65536 of the smallest radius)",
            (scene.particles.position[i] - span.origin).length()
        ))),
    }
}

/// Checks that the batch's counts fit the packed words of layout.wgsl.
pub fn check_counts(scenes: &[&Scene], spans: &[Span]) -> Result<(), SolverError> {
    let t = totals(spans);
    let too_many = |what: &str, n: usize, max: usize| {
        Err(SolverError::Gpu(format!(
            "the device holds at most {max} {what}; this batch has {n}"
        )))
    };
    if scenes.len() > MAX_SCENES {
        return too_many("scenes per batch", scenes.len(), MAX_SCENES);
    }
    if let Some(s) = scenes.iter().find(|s| s.materials.len() > MAX_MATERIALS) {
        return too_many("materials per scene", s.materials.len(), MAX_MATERIALS);
    }
    if t.particles > SLOT_INDEX as usize || t.walls > SLOT_INDEX as usize {
        return too_many(
            "particles and walls",
            t.particles.max(t.walls),
            SLOT_INDEX as usize,
        );
    }
    if t.bond_models > BOND_MODEL as usize {
        return too_many("bond models", t.bond_models, BOND_MODEL as usize);
    }
    Ok(())
}

/// What the adapter allows, as the plan needs it.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct Limits {
    /// `max_storage_buffer_binding_size` [bytes]
    pub binding: u64,
    /// `max_buffer_size` [bytes]
    pub buffer: u64,
    /// `min_storage_buffer_offset_alignment` [bytes]
    pub align: u64,
}

impl Limits {
    pub fn of(l: &wgpu::Limits) -> Limits {
        Limits {
            binding: l.max_storage_buffer_binding_size,
            buffer: l.max_buffer_size,
            align: l.min_storage_buffer_offset_alignment as u64,
        }
    }
}

/// How the batch is cut into chunks, and the wall-sum blocks that follow from that.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Plan {
    pub chunks: Vec<Chunk>,
    /// Slots each chunk's list holds at upload.
    pub live: Vec<u32>,
    /// Each chunk's run of `bond_list`: first entry and length.
    pub lists: Vec<(usize, usize)>,
    /// Bonds in each chunk's window (from `Chunk::bond_window`).
    pub windows: Vec<usize>,
    /// Runs of bonds for the bond pass, each within one binding and aligned.
    pub bond_chunks: Vec<BondChunk>,
    pub blocks: Vec<ReduceBlock>,
    /// Per wall of the batch: its first partial sum and their number.
    pub partials: Vec<(u32, u32)>,
    pub partial_count: usize,
}

/// Slots particle `i` of `scene` has in the host lists: partners both ways and wall candidates.
fn slots_of(scene: &Scene, i: usize) -> usize {
    let c = &scene.contacts;
    let p = &c.pairs;
    let w = &c.walls;
    (p.offsets[i + 1] - p.offsets[i]) as usize
        + (p.reverse_offsets[i + 1] - p.reverse_offsets[i]) as usize
        + WALL_SLOTS as usize * (w.offsets[i + 1] - w.offsets[i]) as usize
}

/// A chunk being filled.
#[derive(Clone, Copy)]
struct Open {
    first: usize,
    count: usize,
    slots: usize,
    ends: usize,
    /// Global bond indices touched: lowest and one past the highest.
    bonds: Option<(usize, usize)>,
}

impl Open {
    fn at(first: usize) -> Open {
        Open {
            first,
            count: 0,
            slots: 0,
            ends: 0,
            bonds: None,
        }
    }

    fn window(&self, align: usize) -> (usize, usize) {
        match self.bonds {
            None => (0, 0),
            Some((lo, hi)) => {
                let start = lo - lo % align;
                (start, hi - start)
            }
        }
    }
}

/// Cuts the batch into chunks. The scenes' host lists must be valid and their bond index built.
pub fn plan(scenes: &[&Scene], spans: &[Span], limits: &Limits) -> Result<Plan, SolverError> {
    let region = (limits.binding.min(limits.buffer).min(MAX_REGION_BYTES) / SLOT_BYTES) as usize;
    let window_max = (limits.binding / WINDOW_ELEMENT) as usize;
    let list_max = (limits.binding / 4) as usize;
    // A window that starts at a multiple of `align` elements starts aligned for any element size.
    let align = limits.align.max(4) as usize;
    let fits =
        |o: &Open| capacity_for(o.slots) <= region && o.window(align).1 <= window_max && o.ends <= list_max;
    let mut closed: Vec<Open> = Vec::new();
    let mut open = Open::at(0);
    for (scene, span) in scenes.iter().zip(spans) {
        let b = &scene.bonds;
        for i in 0..span.particles {
            let ends =
                &b.per_particle[b.per_particle_offsets[i] as usize..b.per_particle_offsets[i + 1] as usize];
            let slots = slots_of(scene, i);
            let with = |o: Open| {
                let mut o = o;
                o.count += 1;
                o.slots += slots;
                o.ends += ends.len();
                for &k in ends {
                    let k = k as usize + span.bond_base;
                    o.bonds = Some(o.bonds.map_or((k, k + 1), |(lo, hi)| (lo.min(k), hi.max(k + 1))));
                }
                o
            };
            let next = with(open);
            if fits(&next) {
                open = next;
                continue;
            }
            let alone = with(Open::at(span.particle_base + i));
            if open.count == 0 || !fits(&alone) {
                let (start, len) = alone.window(align);
                return Err(SolverError::Gpu(format!(
                    "particle {i} alone needs more device storage than one binding holds ({slots} slots, or bonds \
                     spanning {len} bonds from bond {start}: number the particles so that bonded ones are close)"
                )));
            }
            closed.push(open);
            open = alone;
        }
    }
    closed.push(open);

    let mut p = Plan::default();
    let list_align = (align / 4).max(1);
    let mut list_end = 0usize;
    for (index, o) in closed.iter().enumerate() {
        let (window, window_len) = o.window(align);
        p.chunks.push(Chunk {
            first: o.first as u32,
            count: o.count as u32,
            csr: (o.first + index) as u32,
            index: index as u32,
            capacity: capacity_for(o.slots) as u32,
            bond_window: window as u32,
            ..Chunk::default()
        });
        p.live.push(o.slots as u32);
        p.windows.push(window_len);
        let start = list_end.next_multiple_of(list_align);
        p.lists.push((start, o.ends));
        list_end = start + o.ends;
    }

    let bonds = totals(spans).bonds;
    let per = (window_max - window_max % align).max(align);
    for first in (0..bonds).step_by(per) {
        p.bond_chunks.push(BondChunk {
            first: first as u32,
            count: (bonds - first).min(per) as u32,
            ..BondChunk::default()
        });
    }

    // Blocks per wall in particle order, so each wall's partials are consecutive; then grouped
    // by chunk for the per-chunk dispatches.
    let mut per_chunk: Vec<Vec<ReduceBlock>> = vec![Vec::new(); p.chunks.len()];
    for span in spans {
        for w in span.wall_base..span.wall_base + span.walls {
            let base = p.partial_count;
            for (c, ch) in p.chunks.iter().enumerate() {
                let lo = (ch.first as usize).max(span.particle_base);
                let hi = ((ch.first + ch.count) as usize).min(span.particle_base + span.particles);
                for start in (lo..hi).step_by(REDUCE_CHUNK as usize) {
                    per_chunk[c].push(ReduceBlock {
                        wall: w as u32,
                        start: start as u32,
                        end: (start + REDUCE_CHUNK as usize).min(hi) as u32,
                        out: p.partial_count as u32,
                    });
                    p.partial_count += 1;
                }
            }
            p.partials.push((base as u32, (p.partial_count - base) as u32));
        }
    }
    for (ch, blocks) in p.chunks.iter_mut().zip(per_chunk) {
        ch.block_base = p.blocks.len() as u32;
        ch.block_count = blocks.len() as u32;
        p.blocks.extend(blocks);
    }
    Ok(p)
}

impl Plan {
    /// The largest chunk capacity: the size of the build's scratch.
    pub fn max_capacity(&self) -> usize {
        self.chunks.iter().map(|c| c.capacity as usize).max().unwrap_or(0)
    }
}

/// Per-scene parameters, material tables and walls: small, so they are sent before every advance
/// (a script may change gravity, Δt, an interaction or a plate's velocity between advances).
pub struct Settings {
    pub scenes: Vec<SceneParams>,
    pub pair_constants: Vec<PairConstants>,
    pub speed_limit: Vec<f32>,
    pub walls: Vec<Wall>,
    pub bond_models: Vec<BondModel>,
}

impl Settings {
    pub fn new(scenes: &[&Scene], spans: &[Span], plan: &Plan) -> Settings {
        let mut out = Settings {
            scenes: Vec::new(),
            pair_constants: Vec::new(),
            speed_limit: Vec::new(),
            walls: Vec::new(),
            bond_models: Vec::new(),
        };
        for (s, (scene, span)) in scenes.iter().zip(spans).enumerate() {
            out.scenes
                .push(scene_params(scene, span, out.pair_constants.len()));
            out.pair_constants.extend(
                scene
                    .pair_constants()
                    .iter()
                    .map(|c| c.as_ref().map(PairConstants::from).unwrap_or_default()),
            );
            out.speed_limit.extend(
                scene
                    .materials
                    .iter()
                    .map(|m| (0.1 * (m.youngs / m.density).sqrt()) as f32),
            );
            out.bond_models
                .extend(scene.bond_models.iter().map(BondModel::from));
            let built = &scene.contacts.walls_built_at;
            for (w, wall) in scene.walls.iter().enumerate() {
                let mut gw = device_wall(wall, span);
                gw.scene = s as u32;
                if built.len() == scene.walls.len() {
                    gw.built = vec4(built[w] - wall.displacement, 0.0);
                }
                (gw.partial_base, gw.partial_count) = plan.partials[span.wall_base + w];
                out.walls.push(gw);
            }
        }
        out
    }
}

/// Cell size of the neighbour grid: the largest candidate distance, with a margin against the
/// rounding of x / cell at cell borders.
fn cell_size(scene: &Scene, skin: f64) -> f32 {
    let r_max = scene.particles.radius.iter().cloned().fold(0.0, f64::max);
    ((2.0 * r_max + skin) * 1.001).max(1e-30) as f32
}

fn scene_params(scene: &Scene, span: &Span, pair_base: usize) -> SceneParams {
    let o = span.origin;
    let skin = scene.skin();
    // The box the health check uses: fixed at the first step (health::fixed_domain, which the
    // backend has called by now).
    let (lo, hi) = scene
        .options
        .domain
        .or(scene.derived_domain)
        .unwrap_or_else(|| health::domain(scene));
    SceneParams {
        gravity: vec4(scene.options.gravity, scene.options.dt.unwrap_or(0.0) as f32),
        domain_lo: vec4(lo - o, skin as f32),
        domain_hi: vec4(hi - o, cell_size(scene, skin)),
        particle_base: span.particle_base as u32,
        particle_count: span.particles as u32,
        wall_base: span.wall_base as u32,
        wall_count: span.walls as u32,
        material_base: span.material_base as u32,
        material_count: span.materials as u32,
        pair_base: pair_base as u32,
        bond_base: span.bond_base as u32,
        bond_count: span.bonds as u32,
        local_damping: scene.options.local_damping as f32,
        attractive: scene.options.attractive_normal as u32,
        bonded_contact: scene.options.bonded_contact as u32,
        quantum: span.quantum as f32,
        seed_lo: scene.options.seed as u32,
        seed_hi: (scene.options.seed >> 32) as u32,
        external_forces: has_external(scene) as u32,
        adhesion: scene.options.adhesion_force as f32,
        ..Default::default()
    }
}

/// Whether any particle of the scene has an external force.
pub fn has_external(scene: &Scene) -> bool {
    scene.particles.external_force.iter().any(|f| *f != DVec3::ZERO)
}

/// A wall in local coordinates, with no travel yet.
fn device_wall(wall: &crate::scene::Wall, span: &Span) -> Wall {
    let (point, axis, w_normal, w_velocity, kind) = match wall.shape {
        WallShape::Plate {
            point,
            normal,
            radius,
        } => (point, normal, radius.unwrap_or(0.0), 0.0, WALL_PLATE),
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => (base, axis, radius, height, WALL_CYLINDER),
    };
    let (point_grid, point_off) = to_grid(point - span.origin, span.quantum);
    let (motion, params, lag) = match wall.motion {
        WallMotion::Prescribed => (MOTION_PRESCRIBED, [0.0; 4], 0.0),
        WallMotion::Servo {
            target,
            gain,
            max_speed,
        } => (MOTION_SERVO, [target, gain, max_speed, 0.0], 0.0),
        WallMotion::Spring {
            stiffness,
            mass,
            crosshead_speed,
            lag,
        } => (MOTION_SPRING, [stiffness, mass, crosshead_speed, lag], lag),
    };
    Wall {
        point_grid,
        point_off,
        normal: vec4(axis, w_normal as f32),
        velocity: vec4(wall.velocity, w_velocity as f32),
        force: vec4(wall.force, 0.0),
        moment: vec4(wall.moment, 0.0),
        kind,
        motion,
        material: wall.material.0,
        motion_params: params.map(|p| p as f32),
        lag: lag as f32,
        ..Wall::default()
    }
}

/// A local position on the grid of quanta `h`.
pub fn to_position(x: DVec3, h: f64) -> Position {
    let (g, o) = to_grid(x, h);
    Position {
        grid: [g[0], g[1], g[2]],
        off: [o[0], o[1], o[2]],
    }
}

pub fn from_position(p: Position, h: f64) -> DVec3 {
    from_grid(
        [p.grid[0], p.grid[1], p.grid[2], 0],
        [p.off[0], p.off[1], p.off[2], 0.0],
        h,
    )
}

/// The per-particle arrays of the batch.
#[derive(Default)]
pub struct ParticleColumns {
    pub particles: Vec<Particle>,
    pub pos: Vec<Position>,
    pub vel: Vec<[f32; 3]>,
    pub omega: Vec<[f32; 3]>,
    pub built: Vec<[f32; 3]>,
    /// Empty when no scene has external forces.
    pub external_force: Vec<[f32; 3]>,
}

impl ParticleColumns {
    pub fn new(scenes: &[&Scene], spans: &[Span]) -> ParticleColumns {
        let n = totals(spans).particles;
        let external = scenes.iter().any(|s| has_external(s));
        let mut c = ParticleColumns::default();
        for (s, (scene, span)) in scenes.iter().zip(spans).enumerate() {
            let o = span.origin;
            let pt = &scene.particles;
            for i in 0..span.particles {
                let fixed = if pt.fixed[i] { FIXED_BIT } else { 0 };
                c.particles.push(Particle {
                    radius: pt.radius[i] as f32,
                    mass: pt.mass[i] as f32,
                    inertia: pt.inertia[i] as f32,
                    packed: pt.material[i].0 | ((s as u32) << SCENE_SHIFT) | fixed,
                });
                c.pos.push(to_position(pt.position[i] - o, span.quantum));
                c.vel.push(v3(pt.velocity[i]));
                c.omega.push(v3(pt.angular_velocity[i]));
                c.built.push(v3(scene.contacts.built_at[i] - o));
            }
            if external {
                c.external_force.extend(pt.external_force.iter().map(|f| v3(*f)));
            }
        }
        debug_assert_eq!(c.particles.len(), n);
        c
    }
}

/// The scenes overlapping the global particle range `range`, each with its local part of it.
fn scenes_in(spans: &[Span], range: Range<usize>) -> impl Iterator<Item = (usize, Range<usize>)> + '_ {
    spans.iter().enumerate().filter_map(move |(s, span)| {
        let r = span.particle_range();
        let (lo, hi) = (range.start.max(r.start), range.end.min(r.end));
        (lo < hi).then(|| (s, lo - r.start..hi - r.start))
    })
}

/// The scenes overlapping the global bond range `range`, likewise.
fn scenes_with_bonds(
    spans: &[Span],
    range: Range<usize>,
) -> impl Iterator<Item = (usize, Range<usize>)> + '_ {
    spans.iter().enumerate().filter_map(move |(s, span)| {
        let r = span.bond_range();
        let (lo, hi) = (range.start.max(r.start), range.end.min(r.end));
        (lo < hi).then(|| (s, lo - r.start..hi - r.start))
    })
}

fn chunk_range(c: &Chunk) -> Range<usize> {
    c.first as usize..(c.first + c.count) as usize
}

/// One device slot from a code and a 3-vector.
fn slot(code: u32, v: DVec3) -> [u32; 4] {
    let b = bits3(v3(v));
    [code, b[0], b[1], b[2]]
}

/// A chunk's contact lists in device order (layout.wgsl).
pub struct ChunkLists {
    pub slots: Vec<[u32; 4]>,
    /// δ_max beside each slot (a wall candidate's at its first slot).
    pub overlaps: Vec<f32>,
    /// CSR: count + 1 entries, local to the chunk's buffer.
    pub offsets: Vec<u32>,
}

/// A chunk's lists from the host lists.
pub fn chunk_lists(scenes: &[&Scene], spans: &[Span], chunk: &Chunk) -> ChunkLists {
    let mut slots = Vec::new();
    let mut overlaps = Vec::new();
    let mut offsets = Vec::with_capacity(chunk.count as usize + 1);
    for (s, local) in scenes_in(spans, chunk_range(chunk)) {
        let (c, span) = (&scenes[s].contacts, &spans[s]);
        let (p, w) = (&c.pairs, &c.walls);
        let pb = span.particle_base as u32;
        let touch = |on: bool| if on { SLOT_TOUCH } else { 0 };
        for i in local {
            offsets.push(slots.len() as u32);
            for k in w.offsets[i] as usize..w.offsets[i + 1] as usize {
                let code = SLOT_WALL | (span.wall_base as u32 + w.wall[k]) | touch(w.touching[k]);
                slots.push(slot(code, w.tangential[k]));
                slots.push(slot(0, w.force_on_wall[k]));
                slots.push(slot(0, w.moment_on_wall[k]));
                overlaps.extend([w.max_overlap[k] as f32, 0.0, 0.0]);
            }
            for k in p.offsets[i] as usize..p.offsets[i + 1] as usize {
                slots.push(slot((p.j[k] + pb) | touch(p.touching[k]), p.tangential[k]));
                overlaps.push(p.max_overlap[k] as f32);
            }
            // The mirror image of the partner's spring, negated in f32 so the copies stay exact.
            for r in p.reverse_offsets[i] as usize..p.reverse_offsets[i + 1] as usize {
                let k = p.reverse_slots[r] as usize;
                let xi = v3(p.tangential[k]).map(|x| -x);
                let b = bits3(xi);
                slots.push([(p.i[k] + pb) | touch(p.touching[k]), b[0], b[1], b[2]]);
                overlaps.push(p.max_overlap[k] as f32);
            }
        }
    }
    offsets.push(slots.len() as u32);
    ChunkLists {
        slots,
        overlaps,
        offsets,
    }
}

/// A chunk's run of `bond_list` (bond index within the chunk's window, BOND_SIDE_B for the b end)
/// and its CSR (count + 1 entries, local to the run).
pub fn chunk_bond_list(scenes: &[&Scene], spans: &[Span], chunk: &Chunk) -> (Vec<u32>, Vec<u32>) {
    let mut list = Vec::new();
    let mut offsets = Vec::with_capacity(chunk.count as usize + 1);
    for (s, local) in scenes_in(spans, chunk_range(chunk)) {
        let (b, span) = (&scenes[s].bonds, &spans[s]);
        for i in local {
            offsets.push(list.len() as u32);
            for &k in
                &b.per_particle[b.per_particle_offsets[i] as usize..b.per_particle_offsets[i + 1] as usize]
            {
                let entry = k + span.bond_base as u32 - chunk.bond_window;
                let side = if b.a[k as usize] as usize == i {
                    0
                } else {
                    BOND_SIDE_B
                };
                list.push(entry | side);
            }
        }
    }
    offsets.push(list.len() as u32);
    (list, offsets)
}

/// The device bonds and their history for the global bond range `range`.
pub fn bond_columns(scenes: &[&Scene], spans: &[Span], range: Range<usize>) -> (Vec<Bond>, Vec<BondHistory>) {
    let mut bonds = Vec::with_capacity(range.len());
    let mut history = Vec::with_capacity(range.len());
    for (s, local) in scenes_with_bonds(spans, range) {
        let (b, span) = (&scenes[s].bonds, &spans[s]);
        let pb = span.particle_base as u32;
        for k in local {
            // L₀/h as whole quanta and a fraction, for the exact stretch (bond.wgsl).
            let q = b.length0[k] / span.quantum;
            let intact = if b.intact[k] { BOND_INTACT } else { 0 };
            let evaluated = if b.evaluated[k] { BOND_EVALUATED } else { 0 };
            bonds.push(Bond {
                a: b.a[k] + pb,
                b: b.b[k] + pb,
                diameter: b.diameter[k] as f32,
                length0_whole: q.floor() as u32,
                length0_frac: (q - q.floor()) as f32,
                status: (span.bond_model_base + b.model[k].index()) as u32 | intact | evaluated,
                events: b.events[k],
                plastic_strain: b.plastic_strain[k] as f32,
            });
            history.push(BondHistory {
                d: bits3(v3(b.axis[k])),
                shear: bits3(v3(b.shear[k])),
                moment: bits3(v3(b.torsion[k] + b.bending[k])),
            });
        }
    }
    (bonds, history)
}

/// The device's per-particle state of one scene (slices over its particles).
pub struct DeviceParticles<'a> {
    pub pos: &'a [Position],
    pub vel: &'a [[f32; 3]],
    pub omega: &'a [[f32; 3]],
    pub force: &'a [[f32; 3]],
    pub torque: &'a [[f32; 3]],
    pub built: &'a [[f32; 3]],
    pub peak_overlap: &'a [f32],
}

/// Writes `d` into the scene at `span` (positions back in global coordinates).
pub fn unpack_particles(scene: &mut Scene, span: &Span, d: &DeviceParticles) {
    let o = span.origin;
    let p = &mut scene.particles;
    for i in 0..span.particles {
        p.position[i] = o + from_position(d.pos[i], span.quantum);
        p.velocity[i] = from_v3(d.vel[i]);
        p.angular_velocity[i] = from_v3(d.omega[i]);
        p.force[i] = from_v3(d.force[i]);
        p.torque[i] = from_v3(d.torque[i]);
    }
    let c = &mut scene.contacts;
    let peak = d.peak_overlap.iter().fold(0.0f32, |a, &b| a.max(b));
    c.peak_overlap = c.peak_overlap.max(peak as f64);
    c.built_at = d.built.iter().map(|b| o + from_v3(*b)).collect();
}

/// Moves the scene's walls by their travel and takes their forces and the travel at the last
/// list build. `walls` holds the scene's walls.
pub fn unpack_walls(scene: &mut Scene, span: &Span, walls: &[Wall]) {
    let mut built = Vec::with_capacity(walls.len());
    for (wall, d) in scene.walls.iter_mut().zip(walls) {
        let travel = from_grid(d.travel_grid, d.travel_off, span.quantum);
        built.push(wall.displacement + DVec3::new(d.built[0] as f64, d.built[1] as f64, d.built[2] as f64));
        wall.translate(travel);
        wall.velocity = DVec3::new(d.velocity[0] as f64, d.velocity[1] as f64, d.velocity[2] as f64);
        wall.force = DVec3::new(d.force[0] as f64, d.force[1] as f64, d.force[2] as f64);
        wall.moment = DVec3::new(d.moment[0] as f64, d.moment[1] as f64, d.moment[2] as f64);
        if let WallMotion::Spring { lag, .. } = &mut wall.motion {
            *lag = d.lag as f64;
        }
    }
    scene.contacts.walls_built_at = built;
}

/// The host lists of one scene, filled particle by particle from device slots.
pub struct ListBuilder {
    pairs: PairList,
    walls: WallList,
}

impl ListBuilder {
    pub fn new(particles: usize) -> ListBuilder {
        let mut b = ListBuilder {
            pairs: PairList::default(),
            walls: WallList::default(),
        };
        b.pairs.offsets.reserve(particles + 1);
        b.pairs.offsets.push(0);
        b.walls.offsets.reserve(particles + 1);
        b.walls.offsets.push(0);
        b
    }

    /// Adds the next particle, local index `i`, from its device slots and the δ_max beside them.
    /// Partners j < i are the mirror copies of slots that the host keeps at j.
    pub fn push(&mut self, span: &Span, i: usize, slots: &[[u32; 4]], overlaps: &[f32]) {
        let g = (span.particle_base + i) as u32;
        let v = |s: &[u32; 4]| from_v3(floats3([s[1], s[2], s[3]]));
        let mut k = 0;
        while k < slots.len() && slots[k][0] & SLOT_WALL != 0 {
            let w = &mut self.walls;
            w.particle.push(i as u32);
            w.wall.push((slots[k][0] & SLOT_INDEX) - span.wall_base as u32);
            w.tangential.push(v(&slots[k]));
            w.max_overlap.push(overlaps[k] as f64);
            w.touching.push(slots[k][0] & SLOT_TOUCH != 0);
            let f = floats3([slots[k + 1][0], slots[k + 1][1], slots[k + 1][2]]);
            let m = floats3([slots[k + 2][0], slots[k + 2][1], slots[k + 2][2]]);
            w.force_on_wall.push(from_v3(f));
            w.moment_on_wall.push(from_v3(m));
            k += WALL_SLOTS as usize;
        }
        self.walls.offsets.push(self.walls.particle.len() as u32);
        for (s, &d_max) in slots[k..].iter().zip(&overlaps[k..]) {
            let j = s[0] & SLOT_INDEX;
            if j > g {
                let p = &mut self.pairs;
                p.i.push(i as u32);
                p.j.push(j - span.particle_base as u32);
                p.tangential.push(v(s));
                p.max_overlap.push(d_max as f64);
                p.touching.push(s[0] & SLOT_TOUCH != 0);
            }
        }
        self.pairs.offsets.push(self.pairs.i.len() as u32);
    }

    /// The finished lists. The device keeps no per-pair results (each particle sums its own), so
    /// the host's per-slot results are zero but for the wall slots' force and moment; every step
    /// recomputes them before use.
    pub fn finish(self, particles: usize) -> (PairList, WallList) {
        let (mut pairs, mut walls) = (self.pairs, self.walls);
        let m = pairs.len();
        pairs.force_on_j = vec![DVec3::ZERO; m];
        pairs.torque_on_j = vec![DVec3::ZERO; m];
        crate::neighbours::index_reverse(&mut pairs, particles);
        walls.torque_on_particle = vec![DVec3::ZERO; walls.len()];
        (pairs, walls)
    }
}

/// The device's bond arrays over a run of bonds of one scene.
pub struct DeviceBonds<'a> {
    pub bonds: &'a [Bond],
    pub history: &'a [BondHistory],
    pub out: &'a [BondOut],
    pub released: &'a [f32],
}

/// Writes `d`, the bonds `local` of the scene at `span`, into the scene. Breaks since the bonds were
/// last read are added to `breaks` as (step counted as `log_breaks` does, bond, record).
pub fn unpack_bonds(
    scene: &mut Scene,
    span: &Span,
    local: Range<usize>,
    d: &DeviceBonds,
    breaks: &mut Vec<(u32, usize, BreakRecord)>,
) {
    let b = &mut scene.bonds;
    for (n, k) in local.enumerate() {
        let e = &d.bonds[n];
        let h = &d.history[n];
        let o = &d.out[n];
        let intact = e.status & BOND_INTACT != 0;
        b.microcracks += e.events.wrapping_sub(b.events[k]) as u64;
        b.events[k] = e.events;
        b.evaluated[k] = e.status & BOND_EVALUATED != 0;
        b.plastic_strain[k] = e.plastic_strain as f64;
        b.microcrack_energy += d.released[n] as f64;
        if intact {
            let dd = from_v3(floats3(h.d));
            let axis = dd / dd.length();
            let moment = from_v3(floats3(h.moment));
            let torsion = moment.dot(axis) * axis;
            b.axis[k] = axis;
            b.shear[k] = from_v3(floats3(h.shear));
            b.torsion[k] = torsion;
            b.bending[k] = moment - torsion;
            let force = from_v3(o.force);
            let couple = (0.5 * dd.length()) * axis.cross(force);
            let m = from_v3(o.moment);
            b.force_on_a[k] = force;
            b.torque_on_a[k] = couple - m;
            b.torque_on_b[k] = couple + m;
        } else {
            b.force_on_a[k] = DVec3::ZERO;
            b.torque_on_a[k] = DVec3::ZERO;
            b.torque_on_b[k] = DVec3::ZERO;
        }
        if b.intact[k] && !intact {
            // A bond that broke in this advance: its history words hold the break record.
            let grid = h.d.map(|x| x as i32);
            let off = floats3(h.shear);
            let midpoint = span.origin
                + from_grid(
                    [grid[0], grid[1], grid[2], 0],
                    [off[0], off[1], off[2], 0.0],
                    span.quantum,
                );
            let step = h.moment[1];
            breaks.push((
                step,
                k,
                BreakRecord {
                    time: 0.0,
                    step: step as u64,
                    bond: k as u32,
                    a: b.a[k],
                    b: b.b[k],
                    midpoint: midpoint.to_array(),
                    mode: FAILURE_MODES[h.moment[2] as usize],
                    ratio: f32::from_bits(h.moment[0]) as f64,
                },
            ));
        }
        b.intact[k] = intact;
    }
}

/// Logs the breaks of this advance in the CPU's order (by step, then bond), with the step and
/// time they happened at (the scene's step counter and clock have not yet moved past this
/// advance).
pub fn log_breaks(scene: &mut Scene, mut breaks: Vec<(u32, usize, BreakRecord)>) {
    let dt = scene.options.dt.unwrap_or(0.0);
    // After lean advances the records count from the last read-back, not from this advance.
    let (time, steps) = scene
        .unsynced
        .map_or((scene.time, scene.steps), |u| (u.time, u.steps));
    breaks.sort_by_key(|(step, k, _)| (*step, *k));
    for (step, _, mut r) in breaks {
        // The clock as the CPU advances it, one Δt at a time.
        r.time = (0..step).fold(time, |t, _| t + dt);
        r.step = steps + step as u64;
        scene.bonds.breaks.push(r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neighbours;
    use crate::scene::{Interaction, Material, ParticleId};

    /// A row of touching spheres along x, every neighbour bonded, on a plate.
    fn row(n: usize) -> Scene {
        let mut s = Scene::new();
        let m = s.add_material(Material::new("grain", 2500.0, 1e8, 0.3).unwrap());
        s.set_interaction(m, m, Interaction::new(0.5, 0.5, 0.0).unwrap())
            .unwrap();
        s.add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal: DVec3::Z,
                radius: None,
            },
            m,
        )
        .unwrap();
        let model = s.add_bond_model(crate::scene::BondModel {
            youngs: 1e8,
            poisson: 0.3,
            law: crate::scene::BondLaw::Elastic(crate::scene::ElasticLimits {
                tensile_strength: 1e9,
                shear_strength: 1e9,
            }),
            damping: 0.0,
        });
        for k in 0..n {
            s.add_sphere(DVec3::new(k as f64 * 1.9e-3, 0.0, 0.99e-3), 1e-3, m)
                .unwrap();
        }
        for k in 1..n {
            s.add_bond(ParticleId(k as u32 - 1), ParticleId(k as u32), 1e-3, model)
                .unwrap();
        }
        s.bonds.ensure_index(n);
        let skin = s.skin();
        neighbours::rebuild(&mut s.contacts, &s.particles, &s.walls, skin);
        s
    }

    #[test]
    fn chunks_respect_the_binding_and_cover_every_particle_once() {
        let scenes = [row(500), row(300)];
        let refs: Vec<&Scene> = scenes.iter().collect();
        let spans = spans(&refs);
        // One binding holds 3000 slots: the chunks must stay below that.
        let limits = Limits {
            binding: 3000 * SLOT_BYTES,
            buffer: 1 << 30,
            align: 256,
        };
        let p = plan(&refs, &spans, &limits).unwrap();
        assert!(p.chunks.len() > 1, "{} chunks", p.chunks.len());
        let mut next = 0;
        for (c, ch) in p.chunks.iter().enumerate() {
            assert_eq!(ch.first, next);
            assert_eq!(ch.csr, ch.first + c as u32);
            assert!(ch.capacity as u64 * SLOT_BYTES <= limits.binding);
            assert!(ch.bond_window % 256 == 0);
            assert!(p.windows[c] as u64 * WINDOW_ELEMENT <= limits.binding);
            next += ch.count;
            let lists = chunk_lists(&refs, &spans, ch);
            assert_eq!(lists.slots.len(), p.live[c] as usize);
            assert_eq!(lists.overlaps.len(), p.live[c] as usize);
            assert_eq!(lists.offsets.len(), ch.count as usize + 1);
            let (list, _) = chunk_bond_list(&refs, &spans, ch);
            assert!(list.iter().all(|&e| ((e & !BOND_SIDE_B) as usize) < p.windows[c]));
        }
        assert_eq!(next as usize, 800);
        // Every particle's wall slots are summed by exactly one block of its wall.
        for (w, &(base, count)) in p.partials.iter().enumerate() {
            let covered: usize = p
                .blocks
                .iter()
                .filter(|b| b.wall == w as u32)
                .map(|b| (b.end - b.start) as usize)
                .sum();
            assert_eq!(covered, if w == 0 { 500 } else { 300 });
            assert!(p
                .blocks
                .iter()
                .filter(|b| b.wall == w as u32)
                .all(|b| b.out >= base && b.out < base + count));
        }
    }

    /// Host lists → device slots → host lists gives the same lists.
    #[test]
    fn lists_survive_the_round_trip() {
        let mut s = row(40);
        for k in 0..s.contacts.pairs.len() {
            s.contacts.pairs.tangential[k] = DVec3::new(k as f64, 0.5, -0.25) * 1e-6;
            s.contacts.pairs.touching[k] = k % 3 != 0;
            s.contacts.pairs.max_overlap[k] = k as f64 * 1e-6;
        }
        for k in 0..s.contacts.walls.len() {
            s.contacts.walls.tangential[k] = DVec3::new(0.0, k as f64, 1.0) * 1e-7;
            s.contacts.walls.max_overlap[k] = 1e-6 + k as f64 * 1e-7;
        }
        let refs = [&s];
        let spans = spans(&refs);
        let p = plan(
            &refs,
            &spans,
            &Limits {
                binding: 1 << 27,
                buffer: 1 << 31,
                align: 32,
            },
        )
        .unwrap();
        let mut b = ListBuilder::new(40);
        for ch in &p.chunks {
            let lists = chunk_lists(&refs, &spans, ch);
            for local in 0..ch.count as usize {
                let i = ch.first as usize + local;
                let at = lists.offsets[local] as usize..lists.offsets[local + 1] as usize;
                b.push(&spans[0], i, &lists.slots[at.clone()], &lists.overlaps[at]);
            }
        }
        let (pairs, walls) = b.finish(40);
        let (hp, hw) = (&s.contacts.pairs, &s.contacts.walls);
        assert_eq!(
            (&pairs.offsets, &pairs.j, &pairs.touching),
            (&hp.offsets, &hp.j, &hp.touching)
        );
        assert_eq!(
            (&pairs.reverse_offsets, &pairs.reverse_slots),
            (&hp.reverse_offsets, &hp.reverse_slots)
        );
        let f32_of = |v: &DVec3| v3(*v);
        assert!(pairs
            .tangential
            .iter()
            .map(f32_of)
            .eq(hp.tangential.iter().map(f32_of)));
        assert_eq!((&walls.offsets, &walls.wall), (&hw.offsets, &hw.wall));
        assert!(walls
            .tangential
            .iter()
            .map(f32_of)
            .eq(hw.tangential.iter().map(f32_of)));
        let rounded = |d: &[f64]| d.iter().map(|&d| d as f32).collect::<Vec<_>>();
        assert_eq!(rounded(&pairs.max_overlap), rounded(&hp.max_overlap));
        assert_eq!(rounded(&walls.max_overlap), rounded(&hw.max_overlap));
    }
}
