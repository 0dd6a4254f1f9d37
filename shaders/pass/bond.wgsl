// Bonds, one per thread, a chunk of bonds per dispatch (CPU: cpu/bond_pass.rs). Each bond writes
// only its own state and loads; the integration pass gathers the loads per particle. A break is
// written into the bond's own history words, which the host reads back and orders by (step, bond)
// as the CPU logs them. The bond arrays are bound as the chunk's window, indexed from its first
// bond.

@group(0) @binding(0) var<storage, read> control: Control;
@group(0) @binding(1) var<storage, read> scenes: array<SceneParams>;
@group(0) @binding(2) var<storage, read> status: array<SceneStatus>;
@group(0) @binding(3) var<storage, read> particles: array<Particle>;
@group(0) @binding(4) var<storage, read> pos: array<Position>;
@group(0) @binding(5) var<storage, read> vel: array<V3>;
@group(0) @binding(6) var<storage, read> omega: array<V3>;
@group(0) @binding(7) var<storage, read_write> bonds: array<Bond>;
@group(0) @binding(8) var<storage, read> bond_models: array<BondModel>;
@group(0) @binding(9) var<storage, read_write> bond_history: array<BondHistory>;
@group(0) @binding(10) var<storage, read_write> bond_out: array<BondOut>;
// micro-crack energy released in this advance [J]
@group(0) @binding(11) var<storage, read_write> bond_released: array<f32>;
@group(0) @binding(12) var<storage, read> bond_chunk: BondChunk;
// bonds broken in this advance, per scene: what a lean advance reads instead of the bonds
@group(0) @binding(13) var<storage, read_write> bond_breaks: array<atomic<u32>>;

// L − L₀ from |d|² − L₀² = h²(|Δq|² − (L₀/h)²) + 2 D·δ + |δ|², with d = D + δ split into whole
// quanta D = h Δq and offsets δ, and L₀/h = W + φ (whole and fraction): the integer part
// |Δq|² − W² is exact, so a small strain keeps its digits (a plain f32 length would carry ~1e-7 L
// of error into L − L₀). |Δq|² reaches ~2^36, so it is formed modulo 2^32 (u32 arithmetic wraps):
// the difference is exact while it fits an i32, i.e. for |ε| below a few per cent; larger
// stretches take L − L₀ directly, where that error is below 3e-6 of the stretch. The rounding of
// 2Wφ + φ² is about 1e-7 of a quantum in the stretch.
fn stretch(a: GridPoint, b: GridPoint, h: f32, bond: Bond, length0: f32, len: f32) -> f32 {
    let direct = len - length0;
    if abs(direct) > length0 / 32.0 {
        return direct;
    }
    let dq = b.grid - a.grid;
    let u = bitcast<vec3<u32>>(dq);
    let q2 = u.x * u.x + u.y * u.y + u.z * u.z;
    let w = bond.length0_whole;
    let phi = bond.length0_frac;
    let whole = h * vec3<f32>(dq);
    let frac = b.off - a.off;
    let excess = h * h * (f32(bitcast<i32>(q2 - w * w)) - (2.0 * f32(w) * phi + phi * phi))
        + 2.0 * dot(whole, frac) + dot(frac, frac);
    return excess / (len + length0);
}

@compute @workgroup_size(WG)
fn bonds_step(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let k = linear_index(gid, nwg);
    if k >= bond_chunk.count || control.paused != 0u {
        return;
    }
    let bond = bonds[k];
    // A broken bond's loads were zeroed in its last step.
    if (bond.status & BOND_INTACT) == 0u {
        return;
    }
    let pa = particles[bond.a];
    let pb = particles[bond.b];
    let s = particle_scene(pa);
    if status[s].halted != 0u {
        return;
    }
    let sc = scenes[s];
    let h = sc.quantum;
    let xa = grid_point_of(pos[bond.a]);
    let xb = grid_point_of(pos[bond.b]);
    let d = grid_sub(xb, xa, h);
    let length0 = h * (f32(bond.length0_whole) + bond.length0_frac);
    var e: BondEnds;
    e.d = d;
    e.stretch = stretch(xa, xb, h, bond, length0, length(d));
    e.v_a = unpack3(vel[bond.a]);
    e.w_a = unpack3(omega[bond.a]);
    e.m_a = pa.mass;
    e.i_a = pa.inertia;
    e.v_b = unpack3(vel[bond.b]);
    e.w_b = unpack3(omega[bond.b]);
    e.m_b = pb.mass;
    e.i_b = pb.inertia;
    let model = bond_models[bond.status & BOND_MODEL];
    let c = bond_constants(model.youngs, bond_shear_modulus(model), bond.diameter, length0);
    let hist = bond_history[k];
    let d_old = floats3(hist.d);
    // The stored moment stands for torsion + bending: the step only uses their sum.
    let springs = BondSprings(floats3(hist.shear), floats3(hist.moment), vec3<f32>(0.0));
    let evaluated = select(0u, 1u, (bond.status & BOND_EVALUATED) != 0u);
    let state = BondState(d_old / length(d_old), springs, bond.plastic_strain, bond.events, evaluated);
    let id = bond_chunk.first + k - sc.bond_base;
    let out = bond_step(model, c, id, e, state, sc.gravity.w, vec2<u32>(sc.seed_lo, sc.seed_hi));
    bonds[k].events = out.state.events;
    bonds[k].plastic_strain = out.state.plastic_strain;
    bond_out[k] = BondOut(pack3(out.forces.force_on_a), pack3(out.forces.moment));
    bond_released[k] += out.released;
    if out.failure.failed != 0u {
        bonds[k].status = (bond.status | BOND_EVALUATED) & ~BOND_INTACT;
        atomicAdd(&bond_breaks[s], 1u);
        // Midpoint on the grid: half the whole quanta exactly, the odd quantum and the offsets
        // in the small f32 part.
        let dq = xb.grid - xa.grid;
        let half = dq >> vec3<u32>(1u);
        let odd = vec3<f32>(dq - 2 * half);
        let off = xa.off + 0.5 * (odd * h + (xb.off - xa.off));
        let g = bitcast<vec3<u32>>(xa.grid + half);
        let ratio = bitcast<u32>(out.failure.ratio);
        bond_history[k] = BondHistory(U3(g.x, g.y, g.z), bits3(off), U3(ratio, status[s].before + status[s].steps, out.failure.mode));
    } else {
        bonds[k].status = bond.status | BOND_EVALUATED;
        bond_history[k] = BondHistory(bits3(d), bits3(out.state.springs.shear), bits3(out.state.springs.torsion + out.state.springs.bending));
    }
}
