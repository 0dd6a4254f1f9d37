// Twin of solver/src/model/bond_damping.rs (physics.md §3, optional viscous bond damping).

fn bond_damping(zeta: f32, kin: BondKinematics, c: BondConstants, m_star: f32, i_star: f32) -> BondLoads {
    let n = kin.n;
    let v_n = dot(kin.v_rel, n);
    let v_t = kin.v_rel - v_n * n;
    let w_n = dot(kin.w_rel, n) * n;
    let w_t = kin.w_rel - w_n;
    return BondLoads(
        2.0 * zeta * sqrt(c.k_n * m_star) * v_n,
        -2.0 * zeta * sqrt(c.k_t * m_star) * v_t,
        -2.0 * zeta * sqrt(c.k_tor * i_star) * w_n,
        -2.0 * zeta * sqrt(c.k_bend * i_star) * w_t,
    );
}
