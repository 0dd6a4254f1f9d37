// Particle–wall contacts, one wall slot per thread (CPU: cpu/wall_pass.rs). Every particle has a
// slot for each wall of its scene (walls are few), so the slots never need rebuilding and keep
// their history; the slots of one wall are contiguous, which the wall sums rely on.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> pos_grid: array<vec4<i32>>;
@group(0) @binding(5) var<storage, read> pos_off: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> pair_constants: array<PairConstants>;
@group(0) @binding(9) var<storage, read> walls: array<Wall>;
@group(0) @binding(10) var<storage, read> wall_slot_wall: array<u32>;
// ξ in xyz, w = 1 while touching
@group(0) @binding(11) var<storage, read_write> wall_xi: array<vec4<f32>>;
// force on the wall in xyz, w = overlap / radius (for the health report)
@group(0) @binding(12) var<storage, read_write> wall_force: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> wall_moment: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> wall_torque: array<vec4<f32>>;

@compute @workgroup_size(WG)
fn slots(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= arrayLength(&wall_slot_wall) || control.paused != 0u {
        return;
    }
    let w = walls[wall_slot_wall[k]];
    let sc = scenes[w.scene];
    let i = sc.particle_base + (k - w.slot_base);
    let p = particles[i];
    if status[w.scene].halted != 0u {
        return;
    }
    // x − point on the grid, so the gap keeps its precision far from the origin.
    let rel = grid_sub(GridPoint(pos_grid[i].xyz, pos_off[i].xyz), GridPoint(w.point_grid.xyz, w.point_off.xyz), sc.quantum);
    var t: WallTouch;
    if w.kind == WALL_PLATE {
        t = plate(w.normal.xyz, w.normal.w, rel, p.radius);
    } else {
        t = cylinder(w.normal.xyz, w.normal.w, w.velocity.w, rel, p.radius);
    }
    if t.hit == 0u || t.overlap <= 0.0 {
        wall_xi[k] = vec4<f32>(0.0);
        wall_force[k] = vec4<f32>(0.0);
        wall_moment[k] = vec4<f32>(0.0);
        wall_torque[k] = vec4<f32>(0.0);
        return;
    }
    let arm = p.radius - 0.5 * t.overlap;
    let c = pair_constants[sc.pair_base + p.material * sc.material_count + w.material];
    var inp: ContactInput;
    inp.n = t.n;
    inp.overlap = t.overlap;
    inp.arm_i = arm;
    inp.arm_j = 0.0;
    inp.v_rel = contact_velocity(vel[i].xyz, omega[i].xyz, arm, w.velocity.xyz, vec3<f32>(0.0), 0.0, t.n);
    inp.omega_rel = omega[i].xyz;
    inp.r_star = p.radius;
    inp.m_star = p.mass;
    inp.inertia = vec2<f32>(p.inertia, F32_MAX);
    let out = hertz_mindlin(c, inp, wall_xi[k].xyz, sc.gravity.w, sc.attractive);
    wall_xi[k] = vec4<f32>(out.tangential, 1.0);
    wall_force[k] = vec4<f32>(out.force_on_j, t.overlap / p.radius);
    wall_moment[k] = vec4<f32>(cross(rel + arm * t.n, out.force_on_j), 0.0);
    wall_torque[k] = vec4<f32>(out.torque_on_i, 0.0);
}
