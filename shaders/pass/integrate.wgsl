// Gather, gravity, kick and drift, one particle of a chunk per thread (CPU: cpu/integrate.rs),
// followed by the health checks of health.rs. The contact pass left the sums over the particle's
// contacts in `force` and `torque`; the bonds follow in the CPU's order. The bond arrays are bound
// as the chunk's bond window, which `bond_list` indexes into.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read_write> pos: array<Position>;
@group(0) @binding(5) var<storage, read_write> vel: array<V3>;
@group(0) @binding(6) var<storage, read_write> omega: array<V3>;
@group(0) @binding(7) var<storage, read_write> force: array<V3>;
@group(0) @binding(8) var<storage, read_write> torque: array<V3>;
// one element per particle if a scene of the batch has external forces, else a single one
@group(0) @binding(9) var<storage, read> external_force: array<V3>;
// 10 % of the elastic wave speed √(E/ρ) of each material (health.rs)
@group(0) @binding(10) var<storage, read> speed_limit: array<f32>;
@group(0) @binding(11) var<storage, read> bond_offsets: array<u32>;
@group(0) @binding(12) var<storage, read> bond_list: array<u32>;
@group(0) @binding(13) var<storage, read> bond_out: array<BondOut>;
@group(0) @binding(14) var<storage, read> bond_history: array<BondHistory>;
// per scene: [2s] trouble flags, [2s + 1] smallest particle index in trouble
@group(0) @binding(15) var<storage, read_write> trouble: array<atomic<u32>>;
@group(0) @binding(16) var<storage, read> chunk: Chunk;

// Not a finite number: exponent bits all set (a test the compiler cannot fold away).
fn not_finite(v: vec3<f32>) -> bool {
    let e = bitcast<vec3<u32>>(v) & vec3<u32>(0x7f800000u);
    return any(e == vec3<u32>(0x7f800000u));
}

@compute @workgroup_size(WG)
fn step(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let local = linear_index(gid, nwg);
    if local >= chunk.count || control.paused != 0u {
        return;
    }
    let i = chunk.first + local;
    let p = particles[i];
    let s = particle_scene(p);
    let st = status[s];
    if st.halted != 0u {
        return;
    }
    let sc = scenes[s];
    var f = unpack3(force[i]);
    var t = unpack3(torque[i]);
    if sc.bond_count > 0u {
        for (var r = bond_offsets[chunk.csr + local]; r < bond_offsets[chunk.csr + local + 1u]; r++) {
            let e = bond_list[r];
            let k = e & ~BOND_SIDE_B;
            let o = bond_out[k];
            let force_on_a = unpack3(o.force);
            let moment = unpack3(o.moment);
            // Zero loads add nothing; they also mark a broken bond, whose history words hold its
            // break record rather than a separation.
            if all(force_on_a == vec3<f32>(0.0)) && all(moment == vec3<f32>(0.0)) {
                continue;
            }
            // The couple as bond_frame's assemble forms it, from the same separation.
            let d = floats3(bond_history[k].d);
            let len = length(d);
            let couple = (0.5 * len) * cross(d / len, force_on_a);
            if (e & BOND_SIDE_B) == 0u {
                f += force_on_a;
                t += couple - moment;
            } else {
                f -= force_on_a;
                t += couple + moment;
            }
        }
    }
    var load = p.mass * sc.gravity.xyz;
    if sc.external_forces != 0u {
        load += unpack3(external_force[i]);
    }
    f += load;
    var v = unpack3(vel[i]);
    var w = unpack3(omega[i]);
    let alpha = sc.local_damping;
    if alpha > 0.0 {
        f -= alpha * abs(f) * sign(v);
        t -= alpha * abs(t) * sign(w);
    }
    force[i] = pack3(f);
    torque[i] = pack3(t);
    let dt = sc.gravity.w;
    // Leap-frog: the first step kicks half a step, so velocities live at half steps.
    let kick = select(0.5 * dt, dt, st.started != 0u);
    if !particle_fixed(p) {
        v += f / p.mass * kick;
        w += t / p.inertia * kick;
        vel[i] = pack3(v);
        omega[i] = pack3(w);
    }
    let x = grid_add(grid_point_of(pos[i]), v * dt, sc.quantum);
    pos[i] = position_of(x);

    var bad = 0u;
    if not_finite(x.off) || not_finite(v) || not_finite(w) {
        bad = TROUBLE_NAN;
    } else if length(v) > speed_limit[sc.material_base + particle_material(p)] {
        bad = TROUBLE_SPEED;
    } else {
        let xl = grid_value(x, sc.quantum);
        if any(xl < sc.domain_lo.xyz) || any(xl > sc.domain_hi.xyz) {
            bad = TROUBLE_DOMAIN;
        }
    }
    if bad != 0u {
        atomicOr(&trouble[2u * s], bad);
        atomicMin(&trouble[2u * s + 1u], i);
    }
}
