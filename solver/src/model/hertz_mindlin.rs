//! Hertz–Mindlin contact with Coulomb sliding and rolling resistance (physics.md §2). One function
//! serves particle–particle and particle–wall contacts: the caller supplies the geometry.

use super::DAMPING_PREFACTOR;
use crate::scene::PairConstants;
use glam::DVec3;

/// Geometry and kinematics of one contact between body i and body j (j may be a wall).
#[derive(Copy, Clone, Debug)]
pub struct ContactInput {
    /// Unit normal from i towards j.
    pub n: DVec3,
    /// Overlap δ > 0.
    pub overlap: f64,
    /// Lever arm of i to the contact point, r_i − δ/2.
    pub arm_i: f64,
    /// Lever arm of j, r_j − δ/2 (0 for a wall).
    pub arm_j: f64,
    /// Relative velocity at the contact point, j minus i.
    pub v_rel: DVec3,
    /// ω_i − ω_j
    pub omega_rel: DVec3,
    pub r_star: f64,
    pub m_star: f64,
    /// Moments of inertia I_i, I_j (a wall: infinite): limit the rolling torque to one step's stop.
    pub inertia: [f64; 2],
}

#[derive(Copy, Clone, Debug, PartialEq)]
pub struct ContactOutput {
    pub force_on_j: DVec3,
    pub torque_on_i: DVec3,
    pub torque_on_j: DVec3,
    /// New tangential spring ξ.
    pub tangential: DVec3,
}

/// Relative velocity at the contact point, j minus i (physics.md §2), with lever arms r' = r − δ/2.
#[inline(always)]
pub fn contact_velocity(
    v_i: DVec3,
    w_i: DVec3,
    arm_i: f64,
    v_j: DVec3,
    w_j: DVec3,
    arm_j: f64,
    n: DVec3,
) -> DVec3 {
    (v_j + w_j.cross(-arm_j * n)) - (v_i + w_i.cross(arm_i * n))
}

/// Forces of one step of a touching contact; `xi` is the tangential spring of the last step.
// Inlined into the contact loops: the input and output structs then stay in registers.
#[inline(always)]
pub fn hertz_mindlin(
    c: &PairConstants,
    inp: &ContactInput,
    xi: DVec3,
    dt: f64,
    attractive: bool,
) -> ContactOutput {
    let n = inp.n;
    let delta = inp.overlap;
    let a = (inp.r_star * delta).sqrt();
    let s_n = 2.0 * c.e_star * a;
    let s_t = 8.0 * c.g_star * a;

    // Normal: Hertz spring F = (4/3)E*√R* δ^{3/2}, written as (2/3)·S_n·δ to save two roots,
    // plus damping opposing the normal relative velocity.
    let f_el = 2.0 / 3.0 * s_n * delta;
    let v_n = inp.v_rel.dot(n);
    // γ_n = 2√(5/6)|β|√(S_n m*); γ_t = γ_n √(S_t/S_n) with the per-pair constant √(S_t/S_n).
    let gamma_n = DAMPING_PREFACTOR * (-c.beta) * (s_n * inp.m_star).sqrt();
    let gamma_t = gamma_n * c.tangential_ratio;
    let f_n = f_el - gamma_n * v_n;
    let f_n = if attractive { f_n } else { f_n.max(0.0) };
    let f_n_plus = f_n.max(0.0);

    // Tangential: rotate the spring into the current tangent plane keeping its length, then add
    // this step's tangential displacement.
    let v_t = inp.v_rel - v_n * n;
    let xi_len2 = xi.length_squared();
    let mut xi_t = xi - xi.dot(n) * n;
    let proj_len2 = xi_t.length_squared();
    if proj_len2 > 0.0 {
        xi_t *= (xi_len2 / proj_len2).sqrt();
    }
    xi_t += v_t * dt;
    let mut f_t = -s_t * xi_t - gamma_t * v_t;
    // Coulomb limit on the total trial force against the compressive normal force.
    let limit = c.mu_s * f_n_plus;
    let f_t_len2 = f_t.length_squared();
    if f_t_len2 > limit * limit {
        f_t = if f_t_len2 > 0.0 {
            f_t * (limit / f_t_len2.sqrt())
        } else {
            DVec3::ZERO
        };
        xi_t = if s_t > 0.0 { -f_t / s_t } else { DVec3::ZERO };
    }

    let force_on_j = f_n * n + f_t;
    // Lever arms: i touches at +arm_i n and feels −F; j touches at −arm_j n and feels +F.
    let mut torque_on_i = (inp.arm_i * n).cross(-f_t);
    let mut torque_on_j = (-inp.arm_j * n).cross(f_t);

    // Rolling resistance: constant magnitude against the tangential relative rolling velocity,
    // capped so it stops (never reverses) the rolling within this step.
    if c.mu_r > 0.0 {
        let w = inp.omega_rel - inp.omega_rel.dot(n) * n;
        let w_len = w.length();
        if w_len > 0.0 {
            let mut m = c.mu_r * inp.r_star * f_el;
            let inv_inertia = 1.0 / inp.inertia[0] + 1.0 / inp.inertia[1];
            if inv_inertia > 0.0 {
                m = m.min(w_len / (dt * inv_inertia));
            }
            let m_r = -m * w / w_len;
            torque_on_i += m_r;
            torque_on_j -= m_r;
        }
    }

    ContactOutput {
        force_on_j,
        torque_on_i,
        torque_on_j,
        tangential: xi_t,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn constants() -> PairConstants {
        PairConstants {
            e_star: 1e9,
            g_star: 4e8,
            beta: -0.2,
            mu_s: 0.5,
            mu_r: 0.0,
            tangential_ratio: (4.0f64 * 4e8 / 1e9).sqrt(),
        }
    }

    fn input(overlap: f64, v_rel: DVec3) -> ContactInput {
        ContactInput {
            n: DVec3::X,
            overlap,
            arm_i: 1e-3 - overlap / 2.0,
            arm_j: 1e-3 - overlap / 2.0,
            v_rel,
            omega_rel: DVec3::ZERO,
            r_star: 0.5e-3,
            m_star: 1e-5,
            inertia: [f64::INFINITY, f64::INFINITY],
        }
    }

    #[test]
    fn static_normal_force_is_hertz() {
        let c = constants();
        let d = 1e-6;
        let out = hertz_mindlin(&c, &input(d, DVec3::ZERO), DVec3::ZERO, 1e-7, false);
        let expect = 4.0 / 3.0 * c.e_star * (0.5e-3f64).sqrt() * d.powf(1.5);
        assert!((out.force_on_j.x - expect).abs() < 1e-12 * expect);
        assert_eq!(out.torque_on_i, DVec3::ZERO);
    }

    #[test]
    fn no_attraction_when_separating_fast() {
        let c = constants();
        let out = hertz_mindlin(
            &c,
            &input(1e-9, DVec3::new(10.0, 0.0, 0.0)),
            DVec3::ZERO,
            1e-7,
            false,
        );
        assert_eq!(out.force_on_j, DVec3::ZERO);
        let out = hertz_mindlin(
            &c,
            &input(1e-9, DVec3::new(10.0, 0.0, 0.0)),
            DVec3::ZERO,
            1e-7,
            true,
        );
        assert!(out.force_on_j.x < 0.0);
    }

    #[test]
    fn sliding_force_is_capped_by_coulomb() {
        let c = constants();
        let d = 1e-6;
        let out = hertz_mindlin(
            &c,
            &input(d, DVec3::new(0.0, 5.0, 0.0)),
            DVec3::new(0.0, 1e-3, 0.0),
            1e-7,
            false,
        );
        let f_n = out.force_on_j.x;
        let f_t = out.force_on_j.y;
        assert!((f_t.abs() - c.mu_s * f_n).abs() < 1e-9 * f_n);
        // The spring is reset to the sliding force.
        let s_t = 8.0 * c.g_star * (0.5e-3 * d).sqrt();
        assert!((out.tangential.y + f_t / s_t).abs() < 1e-15);
    }
}
