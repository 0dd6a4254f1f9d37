// Structs shared by the passes; twin of solver/src/gpu/layout.rs (same names, same fields; a unit
// test compares naga's layout of each struct with the Rust one).
//
// Positions are scene-local (the host subtracts a per-scene origin) and stored as a whole number
// of quanta h (i32; h is a power of two per scene, about r_min/65536) plus an f32 offset below
// h/2. A step adds v·Δt to the small offset, so it is not rounded to the ulp of
// |x| as a plain f32 position would be (which loses up to half an ulp of |x| per step, a
// systematic error for a steady velocity), and re-basing the offset onto the grid is exact.
// Differences of nearby positions are exact in the integer part. Integers are used rather than an
// error-free float sum (hi + lo) because shader compilers may simplify (a + b) − a to b.
//
// Large arrays hold packed 3-vectors: a struct of three scalars has an alignment of 4 and a
// stride of 12 bytes, where an array of vec3 would take 16.

struct V3 {
    x: f32,
    y: f32,
    z: f32,
}

struct I3 {
    x: i32,
    y: i32,
    z: i32,
}

// Three float bit patterns. Break records share storage with bond springs and hold integers, and
// integers must never pass through f32 variables (they may be denormals or NaNs, which a GPU may
// flush or canonicalise), so that storage is u32 and floats go in and out by bitcast.
struct U3 {
    x: u32,
    y: u32,
    z: u32,
}

fn unpack3(v: V3) -> vec3<f32> {
    return vec3<f32>(v.x, v.y, v.z);
}

fn pack3(v: vec3<f32>) -> V3 {
    return V3(v.x, v.y, v.z);
}

fn floats3(u: U3) -> vec3<f32> {
    return bitcast<vec3<f32>>(vec3<u32>(u.x, u.y, u.z));
}

fn bits3(v: vec3<f32>) -> U3 {
    let u = bitcast<vec3<u32>>(v);
    return U3(u.x, u.y, u.z);
}

// Per-particle constants.
struct Particle {
    radius: f32,
    mass: f32,
    inertia: f32,
    // material index in its scene's table (bits below SCENE_SHIFT), scene (up to FIXED_BIT),
    // fixed (FIXED_BIT)
    packed: u32,
}

fn particle_material(p: Particle) -> u32 {
    return p.packed & MATERIAL_MASK;
}

fn particle_scene(p: Particle) -> u32 {
    return (p.packed & ~FIXED_BIT) >> SCENE_SHIFT;
}

fn particle_fixed(p: Particle) -> bool {
    return (p.packed & FIXED_BIT) != 0u;
}

// A particle position: whole quanta and the offset.
struct Position {
    grid: I3,
    off: V3,
}

// Per-scene parameters (batched scenes never interact: each particle carries its scene).
struct SceneParams {
    // xyz gravity, w = Δt
    gravity: vec4<f32>,
    // lower corner of the health domain (local), w = Verlet skin
    domain_lo: vec4<f32>,
    // upper corner, w = cell size of the neighbour grid
    domain_hi: vec4<f32>,
    particle_base: u32,
    particle_count: u32,
    wall_base: u32,
    wall_count: u32,
    material_base: u32,
    material_count: u32,
    // first PairConstants of this scene: pair_base + m_i · material_count + m_j
    pair_base: u32,
    bond_base: u32,
    bond_count: u32,
    local_damping: f32,
    attractive: u32,
    bonded_contact: u32,
    // h of the position grid [m]
    quantum: f32,
    // the scene's random seed (low, high word)
    seed_lo: u32,
    seed_hi: u32,
    // nonzero: the scene has external forces (otherwise `external_force` holds nothing for it)
    external_forces: u32,
    // F_ad of pairs whose bond broke [N] (0: off; model/hertz_mindlin.wgsl)
    adhesion: f32,
    pad0: u32,
    pad1: u32,
    pad2: u32,
}

// Per-scene progress, written only by the step_end pass.
struct SceneStatus {
    started: u32,
    steps: u32,
    halted: u32,
    // steps made on the device before this advance since the host last read the bonds back (lean
    // advances, gpu/mod.rs): a break record counts its step from there
    before: u32,
}

// Global state of the list builds.
struct Control {
    // nonzero: a list build needed more slots than a chunk has; every kernel stops so the host can
    // grow the lists and go on from the same step
    paused: u32,
    // this step rebuilds the lists
    building: u32,
    builds: u32,
    particles: u32,
    chunks: u32,
    bucket_mask: u32,
    // indirect-dispatch slots gated by `building`: [gated_a, gated_b) before the slot counts are
    // known, [gated_b, gated_end) after them; their templates start at `templates`
    gated_a: u32,
    gated_b: u32,
    gated_end: u32,
    templates: u32,
}

// A run of consecutive particles and the storage that is theirs alone: their contact slots (one
// buffer per chunk) and, inside the batch-wide bond arrays, the window of the bonds they belong to.
// Kernels that touch slots or gather bonds run once per chunk, so no binding exceeds what the
// adapter binds at once.
struct Chunk {
    first: u32,
    count: u32,
    // where the chunk's CSR index starts in `offsets` and `bond_offsets` (count + 1 entries each)
    csr: u32,
    index: u32,
    // slots in the chunk's buffer
    capacity: u32,
    // global index of the first bond of its bond window
    bond_window: u32,
    // its wall-sum blocks
    block_base: u32,
    block_count: u32,
}

// A run of bonds for the bond pass.
struct BondChunk {
    first: u32,
    count: u32,
    pad0: u32,
    pad1: u32,
}

// A plate or cylinder. `point` is the plate point or the cylinder base (local, grid + offset).
struct Wall {
    point_grid: vec4<i32>,
    point_off: vec4<f32>,
    // plate normal or cylinder axis; w = disk radius (0: unbounded) or cylinder radius
    normal: vec4<f32>,
    // w = cylinder height
    velocity: vec4<f32>,
    // travel since upload (grid + offset)
    travel_grid: vec4<i32>,
    travel_off: vec4<f32>,
    // travel at the last list build (xyz): the rebuild test adds the travel since then
    built: vec4<f32>,
    // force of the particles on the wall and its moment about `point`, last step
    force: vec4<f32>,
    moment: vec4<f32>,
    kind: u32,
    motion: u32,
    material: u32,
    scene: u32,
    // parameters of the motion: servo (target force, gain, max speed, 0); spring (stiffness,
    // plate mass, crosshead speed, lag at upload)
    motion_params: vec4<f32>,
    // partial sums of this wall in the reduction
    partial_base: u32,
    partial_count: u32,
    // spring: lag after the last step (read back by the host)
    lag: f32,
    pad0: u32,
}

// One first-level block of the wall sums: the touching slots of `wall` among particles
// [start, end) into partial `out`.
struct ReduceBlock {
    wall: u32,
    start: u32,
    end: u32,
    out: u32,
}

// A bond's data. L₀/h = length0_whole + length0_frac, for the exact stretch (bond.wgsl).
struct Bond {
    a: u32,
    b: u32,
    diameter: f32,
    length0_whole: u32,
    length0_frac: f32,
    // bond model (bits below BOND_INTACT), BOND_INTACT, BOND_EVALUATED
    status: u32,
    events: u32,
    plastic_strain: f32,
}

// What a bond keeps between steps: the separation x_b − x_a of its last step (its axis and length),
// the shear spring, and torsion + bending as one moment (a step only ever uses their sum; it splits
// it anew along the new axis). Once the bond breaks, the same words hold its break record:
// midpoint grid, midpoint offset, then (ratio, step counted from the advance's start, mode).
struct BondHistory {
    d: U3,
    shear: U3,
    moment: U3,
}

// A bond's loads of the last step: the force on a and the moment that is not the couple of that
// force (torque on a = couple − moment, on b = couple + moment; the gather forms the couple).
struct BondOut {
    force: V3,
    moment: V3,
}

// Linear thread index of a dispatch that may use a second dimension for large counts.
fn linear_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * nwg.x * WG;
}

// Linear workgroup index, likewise.
fn linear_group(wid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return wid.x + wid.y * nwg.x;
}

// A position on the grid of quanta h plus an offset.
struct GridPoint {
    grid: vec3<i32>,
    off: vec3<f32>,
}

fn grid_point_of(p: Position) -> GridPoint {
    return GridPoint(vec3<i32>(p.grid.x, p.grid.y, p.grid.z), unpack3(p.off));
}

fn position_of(g: GridPoint) -> Position {
    return Position(I3(g.grid.x, g.grid.y, g.grid.z), pack3(g.off));
}

// Moves `p` by `d` and re-bases the offset onto the grid. For |off| < 2h the products q·h are
// exact and off − q·h is exact (Sterbenz), so the only rounding is that of off + d.
fn grid_add(p: GridPoint, d: vec3<f32>, h: f32) -> GridPoint {
    let off = p.off + d;
    let q = round(off / h);
    return GridPoint(p.grid + vec3<i32>(q), off - q * h);
}

// b − a for two nearby grid points: the whole quanta subtract exactly.
fn grid_sub(b: GridPoint, a: GridPoint, h: f32) -> vec3<f32> {
    return vec3<f32>(b.grid - a.grid) * h + (b.off - a.off);
}

// The approximate f32 position (for cells and the domain check).
fn grid_value(p: GridPoint, h: f32) -> vec3<f32> {
    return vec3<f32>(p.grid) * h + p.off;
}

// Contact slots. A particle's slots list, in this order: its wall candidates, ascending by wall,
// three slots each (the wall code and ξ; the force on the wall and overlap / radius; the moment on
// the wall); then its partners j > i ascending, then j < i ascending, one slot each (the partner
// code and ξ). Every particle of a pair keeps its own copy of the pair's ξ, the mirror image of
// the other's: the contact law is exactly antisymmetric, so the copies stay mirror images.
fn slot_is_wall(s: vec4<u32>) -> bool {
    return (s.x & SLOT_WALL) != 0u;
}

fn slot_index(s: vec4<u32>) -> u32 {
    return s.x & SLOT_INDEX;
}

// Sort key of partner j in the list of particle i: j > i first, then j < i, each ascending.
fn partner_key(j: u32, i: u32) -> u32 {
    return j - i - 1u;
}
