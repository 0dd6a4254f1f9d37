// Bonds, one per thread (CPU: cpu/bond_pass.rs). Each bond writes only its own state and results;
// the integration pass gathers the results per particle. A break is written into the bond's own
// record, which the host reads back and orders by (step, bond) as the CPU logs them.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> pos_grid: array<vec4<i32>>;
@group(0) @binding(5) var<storage, read> pos_off: array<vec4<f32>>;
@group(0) @binding(6) var<storage, read> vel: array<vec4<f32>>;
@group(0) @binding(7) var<storage, read> omega: array<vec4<f32>>;
@group(0) @binding(8) var<storage, read> bonds: array<Bond>;
@group(0) @binding(9) var<storage, read> bond_models: array<BondModel>;
// axis n_b of the last step in xyz, w = plastic strain ε_p
@group(0) @binding(10) var<storage, read_write> bond_axis: array<vec4<f32>>;
@group(0) @binding(11) var<storage, read_write> bond_shear: array<vec4<f32>>;
@group(0) @binding(12) var<storage, read_write> bond_torsion: array<vec4<f32>>;
@group(0) @binding(13) var<storage, read_write> bond_bending: array<vec4<f32>>;
@group(0) @binding(14) var<storage, read_write> bond_intact: array<u32>;
@group(0) @binding(15) var<storage, read_write> bond_events: array<u32>;
@group(0) @binding(16) var<storage, read_write> bond_evaluated: array<u32>;
@group(0) @binding(17) var<storage, read_write> bond_force_on_a: array<vec4<f32>>;
@group(0) @binding(18) var<storage, read_write> bond_torque_on_a: array<vec4<f32>>;
@group(0) @binding(19) var<storage, read_write> bond_torque_on_b: array<vec4<f32>>;
@group(0) @binding(20) var<storage, read_write> bond_break: array<BondBreak>;
// micro-crack energy released in this advance [J]
@group(0) @binding(21) var<storage, read_write> bond_released: array<f32>;

fn grid_point(i: u32) -> GridPoint {
    return GridPoint(pos_grid[i].xyz, pos_off[i].xyz);
}

// L − L₀ from |d|² − L₀² = h²(|Δq|² − (L₀/h)²) + 2 D·δ + |δ|², with d = D + δ split into whole
// quanta D = h Δq and offsets δ: the integer part of the cancellation is exact, so a small strain
// keeps its digits (a plain f32 length would carry ~1e-7 L of error into L − L₀). |Δq|² reaches
// ~2^36, so it is formed modulo 2^32 (u32 arithmetic wraps) against (L₀/h)² mod 2^32: the
// difference is exact while it fits an i32, i.e. for |ε| below about 6 %; larger stretches take
// L − L₀ directly, where that error is below 3e-6 of the stretch.
fn stretch(a: GridPoint, b: GridPoint, h: f32, bond: Bond, len: f32) -> f32 {
    let direct = len - bond.length0;
    if abs(direct) > bond.length0 / 32.0 {
        return direct;
    }
    let dq = b.grid - a.grid;
    let u = bitcast<vec3<u32>>(dq);
    let q2 = u.x * u.x + u.y * u.y + u.z * u.z;
    let whole = h * vec3<f32>(dq);
    let frac = b.off - a.off;
    let excess = h * h * (f32(bitcast<i32>(q2 - bond.length0_q2_int)) - bond.length0_q2_frac)
        + 2.0 * dot(whole, frac) + dot(frac, frac);
    return excess / (len + bond.length0);
}

@compute @workgroup_size(WG)
fn bonds_step(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= arrayLength(&bonds) || control.paused != 0u {
        return;
    }
    let bond = bonds[k];
    if status[bond.scene].halted != 0u {
        return;
    }
    if bond_intact[k] == 0u {
        bond_force_on_a[k] = vec4<f32>(0.0);
        bond_torque_on_a[k] = vec4<f32>(0.0);
        bond_torque_on_b[k] = vec4<f32>(0.0);
        return;
    }
    let sc = scenes[bond.scene];
    let h = sc.quantum;
    let pa = particles[bond.a];
    let pb = particles[bond.b];
    let xa = grid_point(bond.a);
    let d = grid_sub(grid_point(bond.b), xa, h);
    var e: BondEnds;
    e.d = d;
    e.stretch = stretch(xa, grid_point(bond.b), h, bond, length(d));
    e.v_a = vel[bond.a].xyz;
    e.w_a = omega[bond.a].xyz;
    e.m_a = pa.mass;
    e.i_a = pa.inertia;
    e.v_b = vel[bond.b].xyz;
    e.w_b = omega[bond.b].xyz;
    e.m_b = pb.mass;
    e.i_b = pb.inertia;
    let model = bond_models[bond.model];
    let c = bond_constants(model.youngs, bond_shear_modulus(model), bond.diameter, bond.length0);
    let axis = bond_axis[k];
    let state = BondState(axis.xyz, BondSprings(bond_shear[k].xyz, bond_torsion[k].xyz, bond_bending[k].xyz), axis.w, bond_events[k], bond_evaluated[k]);
    let out = bond_step(model, c, k - sc.bond_base, e, state, sc.gravity.w, vec2<u32>(sc.seed_lo, sc.seed_hi));
    bond_axis[k] = vec4<f32>(out.state.axis, out.state.plastic_strain);
    bond_shear[k] = vec4<f32>(out.state.springs.shear, 0.0);
    bond_torsion[k] = vec4<f32>(out.state.springs.torsion, 0.0);
    bond_bending[k] = vec4<f32>(out.state.springs.bending, 0.0);
    bond_events[k] = out.state.events;
    bond_evaluated[k] = 1u;
    bond_force_on_a[k] = vec4<f32>(out.forces.force_on_a, 0.0);
    bond_torque_on_a[k] = vec4<f32>(out.forces.torque_on_a, 0.0);
    bond_torque_on_b[k] = vec4<f32>(out.forces.torque_on_b, 0.0);
    bond_released[k] += out.released;
    if out.failure.failed != 0u {
        bond_intact[k] = 0u;
        // Midpoint on the grid: half the whole quanta exactly, the odd quantum and the offsets
        // in the small f32 part.
        let xb = grid_point(bond.b);
        let dq = xb.grid - xa.grid;
        let half = dq >> vec3<u32>(1u);
        let odd = vec3<f32>(dq - 2 * half);
        let off = xa.off + 0.5 * (odd * h + (xb.off - xa.off));
        bond_break[k] = BondBreak(vec4<i32>(xa.grid + half, 0), vec4<f32>(off, 0.0), out.failure.ratio, status[bond.scene].steps, out.failure.mode, 0u);
    }
}
