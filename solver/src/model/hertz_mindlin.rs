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
//!
//! # Yield (the interaction's `yield_pressure`)
//! Hertz's law lets the contact pressure grow without bound, so a hard primary pressed deep into
//! another (60–75 % of R* in a crushed bed) pushes back with forces that no real material carries.
//! With a yield pressure p_y > 0 the normal spring follows Thornton's elastic–perfectly-plastic
//! model (Thornton 1997, J. Appl. Mech. 64:383; Thornton & Ning 1998, Powder Technol. 99:154):
//! Hertz up to the overlap δ_y = R*(π p_y / 2E*)², where the pressure at the centre reaches p_y;
//! beyond it the pressure is capped and the force grows linearly, F = F_y + π p_y R*(δ − δ_y);
//! unloading from the largest overlap δ_max (force F_max) follows a Hertz curve of the flattened
//! radius R_p = 4E* a_p³ / (3 F_max), a_p² = (2F_max + F_y)/(2π p_y), which reaches zero at the
//! plastic overlap δ_p = δ_max − 3F_max/(4E* a_p); reloading retraces it up to δ_max. The contact
//! keeps δ_max (ContactOutput::max_overlap) for as long as it touches; a pair that separates and
//! meets again starts afresh, as the tangential spring does. With p_y = 0 the law is Hertz's bit
//! for bit and δ_max stays 0. The damping and the tangential stiffness take the contact radius of
//! the branch the spring is on.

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
    /// New largest overlap δ_max (0 unless the contact can yield).
    pub max_overlap: f64,
}

/// The normal spring of a contact at overlap δ: its elastic force, the contact radius a of its
/// branch, and the new largest overlap.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct NormalSpring {
    pub force: f64,
    pub radius: f64,
    pub max_overlap: f64,
}

/// Hertz's spring, or Thornton's elastic–perfectly-plastic one where the pair can yield (module
/// docs); `max_overlap` is δ_max of the last step.
#[inline(always)]
pub fn normal_spring(c: &PairConstants, r_star: f64, delta: f64, max_overlap: f64) -> NormalSpring {
    let hertz = |max_overlap| {
        let a = (r_star * delta).sqrt();
        NormalSpring {
            // F = (4/3)E*√R* δ^{3/2}, written as (2/3)·S_n·δ to save two roots.
            force: 2.0 / 3.0 * (2.0 * c.e_star * a) * delta,
            radius: a,
            max_overlap,
        }
    };
    if c.yield_pressure <= 0.0 {
        return hertz(0.0);
    }
    let d_max = max_overlap.max(delta);
    let d_y = c.yield_ratio * r_star;
    if d_max <= d_y {
        return hertz(d_max);
    }
    let p_y = c.yield_pressure;
    let pi = std::f64::consts::PI;
    let f_y = 2.0 / 3.0 * (2.0 * c.e_star * (r_star * d_y).sqrt()) * d_y;
    let f_max = f_y + pi * p_y * r_star * (d_max - d_y);
    let a_p = ((2.0 * f_max + f_y) / (2.0 * pi * p_y)).sqrt();
    let r_p = 4.0 * c.e_star * a_p * a_p * a_p / (3.0 * f_max);
    // The unloading curve's own overlap δ − δ_p: at δ_max it gives back F_max.
    let d_e = delta - d_max + 3.0 * f_max / (4.0 * c.e_star * a_p);
    if d_e <= 0.0 {
        return NormalSpring {
            force: 0.0,
            radius: 0.0,
            max_overlap: d_max,
        };
    }
    let a = (r_p * d_e).sqrt();
    NormalSpring {
        force: 2.0 / 3.0 * (2.0 * c.e_star * a) * d_e,
        radius: a,
        max_overlap: d_max,
    }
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

/// Forces of one step of a touching contact; `xi` is the tangential spring and `max_overlap` the
/// δ_max of the last step, `adhesion` the attraction F_ad ≥ 0 of the pair (0: none).
// Inlined into the contact loops: the input and output structs then stay in registers.
#[inline(always)]
pub fn hertz_mindlin(
    c: &PairConstants,
    inp: &ContactInput,
    xi: DVec3,
    max_overlap: f64,
    dt: f64,
    attractive: bool,
    adhesion: f64,
) -> ContactOutput {
    let n = inp.n;
    let spring = normal_spring(c, inp.r_star, inp.overlap, max_overlap);
    let a = spring.radius;
    let s_n = 2.0 * c.e_star * a;
    let s_t = 8.0 * c.g_star * a;

    // Normal: the spring plus damping opposing the normal relative velocity.
    let f_el = spring.force;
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
        max_overlap: spring.max_overlap,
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
            yield_pressure: 0.0,
            yield_ratio: 0.0,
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
        let out = hertz_mindlin(&c, &input(d, DVec3::ZERO), DVec3::ZERO, 0.0, 1e-7, false, 0.0);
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
            0.0,
            1e-7,
            false,
            0.0,
        );
        assert_eq!(out.force_on_j, DVec3::ZERO);
        let out = hertz_mindlin(
            &c,
            &input(1e-9, DVec3::new(10.0, 0.0, 0.0)),
            DVec3::ZERO,
            0.0,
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
            0.0,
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
            hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-3, 0.0), 0.0, 1e-7, attractive, f_ad)
        };
        for attractive in [false, true] {
            let out = slide(f_ad, attractive);
            let f_n = hertz(d);
            assert!((out.force_on_j.x - (f_n - f_ad)).abs() < 1e-12 * f_n);
            assert!((out.force_on_j.y.abs() - c.mu_s * (f_n + f_ad)).abs() < 1e-9 * f_n);
            // Rolling with no sliding: M = −μ_r R* (F_el + F_ad) about the rolling axis z.
            let mut inp = input(d, DVec3::ZERO);
            inp.omega_rel = DVec3::new(0.0, 0.0, 2.0);
            let out = hertz_mindlin(&c, &inp, DVec3::ZERO, 0.0, 1e-7, attractive, f_ad);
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
        let plain = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 0.0, 1e-7, true, 0.0);
        let f_ad = 1e-3 * plain.force_on_j.x.abs();
        let out = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 0.0, 1e-7, true, f_ad);
        assert_eq!(out.force_on_j.x, plain.force_on_j.x - f_ad);
        assert_eq!(out.force_on_j.y, 0.0);
        // Without `attractive` the damping cannot pull: F_n = 0 and the load is F_ad alone.
        let out = hertz_mindlin(&c, &inp, DVec3::new(0.0, 1e-9, 0.0), 0.0, 1e-7, false, f_ad);
        assert_eq!(out.force_on_j.x, -f_ad);
        assert!(out.force_on_j.y.abs() <= c.mu_s * f_ad * (1.0 + 1e-12));
        assert!(out.force_on_j.y.abs() > 0.0);
    }

    /// Constants of two equal spheres (E = 70 GPa, ν = 0.3) whose contact yields at `p_y`.
    fn yielding(p_y: f64) -> PairConstants {
        let m = crate::scene::Material::new("al", 2700.0, 70e9, 0.3).expect("valid material");
        let inter = crate::scene::Interaction::new(1.0, 0.5, 0.0)
            .and_then(|i| i.with_yield_pressure(p_y))
            .expect("valid interaction");
        PairConstants::new(&m, &m, &inter)
    }

    const R_STAR: f64 = 0.5e-3;

    /// Hertz's F = (4/3)E*√R δ^{3/2} for any radius.
    fn hertz_force(e_star: f64, r: f64, delta: f64) -> f64 {
        4.0 / 3.0 * e_star * r.sqrt() * delta.powf(1.5)
    }

    #[test]
    fn yield_starts_where_the_hertz_pressure_reaches_p_y() {
        let p_y = 1e9;
        let c = yielding(p_y);
        let d_y = c.yield_ratio * R_STAR;
        // Hertz's largest pressure p₀ = 3F/(2πa²), a² = R*δ, is p_y at δ_y.
        let f_y = hertz_force(c.e_star, R_STAR, d_y);
        let p_0 = 3.0 * f_y / (2.0 * std::f64::consts::PI * R_STAR * d_y);
        assert!((p_0 - p_y).abs() < 1e-12 * p_y, "p₀ at δ_y = {p_0}");
        // Below δ_y the spring is Hertz's; across δ_y the force is continuous.
        let below = normal_spring(&c, R_STAR, 0.999 * d_y, 0.0);
        let plain = normal_spring(&yielding(0.0), R_STAR, 0.999 * d_y, 0.0);
        assert_eq!(below.force, plain.force);
        assert_eq!(below.max_overlap, 0.999 * d_y);
        assert_eq!(
            plain.max_overlap, 0.0,
            "a contact that cannot yield keeps no δ_max"
        );
        let above = normal_spring(&c, R_STAR, 1.000_001 * d_y, 0.0);
        assert!((above.force - f_y).abs() < 1e-5 * f_y);
    }

    #[test]
    fn plastic_loading_stiffness_is_pi_p_y_r_star() {
        let p_y = 1e9;
        let c = yielding(p_y);
        let d_y = c.yield_ratio * R_STAR;
        for k in [2.0, 10.0, 100.0] {
            let (d, h) = (k * d_y, 1e-3 * d_y);
            let f = |x: f64| normal_spring(&c, R_STAR, x, 0.0).force;
            let slope = (f(d + h) - f(d - h)) / (2.0 * h);
            let want = std::f64::consts::PI * p_y * R_STAR;
            assert!((slope - want).abs() < 1e-6 * want, "δ = {k} δ_y: slope {slope}");
        }
    }

    #[test]
    fn unloading_follows_thorntons_flattened_hertz_curve() {
        let p_y = 1e9;
        let c = yielding(p_y);
        let pi = std::f64::consts::PI;
        let d_y = c.yield_ratio * R_STAR;
        let f_y = hertz_force(c.e_star, R_STAR, d_y);
        let d_max = 8.0 * d_y;
        let f_max = normal_spring(&c, R_STAR, d_max, 0.0).force;
        // Thornton (1997): R_p = (4E*/3F_max)·((2F_max + F_y)/(2πp_y))^{3/2} and the plastic
        // overlap δ_p = δ_max − (3F_max/(4E*√R_p))^{2/3}.
        let r_p = 4.0 * c.e_star / (3.0 * f_max) * ((2.0 * f_max + f_y) / (2.0 * pi * p_y)).powf(1.5);
        let d_p = d_max - (3.0 * f_max / (4.0 * c.e_star * r_p.sqrt())).powf(2.0 / 3.0);
        assert!(d_p > 0.0 && d_p < d_max);
        // At δ_max the unloading branch gives F_max back, and δ_max is kept.
        let at_max = normal_spring(&c, R_STAR, d_max, d_max);
        assert!((at_max.force - f_max).abs() < 1e-9 * f_max);
        for frac in [0.1, 0.5, 0.9] {
            let d = d_p + frac * (d_max - d_p);
            let s = normal_spring(&c, R_STAR, d, d_max);
            let want = hertz_force(c.e_star, r_p, d - d_p);
            assert!(
                (s.force - want).abs() < 1e-9 * f_max,
                "{frac}: {} vs {want}",
                s.force
            );
            assert_eq!(s.max_overlap, d_max);
        }
        // Below δ_p the contact has let go.
        assert_eq!(normal_spring(&c, R_STAR, 0.99 * d_p, d_max).force, 0.0);
    }

    #[test]
    fn a_contact_that_cannot_yield_is_hertz_bit_for_bit() {
        let c = constants();
        let d = 1e-6;
        let out = hertz_mindlin(
            &c,
            &input(d, DVec3::new(-0.1, 0.02, 0.0)),
            DVec3::ZERO,
            0.0,
            1e-7,
            false,
            0.0,
        );
        let s_n = 2.0 * c.e_star * (0.5e-3 * d).sqrt();
        let gamma_n = DAMPING_PREFACTOR * (-c.beta) * (s_n * 1e-5).sqrt();
        let want = 2.0 / 3.0 * s_n * d + gamma_n * 0.1;
        assert_eq!(out.force_on_j.x, want);
        assert_eq!(out.max_overlap, 0.0);
    }
}
