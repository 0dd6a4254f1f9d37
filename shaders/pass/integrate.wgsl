// Gather, gravity, kick and drift, one particle per thread (CPU: cpu/integrate.rs), followed by
// the health checks of health.rs. The sums run in the CPU's order: own pair slots, reverse slots,
// wall slots, bonds.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read_write> pos_grid: array<vec4<i32>>;
@group(0) @binding(5) var<storage, read_write> pos_off: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read_write> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read_write> omega: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read_write> force: array<vec4<f32>>;
@group(0) @binding(9) var<storage, read_write> torque: array<vec4<f32>>;
@group(0) @binding(10) var<storage, read> external_force: array<vec4<f32>>;
// 10 % of the elastic wave speed √(E/ρ) of each material (health.rs)
@group(0) @binding(11) var<storage, read> speed_limit: array<f32>;
@group(0) @binding(12) var<storage, read> offsets: array<u32>;
@group(0) @binding(13) var<storage, read> force_on_j: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read> torque_on_i: array<vec4<f32>>;
@group(0) @binding(15) var<storage, read> torque_on_j: array<vec4<f32>>;
@group(0) @binding(16) var<storage, read> rev_offsets: array<u32>;
@group(0) @binding(17) var<storage, read> rev_slots: array<u32>;
@group(0) @binding(18) var<storage, read> walls: array<Wall>;
@group(0) @binding(19) var<storage, read> wall_force: array<vec4<f32>>;
@group(0) @binding(20) var<storage, read> wall_torque: array<vec4<f32>>;
@group(0) @binding(21) var<storage, read> bond_offsets: array<u32>;
@group(0) @binding(22) var<storage, read> bond_list: array<u32>;
@group(0) @binding(23) var<storage, read> bonds: array<Bond>;
@group(0) @binding(24) var<storage, read> bond_force_on_a: array<vec4<f32>>;
@group(0) @binding(25) var<storage, read> bond_torque_on_a: array<vec4<f32>>;
@group(0) @binding(26) var<storage, read> bond_torque_on_b: array<vec4<f32>>;
// per scene: [2s] trouble flags, [2s + 1] smallest particle index in trouble
@group(0) @binding(27) var<storage, read_write> trouble: array<atomic<u32>>;
// largest overlap / radius of the particle's contacts since the advance began (health.rs names it)
@group(0) @binding(28) var<storage, read_write> peak_overlap: array<f32>;

// Not a finite number: exponent bits all set (a test the compiler cannot fold away).
fn not_finite(v: vec3<f32>) -> bool {
    let e = bitcast<vec3<u32>>(v) & vec3<u32>(0x7f800000u);
    return any(e == vec3<u32>(0x7f800000u));
}

@compute @workgroup_size(WG)
fn step(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = linear_index(gid, nwg);
    if i >= control.particles || control.paused != 0u {
        return;
    }
    let p = particles[i];
    let st = status[p.scene];
    if st.halted != 0u {
        return;
    }
    let sc = scenes[p.scene];
    var f = vec3<f32>(0.0);
    var t = vec3<f32>(0.0);
    var peak = peak_overlap[i];
    for (var k = offsets[i]; k < offsets[i + 1u]; k++) {
        let fk = force_on_j[k];
        f -= fk.xyz;
        t += torque_on_i[k].xyz;
        peak = max(peak, fk.w);
    }
    for (var r = rev_offsets[i]; r < rev_offsets[i + 1u]; r++) {
        let k = rev_slots[r];
        let fk = force_on_j[k];
        f += fk.xyz;
        t += torque_on_j[k].xyz;
        peak = max(peak, fk.w);
    }
    let local = i - sc.particle_base;
    for (var w = sc.wall_base; w < sc.wall_base + sc.wall_count; w++) {
        let k = walls[w].slot_base + local;
        let fk = wall_force[k];
        f -= fk.xyz;
        t += wall_torque[k].xyz;
        peak = max(peak, fk.w);
    }
    peak_overlap[i] = peak;
    if sc.bond_count > 0u {
        for (var r = bond_offsets[i]; r < bond_offsets[i + 1u]; r++) {
            let k = bond_list[r];
            if bonds[k].a == i {
                f += bond_force_on_a[k].xyz;
                t += bond_torque_on_a[k].xyz;
            } else {
                f -= bond_force_on_a[k].xyz;
                t += bond_torque_on_b[k].xyz;
            }
        }
    }
    f += p.mass * sc.gravity.xyz + external_force[i].xyz;
    var v = vel[i].xyz;
    var w = omega[i].xyz;
    let alpha = sc.local_damping;
    if alpha > 0.0 {
        f -= alpha * abs(f) * sign(v);
        t -= alpha * abs(t) * sign(w);
    }
    force[i] = vec4<f32>(f, 0.0);
    torque[i] = vec4<f32>(t, 0.0);
    let dt = sc.gravity.w;
    // Leap-frog: the first step kicks half a step, so velocities live at half steps.
    let kick = select(0.5 * dt, dt, st.started != 0u);
    if p.fixed == 0u {
        v += f / p.mass * kick;
        w += t / p.inertia * kick;
        vel[i] = vec4<f32>(v, 0.0);
        omega[i] = vec4<f32>(w, 0.0);
    }
    let x = grid_add(GridPoint(pos_grid[i].xyz, pos_off[i].xyz), v * dt, sc.quantum);
    pos_grid[i] = vec4<i32>(x.grid, 0);
    pos_off[i] = vec4<f32>(x.off, 0.0);

    var bad = 0u;
    if not_finite(x.off) || not_finite(v) || not_finite(w) {
        bad = TROUBLE_NAN;
    } else if length(v) > speed_limit[sc.material_base + p.material] {
        bad = TROUBLE_SPEED;
    } else {
        let xl = grid_value(x, sc.quantum);
        if any(xl < sc.domain_lo.xyz) || any(xl > sc.domain_hi.xyz) {
            bad = TROUBLE_DOMAIN;
        }
    }
    if bad != 0u {
        atomicOr(&trouble[2u * p.scene], bad);
        atomicMin(&trouble[2u * p.scene + 1u], i);
    }
}
