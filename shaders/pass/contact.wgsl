// Particle–particle contacts, one pair slot per thread (CPU: cpu/contact_pass.rs). Results stay in
// the slot; the integration pass gathers them per particle, so no two threads add to one value.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> pos_grid: array<vec4<i32>>;
@group(0) @binding(5) var<storage, read> pos_off: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> pair_constants: array<PairConstants>;
@group(0) @binding(9) var<storage, read> pair_i: array<u32>;
@group(0) @binding(10) var<storage, read> pair_j: array<u32>;
// ξ in xyz, w = 1 while touching
@group(0) @binding(11) var<storage, read_write> xi: array<vec4<f32>>;
// force on j in xyz, w = overlap / smaller radius (for the health report)
@group(0) @binding(12) var<storage, read_write> force_on_j: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> torque_on_i: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> torque_on_j: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read> bond_offsets: array<u32>;
@group(0) @binding(16) var<storage, read> bond_list: array<u32>;
@group(0) @binding(17) var<storage, read> bonds: array<Bond>;
@group(0) @binding(18) var<storage, read> bond_intact: array<u32>;

// True if p and q share an intact bond (the CPU's Bonds::bonded).
fn bonded(p: u32, q: u32) -> bool {
    for (var r = bond_offsets[p]; r < bond_offsets[p + 1u]; r++) {
        let k = bond_list[r];
        let e = bonds[k];
        if bond_intact[k] != 0u && (e.a == q || e.b == q) {
            return true;
        }
    }
    return false;
}

fn clear(k: u32) {
    xi[k] = vec4<f32>(0.0);
    force_on_j[k] = vec4<f32>(0.0);
    torque_on_i[k] = vec4<f32>(0.0);
    torque_on_j[k] = vec4<f32>(0.0);
}

@compute @workgroup_size(WG)
fn pairs(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= control.pairs || control.paused != 0u {
        return;
    }
    let i = pair_i[k];
    let j = pair_j[k];
    let pi = particles[i];
    let pj = particles[j];
    if status[pi.scene].halted != 0u {
        return;
    }
    let sc = scenes[pi.scene];
    let d = grid_sub(GridPoint(pos_grid[j].xyz, pos_off[j].xyz), GridPoint(pos_grid[i].xyz, pos_off[i].xyz), sc.quantum);
    let dist2 = dot(d, d);
    let reach = pi.radius + pj.radius;
    if dist2 >= reach * reach || (sc.bonded_contact == 0u && sc.bond_count > 0u && bonded(i, j)) {
        // Not touching: the history of this contact is deleted.
        clear(k);
        return;
    }
    let dist = sqrt(dist2);
    let n = d / dist;
    let overlap = reach - dist;
    let arm_i = pi.radius - 0.5 * overlap;
    let arm_j = pj.radius - 0.5 * overlap;
    let c = pair_constants[sc.pair_base + pi.material * sc.material_count + pj.material];
    var inp: ContactInput;
    inp.n = n;
    inp.overlap = overlap;
    inp.arm_i = arm_i;
    inp.arm_j = arm_j;
    inp.v_rel = contact_velocity(vel[i].xyz, omega[i].xyz, arm_i, vel[j].xyz, omega[j].xyz, arm_j, n);
    inp.omega_rel = omega[i].xyz - omega[j].xyz;
    inp.r_star = pi.radius * pj.radius / reach;
    inp.m_star = pi.mass * pj.mass / (pi.mass + pj.mass);
    inp.inertia = vec2<f32>(pi.inertia, pj.inertia);
    let out = hertz_mindlin(c, inp, xi[k].xyz, sc.gravity.w, sc.attractive);
    xi[k] = vec4<f32>(out.tangential, 1.0);
    force_on_j[k] = vec4<f32>(out.force_on_j, overlap / min(pi.radius, pj.radius));
    torque_on_i[k] = vec4<f32>(out.torque_on_i, 0.0);
    torque_on_j[k] = vec4<f32>(out.torque_on_j, 0.0);
}
