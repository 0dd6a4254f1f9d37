//! Optional viscous bond damping (physics.md §3, "a separate switch").
//!
//! Each of the four bond springs gets a dashpot in parallel whose coefficient is a damping ratio ζ
//! (`BondModel::damping`, dimensionless, 0 = off) times the critical value of that spring acting
//! alone on the free pair: 2ζ√(m* k_n) for the normal spring with m* = m_a m_b/(m_a + m_b),
//! 2ζ√(m_t k_t) for the shear spring, and 2ζ√(I* k) for torsion and bending with
//! I* = I_a I_b/(I_a + I_b). The shear force acts at the bond midpoint, a lever L₀/2 from each
//! centre, so it turns the particles as well as pushing them: its contact point has the inverse
//! mass 1/m + (L₀/2)²/I on each side and the pair's shear mode the inertia
//! m_t = 1/(1/m* + (L₀/2)²/I*) ([`shear_inertia`]; m*/3.5 for equal touching spheres). With m* in
//! its place ζ = 1 would damp shear at 1.87 times its critical value. ζ = 1 critically damps each
//! of the pair's oscillations whatever the bond size, which a coefficient in N·s/m would not.
//! The loads act on b and oppose the midpoint relative motion (b minus a); they add to the elastic
//! loads but not to the stresses of the breakage criteria, which are the elastic ones.

use super::bond_frame::{BondConstants, BondKinematics, BondLoads};

/// m_t = 1/(1/m* + (L₀/2)²/I*), the inertia of the pair's shear mode [kg].
pub fn shear_inertia(m_star: f64, i_star: f64, length0: f64) -> f64 {
    let lever = 0.5 * length0;
    1.0 / (1.0 / m_star + lever * lever / i_star)
}

pub fn bond_damping(
    zeta: f64,
    kin: &BondKinematics,
    c: &BondConstants,
    m_star: f64,
    i_star: f64,
) -> BondLoads {
    let n = kin.n;
    let v_n = kin.v_rel.dot(n);
    let v_t = kin.v_rel - v_n * n;
    let w_n = kin.w_rel.dot(n) * n;
    let w_t = kin.w_rel - w_n;
    let eta = |k: f64, inertia: f64| 2.0 * zeta * (k * inertia).sqrt();
    let m_t = shear_inertia(m_star, i_star, c.length0);
    BondLoads {
        // Separation (v_n > 0) reads as extra tension: it pulls b back towards a.
        f_n: eta(c.k_n, m_star) * v_n,
        f_t: -eta(c.k_t, m_t) * v_t,
        m_tor: -eta(c.k_tor, i_star) * w_n,
        m_bend: -eta(c.k_bend, i_star) * w_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bond_frame::assemble;
    use glam::DVec3;

    #[test]
    fn dashpots_oppose_the_relative_motion() {
        let c = BondConstants::new(1e9, 1e9 / 2.6, 2e-3, 2e-3);
        let kin = BondKinematics {
            n: DVec3::X,
            length: 2e-3,
            n_mid: DVec3::X,
            v_rel: DVec3::new(0.3, -0.2, 0.1),
            w_rel: DVec3::new(5.0, 2.0, -1.0),
        };
        let (m, i) = (1e-5, 4e-12);
        let d = bond_damping(0.5, &kin, &c, m, i);
        let f = assemble(&d, kin.n, kin.length);
        // The force on b (−force_on_a) does negative work on the relative velocity.
        assert!((-f.force_on_a).dot(kin.v_rel) < 0.0);
        assert!((d.f_n - (c.k_n * m).sqrt() * 0.3).abs() < 1e-12 * d.f_n);
        // m_t = 1/(1/m + (1 mm)²/i) = 1e-5/3.5.
        let m_t = 1e-5 / 3.5;
        assert!((shear_inertia(m, i, 2e-3) - m_t).abs() < 1e-12 * m_t);
        let f_t = -DVec3::new(0.0, -0.2, 0.1) * (c.k_t * m_t).sqrt();
        assert!((d.f_t - f_t).length() < 1e-12 * f_t.length());
        assert!((d.m_tor.x + (c.k_tor * i).sqrt() * 5.0).abs() < 1e-12 * d.m_tor.x.abs());
        assert!(
            (d.m_bend - DVec3::new(0.0, -2.0, 1.0) * (c.k_bend * i).sqrt()).length()
                < 1e-12 * d.m_bend.length()
        );
        assert_eq!(bond_damping(0.0, &kin, &c, m, i), BondLoads::default());
    }
}
