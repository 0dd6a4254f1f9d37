//! The `adhesion` effect (discrepancy.md, "Effect library"; model/hertz_mindlin.rs): a touching
//! pair of primaries whose bond broke feels F_n − F_ad, and slides at μ(F_n + F_ad); pairs that
//! were never bonded and pairs with an intact bond feel plain Hertz.
//!
//! One scene holds three pairs of held (fixed) spheres, far apart:
//! - A, bonded at a small gap, pulled apart until the bond breaks in tension, pushed back into an
//!   overlap δ and stopped;
//! - B, never bonded, placed at an overlap;
//! - C, bonded at an overlap (the bond at rest carries no load), so an intact bond with Hertz
//!   contact.
//!
//! Held at rest (v_rel = 0, no damping), each sphere feels only its contact: A gets
//! F_el(δ) − F_ad, B and C get F_el(δ), with F_el = (4/3)E*√R* δ^{3/2} of the overlap measured
//! from the positions. Then the second sphere of A and B spins about an axis perpendicular to the
//! normal until the contacts slide: |F_t| = μ(F_el + F_ad) for A and μF_el for B. The same with the
//! effect off gives F_el and μF_el for A, so the checks fail without the effect. Everything runs on
//! the CPU and, where there is an adapter, on the GPU.
//!
//! Gates: on the CPU the overlap and the law are f64, 1e-9 of F_el + F_ad. On the GPU δ is a
//! difference of lengths of size 2R in f32, a few ulp of 2R, so F_el ∝ δ^{3/2} carries a relative
//! error of about 1.5·4ε₃₂·2R/δ (tests/gpu_validation.rs), plus 1e-5 for the rest of the f32 law;
//! the gate takes that of F_el + F_ad.

mod gpu_support;

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::effects::{Adhesion, Effects};
use dembpm_solver::scene::{BondLaw, BondModel, ElasticLimits, Interaction, Material, Scene};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::Hertz;

const RADIUS: f64 = 0.5e-3;
const DENSITY: f64 = 2500.0;
const YOUNGS: f64 = 1e9;
const POISSON: f64 = 0.3;
const MU: f64 = 0.5;
/// About 40 % of the Hertz force at the overlap of pair A, so either sign of error shows.
const F_AD: f64 = 0.05;
/// Bond breaking at a tensile strain of 1e-3: σ_max = E_b·1e-3.
const BOND_STRENGTH: f64 = 1e6;
const GAP: f64 = 0.5e-6;
const OVERLAP: f64 = 4.5e-6;
const DT: f64 = 1e-7;
/// Prescribed speed: 10 nm per step.
const SPEED: f64 = 0.1;
/// Contact-point speed of the sliding phase, 10 nm per step.
const SLIDE_SPEED: f64 = 0.1;
/// ε₃₂ = 2⁻²⁴
const EPS32: f64 = 5.960_464_477_539_063e-8;

/// Particles of the pairs: (first, second).
const A: (usize, usize) = (0, 1);
const B: (usize, usize) = (2, 3);
const C: (usize, usize) = (4, 5);

fn material() -> Material {
    Material::new("grain", DENSITY, YOUNGS, POISSON).unwrap()
}

fn hertz() -> Hertz {
    Hertz::spheres(&material(), RADIUS, &material(), RADIUS)
}

/// The three pairs on lines along x, 5 mm apart in y; every sphere fixed at rest.
fn scene(adhesion: bool) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(material());
    s.set_interaction(m, m, Interaction::new(0.5, MU, 0.0).unwrap())
        .unwrap();
    let model = s.add_bond_model(BondModel {
        youngs: YOUNGS,
        poisson: POISSON,
        law: BondLaw::Elastic(ElasticLimits {
            tensile_strength: BOND_STRENGTH,
            shear_strength: 1e3 * BOND_STRENGTH,
        }),
        damping: 0.0,
    });
    let at = |k: f64, x: f64| DVec3::new(x, 5e-3 * k, 0.0);
    let mut add = |x: DVec3| s.add_sphere(x, RADIUS, m).unwrap();
    let a = [add(at(0.0, 0.0)), add(at(0.0, 2.0 * RADIUS + GAP))];
    add(at(1.0, 0.0));
    add(at(1.0, 2.0 * RADIUS - OVERLAP));
    let c = [add(at(2.0, 0.0)), add(at(2.0, 2.0 * RADIUS - OVERLAP))];
    s.add_bond(a[0], a[1], RADIUS, model).unwrap();
    s.add_bond(c[0], c[1], RADIUS, model).unwrap();
    s.particles.fixed.iter_mut().for_each(|f| *f = true);
    s.options.dt = Some(DT);
    if adhesion {
        s.effects.adhesion = Some(Adhesion { force: F_AD });
    }
    Effects::apply(&mut s).unwrap();
    s
}

/// Overlap of a pair from the positions.
fn overlap(s: &Scene, (i, j): (usize, usize)) -> f64 {
    2.0 * RADIUS - (s.particles.position[j] - s.particles.position[i]).length()
}

/// Steps the pull, the push back and one step at rest; returns the scene at rest.
fn pull_break_and_press(mut advance: impl FnMut(&mut Scene, u64), adhesion: bool) -> Scene {
    let mut s = scene(adhesion);
    let step = SPEED * DT;
    // The bond breaks at a stretch of 1e-3·L₀ = 1 µm, i.e. after 100 steps: pull 150.
    let pull = 150;
    s.particles.velocity[A.1] = DVec3::X * SPEED;
    advance(&mut s, pull);
    assert!(!s.bonds.intact[0], "the bond of pair A broke");
    assert!(s.bonds.intact[1], "the bond of pair C holds");
    assert_eq!(s.bonds.breaks.len(), 1);
    assert_eq!(s.bonds.breaks[0].mode.name(), "tension");
    s.particles.velocity[A.1] = -DVec3::X * SPEED;
    advance(&mut s, pull + ((GAP + OVERLAP) / step).round() as u64);
    s.particles.velocity[A.1] = DVec3::ZERO;
    advance(&mut s, 1);
    s
}

/// Spins the second sphere of A and B about z so that their contacts slide along −y.
fn slide(mut advance: impl FnMut(&mut Scene, u64), s: &mut Scene) {
    for p in [A.1, B.1] {
        s.particles.angular_velocity[p] = DVec3::Z * (SLIDE_SPEED / RADIUS);
    }
    // The spring reaches the limit μ(F_el + F_ad)/S_t ≈ 2.6 µm after about 260 steps.
    advance(s, 400);
}

struct Measured {
    /// Normal force on the second sphere of each pair (along +x, repulsive) and its F_el(δ).
    normal: [f64; 3],
    hertz: [f64; 3],
    /// |F_t| of A and B while sliding, and their F_el(δ).
    sliding: [f64; 2],
    sliding_hertz: [f64; 2],
}

fn measure(mut advance: impl FnMut(&mut Scene, u64), adhesion: bool) -> Measured {
    let h = hertz();
    let mut s = pull_break_and_press(&mut advance, adhesion);
    let pairs = [A, B, C];
    let normal = pairs.map(|p| s.particles.force[p.1].x);
    let hertz = pairs.map(|p| h.force(overlap(&s, p)));
    for p in pairs {
        let f = s.particles.force[p.1];
        assert!(
            f.y.abs() + f.z.abs() <= 1e-6 * f.x.abs(),
            "at rest: only a normal force, {f}"
        );
    }
    slide(&mut advance, &mut s);
    let sliding = [A, B].map(|p| s.particles.force[p.1].y.hypot(s.particles.force[p.1].z));
    let sliding_hertz = [A, B].map(|p| h.force(overlap(&s, p)));
    Measured {
        normal,
        hertz,
        sliding,
        sliding_hertz,
    }
}

/// Checks the measured forces against the law with F_ad = `f_ad`, within `gate` of the size of
/// the forces that make each up; returns the worst relative error.
fn check(backend: &str, m: &Measured, f_ad: f64, gate: f64) -> f64 {
    let mut worst: f64 = 0.0;
    let a_slide = MU * (m.sliding_hertz[0] + f_ad);
    // (case, got, want, scale of the gate)
    let cases = [
        ("A normal", m.normal[0], m.hertz[0] - f_ad, m.hertz[0] + f_ad),
        ("B normal", m.normal[1], m.hertz[1], m.hertz[1]),
        ("C normal", m.normal[2], m.hertz[2], m.hertz[2]),
        ("A sliding", m.sliding[0], a_slide, a_slide),
        (
            "B sliding",
            m.sliding[1],
            MU * m.sliding_hertz[1],
            MU * m.sliding_hertz[1],
        ),
    ];
    for (case, got, want, scale) in cases {
        let err = (got - want).abs() / scale;
        println!("{backend} F_ad = {f_ad}: {case} {got:.9e} N, law {want:.9e} N, error {err:.2e}");
        assert!(
            err < gate,
            "{backend} F_ad = {f_ad}: {case} force {got} N, the law gives {want} N"
        );
        worst = worst.max(err);
    }
    worst
}

fn cpu_advance(s: &mut Scene, steps: u64) {
    CpuBackend::new(Some(1)).unwrap().advance(s, steps).unwrap();
}

#[test]
fn broken_bonds_adhere_on_cpu() {
    let on = measure(cpu_advance, true);
    let off = measure(cpu_advance, false);
    check("CPU", &on, F_AD, 1e-9);
    check("CPU", &off, 0.0, 1e-9);
    // The pressed overlap is the intended one (to the rounding of 650 steps of drift).
    let s = pull_break_and_press(cpu_advance, true);
    assert!((overlap(&s, A) - OVERLAP).abs() < 1e-3 * OVERLAP);
}

#[test]
fn broken_bonds_adhere_on_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("broken_bonds_adhere_on_gpu") else {
        return;
    };
    let mut advance = |s: &mut Scene, steps: u64| gpu.advance(s, steps).unwrap();
    let rel = 1e-5 + 1.5 * 4.0 * EPS32 * 2.0 * RADIUS / OVERLAP;
    let on = measure(&mut advance, true);
    let off = measure(&mut advance, false);
    let worst = check("GPU", &on, F_AD, rel).max(check("GPU", &off, 0.0, rel));
    // Against the CPU running the same scenes.
    let cpu = measure(cpu_advance, true);
    let mut worst_cpu: f64 = 0.0;
    let pairs = on
        .normal
        .iter()
        .zip(&cpu.normal)
        .chain(on.sliding.iter().zip(&cpu.sliding));
    for (g, c) in pairs {
        let err = (g - c).abs() / (c.abs() + F_AD);
        assert!(err < rel, "GPU {g} N, CPU {c} N");
        worst_cpu = worst_cpu.max(err);
    }
    println!(
        "GPU: worst error against the law {worst:.2e}, against the CPU {worst_cpu:.2e} (gate {rel:.2e})"
    );
}
