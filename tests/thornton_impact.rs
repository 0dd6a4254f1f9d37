//! Elastic–perfectly-plastic impacts (the interaction's `yield_pressure`, model/hertz_mindlin.rs)
//! against Thornton's closed forms, on the CPU and the GPU backend: a sphere onto a rigid plate
//! (the wall pass) and two equal spheres head-on (the pair pass), undamped, at 2, 5 and 10 times
//! the yield velocity V_y.
//!
//! Known answers, independent of the solver's code: V_y from ½m*V_y² = ∫₀^δ_y F dδ =
//! (8/15)E*√R* δ_y^{5/2} with δ_y = R*(π p_y / 2E*)² (for a sphere on a plate this is Thornton's
//! V_y = 1.56 (p_y⁵ / (E*⁴ρ))^{1/2}); the coefficient of restitution of Thornton (1997, J. Appl.
//! Mech. 64:383, eq. 42), e = (6√3/5)^{1/2} [1 − (V_y/V_i)²/6]^{1/2}
//! [(V_y/V_i) / ((V_y/V_i) + 2((6/5) − (V_y/V_i)²/5)^{1/2})]^{1/4}; and the largest overlap from
//! the work of the loading curve, (8/15)E*√R* δ_y^{5/2} + F_y Δ + ½π p_y R* Δ² = ½m*V_i², with
//! Δ = δ_max − δ_y.
//!
//! Gates: the impacts run at Δt = t_c/1000 of the elastic contact at the same speed, which leaves
//! a leap-frog error of e and δ_max below 1e-6 on the CPU; the GPU's f32 overlaps (4ε₃₂·R/δ_max,
//! 1e-5 to 1e-4 here, gpu_validation.rs) and its f32 δ_max, which the unloading curve amplifies by
//! δ_max/(δ_max − δ_p), bring it to a few 1e-5. So 1e-4 against the formulas on both, and 1e-4
//! between the backends; a wrong branch or a lost δ_max moves e by more than 10 %.

mod gpu_support;

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{Interaction, Material, ParticleId, Scene, WallId};
use dembpm_solver::{DVec3, SolverError};
use dembpm_tests::hertz::Hertz;
use dembpm_tests::impact::{
    material, pair_overlap, particle_force, plate_normal_force, plate_overlap, rigid, run_impact_with,
    sphere_on_plate, sphere_pair, Body, Impact,
};
use std::f64::consts::PI;

const A: ParticleId = ParticleId(0);
const B: ParticleId = ParticleId(1);
const PLATE: WallId = WallId(0);
const STEPS_PER_CONTACT: f64 = 1000.0;
const LEAD_STEPS: f64 = 3.37;
const FORMULA_GATE: f64 = 1e-4;
const AGREEMENT_GATE: f64 = 1e-4;
/// Impact speeds, in units of V_y.
const SPEEDS: [f64; 3] = [2.0, 5.0, 10.0];
/// Yield pressure of the aluminium spheres [Pa]: V_y ≈ 0.16 m/s onto the plate.
const P_Y: f64 = 1e9;

fn aluminium() -> Material {
    material("Al alloy", 2700.0, 70e9, 0.30)
}

fn yielding() -> Interaction {
    Interaction::new(1.0, 0.0, 0.0)
        .and_then(|i| i.with_yield_pressure(P_Y))
        .expect("valid test interaction")
}

/// Thornton's answers for one contact.
struct Thornton {
    h: Hertz,
    d_y: f64,
    f_y: f64,
    v_y: f64,
}

impl Thornton {
    fn new(h: Hertz) -> Self {
        let d_y = h.r_star * (PI * P_Y / (2.0 * h.e_star)).powi(2);
        let w_y = 8.0 / 15.0 * h.e_star * h.r_star.sqrt() * d_y.powf(2.5);
        Thornton {
            h,
            d_y,
            f_y: h.force(d_y),
            v_y: (2.0 * w_y / h.m_star).sqrt(),
        }
    }

    fn restitution(&self, v: f64) -> f64 {
        let q = self.v_y / v;
        (6.0 * 3f64.sqrt() / 5.0).sqrt()
            * (1.0 - q * q / 6.0).sqrt()
            * (q / (q + 2.0 * (1.2 - q * q / 5.0).sqrt())).powf(0.25)
    }

    fn max_overlap(&self, v: f64) -> f64 {
        let h = &self.h;
        let w_y = 8.0 / 15.0 * h.e_star * h.r_star.sqrt() * self.d_y.powf(2.5);
        let (a, b, c) = (0.5 * PI * P_Y * h.r_star, self.f_y, w_y - 0.5 * h.m_star * v * v);
        self.d_y + (-b + (b * b - 4.0 * a * c).sqrt()) / (2.0 * a)
    }
}

/// One case: the scene, its contact, the approach speed, and how to measure it.
struct Case {
    name: String,
    scene: Scene,
    t: Thornton,
    v: f64,
    on_plate: bool,
}

fn onto_plate(k: f64) -> Case {
    let (mat, wall, r) = (aluminium(), rigid("rigid plate"), 0.01);
    let t = Thornton::new(Hertz::sphere_wall(&mat, r, &wall));
    let v = k * t.v_y;
    let dt = t.h.contact_time(v) / STEPS_PER_CONTACT;
    let body = Body::at(DVec3::new(0.0, 0.0, r + LEAD_STEPS * v * dt), r).moving(-DVec3::Z * v);
    Case {
        name: format!("sphere onto plate at {k} V_y"),
        scene: sphere_on_plate(&mat, &wall, yielding(), body, DVec3::Z, dt),
        t,
        v,
        on_plate: true,
    }
}

fn head_on(k: f64) -> Case {
    let (mat, r) = (aluminium(), 0.01);
    let t = Thornton::new(Hertz::spheres(&mat, r, &mat, r));
    let v = k * t.v_y;
    let dt = t.h.contact_time(v) / STEPS_PER_CONTACT;
    let half_gap = 0.5 * LEAD_STEPS * v * dt;
    let bodies = [
        Body::at(DVec3::new(-r - half_gap, 0.0, 0.0), r).moving(DVec3::X * 0.5 * v),
        Body::at(DVec3::new(r + half_gap, 0.0, 0.0), r).moving(-DVec3::X * 0.5 * v),
    ];
    Case {
        name: format!("head-on spheres at {k} V_y"),
        scene: sphere_pair(&mat, &mat, yielding(), bodies, dt),
        t,
        v,
        on_plate: false,
    }
}

fn cases() -> Vec<Case> {
    SPEEDS.iter().flat_map(|&k| [onto_plate(k), head_on(k)]).collect()
}

/// Runs `case` with `step` and returns the impact and its rebound speed.
fn run(case: &Case, step: impl FnMut(&mut Scene) -> Result<(), SolverError>) -> (Impact, f64) {
    let mut scene = case.scene.clone();
    let got = if case.on_plate {
        run_impact_with(
            step,
            &mut scene,
            plate_overlap(A, PLATE),
            plate_normal_force(PLATE),
            |_| {},
            20_000,
        )
    } else {
        run_impact_with(
            step,
            &mut scene,
            pair_overlap(A, B),
            particle_force(B),
            |_| {},
            20_000,
        )
    }
    .expect("impact runs");
    let rebound = if case.on_plate {
        got.velocity[0].z
    } else {
        got.velocity[1].x - got.velocity[0].x
    };
    (got, rebound)
}

/// e and δ_max of `got` against Thornton; returns e.
fn check(case: &Case, got: &Impact, rebound: f64, backend: &str) -> f64 {
    let e = rebound / case.v;
    let want_e = case.t.restitution(case.v);
    let want_d = case.t.max_overlap(case.v);
    let (err_e, err_d) = ((e / want_e - 1.0).abs(), (got.max_overlap / want_d - 1.0).abs());
    println!(
        "{backend} {}: e = {e:.6} (Thornton {want_e:.6}, {err_e:.1e}), δ_max = {:.4e} m ({err_d:.1e})",
        case.name, got.max_overlap
    );
    assert!(
        err_e < FORMULA_GATE,
        "{backend} {}: e = {e}, Thornton {want_e}",
        case.name
    );
    assert!(
        err_d < FORMULA_GATE,
        "{backend} {}: δ_max = {}, want {want_d}",
        case.name,
        got.max_overlap
    );
    // The impact was plastic: far from the elastic e = 1.
    assert!(e < 0.95, "{backend} {}: e = {e}", case.name);
    e
}

#[test]
fn plastic_impacts_follow_thornton_on_the_cpu() {
    let cpu = CpuBackend::new(Some(1)).expect("a one-thread pool");
    for case in cases() {
        let (got, rebound) = run(&case, |s| cpu.advance(s, 1));
        check(&case, &got, rebound, "CPU");
    }
}

#[test]
fn plastic_impacts_follow_thornton_on_the_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("plastic_impacts_on_gpu") else {
        return;
    };
    let cpu = CpuBackend::new(Some(1)).expect("a one-thread pool");
    for case in cases() {
        let (got, rebound) = run(&case, |s| gpu.advance(s, 1));
        let e = check(&case, &got, rebound, "GPU");
        let (_, on_cpu) = run(&case, |s| cpu.advance(s, 1));
        let diff = (e - on_cpu / case.v).abs() / e;
        println!("{}: GPU−CPU {diff:.1e}", case.name);
        assert!(
            diff < AGREEMENT_GATE,
            "{}: GPU e {e}, CPU {}",
            case.name,
            on_cpu / case.v
        );
    }
}
