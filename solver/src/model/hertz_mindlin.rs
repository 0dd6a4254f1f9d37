//! Hertz–Mindlin contact with Coulomb sliding and rolling resistance (physics.md §2). One function
//! serves particle–particle and particle–wall contacts: the caller supplies the geometry.
//!
//! # Adhesion (the `adhesion` effect, discrepancy.md)
//! A touching pair of primaries whose bond broke attracts with a constant force F_ad: the normal
//! force on j becomes F_n − F_ad, with F_n the Hertz–Mindlin normal force (elastic plus damping,
//! clamped at 0 unless `attractive`), and the adhesion presses the surfaces together, so the
//! friction limits take F_n + F_ad as the load the contact carries (as adhesive contact models
//! do): Coulomb μ_s·max(F_n + F_ad, 0), rolling μ_r R* (F_n,el + F_ad). With `attractive` the
//! damping may pull on top of F_ad, and the Coulomb load is cut at 0 only after adding F_ad. The
//! force acts only while δ > 0: a pair pulled apart lets go at contact, with no neck or hysteresis.
//! Which pairs adhere is the caller's choice (cpu/contact_pass.rs, `Bonds::broken_bond`); walls
//! never do. With F_ad = 0 every operation gives the plain law's value bit for bit (x − 0 = x, and
//! F_n,el + 0 = F_n,el; F_n + 0 differs from F_n only for F_n = −0, which max(·, 0) maps to 0 anyway).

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

/// Forces of one step of a touching contact; `xi` is the tangential spring of the last step and
/// `adhesion` the attraction F_ad ≥ 0 of the pair (0: none).
// Inlined into the contact loops: the input and output structs then stay in registers.
#[inline(always)]
pub fn hertz_mindlin(
    c: &PairConstants,
    inp: &ContactInput,
    xi: DVec3,
    dt: f64,
    attractive: bool,
    adhesion: f64,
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
    // The load of the friction limits: the contact force plus the adhesion pressing it on.
    let load = (f_n + adhesion).max(0.0);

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
    // Coulomb limit on the total trial force against the compressive load.
    let limit = c.mu_s * load;
    let f_t_len2 = f_t.length_squared();
    if f_t_len2 > limit * limit {
        f_t = if f_t_len2 > 0.0 {
            f_t * (limit / f_t_len2.sqrt())
        } else {
            DVec3::ZERO
        };
        xi_t = if s_t > 0.0 { -f_t / s_t } else { DVec3::ZERO };
    }

    let force_on_j = (f_n - adhesion) * n + f_t;
    // Lever arms: i touches at +arm_i n and feels −F; j touches at −arm_j n and feels +F.
    let mut torque_on_i = (inp.arm_i * n).cross(-f_t);
    let mut torque_on_j = (-inp.arm_j * n).cross(f_t);

    // Rolling resistance: constant magnitude against the tangential relative rolling velocity,
    // capped so it stops (never reverses) the rolling within this step.
    if c.mu_r > 0.0 {
        let w = inp.omega_rel - inp.omega_rel.dot(n) * n;
        let w_len = w.length();
        if w_len > 0.0 {
            let mut m = c.mu_r * inp.r_star * (f_el + adhesion);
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
        let out = hertz_mindlin(&c, &input(d, DVec3::ZERO), DVec3::ZERO, 1e-7, false, 0.0);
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
            0.0,
        );
        assert_eq!(out.force_on_j, DVec3::ZERO);
        let out = hertz_mindlin(
            &c,
            &input(1e-9, DVec3::new(10.0, 0.0, 0.0)),
            DVec3::ZERO,
            1e-7,
            true,
            0.0,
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
            0.0,
        );
        let f_n = out.force_on_j.x;
        let f_t = out.force_on_j.y;
        assert!((f_t.abs() - c.mu_s * f_n).abs() < 1e-9 * f_n);
        // The spring is reset to the sliding force.
        let s_t = 8.0 * c.g_star * (0.5e-3 * d).sqrt();
        assert!((out.tangential.y + f_t / s_t).abs() < 1e-15);
    }

    /// Hertz F = (4/3)E*√R* δ^{3/2} of `constants()` and `input`.
    fn hertz(d: f64) -> f64 {
        4.0 / 3.0 * constants().e_star * (0.5e-3f64).sqrt() * d.powf(1.5)
    }

    #[test]
    fn adhesion_pulls_with_f_ad_and_raises_the_coulomb_limit() {
        let mut c = constants();
        c.mu_r = 0.1;
        let d = 1e-6;
        let f_ad = 0.3 * hertz(d);
        // Sliding: the spring far beyond the limit, no normal damping (v_n = 0).
        let slide = |f_ad: f64, attractive: bool| {
            let inp = input(d, DVec3::new(0.0, 5.0, 0.0));
            hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-3, 0.0), 1e-7, attractive, f_ad)
        };
        for attractive in [false, true] {
            let out = slide(f_ad, attractive);
            let f_n = hertz(d);
            assert!((out.force_on_j.x - (f_n - f_ad)).abs() < 1e-12 * f_n);
            assert!((out.force_on_j.y.abs() - c.mu_s * (f_n + f_ad)).abs() < 1e-9 * f_n);
            // Rolling with no sliding: M = −μ_r R* (F_el + F_ad) about the rolling axis z.
            let mut inp = input(d, DVec3::ZERO);
            inp.omega_rel = DVec3::new(0.0, 0.0, 2.0);
            let out = hertz_mindlin(&c, &inp, DVec3::ZERO, 1e-7, attractive, f_ad);
            let m_r = c.mu_r * 0.5e-3 * (f_n + f_ad);
            assert!((out.torque_on_i.z + m_r).abs() < 1e-12 * m_r);
        }
        // Below F_ad the pair pulls: the net force on j points back to i.
        let out = slide(3.0 * hertz(d), false);
        assert!((out.force_on_j.x + 2.0 * hertz(d)).abs() < 1e-12 * hertz(d));
    }

    #[test]
    fn adhesion_with_attraction_cuts_the_coulomb_load_at_zero() {
        let c = constants();
        // Fast separation: F_n = F_el − γ_n v_n is far below zero; with `attractive` it is kept,
        // and F_n + F_ad stays negative, so no friction is left.
        let inp = input(1e-9, DVec3::new(10.0, 0.0, 0.0));
        let plain = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 1e-7, true, 0.0);
        let f_ad = 1e-3 * plain.force_on_j.x.abs();
        let out = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 1e-7, true, f_ad);
        assert_eq!(out.force_on_j.x, plain.force_on_j.x - f_ad);
        assert_eq!(out.force_on_j.y, 0.0);
        // Without `attractive` the damping cannot pull: F_n = 0 and the load is F_ad alone.
        let out = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 1e-7, false, f_ad);
        assert_eq!(out.force_on_j.x, -f_ad);
        assert!(out.force_on_j.y.abs() <= c.mu_s * f_ad * (1.0 + 1e-12));
        assert!(out.force_on_j.y.abs() > 0.0);
    }
}
