//! The tangential contact law (validation.md "Tangential contact"; physics.md §2): a loaded
//! sphere–plane contact sheared slowly at constant normal force has the initial slope
//! dF_t/ds = S_t = 8G*a, a plateau at μF_n, and no drift once the shear stops.
//!
//! Set-up: a steel sphere R = 5 mm pressed into a steel plate to the Hertz overlap of F_n = 10 N and
//! held there (a fixed particle keeps its zero velocity and spin), so the overlap and hence the
//! normal force and the contact radius a = √(Rδ) stay constant. The plate slides in its own plane
//! at a prescribed 1 mm/s — displacement control of the shear s. Time step: 0.1 of the critical
//! step the solver's advisor reports (Rayleigh-limited, ≈ 0.53 µs): the plate moves 0.53 nm per
//! step and reaches the slip distance μF_n/S_t ≈ 0.23 µm after about 430 steps.

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::timestep;
use dembpm_solver::scene::Scene;
use dembpm_solver::DVec3;
use dembpm_tests::hertz::{rel_err, Hertz};
use dembpm_tests::impact::{interaction, material, sphere_on_plate, Body};

const R: f64 = 5e-3;
const F_N: f64 = 10.0;
const MU: f64 = 0.3;
/// Shear speed [m/s] and direction in the plate's plane (not along an axis).
const SPEED: f64 = 1e-3;

fn shear_direction() -> DVec3 {
    DVec3::new(1.0, 0.6, 0.0).normalize()
}

/// The held, loaded sphere on the plate, and the contact's Hertz constants.
fn loaded_contact() -> (Scene, Hertz, f64) {
    let steel = material("steel", 7850.0, 210e9, 0.30);
    let plate = material("plate steel", 7850.0, 210e9, 0.30);
    let h = Hertz::sphere_wall(&steel, R, &plate);
    let delta = h.overlap_for_force(F_N);
    // Restitution 0.5: the contact is damped, as in any real scene; the damping part of F_t is
    // constant at constant shear speed, so it drops out of the slope and cannot pass the plateau.
    let body = Body::at(DVec3::new(0.0, 0.0, R - delta), R);
    let mut scene = sphere_on_plate(&steel, &plate, interaction(0.5, MU, 0.0), body, DVec3::Z, 1.0);
    scene.particles.fixed[0] = true;
    scene.options.dt = Some(0.1 * timestep::advise(&scene).critical);
    (scene, h, delta)
}

/// Tangential force the sphere exerts on the plate, resisting the plate's motion (positive).
fn shear_force(s: &Scene) -> f64 {
    -s.walls[0].force.dot(shear_direction())
}

#[test]
fn slope_plateau_and_hold() {
    let (mut scene, h, delta) = loaded_contact();
    let cpu = CpuBackend::new(Some(1)).expect("a one-thread pool");
    let dt = scene.dt().expect("dt set");
    let s_t = h.tangential_stiffness(delta);
    let slip = MU * F_N / s_t;
    scene.walls[0].velocity = SPEED * shear_direction();

    // Elastic branch: sample F_t(s) for the first steps, s = plate travel.
    let mut samples = Vec::new();
    for _ in 0..50 {
        cpu.advance(&mut scene, 1).expect("step");
        samples.push((
            scene.walls[0].displacement.dot(shear_direction()),
            shear_force(&scene),
        ));
    }
    assert!(
        samples.last().unwrap().0 < 0.5 * slip,
        "the samples must lie in the elastic range"
    );
    let mut worst_slope: f64 = 0.0;
    for w in samples.windows(2) {
        // The force of a step comes from the plate position it started from, one step behind the
        // recorded travel; differences are unaffected.
        let slope = (w[1].1 - w[0].1) / (w[1].0 - w[0].0);
        worst_slope = worst_slope.max(rel_err(slope, s_t));
    }
    println!("S_t = 8G*a = {s_t:.6e} N/m; worst relative error of dF_t/ds {worst_slope:.2e}");
    assert!(worst_slope < 1e-6, "dF_t/ds differs from 8G*a by {worst_slope:e}");

    // The normal force stays the Hertz force of the held overlap.
    let f_n = scene.walls[0].normal_force();
    assert!(rel_err(f_n, F_N) < 1e-9, "normal force {f_n} N, expected {F_N} N");

    // Stop in the elastic range: the force stays S_t·s (the damping part vanishes with the speed).
    let (mut elastic, _, _) = loaded_contact();
    elastic.walls[0].velocity = SPEED * shear_direction();
    let stop_steps = (0.5 * slip / (SPEED * dt)).round() as u64;
    cpu.advance(&mut elastic, stop_steps).expect("shear");
    elastic.walls[0].velocity = DVec3::ZERO;
    cpu.advance(&mut elastic, 1).expect("stop");
    let s_stop = elastic.walls[0].displacement.dot(shear_direction());
    let held = shear_force(&elastic);
    println!("elastic hold: F_t = {held:.9} N, S_t·s = {:.9} N", s_t * s_stop);
    assert!(
        rel_err(held, s_t * s_stop) < 1e-6,
        "held force {held} N, S_t·s = {} N",
        s_t * s_stop
    );
    cpu.advance(&mut elastic, 1000).expect("hold");
    let drift = rel_err(shear_force(&elastic), held);
    assert!(drift < 1e-12, "the held elastic force drifted by {drift:e}");

    // Plateau: shear on to three times the slip distance; F_t = μF_n from the slip point on.
    let to_plateau = (3.0 * slip / (SPEED * dt)).ceil() as u64;
    let mut worst_plateau: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for _ in 0..to_plateau {
        cpu.advance(&mut scene, 1).expect("step");
        let f = shear_force(&scene);
        peak = peak.max(f);
        if scene.walls[0].displacement.dot(shear_direction()) > 1.5 * slip {
            worst_plateau = worst_plateau.max(rel_err(f, MU * scene.walls[0].normal_force()));
        }
    }
    println!("plateau: worst |F_t − μF_n|/μF_n = {worst_plateau:.2e}");
    assert!(
        worst_plateau < 1e-12,
        "plateau differs from μF_n by {worst_plateau:e}"
    );
    assert!(peak <= MU * F_N * (1.0 + 1e-12), "F_t = {peak} N exceeded μF_n");

    // Stop on the plateau: the force stays μF_n, no creep.
    scene.walls[0].velocity = DVec3::ZERO;
    cpu.advance(&mut scene, 1).expect("stop");
    let held = shear_force(&scene);
    cpu.advance(&mut scene, 1000).expect("hold");
    let drift = rel_err(shear_force(&scene), held);
    println!(
        "plateau hold: F_t = {held:.12} N (μF_n = {}), drift {drift:.2e}",
        MU * F_N
    );
    assert!(
        rel_err(held, MU * F_N) < 1e-9,
        "held sliding force {held} N, μF_n = {} N",
        MU * F_N
    );
    assert!(drift < 1e-12, "the held sliding force drifted by {drift:e}");

    // The force stays in the shear direction and the sphere feels the opposite force.
    let f_w = scene.walls[0].force;
    let sideways = f_w - f_w.dot(shear_direction()) * shear_direction() - f_w.dot(DVec3::Z) * DVec3::Z;
    assert!(sideways.length() < 1e-12 * F_N, "sideways force {sideways}");
    assert!((scene.particles.force[0] + f_w).length() < 1e-12 * F_N);
}
