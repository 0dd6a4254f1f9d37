//! What every solid-bond law shares (physics.md §3): the cross-section and stiffnesses, the
//! kinematics at the bond midpoint, the incremental update of the shear spring and the moments in
//! the rotating bond frame, and the assembly of forces and torques on the two particles.
//!
//! Sign conventions, fixed once: the bond joins particle a (the lower index, "i" of the spec) to
//! particle b ("j"); the axis n_b points from a to b and relative motion is b minus a. Every load
//! below is the one acting **on b**; a receives the opposite, so each response resists the relative
//! motion that caused it. The normal force F_n is signed, tension positive: a stretched bond pulls b
//! towards a (force −F_n n_b on b).

use crate::scene::FailureMode;
use glam::DVec3;
use std::f64::consts::PI;

/// Cross-section of a bond of diameter d_b: A = πd_b²/4, I = πd_b⁴/64, J = 2I, and the factors
/// that turn loads into the stresses of the breakage criteria.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondSection {
    pub diameter: f64,
    pub area: f64,
    pub inertia: f64,
    pub polar: f64,
    /// 1/A: a force over it is a stress.
    pub inv_area: f64,
    /// (d_b/2)/I = 32/(πd_b³): the outer-fibre stress per unit bending moment. (d_b/2)/J is half
    /// of it.
    pub bending_stress: f64,
}

impl BondSection {
    #[inline(always)]
    pub fn new(diameter: f64) -> Self {
        let area = PI * diameter * diameter / 4.0;
        let inertia = area * diameter * diameter / 16.0;
        let inv_area = 1.0 / area;
        BondSection {
            diameter,
            area,
            inertia,
            polar: 2.0 * inertia,
            inv_area,
            bending_stress: 2.0 * PI * diameter * inv_area * inv_area,
        }
    }
}

/// Everything fixed about one bond: section, reference length, moduli and the four stiffnesses
/// k_n = E_bA/L₀, k_t = G_bA/L₀, k_tor = G_bJ/L₀, k_bend = E_bI/L₀.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondConstants {
    pub section: BondSection,
    /// L₀ [m]
    pub length0: f64,
    /// E_b [Pa]
    pub youngs: f64,
    /// G_b [Pa]
    pub shear_modulus: f64,
    pub k_n: f64,
    pub k_t: f64,
    pub k_tor: f64,
    pub k_bend: f64,
    /// 1/L₀
    pub inv_length0: f64,
}

impl BondConstants {
    #[inline(always)]
    pub fn new(youngs: f64, shear_modulus: f64, diameter: f64, length0: f64) -> Self {
        let section = BondSection::new(diameter);
        let inv_length0 = 1.0 / length0;
        BondConstants {
            section,
            length0,
            youngs,
            shear_modulus,
            k_n: youngs * section.area * inv_length0,
            k_t: shear_modulus * section.area * inv_length0,
            k_tor: shear_modulus * section.polar * inv_length0,
            k_bend: youngs * section.inertia * inv_length0,
            inv_length0,
        }
    }

    /// ε = (L − L₀)/L₀ of a bond of length L, tension positive.
    #[inline(always)]
    pub fn strain(&self, length: f64) -> f64 {
        (length - self.length0) * self.inv_length0
    }
}

/// Current geometry and relative motion of a bond.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondKinematics {
    /// Current axis n_b, unit, from a to b.
    pub n: DVec3,
    /// Current centre distance L [m].
    pub length: f64,
    /// Axis in the middle of the step, where the leap-frog velocities live.
    pub n_mid: DVec3,
    /// Velocity of b's material point at the bond midpoint minus a's, in the mid-step
    /// configuration [m/s].
    pub v_rel: DVec3,
    /// ω_b − ω_a [rad/s]
    pub w_rel: DVec3,
}

/// Axis, length and midpoint relative velocities of a bond whose particles moved with the given
/// velocities over the last `dt` (the half-step velocities of leap-frog, so the middle of that
/// interval is at x − vΔt/2). Each particle's material point at the bond midpoint moves with
/// v + ω × (lever arm): +(L/2)n_b from a, −(L/2)n_b from b. A rigid motion of the pair therefore
/// gives v_rel = 0 and ω_rel = 0.
#[inline(always)]
pub fn bond_kinematics(
    x_a: DVec3,
    v_a: DVec3,
    w_a: DVec3,
    x_b: DVec3,
    v_b: DVec3,
    w_b: DVec3,
    dt: f64,
) -> BondKinematics {
    let d = x_b - x_a;
    let length = d.length();
    let d_mid = d - 0.5 * dt * (v_b - v_a);
    let length_mid = d_mid.length();
    // Reciprocals: one division for three components.
    let n_mid = d_mid * (1.0 / length_mid);
    BondKinematics {
        n: d * (1.0 / length),
        length,
        n_mid,
        v_rel: (v_b - v_a) - (0.5 * length_mid) * (w_a + w_b).cross(n_mid),
        w_rel: w_b - w_a,
    }
}

/// Below this value of 1 + n_old·n the axis is taken as reversed (the formula below divides by it).
pub(crate) const ANTIPARALLEL: f64 = 1e-12;

/// Rotates `v` by the smallest rotation that takes the unit vector `from` onto the unit vector `to`.
///
/// Rodrigues' formula v cosθ + (k × v) sinθ + k (k·v)(1 − cosθ) with unit axis k and exact angle θ,
/// written with w = from × to = k sinθ and c = from·to = cosθ, using (1 − c)/sin²θ = 1/(1 + c): no
/// normalisation of the axis is needed and parallel axes (w = 0) give the identity exactly. The
/// result is orthogonal for unit inputs, so stored springs keep their length (physics.md §3 rules
/// out the unnormalised cross-product update, which shrinks or stretches them).
pub fn rotate_onto(v: DVec3, from: DVec3, to: DVec3) -> DVec3 {
    rotate_pair_onto(v, DVec3::ZERO, from, to).0
}

/// [`rotate_onto`] for two vectors at once: the rotation is set up once.
#[inline(always)]
pub fn rotate_pair_onto(a: DVec3, b: DVec3, from: DVec3, to: DVec3) -> (DVec3, DVec3) {
    let c = from.dot(to);
    let w = from.cross(to);
    if 1.0 + c > ANTIPARALLEL {
        let inv = 1.0 / (1.0 + c);
        let r = |v: DVec3| v * c + w.cross(v) + w * (w.dot(v) * inv);
        (r(a), r(b))
    } else {
        // Reversed axis: the rotation is a half turn about any axis normal to `from`; pick one
        // deterministically so both backends agree.
        let k = perpendicular(from);
        let r = |v: DVec3| 2.0 * k.dot(v) * k - v;
        (r(a), r(b))
    }
}

/// A unit vector normal to the unit vector `u`: u crossed with the coordinate axis least aligned
/// with it.
fn perpendicular(u: DVec3) -> DVec3 {
    let a = u.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        DVec3::X
    } else if a.y <= a.z {
        DVec3::Y
    } else {
        DVec3::Z
    };
    u.cross(e).normalize()
}

/// The history of a bond: shear spring ξ_b [m] and the torsion and bending moments on b [N·m].
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct BondSprings {
    pub shear: DVec3,
    pub torsion: DVec3,
    pub bending: DVec3,
}

/// One step of the incremental springs (physics.md §3): rotate the stored ξ_b and moments with
/// the bond axis, then ξ_b −= v_t Δt, M_tor −= k_tor ω_n Δt, M_bend −= k_bend ω_t Δt with the
/// midpoint relative motion, and split the moment again into torsion (along n_b) and bending
/// (normal to n_b).
///
/// The increments are time-centred: the leap-frog velocities describe the motion between the last
/// positions and these, so they are split into normal and tangential parts about the axis in the
/// middle of the step, and the increments are then carried to the current frame by the rest of the
/// same axis rotation. Splitting them about the current axis instead is first order in Δt: a free
/// elastic pair then drifts in energy in proportion to Δt (tests/bonds_energy.rs).
///
/// `dt` is the time over which the relative velocities act; it is 0 on a bond's first step, whose
/// velocities describe motion from before the bond existed.
#[inline(always)]
pub fn update_springs(
    old: &BondSprings,
    axis_old: DVec3,
    kin: &BondKinematics,
    c: &BondConstants,
    dt: f64,
) -> BondSprings {
    let (n, h) = (kin.n, kin.n_mid);
    let v_t = kin.v_rel - kin.v_rel.dot(h) * h;
    let w_n = kin.w_rel.dot(h) * h;
    let w_t = kin.w_rel - w_n;
    let (d_xi, d_m) = rotate_pair_onto(-v_t * dt, -c.k_tor * dt * w_n - c.k_bend * dt * w_t, h, n);
    let (xi, m) = rotate_pair_onto(old.shear, old.torsion + old.bending, axis_old, n);
    let (xi, m) = (xi + d_xi, m + d_m);
    let m_tor = m.dot(n) * n;
    BondSprings {
        // The rotations keep ξ_b normal to the axis up to round-off; remove that round-off.
        shear: xi - xi.dot(n) * n,
        torsion: m_tor,
        bending: m - m_tor,
    }
}

/// The state a bond law starts a step from: the strain ε of the current length, the plastic strain
/// ε_p of the last step and the springs after [`update_springs`].
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Trial {
    pub strain: f64,
    pub plastic_strain: f64,
    pub springs: BondSprings,
}

/// The loads a bond carries in one step, all acting on b.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct BondLoads {
    /// Normal force, tension positive [N]: the force on b is −F_n n_b.
    pub f_n: f64,
    /// Shear force F_t on b, normal to the axis [N].
    pub f_t: DVec3,
    /// Torsion moment on b, along the axis [N·m].
    pub m_tor: DVec3,
    /// Bending moment on b, normal to the axis [N·m].
    pub m_bend: DVec3,
}

impl BondLoads {
    /// The elastic loads of a spring state: F_n = E_bA(ε − ε_p), F_t = k_t ξ_b, moments as stored.
    #[inline(always)]
    pub fn elastic(strain: f64, plastic_strain: f64, springs: &BondSprings, c: &BondConstants) -> Self {
        BondLoads {
            f_n: c.youngs * c.section.area * (strain - plastic_strain),
            f_t: c.k_t * springs.shear,
            m_tor: springs.torsion,
            m_bend: springs.bending,
        }
    }

    pub fn add(&self, other: &BondLoads) -> Self {
        BondLoads {
            f_n: self.f_n + other.f_n,
            f_t: self.f_t + other.f_t,
            m_tor: self.m_tor + other.m_tor,
            m_bend: self.m_bend + other.m_bend,
        }
    }

    /// Elastic energy stored in the four springs when these are elastic loads [J]:
    /// F_n²/(2k_n) + |F_t|²/(2k_t) + |M_tor|²/(2k_tor) + |M_bend|²/(2k_bend).
    pub fn energy(&self, c: &BondConstants) -> f64 {
        0.5 * (self.f_n * self.f_n / c.k_n
            + self.f_t.length_squared() / c.k_t
            + self.m_tor.length_squared() / c.k_tor
            + self.m_bend.length_squared() / c.k_bend)
    }
}

/// Why a bond broke and by how much its limit was passed.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Failure {
    pub mode: FailureMode,
    /// The failing stress (or strain) over its limit, ≥ 1.
    pub ratio: f64,
}

/// What a bond law decides for one step from the trial state.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct LawResult {
    /// The elastic loads the bond carries (zero when it failed).
    pub loads: BondLoads,
    /// ξ_b kept for the next step (a law may cap or weaken it).
    pub shear: DVec3,
    /// ε_p kept for the next step.
    pub plastic_strain: f64,
    pub failure: Option<Failure>,
    /// Micro-cracks in this step.
    pub cracks: u32,
    /// Elastic energy released by them [J].
    pub released: f64,
}

impl LawResult {
    /// A step without plasticity, cracks or failure.
    #[inline(always)]
    pub fn intact(strain: f64, plastic_strain: f64, springs: &BondSprings, c: &BondConstants) -> Self {
        LawResult {
            loads: BondLoads::elastic(strain, plastic_strain, springs, c),
            shear: springs.shear,
            plastic_strain,
            failure: None,
            cracks: 0,
            released: 0.0,
        }
    }

    pub fn failed(failure: Failure, plastic_strain: f64, springs: &BondSprings) -> Self {
        LawResult {
            loads: BondLoads::default(),
            shear: springs.shear,
            plastic_strain,
            failure: Some(failure),
            cracks: 0,
            released: 0.0,
        }
    }
}

/// Forces and torques of a bond on its two particles.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
pub struct BondForces {
    pub force_on_a: DVec3,
    pub torque_on_a: DVec3,
    pub torque_on_b: DVec3,
}

/// Distributes the loads on b over both particles. The shear force acts at the midpoint, so each
/// particle also feels the couple (L/2) n_b × F_a with F_a = −F_b the force on a: together they
/// cancel the moment (x_b − x_a) × F_b of the force pair, and angular momentum is conserved.
#[inline(always)]
pub fn assemble(loads: &BondLoads, n: DVec3, length: f64) -> BondForces {
    let force_on_a = loads.f_n * n - loads.f_t;
    let couple = (0.5 * length) * n.cross(force_on_a);
    let moment = loads.m_tor + loads.m_bend;
    BondForces {
        force_on_a,
        torque_on_a: couple - moment,
        torque_on_b: couple + moment,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3, tol: f64) -> bool {
        (a - b).length() <= tol * b.length().max(1e-300)
    }

    #[test]
    // The table's k_bend happens to be π/8 rounded: it is compared as printed there.
    #[allow(clippy::approx_constant)]
    fn stiffnesses_of_the_validation_example() {
        // validation.md: E = 1 GPa, ν = 0.3, d_b = 2 mm, L = 2 mm.
        let c = BondConstants::new(1e9, 1e9 / 2.6, 2e-3, 2e-3);
        let rel = |x: f64, y: f64| ((x - y) / y).abs();
        assert!(rel(c.k_n, 1.5708e6) < 5e-5);
        assert!(rel(c.k_t, 6.0415e5) < 5e-5);
        assert!(rel(c.k_bend, 0.39270) < 5e-5);
        assert!(rel(c.k_tor, 0.30208) < 5e-5);
    }

    #[test]
    fn rotation_takes_the_axis_and_keeps_lengths() {
        let from = DVec3::new(1.0, 2.0, -0.5).normalize();
        let to = DVec3::new(-0.3, 1.0, 2.0).normalize();
        assert!(close(rotate_onto(from, from, to), to, 1e-15));
        let v = DVec3::new(0.7, -1.1, 0.2);
        let r = rotate_onto(v, from, to);
        assert!((r.length() - v.length()).abs() < 1e-15 * v.length());
        // Angles are kept: the component along the axis moves with it.
        assert!((r.dot(to) - v.dot(from)).abs() < 1e-15);
        // The rotation axis itself is unchanged.
        let k = from.cross(to).normalize();
        assert!(close(rotate_onto(k, from, to), k, 1e-15));
        // Parallel: identity.
        assert!(close(rotate_onto(v, to, to), v, 1e-15));
        // Reversed: a half turn normal to the axis, still a rotation.
        let r = rotate_onto(v, from, -from);
        assert!(close(rotate_onto(from, from, -from), -from, 1e-15));
        assert!((r.length() - v.length()).abs() < 1e-15);
    }

    #[test]
    fn rigid_motion_has_no_relative_velocity() {
        let (x_a, x_b) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(0.4, -0.1, 0.5));
        let (u, omega, centre) = (
            DVec3::new(1.0, -2.0, 0.5),
            DVec3::new(3.0, 1.0, -2.0),
            DVec3::new(0.0, 1.0, 0.0),
        );
        let v = |x: DVec3| u + omega.cross(x - centre);
        let k = bond_kinematics(x_a, v(x_a), omega, x_b, v(x_b), omega, 0.0);
        assert!(k.v_rel.length() < 1e-14);
        assert_eq!(k.w_rel, DVec3::ZERO);
        // Over a step the velocities belong to the mid-step positions x − vΔt/2.
        let dt = 1e-3;
        let k = bond_kinematics(
            x_a + 0.5 * dt * v(x_a),
            v(x_a),
            omega,
            x_b + 0.5 * dt * v(x_b),
            v(x_b),
            omega,
            dt,
        );
        assert!(k.v_rel.length() < 1e-14);
        assert!((k.n_mid - (x_b - x_a).normalize()).length() < 1e-15);
    }

    #[test]
    fn assembled_loads_balance_force_and_moment() {
        let (x_a, x_b) = (DVec3::new(0.1, 0.2, 0.3), DVec3::new(0.4, -0.1, 0.5));
        let d = x_b - x_a;
        let n = d.normalize();
        let raw = DVec3::new(0.3, 0.8, -0.4);
        let t = DVec3::new(-1.0, 0.2, 0.7);
        let loads = BondLoads {
            f_n: 2.5,
            f_t: raw - raw.dot(n) * n,
            m_tor: 0.4 * n,
            m_bend: t - t.dot(n) * n,
        };
        let f = assemble(&loads, n, d.length());
        let moment = x_a.cross(f.force_on_a) + x_b.cross(-f.force_on_a) + f.torque_on_a + f.torque_on_b;
        assert!(moment.length() < 1e-15);
        // Tension pulls a towards b.
        assert!((f.force_on_a.dot(n) - 2.5).abs() < 1e-15);
    }
}
