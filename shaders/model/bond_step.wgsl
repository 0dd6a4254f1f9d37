// Twin of solver/src/model/bond_step.rs: one step of one bond. The ends enter as the separation
// d = x_b − x_a and the stretch L − L₀, both formed by the pass from grid positions (the stretch
// from exact integer squares, so small strains keep their digits in f32); the strain is
// stretch / L₀, which is Rust's (L − L₀)/L₀. The model and its law: bond_laws.wgsl.

struct BondEnds {
    d: vec3<f32>,
    stretch: f32,
    v_a: vec3<f32>,
    w_a: vec3<f32>,
    m_a: f32,
    i_a: f32,
    v_b: vec3<f32>,
    w_b: vec3<f32>,
    m_b: f32,
    i_b: f32,
}

struct BondState {
    axis: vec3<f32>,
    springs: BondSprings,
    plastic_strain: f32,
    events: u32,
    evaluated: u32,
}

struct BondStep {
    forces: BondForces,
    state: BondState,
    failure: Failure,
    cracks: u32,
    released: f32,
}

fn bond_step(model: BondModel, c: BondConstants, id: u32, e: BondEnds, state: BondState, dt: f32, seed: vec2<u32>) -> BondStep {
    // A bond's first step takes no increment: its velocities moved the particles before it existed.
    let increment = select(0.0, dt, state.evaluated != 0u);
    let kin = bond_kinematics(e.d, e.v_a, e.w_a, e.v_b, e.w_b, increment);
    let trial = Trial(e.stretch / c.length0, state.plastic_strain, update_springs(state.springs, state.axis, kin, c, increment));
    let law = bond_law(model, CrackStream(seed, id, state.events), trial, c);
    var out: BondStep;
    if law.failure.failed != 0u {
        out.forces = BondForces(vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    } else if model.damping > 0.0 {
        let m_star = e.m_a * e.m_b / (e.m_a + e.m_b);
        let i_star = e.i_a * e.i_b / (e.i_a + e.i_b);
        out.forces = assemble(loads_add(law.loads, bond_damping(model.damping, kin, c, m_star, i_star)), kin.n, kin.length);
    } else {
        out.forces = assemble(law.loads, kin.n, kin.length);
    }
    out.state = BondState(kin.n, BondSprings(law.shear, trial.springs.torsion, trial.springs.bending), law.plastic_strain, state.events + law.cracks, 1u);
    out.failure = law.failure;
    out.cracks = law.cracks;
    out.released = law.released;
    return out;
}
