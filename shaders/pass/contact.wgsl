// Particle–particle and particle–wall contacts, one particle of a chunk per thread (CPU:
// cpu/contact_pass.rs and cpu/wall_pass.rs). Each particle evaluates every pair it is part of
// from its own side, writing only its own slots and its own force, torque and peak overlap, so no
// two threads add to one value and no pair needs a per-step result slot: the law is exactly
// antisymmetric (both sides negate n, v_rel, ω_rel and ξ exactly, and round alike), so the two
// evaluations of a pair give exactly opposite forces. The sums run in the CPU's gather order:
// partners j > i, partners j < i, walls; the integration pass adds the bonds.
//
// A wall slot keeps the force on the wall and its moment for the wall sums (wall_sum.wgsl).
// `overlaps` holds each contact's δ_max beside its slot (a wall candidate's at its first slot).

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> pos: array<Position>;
@group(0) @binding(5) var<storage, read> vel: array<V3>;
@group(0) @binding(6) var<storage, read> omega: array<V3>;
@group(0) @binding(7) var<storage, read> pair_constants: array<PairConstants>;
@group(0) @binding(8) var<storage, read> walls: array<Wall>;
@group(0) @binding(9) var<storage, read> offsets: array<u32>;
@group(0) @binding(10) var<storage, read_write> slots: array<vec4<u32>>;
// sums over the particle's contacts (the integration pass adds the rest)
@group(0) @binding(11) var<storage, read_write> force: array<V3>;
@group(0) @binding(12) var<storage, read_write> torque: array<V3>;
// largest overlap / radius of the particle's contacts since the advance began (health.rs names it)
@group(0) @binding(13) var<storage, read_write> peak_overlap: array<f32>;
@group(0) @binding(14) var<storage, read> bond_offsets: array<u32>;
@group(0) @binding(15) var<storage, read> bond_list: array<u32>;
@group(0) @binding(16) var<storage, read> bonds: array<Bond>;
@group(0) @binding(17) var<storage, read> chunk: Chunk;
@group(0) @binding(18) var<storage, read_write> overlaps: array<f32>;

// True if particle `local` of the chunk and q share an intact bond (the CPU's Bonds::bonded).
fn bonded(local: u32, q: u32) -> bool {
    for (var r = bond_offsets[chunk.csr + local]; r < bond_offsets[chunk.csr + local + 1u]; r++) {
        let e = bonds[bond_list[r] & ~BOND_SIDE_B];
        if (e.status & BOND_INTACT) != 0u && (e.a == q || e.b == q) {
            return true;
        }
    }
    return false;
}

// True if particle `local` of the chunk and q were bonded and every bond between them broke (the
// CPU's Bonds::broken_bond): the pairs that adhere.
fn broken_bond(local: u32, q: u32) -> bool {
    var between = false;
    for (var r = bond_offsets[chunk.csr + local]; r < bond_offsets[chunk.csr + local + 1u]; r++) {
        let e = bonds[bond_list[r] & ~BOND_SIDE_B];
        if e.a == q || e.b == q {
            if (e.status & BOND_INTACT) != 0u {
                return false;
            }
            between = true;
        }
    }
    return between;
}

struct Sums {
    f: vec3<f32>,
    t: vec3<f32>,
    peak: f32,
}

// Particle i of the chunk, as every one of its contacts reads it.
struct Own {
    local: u32,
    p: Particle,
    x: GridPoint,
    v: vec3<f32>,
    w: vec3<f32>,
}

fn pair(k: u32, me: Own, sc: SceneParams, sums: ptr<function, Sums>) {
    let s = slots[k];
    let j = slot_index(s);
    let pi = me.p;
    let pj = particles[j];
    let x_i = me.x;
    let d = grid_sub(grid_point_of(pos[j]), x_i, sc.quantum);
    let dist2 = dot(d, d);
    let reach = pi.radius + pj.radius;
    if dist2 >= reach * reach || (sc.bonded_contact == 0u && sc.bond_count > 0u && bonded(me.local, j)) {
        // Not touching: the history of this contact is deleted.
        slots[k] = vec4<u32>(j, 0u, 0u, 0u);
        overlaps[k] = 0.0;
        return;
    }
    let dist = sqrt(dist2);
    let n = d / dist;
    let overlap = reach - dist;
    let arm_i = pi.radius - 0.5 * overlap;
    let arm_j = pj.radius - 0.5 * overlap;
    // Indexed by the ordered material pair, so both sides of the pair read the same constants.
    let mi = particle_material(pi);
    let mj = particle_material(pj);
    let c = pair_constants[sc.pair_base + min(mi, mj) * sc.material_count + max(mi, mj)];
    var inp: ContactInput;
    inp.n = n;
    inp.overlap = overlap;
    inp.arm_i = arm_i;
    inp.arm_j = arm_j;
    let w_j = unpack3(omega[j]);
    inp.v_rel = contact_velocity(me.v, me.w, arm_i, unpack3(vel[j]), w_j, arm_j, n);
    inp.omega_rel = me.w - w_j;
    inp.r_star = pi.radius * pj.radius / reach;
    inp.m_star = pi.mass * pj.mass / (pi.mass + pj.mass);
    inp.inertia = vec2<f32>(pi.inertia, pj.inertia);
    // Both sides of the pair scan their own list and find the same bonds, so they agree on F_ad.
    var f_ad = 0.0;
    if sc.adhesion > 0.0 && sc.bond_count > 0u && broken_bond(me.local, j) {
        f_ad = sc.adhesion;
    }
    let out = hertz_mindlin(c, inp, bitcast<vec3<f32>>(s.yzw), overlaps[k], sc.gravity.w, sc.attractive, f_ad);
    slots[k] = vec4<u32>(j | SLOT_TOUCH, bitcast<vec3<u32>>(out.tangential));
    overlaps[k] = out.max_overlap;
    (*sums).f -= out.force_on_j;
    (*sums).t += out.torque_on_i;
    (*sums).peak = max((*sums).peak, overlap / min(pi.radius, pj.radius));
}

fn wall(k: u32, me: Own, sc: SceneParams, sums: ptr<function, Sums>) {
    let s = slots[k];
    let code = s.x & ~SLOT_TOUCH;
    let w = walls[slot_index(s)];
    let p = me.p;
    // x − point on the grid, so the gap keeps its precision far from the origin.
    let rel = grid_sub(me.x, GridPoint(w.point_grid.xyz, w.point_off.xyz), sc.quantum);
    var t: WallTouch;
    if w.kind == WALL_PLATE {
        t = plate(w.normal.xyz, w.normal.w, rel, p.radius);
    } else {
        t = cylinder(w.normal.xyz, w.normal.w, w.velocity.w, rel, p.radius);
    }
    if t.hit == 0u || t.overlap <= 0.0 {
        slots[k] = vec4<u32>(code, 0u, 0u, 0u);
        slots[k + 1u] = vec4<u32>(0u);
        slots[k + 2u] = vec4<u32>(0u);
        overlaps[k] = 0.0;
        return;
    }
    let arm = p.radius - 0.5 * t.overlap;
    let c = pair_constants[sc.pair_base + particle_material(p) * sc.material_count + w.material];
    var inp: ContactInput;
    inp.n = t.n;
    inp.overlap = t.overlap;
    inp.arm_i = arm;
    inp.arm_j = 0.0;
    inp.v_rel = contact_velocity(me.v, me.w, arm, w.velocity.xyz, vec3<f32>(0.0), 0.0, t.n);
    inp.omega_rel = me.w;
    inp.r_star = p.radius;
    inp.m_star = p.mass;
    inp.inertia = vec2<f32>(p.inertia, F32_MAX);
    // Walls never adhere.
    let out = hertz_mindlin(c, inp, bitcast<vec3<f32>>(s.yzw), overlaps[k], sc.gravity.w, sc.attractive, 0.0);
    let ratio = t.overlap / p.radius;
    slots[k] = vec4<u32>(code | SLOT_TOUCH, bitcast<vec3<u32>>(out.tangential));
    overlaps[k] = out.max_overlap;
    slots[k + 1u] = bitcast<vec4<u32>>(vec4<f32>(out.force_on_j, ratio));
    slots[k + 2u] = bitcast<vec4<u32>>(vec4<f32>(cross(rel + arm * t.n, out.force_on_j), 0.0));
    (*sums).f -= out.force_on_j;
    (*sums).t += out.torque_on_i;
    (*sums).peak = max((*sums).peak, ratio);
}

@compute @workgroup_size(WG)
fn contacts(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let local = linear_index(gid, nwg);
    if local >= chunk.count || control.paused != 0u {
        return;
    }
    let i = chunk.first + local;
    let p = particles[i];
    let s = particle_scene(p);
    if status[s].halted != 0u {
        return;
    }
    let sc = scenes[s];
    let me = Own(local, p, grid_point_of(pos[i]), unpack3(vel[i]), unpack3(omega[i]));
    let start = offsets[chunk.csr + local];
    let end = offsets[chunk.csr + local + 1u];
    var sums = Sums(vec3<f32>(0.0), vec3<f32>(0.0), peak_overlap[i]);
    var k = start;
    while k < end && slot_is_wall(slots[k]) {
        k += WALL_SLOTS;
    }
    let walls_end = k;
    for (; k < end; k++) {
        pair(k, me, sc, &sums);
    }
    for (k = start; k < walls_end; k += WALL_SLOTS) {
        wall(k, me, sc, &sums);
    }
    force[i] = pack3(sums.f);
    torque[i] = pack3(sums.t);
    peak_overlap[i] = sums.peak;
}
