//! Bonds in the linear regime (validation.md "Bonds"): two particles, both fixed, one moved or
//! turned at constant rate; the bond loads must equal the beam stiffnesses k_n = E_bA/L,
//! k_t = G_bA/L, k_bend = E_bI/L, k_tor = G_bJ/L times the prescribed displacement or rotation.
//!
//! Time step Δt = 1e-8 s, 101 steps. With fixed particles Δt does not enter the loads (no
//! dynamics); it only sets the increment size. The loads of a step belong to the positions at its
//! start, so after n steps the bond has seen n − 1 increments of motion. Every case is repeated in
//! a rotated and shifted frame and with the particle indices swapped (Frame::all).
//! Gate: 1e-9 relative on the CPU.

mod bond_pair;

use bond_pair::*;
use glam::DVec3;

const DT: f64 = 1e-8;
const STEPS: u64 = 101;
const TOL: f64 = 1e-9;

/// Time over which the bond has seen the prescribed motion when the last step's loads were taken.
fn loaded_time() -> f64 {
    (STEPS - 1) as f64 * DT
}

#[test]
// The table's k_bend happens to be π/8 rounded: it is compared as printed there.
#[allow(clippy::approx_constant)]
fn example_stiffnesses_match_the_validation_numbers() {
    let c = closed();
    assert!(rel(c.k_n, 1.5708e6) < 5e-5, "k_n = {}", c.k_n);
    assert!(rel(c.k_t, 6.0415e5) < 5e-5, "k_t = {}", c.k_t);
    assert!(rel(c.k_bend, 0.39270) < 5e-5, "k_bend = {}", c.k_bend);
    assert!(rel(c.k_tor, 0.30208) < 5e-5, "k_tor = {}", c.k_tor);
}

#[test]
fn tension_and_compression_give_k_n_du_and_no_moments() {
    let c = closed();
    for frame in Frame::all() {
        // Δu/L = ±1e-3 at the end.
        for du in [2e-6, -2e-6] {
            let mut s = pair(UNBREAKABLE, 0.0, frame, DT);
            let (p, q) = (s.p, s.q);
            s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
            s.prescribe(q, DVec3::new(du / loaded_time(), 0.0, 0.0), DVec3::ZERO);
            s.advance(STEPS);
            let f = c.k_n * du;
            // Stretched (du > 0): q is pulled back towards p, p towards q.
            let (f_q, t_q) = s.load_on(q);
            let (f_p, t_p) = s.load_on(p);
            let x = DVec3::X;
            assert_close("force on q", f_q, -f * x, TOL, f.abs());
            assert_close("force on p", f_p, f * x, TOL, f.abs());
            assert_close("torque on q", t_q, DVec3::ZERO, TOL, f.abs() * L0);
            assert_close("torque on p", t_p, DVec3::ZERO, TOL, f.abs() * L0);
        }
    }
}

#[test]
fn shear_gives_k_t_delta_and_the_couple() {
    let c = closed();
    // δ/L = 1e-5: the geometric terms neglected by the linear theory are O((δ/L)²) = 1e-10.
    let delta = 2e-8;
    for frame in Frame::all() {
        let mut s = pair(UNBREAKABLE, 0.0, frame, DT);
        let (p, q) = (s.p, s.q);
        s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
        s.prescribe(q, DVec3::new(0.0, delta / loaded_time(), 0.0), DVec3::ZERO);
        s.advance(STEPS);
        let f_t = c.k_t * delta;
        let (f_q, t_q) = s.load_on(q);
        let (f_p, t_p) = s.load_on(p);
        // The axis turned with q's displacement: split the force about the axis of the loads' step.
        let x_q = DVec3::new(L0, delta, 0.0);
        let n = x_q.normalize();
        let normal = f_q.dot(n);
        let shear = f_q - normal * n;
        assert!(
            rel(shear.length(), f_t) < TOL,
            "|F_t| = {}, expected {f_t}",
            shear.length()
        );
        // Normal to the turned axis, in the plane of the motion.
        assert_close("shear on q", shear, -f_t * DVec3::new(-n.y, n.x, 0.0), TOL, f_t);
        // The stretch of the turned bond gives the normal part, as in tension.
        let stretch = c.k_n * (x_q.length() - L0);
        assert!(
            (normal + stretch).abs() <= TOL * f_t,
            "normal force {normal}, expected {}",
            -stretch
        );
        assert_close("force balance", f_p, -f_q, 1e-15, f_t);
        // The shear force acts at the midpoint: a couple F_t·L/2 on each particle, turning both
        // towards the new axis.
        let couple = f_t * L0 / 2.0 * DVec3::Z;
        assert_close("torque on q", t_q, couple, TOL, f_t * L0 / 2.0);
        assert_close("torque on p", t_p, couple, TOL, f_t * L0 / 2.0);
    }
}

#[test]
fn bending_gives_k_bend_theta_and_no_force() {
    let c = closed();
    let theta = 1e-3;
    for frame in Frame::all() {
        let mut s = pair(UNBREAKABLE, 0.0, frame, DT);
        let (p, q) = (s.p, s.q);
        let rate = theta / loaded_time();
        s.prescribe(p, DVec3::ZERO, -0.5 * rate * DVec3::Z);
        s.prescribe(q, DVec3::ZERO, 0.5 * rate * DVec3::Z);
        s.advance(STEPS);
        let m = c.k_bend * theta;
        let (f_q, t_q) = s.load_on(q);
        let (_, t_p) = s.load_on(p);
        assert_close("torque on q", t_q, -m * DVec3::Z, TOL, m);
        assert_close("torque on p", t_p, m * DVec3::Z, TOL, m);
        // Equal and opposite rotations leave the midpoints together: no shear force.
        assert_close("force on q", f_q, DVec3::ZERO, TOL, m / L0);
    }
}

#[test]
fn torsion_gives_k_tor_theta() {
    let c = closed();
    let theta = 1e-3;
    for frame in Frame::all() {
        let mut s = pair(UNBREAKABLE, 0.0, frame, DT);
        let (p, q) = (s.p, s.q);
        let rate = theta / loaded_time();
        s.prescribe(p, DVec3::ZERO, -0.5 * rate * DVec3::X);
        s.prescribe(q, DVec3::ZERO, 0.5 * rate * DVec3::X);
        s.advance(STEPS);
        let m = c.k_tor * theta;
        let (f_q, t_q) = s.load_on(q);
        let (_, t_p) = s.load_on(p);
        assert_close("torque on q", t_q, -m * DVec3::X, TOL, m);
        assert_close("torque on p", t_p, m * DVec3::X, TOL, m);
        assert_close("force on q", f_q, DVec3::ZERO, TOL, m / L0);
    }
}

/// All four modes at once, with both particles moving: the loads on p and q, expressed in the
/// set-up's axes, are the same in every frame and for either particle order.
#[test]
fn index_swap_and_rigid_rotation_change_no_bond_load() {
    let run = |frame: Frame| {
        let mut s = pair(UNBREAKABLE, 0.0, frame, DT);
        let (p, q) = (s.p, s.q);
        s.prescribe(p, DVec3::new(-0.3, 0.1, 0.05), DVec3::new(20.0, -15.0, 40.0));
        s.prescribe(q, DVec3::new(0.5, -0.2, 0.15), DVec3::new(-30.0, 25.0, 10.0));
        s.advance(STEPS);
        (s.load_on(p), s.load_on(q))
    };
    let ((f_p, t_p), (f_q, t_q)) = run(Frame::PLAIN);
    assert!(f_p.length() > 0.0 && t_p.length() > 0.0 && t_q.length() > 0.0);
    for frame in &Frame::all()[1..] {
        let ((g_p, u_p), (g_q, u_q)) = run(*frame);
        assert_close("force on p", g_p, f_p, TOL, f_p.length());
        assert_close("force on q", g_q, f_q, TOL, f_q.length());
        assert_close("torque on p", u_p, t_p, TOL, t_p.length());
        assert_close("torque on q", u_q, t_q, TOL, t_q.length());
    }
}
