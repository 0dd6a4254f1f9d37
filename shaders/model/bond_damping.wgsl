// Twin of solver/src/model/bond_damping.rs (physics.md §3, optional viscous bond damping).

// m_t = 1/(1/m* + (L0/2)^2/I*), the inertia of the pair's shear mode.
fn shear_inertia(m_star: f32, i_star: f32, length0: f32) -> f32 {
    let lever = 0.5 * length0;
    return 1.0 / (1.0 / m_star + lever * lever / i_star);
}

fn bond_damping(zeta: f32, kin: BondKinematics, c: BondConstants, m_star: f32, i_star: f32) -> BondLoads {
    let n = kin.n;
    let v_n = dot(kin.v_rel, n);
    let v_t = kin.v_rel - v_n * n;
    let w_n = dot(kin.w_rel, n) * n;
    let w_t = kin.w_rel - w_n;
    let m_t = shear_inertia(m_star, i_star, c.length0);
    return BondLoads(
        2.0 * zeta * sqrt(c.k_n * m_star) * v_n,
        -2.0 * zeta * sqrt(c.k_t * m_t) * v_t,
        -2.0 * zeta * sqrt(c.k_tor * i_star) * w_n,
        -2.0 * zeta * sqrt(c.k_bend * i_star) * w_t,
    );
}
