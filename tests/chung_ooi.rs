//! Chung & Ooi particle-impact benchmarks 1, 2, 3, 4 and 7 (validation.md "Particle impact") on the
//! CPU backend. Every expected value is computed here from the Hertz formulas of validation.md or
//! from rigid-body impulse theory; the printed numbers of the table are only a looser sanity check.
//!
//! Time steps: every impact runs at Δt = t_c/1000, with t_c the undamped Hertz contact time of the
//! case's normal approach speed (validation.md "Hertz reference formulas"). The bodies start a few
//! steps of travel apart, with no gravity (the benchmarks neglect it).

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{Material, PairConstants, ParticleId, Scene, WallId};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::{rel_err, shear_modulus, Hertz};
use dembpm_tests::impact::{
    interaction, material, pair_overlap, particle_force, plate_normal_force, plate_overlap, rigid,
    run_impact, sphere_on_plate, sphere_pair, Body, Impact,
};

/// Gate of the Hertz quantities δ_max, F_max, t_c (validation.md, cases 1 and 2).
const HERTZ_GATE: f64 = 5e-3;
/// Gate of a measured coefficient of restitution (case 3: absolute).
const RESTITUTION_GATE: f64 = 1e-3;
/// Looser gate for the comparison with the printed table values.
const TABLE_GATE: f64 = 1e-2;
/// Steps per contact duration.
const STEPS_PER_CONTACT: f64 = 1000.0;
/// Initial gap, in steps of relative travel (not an integer, so contact starts between steps).
const LEAD_STEPS: f64 = 3.37;

fn backend() -> CpuBackend {
    CpuBackend::new(Some(1)).expect("a one-thread pool")
}

fn glass() -> Material {
    material("glass", 2800.0, 48e9, 0.20)
}

fn limestone() -> Material {
    material("limestone", 2500.0, 20e9, 0.25)
}

fn alumina() -> Material {
    material("aluminium oxide", 4000.0, 380e9, 0.23)
}

fn cast_iron() -> Material {
    material("cast iron", 7000.0, 100e9, 0.25)
}

/// Two equal spheres on the x axis meeting head-on at ±v, spinning with ±ω about z.
fn head_on(mat: &Material, r: f64, v: f64, spin: f64, e: f64, mu: f64) -> (Scene, Hertz) {
    let h = Hertz::spheres(mat, r, mat, r);
    let dt = h.contact_time(2.0 * v) / STEPS_PER_CONTACT;
    let half_gap = 0.5 * LEAD_STEPS * 2.0 * v * dt;
    let bodies = [
        Body::at(DVec3::new(-r - half_gap, 0.0, 0.0), r)
            .moving(DVec3::X * v)
            .spinning(DVec3::Z * spin),
        Body::at(DVec3::new(r + half_gap, 0.0, 0.0), r)
            .moving(-DVec3::X * v)
            .spinning(-DVec3::Z * spin),
    ];
    (sphere_pair(mat, mat, interaction(e, mu, 0.0), bodies, dt), h)
}

/// A sphere of radius r hitting a rigid plate z = 0 (normal +z) with velocity v.
fn onto_plane(mat: &Material, r: f64, v: DVec3, e: f64, mu: f64) -> (Scene, Hertz) {
    let h = Hertz::sphere_wall(mat, r, &rigid("rigid plane"));
    let v_n = -v.z;
    let dt = h.contact_time(v_n) / STEPS_PER_CONTACT;
    let body = Body::at(DVec3::new(0.0, 0.0, r + LEAD_STEPS * v_n * dt), r).moving(v);
    (
        sphere_on_plate(
            mat,
            &rigid("rigid plane"),
            interaction(e, mu, 0.0),
            body,
            DVec3::Z,
            dt,
        ),
        h,
    )
}

const A: ParticleId = ParticleId(0);
const B: ParticleId = ParticleId(1);
const PLATE: WallId = WallId(0);

fn pair_impact(scene: &mut Scene) -> Impact {
    run_impact(
        &backend(),
        scene,
        pair_overlap(A, B),
        particle_force(B),
        |_| {},
        20_000,
    )
    .expect("impact runs")
}

fn plane_impact(scene: &mut Scene) -> Impact {
    run_impact(
        &backend(),
        scene,
        plate_overlap(A, PLATE),
        plate_normal_force(PLATE),
        |_| {},
        20_000,
    )
    .expect("impact runs")
}

/// Asserts measured δ_max, F_max and t_c against the formulas (gate 0.5 %) and the printed table.
fn check_hertz(case: &str, got: &Impact, h: &Hertz, v: f64, table: [f64; 3]) {
    let want = [h.max_overlap(v), h.max_force(v), h.contact_time(v)];
    let measured = [got.max_overlap, got.max_force, got.duration()];
    for (k, name) in ["δ_max", "F_max", "t_c"].iter().enumerate() {
        let err = rel_err(measured[k], want[k]);
        println!(
            "{case}: {name} = {:.6e} (formula {:.6e}, table {:.5e}), rel. error {err:.2e}",
            measured[k], want[k], table[k]
        );
        assert!(
            err < HERTZ_GATE,
            "{case}: {name} = {} differs from the Hertz value {} by {err:.2e}",
            measured[k],
            want[k]
        );
        let err_table = rel_err(measured[k], table[k]);
        assert!(
            err_table < TABLE_GATE,
            "{case}: {name} = {} is {err_table:.2e} off the table's {}",
            measured[k],
            table[k]
        );
    }
}

#[test]
fn rigid_plane_material_gives_half_space_moduli() {
    // validation.md: a rigid plane has E* = E/(1−ν²) and G* = G/(2−ν) of the sphere alone.
    let wall = rigid("rigid plane");
    assert!(wall.youngs.is_infinite());
    for m in [glass(), alumina(), material("Al alloy", 2699.0, 70e9, 0.30)] {
        let c = PairConstants::new(&m, &wall, &interaction(1.0, 0.0, 0.0));
        let e_star = m.youngs / (1.0 - m.poisson * m.poisson);
        let g_star = shear_modulus(&m) / (2.0 - m.poisson);
        assert!(
            rel_err(c.e_star, e_star) < 1e-14,
            "{}: E* = {}, want {e_star}",
            m.name,
            c.e_star
        );
        assert!(
            rel_err(c.g_star, g_star) < 1e-14,
            "{}: G* = {}, want {g_star}",
            m.name,
            c.g_star
        );
        assert_eq!(c.beta, 0.0, "e = 1 means no damping");
    }
}

#[test]
fn case1_head_on_glass_and_limestone() {
    // Two spheres R = 10 mm meeting head-on at ±10 m/s (approach speed 20 m/s), e = 1.
    let r = 0.01;
    let v = 10.0;
    let cases = [
        ("glass", glass(), [274.11e-6, 10_697.0, 40.34e-6]),
        ("limestone", limestone(), [368.30e-6, 7_108.2, 54.20e-6]),
    ];
    for (name, mat, table) in cases {
        let (mut scene, h) = head_on(&mat, r, v, 0.0, 1.0, 0.0);
        let got = pair_impact(&mut scene);
        check_hertz(&format!("case 1 {name}"), &got, &h, 2.0 * v, table);
        // e = 1: each sphere rebounds with its approach speed (gate 1e-4 on e).
        for (k, sign) in [(0, -1.0), (1, 1.0)] {
            let e = sign * got.velocity[k].x / v;
            println!("case 1 {name}: rebound e of sphere {k} = {e:.8}");
            assert!(
                (e - 1.0).abs() < 1e-4,
                "case 1 {name}: sphere {k} rebounds with e = {e}"
            );
        }
    }
}

#[test]
fn case2_sphere_onto_rigid_plane() {
    // R = 0.1 m onto a rigid plane at 0.2 m/s, e = 1, μ = 0.
    let r = 0.1;
    let v = 0.2;
    let cases = [
        (
            "Al alloy",
            material("Al alloy", 2699.0, 70e9, 0.30),
            [49.717e-6, 11_370.0, 731.66e-6],
        ),
        (
            "Mg alloy",
            material("Mg alloy", 1800.0, 40e9, 0.35),
            [52.123e-6, 7_232.7, 767.07e-6],
        ),
    ];
    for (name, mat, table) in cases {
        let (mut scene, h) = onto_plane(&mat, r, -DVec3::Z * v, 1.0, 0.0);
        let got = plane_impact(&mut scene);
        check_hertz(&format!("case 2 {name}"), &got, &h, v, table);
        let e = got.velocity[0].z / v;
        println!("case 2 {name}: rebound e = {e:.8}");
        assert!((e - 1.0).abs() < 1e-4, "case 2 {name}: rebound e = {e}");
    }
}

#[test]
fn case3_restitution_onto_rigid_plane() {
    // R = 2.5 mm onto a rigid plane at 3.9 m/s: the measured rebound e = v'/v equals the input e
    // within 1e-3 absolute. The e → β map must hold over the whole of [0.1, 1] (physics.md §2), so
    // 0.1 and 0.95 are added to the table's 0.2 … 1.0.
    let r = 2.5e-3;
    let v = 3.9;
    let mut worst: f64 = 0.0;
    for mat in [alumina(), cast_iron()] {
        for e in [0.1, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0] {
            let (mut scene, _h) = onto_plane(&mat, r, -DVec3::Z * v, e, 0.0);
            let got = plane_impact(&mut scene);
            let measured = got.velocity[0].z / v;
            println!("case 3 {}: input e = {e}, measured e = {measured:.6}", mat.name);
            worst = worst.max((measured - e).abs());
            assert!(
                (measured - e).abs() < RESTITUTION_GATE,
                "case 3 {}: input e = {e}, rebound e = {measured}",
                mat.name
            );
            // A normal impact without friction leaves the sphere without spin or sideways motion.
            assert_eq!(got.angular_velocity[0], DVec3::ZERO);
            assert_eq!(got.velocity[0].x, 0.0);
        }
    }
    println!("case 3: worst |e − e_input| = {worst:.2e}");
}

/// Outcome of an oblique impact in the quantities of Chung & Ooi.
struct Oblique {
    /// e_t = v_t'/v_t: tangential centre velocity after over before.
    e_t: f64,
    /// ω' about t̂ × n̂ (the sign convention in which the formulas of validation.md are negative).
    omega: f64,
    /// Recoil angle of the contact-point velocity from the normal [rad].
    recoil: f64,
    /// Normal restitution v_n'/v_n.
    e_n: f64,
}

// Case 4, derivation of the expected values (rigid-body impulse theory). A sphere (mass m, radius
// R, I = (2/5)mR²) hits a plane with normal n̂ = +z at speed v, angle θ from the normal: v_n = v cos θ
// towards the plane, v_t = v sin θ along t̂ = +x, no spin. The normal impulse is J_n = m(1+e)v_n.
// In gross sliding the contact point slides throughout, so the tangential impulse is Coulomb's
// J_t = μ J_n against t̂. Then
//   centre:  v_t' = v_t − μ(1+e)v_n            ⇒ e_t ≡ v_t'/v_t = 1 − μ(1+e) cot θ,
//   spin:    I ω' = (−R n̂) × (−J_t t̂) = R J_t (n̂ × t̂) ⇒ |ω'| = (5/2) μ(1+e) v cos θ / R,
//            about n̂ × t̂; the spec's negative sign means its positive axis is t̂ × n̂;
//   contact point: v_cp,t' = v_t' − R|ω'| = v_t − (7/2) μ(1+e) v_n, normal e v_n
//            ⇒ tan θ' = (tan θ − 3.5 μ(1+e))/e.
// So e_t is the ratio of the tangential centre velocities and θ' the recoil angle of the contact
// point's velocity. Sliding lasts the whole impact while v_cp,t' ≥ 0, i.e. tan θ ≥ 3.5 μ(1+e)
// (θ ≥ 32.5° for μ = 0.092, e = 0.98): the gate applies from 35° on. The Mindlin spring starts
// sliding at once there too (its trial force 6G* tan θ/E* exceeds μ times the normal force from
// the first step), so the model meets the rigid-body values up to its lever arm r − δ/2 (≈ 0.1 %).
const MU4: f64 = 0.092;
const E4: f64 = 0.98;
const R4: f64 = 2.5e-3;
const V4: f64 = 3.9;

fn oblique_impact(theta_deg: f64) -> Oblique {
    let th = theta_deg.to_radians();
    let v = DVec3::new(V4 * th.sin(), 0.0, -V4 * th.cos());
    let (mut scene, _h) = onto_plane(&alumina(), R4, v, E4, MU4);
    let got = plane_impact(&mut scene);
    let (v1, w1) = (got.velocity[0], got.angular_velocity[0]);
    // Contact point after separation: the undeformed lever arm R, towards the plane.
    let v_cp = v1 + w1.cross(-R4 * DVec3::Z);
    Oblique {
        e_t: v1.x / v.x,
        omega: w1.dot(DVec3::X.cross(DVec3::Z)),
        recoil: v_cp.x.atan2(v1.z),
        e_n: v1.z / -v.z,
    }
}

#[test]
fn case4_oblique_impact_gross_sliding() {
    // θ ≥ 35°: e_t and ω' within 0.5 %, θ' within 0.2° of rigid-body theory; e.g. θ = 50° gives
    // e_t 0.8471, |ω'| 456.7 rad/s, θ' 29.49° (checked against the table more loosely).
    let k = MU4 * (1.0 + E4);
    let (mut worst_et, mut worst_w, mut worst_th): (f64, f64, f64) = (0.0, 0.0, 0.0);
    for deg in [35.0, 40.0, 45.0, 50.0, 55.0, 60.0, 65.0, 70.0, 75.0, 80.0, 85.0] {
        let th: f64 = f64::to_radians(deg);
        let got = oblique_impact(deg);
        let e_t = 1.0 - k / th.tan();
        let omega = -2.5 * k * V4 * th.cos() / R4;
        let recoil = ((th.tan() - 3.5 * k) / E4).atan();
        let (d_et, d_w) = (rel_err(got.e_t, e_t), rel_err(got.omega, omega));
        let d_th = (got.recoil - recoil).abs().to_degrees();
        println!(
            "case 4 θ = {deg}°: e_t {:.5} ({e_t:.5}), ω' {:.2} ({omega:.2}) rad/s, θ' {:.3}° ({:.3}°), e_n {:.5}",
            got.e_t,
            got.omega,
            got.recoil.to_degrees(),
            recoil.to_degrees(),
            got.e_n
        );
        worst_et = worst_et.max(d_et);
        worst_w = worst_w.max(d_w);
        worst_th = worst_th.max(d_th);
        assert!(
            d_et < 5e-3,
            "θ = {deg}°: e_t = {}, rigid-body theory {e_t}",
            got.e_t
        );
        assert!(
            d_w < 5e-3,
            "θ = {deg}°: ω' = {}, rigid-body theory {omega}",
            got.omega
        );
        assert!(
            d_th < 0.2,
            "θ = {deg}°: θ' = {}°, rigid-body theory {}°",
            got.recoil.to_degrees(),
            recoil.to_degrees()
        );
        assert!(
            (got.e_n - E4).abs() < RESTITUTION_GATE,
            "θ = {deg}°: normal restitution {}",
            got.e_n
        );
        if deg == 50.0 {
            assert!(rel_err(got.e_t, 0.8471) < TABLE_GATE);
            assert!(rel_err(got.omega, -456.7) < TABLE_GATE);
            assert!((got.recoil.to_degrees() - 29.49).abs() < 0.5);
        }
    }
    println!("case 4 (θ ≥ 35°): worst rel. error e_t {worst_et:.2e}, ω' {worst_w:.2e}; worst θ' error {worst_th:.3}°");
}

#[test]
fn case4_oblique_impact_small_angles() {
    // θ = 5° … 30°: the contact sticks for part of the impact and the tangential compliance of the
    // Mindlin spring decides the outcome, so there is no closed form; validation.md gives
    // e_t(10°) ≈ 0.687 and ω'(20°) ≈ −511 rad/s (gate 5 %, model-dependent). At every angle
    // Coulomb's law bounds the tangential impulse by μ times the normal one, which gives
    // e_t ≥ 1 − μ(1+e) cot θ and |ω'| ≤ (5/2)μ(1+e) v cos θ / R; the normal rebound stays e.
    let k = MU4 * (1.0 + E4);
    for deg in [5.0, 10.0, 15.0, 20.0, 25.0, 30.0] {
        let th: f64 = f64::to_radians(deg);
        let got = oblique_impact(deg);
        println!(
            "case 4 θ = {deg}°: e_t {:.4}, ω' {:.1} rad/s, θ' {:.2}°, e_n {:.5}",
            got.e_t,
            got.omega,
            got.recoil.to_degrees(),
            got.e_n
        );
        let bound_w = 2.5 * k * V4 * th.cos() / R4;
        assert!(
            got.omega < 0.0,
            "θ = {deg}°: the sphere must roll forward, ω' = {}",
            got.omega
        );
        assert!(
            got.omega.abs() <= bound_w * (1.0 + 1e-9),
            "θ = {deg}°: |ω'| = {} beyond Coulomb's {bound_w}",
            got.omega.abs()
        );
        assert!(
            got.e_t >= 1.0 - k / th.tan() - 1e-9,
            "θ = {deg}°: e_t = {} below Coulomb's bound",
            got.e_t
        );
        assert!(
            (got.e_n - E4).abs() < RESTITUTION_GATE,
            "θ = {deg}°: normal restitution {}",
            got.e_n
        );
        if deg == 10.0 {
            assert!(
                rel_err(got.e_t, 0.687) < 0.05,
                "e_t(10°) = {}, expected ≈ 0.687",
                got.e_t
            );
        }
        if deg == 20.0 {
            assert!(
                rel_err(got.omega, -511.0) < 0.05,
                "ω'(20°) = {}, expected ≈ −511 rad/s",
                got.omega
            );
        }
    }
}

#[test]
fn case7_counter_rotating_pair() {
    // Two identical spheres R = 0.1 m (Al alloy 70 GPa, ν 0.33, ρ 2700) meeting head-on at
    // ±0.2 m/s while spinning with +ω₀ and −ω₀ about z: at the contact point the surface velocities
    // ω₀ ẑ × (R x̂) and (−ω₀ ẑ) × (−R x̂) are equal, so the tangential relative velocity is exactly
    // zero, no tangential force arises, the spins stay ω₀ and the pair rebounds like a non-spinning
    // one (e = 0.5: 0.1 m/s). Gate: round-off (1e-10 relative) for the tangential velocity and the
    // spins, and for the rebound against the same impact without spin; the rebound against e·v has
    // the restitution gate of case 3 (the e → β map and the integration are exact only to that).
    let mat = material("Al alloy", 2700.0, 70e9, 0.33);
    let (r, v, w0, e, mu) = (0.1, 0.2, 3.0, 0.5, 0.4);
    let (mut scene, _h) = head_on(&mat, r, v, w0, e, mu);
    let scale = v + w0 * r;
    let mut worst_vt: f64 = 0.0;
    let mut worst_spin: f64 = 0.0;
    let got = run_impact(
        &backend(),
        &mut scene,
        pair_overlap(A, B),
        particle_force(B),
        |s| {
            let p = &s.particles;
            let n = (p.position[1] - p.position[0]).normalize();
            let arm = 0.5 * (p.position[1] - p.position[0]).length();
            let v_rel = (p.velocity[1] + p.angular_velocity[1].cross(-arm * n))
                - (p.velocity[0] + p.angular_velocity[0].cross(arm * n));
            let v_t = v_rel - v_rel.dot(n) * n;
            worst_vt = worst_vt.max(v_t.length() / scale);
            for (k, sign) in [(0, 1.0), (1, -1.0)] {
                worst_spin = worst_spin.max((p.angular_velocity[k] - sign * w0 * DVec3::Z).length() / w0);
                worst_vt = worst_vt.max(p.velocity[k].y.abs().max(p.velocity[k].z.abs()) / scale);
            }
        },
        20_000,
    )
    .expect("impact runs");
    println!("case 7: worst |v_t|/(v+ω₀R) = {worst_vt:.2e}, worst spin change {worst_spin:.2e}");
    assert!(
        worst_vt <= 1e-10,
        "tangential velocity {worst_vt:e} (relative) appeared"
    );
    assert!(worst_spin <= 1e-10, "spins changed by {worst_spin:e} (relative)");

    let (mut plain, _h) = head_on(&mat, r, v, 0.0, e, mu);
    let reference = pair_impact(&mut plain);
    for k in 0..2 {
        let speed = got.velocity[k].length();
        let d_ref = rel_err(speed, reference.velocity[k].length());
        println!(
            "case 7: sphere {k} rebounds at {speed:.8} m/s (e·v = {}), vs no spin {d_ref:.2e}",
            e * v
        );
        assert!(
            d_ref <= 1e-10,
            "sphere {k}: spin changed the rebound by {d_ref:e}"
        );
        assert!(
            (speed / v - e).abs() < RESTITUTION_GATE,
            "sphere {k}: rebound {speed} m/s, e·v = {}",
            e * v
        );
        // Each sphere reverses: sphere 0 came along +x, sphere 1 along −x.
        assert!(got.velocity[k].x * [1.0, -1.0][k] < 0.0);
    }
}
