//! The compliance effect (solver/src/effects/mod.rs): the upper plate hangs on the machine's spring
//! k_m (damping ratio 1) from a crosshead moving at the test speed, and the displacement recorded
//! is crosshead travel. Quasi-statically the machine is a spring in series with the specimen, so
//! at a given force F the crosshead has travelled F/k_m further than a rigid plate would have
//! (1/k_app = 1/k_spec + 1/k_m).
//!
//! - A sphere pressed between two plates (Hertz on both sides): the crosshead travel at force F is
//!   2 δ_Hertz(F) + F/k_m, and exceeds the rigid plate's travel at F by F/k_m.
//! - The signature on a small SPT: softer apparent loading, shifted by F/k_m at each force.
//! - The same sphere scene and a compressed agglomerate on the CPU and the GPU.

mod gpu_support;

use dembpm_solver::agglomerate::{generate_lf, LfParams};
use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::effects::Compliance;
use dembpm_solver::model::timestep;
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::spt::{plate_mass, run_batch, SptConfig, SptResult, SptRun, SptSample};
use dembpm_solver::scene::{Interaction, Material, Scene, WallShape};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::{rel_err, Hertz};
use dembpm_tests::spt::{assert_same_first_breaks, history, print_histories};

const R: f64 = 1.0e-3;
/// Gap between the sphere and the upper plate at the start.
const GAP: f64 = 1.0e-6;
const SPEED: f64 = 4.0e-4;
/// Crosshead travel between two samples.
const SPACING: f64 = 2.0e-7;
/// Machine stiffness of the sphere tests: of the order of the two contacts' stiffness in series.
const K_M: f64 = 1.0e4;

fn grain() -> Material {
    Material::new("grain", 2500.0, 1.0e8, 0.3).unwrap()
}

fn steel() -> Material {
    Material::new("steel", 7850.0, 210.0e9, 0.3).unwrap()
}

/// A sphere of radius R resting on a fixed plate, the upper plate GAP above it moving down at
/// SPEED, on a spring K_M when `compliant` (with the rig's rule for the plate mass).
fn sphere_press(compliant: bool) -> Scene {
    let mut s = Scene::new();
    let g = s.add_material(grain());
    let st = s.add_material(steel());
    let inter = Interaction::new(0.5, 0.3, 0.0).unwrap();
    s.set_interaction(g, g, inter).unwrap();
    s.set_interaction(g, st, inter).unwrap();
    s.add_sphere(DVec3::new(0.0, 0.0, R), R, g).unwrap();
    let plate = |point: DVec3, normal: DVec3| WallShape::Plate {
        point,
        normal,
        radius: None,
    };
    s.add_wall(plate(DVec3::ZERO, DVec3::Z), st).unwrap();
    let top = s
        .add_wall(plate(DVec3::new(0.0, 0.0, 2.0 * R + GAP), -DVec3::Z), st)
        .unwrap();
    s.walls[top.index()].velocity = -DVec3::Z * SPEED;
    let dt = 0.1 * timestep::advise(&s).critical;
    s.options.dt = Some(dt);
    if compliant {
        let m = plate_mass(K_M, grain().youngs, 2.0 * R, SPEED, dt, SPACING);
        s.walls[top.index()].hang_on_spring(K_M, m, SPEED).unwrap();
    }
    s
}

/// (crosshead travel since contact, force on the upper plate) every SPACING of crosshead travel,
/// until the crosshead has travelled `travel` beyond contact.
fn press(backend: &mut dyn Backend, mut s: Scene, travel: f64) -> Vec<(f64, f64)> {
    let steps = (SPACING / (SPEED * s.dt().unwrap())).round() as u64;
    let mut curve = Vec::new();
    loop {
        backend.advance(&mut s, steps).expect("advances");
        let x = s.walls[1].crosshead_travel() - GAP;
        curve.push((x, s.walls[1].normal_force()));
        if x > travel {
            return curve;
        }
    }
}

/// The displacement at which a curve first reaches force `f` (linear between samples).
fn displacement_at(curve: &[(f64, f64)], f: f64) -> f64 {
    let k = curve.iter().position(|p| p.1 >= f).expect("force reached");
    assert!(k > 0, "force {f} reached at the first sample");
    let (a, b) = (curve[k - 1], curve[k]);
    a.0 + (f - a.1) / (b.1 - a.1) * (b.0 - a.0)
}

#[test]
fn a_sphere_under_a_compliant_plate_is_a_spring_in_series() {
    let h = Hertz::sphere_wall(&grain(), R, &steel());
    // Loading to 1 % of R on each contact.
    let f_max = h.force(0.01 * R);
    // At this speed the contacts' viscous damping (a rate effect: it differs between a plate at
    // the crosshead's speed and a slower one) moves the shift by about 0.2 % of F/k_m.
    let travel = 2.0 * h.overlap_for_force(f_max) + f_max / K_M;
    let cpu = &mut CpuBackend::new(Some(1)).unwrap();
    let rigid = press(cpu, sphere_press(false), 1.05 * travel);
    let soft = press(cpu, sphere_press(true), 1.05 * travel);
    let (mut worst_shift, mut worst_total): (f64, f64) = (0.0, 0.0);
    for f in [0.2, 0.4, 0.6, 0.8, 1.0].map(|x| x * f_max) {
        let shift = displacement_at(&soft, f) - displacement_at(&rigid, f);
        let total = displacement_at(&soft, f);
        let want_total = 2.0 * h.overlap_for_force(f) + f / K_M;
        println!(
            "F = {f:.4e} N: shift {shift:.4e} m (F/k_m {:.4e}), crosshead {total:.4e} m (closed form {want_total:.4e})",
            f / K_M
        );
        worst_shift = worst_shift.max(rel_err(shift, f / K_M));
        worst_total = worst_total.max(rel_err(total, want_total));
    }
    println!("worst: shift vs F/k_m {worst_shift:.2e}, crosshead vs closed form {worst_total:.2e}");
    assert!(worst_shift < 0.01, "shift off F/k_m by {worst_shift:e}");
    assert!(
        worst_total < 0.01,
        "crosshead travel off 2δ(F) + F/k_m by {worst_total:e}"
    );
}

/// A small LF agglomerate (D = 1 mm, ≈ 40 Poraver primaries of 0.25 mm) in the SPT rig, with the
/// given effects, at `speed`.
fn spt(compliance: Option<f64>, speed: f64, max_displacement: f64) -> SptRun {
    let agg = generate_lf(&LfParams {
        diameter: 1.0e-3,
        ..Default::default()
    })
    .unwrap();
    let (mut scene, materials, steel) = PaperParameters::of(PaperModel::Lf228).scene(1).unwrap();
    scene.effects.compliance = compliance.map(|stiffness| Compliance { stiffness });
    let config = SptConfig {
        speed,
        max_displacement,
        ..Default::default()
    };
    SptRun::new(scene, &agg, &materials, steel, config).unwrap()
}

fn run_cpu(runs: &mut [SptRun]) -> Vec<SptResult> {
    let cpu = CpuBackend::new(None).unwrap();
    let mut advance =
        |scenes: &mut [Scene], steps: u64| scenes.iter_mut().map(|s| cpu.advance(s, steps)).collect();
    for status in run_batch(runs, &mut advance, &mut |_, _| {}) {
        status.unwrap();
    }
    runs.iter().map(SptRun::result).collect()
}

/// The LF agglomerate's loading up to its first break, with and without a machine of stiffness
/// k_m = 4·10⁴ N/m (about the agglomerate's own secant stiffness here, so the shift is as large as
/// its own displacement). At each force the compliant curve lies F/k_m further on; the rigid
/// plate's curve does not (the shift is zero there, which fails the test).
#[test]
fn compliance_shifts_the_spt_loading_by_f_over_k_m() {
    let k_m = 4.0e4;
    let speed = 0.2;
    let mut runs = vec![spt(None, speed, 0.08e-3), spt(Some(k_m), speed, 0.13e-3)];
    let dt = runs[1].scene.dt().unwrap();
    let r = run_cpu(&mut runs);
    let (rigid, soft) = (&r[0], &r[1]);
    assert_eq!(rigid.plate_mass, None);
    // The rule of the rig: the inertia bound (the larger one at this speed), and no warning that
    // the inertia force exceeded 1 % of the force.
    let poraver = PaperParameters::of(PaperModel::Lf228).poraver_youngs;
    let m_p = plate_mass(
        k_m,
        poraver,
        1.0e-3,
        speed,
        dt,
        SptConfig::default().sample_spacing,
    );
    assert_eq!(soft.plate_mass, Some(m_p));
    println!(
        "m_p = {m_p:.3e} kg, Δt = {dt:.3e} s; warnings {:?}",
        soft.warnings
    );
    assert!(!soft.warnings.iter().any(|w| w.contains("inertia force")));
    // Forces up to 80 % of the rigid run's force at its first break, both curves still intact.
    let f_break = force_at_first_break(rigid);
    let intact = |res: &SptResult, f: f64| {
        let n0 = res.samples[0].intact_bonds;
        res.samples
            .iter()
            .take_while(|x| x.force < f)
            .all(|x| x.intact_bonds == n0)
    };
    let curve = |res: &SptResult| -> Vec<(f64, f64)> {
        res.samples.iter().map(|x| (x.displacement, x.force)).collect()
    };
    let (c_rigid, c_soft) = (curve(rigid), curve(soft));
    let mut worst: f64 = 0.0;
    for f in [0.2, 0.4, 0.6, 0.8].map(|x| x * f_break) {
        assert!(intact(rigid, f) && intact(soft, f));
        let (x_rigid, x_soft) = (displacement_at(&c_rigid, f), displacement_at(&c_soft, f));
        let shift = x_soft - x_rigid;
        println!(
            "F = {f:.3} N: rigid {x_rigid:.4e} m, compliant {x_soft:.4e} m, shift {shift:.4e} m, F/k_m {:.4e} m",
            f / k_m
        );
        worst = worst.max(rel_err(shift, f / k_m));
        // Softer apparent loading: at the rigid run's displacement the compliant force is lower.
        let at = soft.samples.iter().find(|x| x.displacement >= x_rigid).unwrap();
        assert!(at.force < f, "compliant force {} at {x_rigid:e} m", at.force);
    }
    println!("worst relative difference of the shift from F/k_m: {worst:.2e}");
    assert!(worst < 0.03, "shift off F/k_m by {worst:e}");
}

fn force_at_first_break(res: &SptResult) -> f64 {
    let n0 = res.samples[0].intact_bonds;
    let s: &[SptSample] = &res.samples;
    let k = s.iter().position(|x| x.intact_bonds < n0).expect("a bond broke");
    s[k - 1].force
}

/// The agglomerate compression of tests/backend_agreement.rs (there D = 1.4 mm) with the upper
/// plate on a spring k_m = 2·10⁴ N/m, on both backends until the first break: the plate force and
/// the crosshead travel (the spring's lag read back from the device after every advance) agree.
/// The crosshead moves at 3 m/s so that bonds break within 3000 steps (a backend comparison, not
/// a quasi-static test). Gates: forces within 1e-3 of the peak force (that test's gate) and the
/// lag within 1e-3 of its largest value until the first break, and the same first breaks (bond,
/// step and mode) on both backends.
#[test]
fn compliant_compression_agrees_between_cpu_and_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("compliance agreement") else {
        return;
    };
    let agg = generate_lf(&LfParams {
        diameter: 1.0e-3,
        seed: 3,
        ..LfParams::default()
    })
    .unwrap();
    let (mut base, materials, steel) = PaperParameters::of(PaperModel::Lf228).scene(5).unwrap();
    base.effects.compliance = Some(Compliance { stiffness: 2.0e4 });
    let config = SptConfig {
        speed: 3.0,
        initial_gap: 0.0,
        ..SptConfig::default()
    };
    let run = SptRun::new(base, &agg, &materials, steel, config).unwrap();
    let top = run.top.index();
    let (sample, samples) = (100, 30);
    let lag_of = |s: &Scene| {
        let w = &s.walls[top];
        (
            w.normal_force(),
            w.crosshead_travel() - w.displacement.dot(-DVec3::Z),
        )
    };
    let (hc, bc) = history(
        &mut CpuBackend::new(Some(1)).unwrap(),
        &run,
        samples,
        sample,
        lag_of,
    );
    let (hg, bg) = history(&mut gpu, &run, samples, sample, lag_of);
    let peak = hc.iter().map(|x| x.0).fold(0.0, f64::max);
    let lag_peak = hc.iter().map(|x| x.1).fold(0.0, f64::max);
    let (mut worst_f, mut worst_lag): (f64, f64) = (0.0, 0.0);
    print_histories(["force [N]", "lag [m]"], &hc, &hg, sample);
    for (c, g) in hc.iter().zip(&hg) {
        if c.2 == 0 && g.2 == 0 {
            worst_f = worst_f.max((c.0 - g.0).abs() / peak);
            worst_lag = worst_lag.max((c.1 - g.1).abs() / lag_peak);
        }
    }
    println!("peak {peak:.4e} N, lag {lag_peak:.4e} m; worst before the first break: force {worst_f:.2e}, lag {worst_lag:.2e}");
    assert!(peak > 0.0 && lag_peak > 0.0);
    assert!(worst_f < 1e-3, "forces differ by {worst_f:e} of the peak");
    assert!(worst_lag < 1e-3, "lags differ by {worst_lag:e} of the largest");
    assert_same_first_breaks(&bc, &bg);
}
