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

// Per-particle constants.
struct Particle {
    radius: f32,
    mass: f32,
    inertia: f32,
    // Index into its scene's material table.
    material: u32,
    scene: u32,
    fixed: u32,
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
    pad0: u32,
}

// Per-scene progress, written only by the step_end pass.
struct SceneStatus {
    started: u32,
    steps: u32,
    halted: u32,
    pad: u32,
}

// Global state of the list builds.
struct Control {
    // nonzero: a list build needed more pair slots than exist; every kernel stops so the host can
    // grow the lists and go on from the same step
    paused: u32,
    // this step rebuilds the lists
    building: u32,
    // live pair slots
    pairs: u32,
    capacity: u32,
    // slots the last build asked for
    needed: u32,
    builds: u32,
    particles: u32,
    bucket_mask: u32,
    // indirect-dispatch slots gated by `building`: [gated_a, gated_b) before the pair count is
    // known, [gated_b, gated_end) after it; their templates start at `templates`
    gated_a: u32,
    gated_b: u32,
    gated_end: u32,
    templates: u32,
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
    // force of the particles on the wall and its moment about `point`, last step
    force: vec4<f32>,
    moment: vec4<f32>,
    kind: u32,
    motion: u32,
    material: u32,
    scene: u32,
    servo_target: f32,
    servo_gain: f32,
    servo_max_speed: f32,
    // wall slot of the scene's first particle; the others follow in particle order
    slot_base: u32,
    // partial sums of this wall in the reduction
    partial_base: u32,
    partial_count: u32,
    pad0: u32,
    pad1: u32,
}

// A bond's fixed data. (L₀/h)² = length0_q2_int (mod 2^32) + length0_q2_frac, for the exact
// stretch (bond.wgsl).
struct Bond {
    a: u32,
    b: u32,
    // index into the batch's bond models
    model: u32,
    scene: u32,
    diameter: f32,
    length0: f32,
    length0_q2_int: u32,
    length0_q2_frac: f32,
}

// A bond's break in this advance: the midpoint (local, grid + offset), the failing ratio, the
// step counted from the advance's start and the failure mode.
struct BondBreak {
    midpoint_grid: vec4<i32>,
    midpoint_off: vec4<f32>,
    ratio: f32,
    step: u32,
    mode: u32,
    pad: u32,
}

// One first-level block of the wall sums: slots [start, end) of `wall` into partial `out`.
struct ReduceBlock {
    wall: u32,
    start: u32,
    end: u32,
    out: u32,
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
