//! The effect library's scene-level effects (solver/src/effects/mod.rs): each switched on through
//! `Scene::effects` and `Effects::apply`, as scripts and rigs do, checked against a known answer
//! on a small rig, and each test fails with the effect off. Then the same effects on the GPU
//! against the CPU. compliance, adhesion and size_spread have files of their own
//! (tests/effect_*.rs).

mod bond_pair;
mod gpu_support;

use bond_pair::{pair, rel, Frame, D_B, L0};
use dembpm_solver::agglomerate::{generate_lf, LfParams};
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::effects::{Coating, Effects, Plasticity, Rolling, SizeSpread, Viscosity, WallFriction};
use dembpm_solver::model::params::Parameters;
use dembpm_solver::rig::spt::{SptConfig, SptRun};
use dembpm_solver::scene::{BondLaw, CrackLimits, Interaction, Material, Scene, WallShape};
use dembpm_solver::DVec3;
use dembpm_tests::spt::{finish_on_cpu, lf_spt, plate_history, worst_before_first_break};

const G: f64 = 9.81;

/// A 1 cm sphere of a soft solid resting on a plate under gravity, moving along x at `v` with spin
/// `w` about y (rolling without slipping is w = v / R). Base interaction: e = 0.5, μ_s = 0.5, no
/// rolling friction.
fn sphere_on_plate(v: f64, w: f64, effects: Effects) -> Scene {
    let mut s = Scene::new();
    let m = s.add_material(Material::new("ball", 2500.0, 1e7, 0.3).unwrap());
    let floor = s.add_material(Material::new("floor", 7800.0, 2e11, 0.3).unwrap());
    let base = Interaction::new(0.5, 0.5, 0.0).unwrap();
    s.set_interaction(m, m, base).unwrap();
    s.set_interaction(m, floor, base).unwrap();
    let r = 0.01;
    // Start at the static overlap of Hertz under the weight: (3 m g / (4 E* √R))^(2/3).
    let mass = 2500.0 * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    let e_star = 1.0 / ((1.0 - 0.09) / 1e7 + (1.0 - 0.09) / 2e11);
    let overlap = (3.0 * mass * G / (4.0 * e_star * r.sqrt())).powf(2.0 / 3.0);
    let k = s.add_sphere(DVec3::new(0.0, 0.0, r - overlap), r, m).unwrap();
    s.add_wall(
        WallShape::Plate {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            radius: None,
        },
        floor,
    )
    .unwrap();
    s.particles.velocity[k.0 as usize] = DVec3::new(v, 0.0, 0.0);
    s.particles.angular_velocity[k.0 as usize] = DVec3::new(0.0, w, 0.0);
    s.options.gravity = DVec3::new(0.0, 0.0, -G);
    s.effects = effects;
    Effects::apply(&mut s).unwrap();
    s.options.dt = Some(0.05 * dembpm_solver::model::timestep::advise(&s).critical);
    s
}

/// The sphere's speed along x after each of `samples` intervals of `every` steps, with the time.
fn speeds(s: &mut Scene, samples: usize, every: u64) -> Vec<(f64, f64)> {
    let cpu = CpuBackend::new(Some(1)).unwrap();
    (0..samples)
        .map(|_| {
            cpu.advance(s, every).unwrap();
            (s.time, s.particles.velocity[0].x)
        })
        .collect()
}

/// Least-squares slope of (t, v).
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mt, mv) = points
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p.0 / n, a.1 + p.1 / n));
    let num: f64 = points.iter().map(|p| (p.0 - mt) * (p.1 - mv)).sum();
    let den: f64 = points.iter().map(|p| (p.0 - mt).powi(2)).sum();
    num / den
}

/// `rolling`: a sphere rolling without slipping decelerates at (5/7) μ_r g under a rolling torque
/// μ_r R F_n (m a = −F_f, I a/R = F_f R − μ_r R m g with I = 2/5 m R²); without the effect it
/// keeps rolling. Gate 3 % on the deceleration (the contact's own damping and the settling of the
/// static overlap are the rest).
#[test]
fn rolling_effect_decelerates_a_rolling_sphere_at_five_sevenths_mu_r_g() {
    let (v, mu_r) = (0.1, 0.05);
    let rolling = Effects {
        rolling: Some(Rolling { friction: mu_r }),
        ..Effects::default()
    };
    let mut on = sphere_on_plate(v, v / 0.01, rolling);
    let mut off = sphere_on_plate(v, v / 0.01, Effects::default());
    let dt = on.options.dt.unwrap();
    // 0.1 s of rolling, after a first 0.01 s in which the contact settles.
    let every = (0.01 / dt).round() as u64;
    let slope_of = |s: &mut Scene| slope(&speeds(s, 10, every)[1..]);
    let a_on = -slope_of(&mut on);
    let a_off = -slope_of(&mut off);
    let expected = 5.0 / 7.0 * mu_r * G;
    println!("deceleration with rolling {a_on:.4} m/s², without {a_off:.2e}, expected {expected:.4}");
    assert!(rel(a_on, expected) < 0.03, "{a_on} vs {expected}");
    assert!(a_off.abs() < 0.01 * expected, "without the effect: {a_off}");
}

/// `wall_friction`: a sphere thrown without spin along a plate slides with deceleration μ g until
/// it rolls; μ is the effect's μ_w against the wall (0.2 here), not the base 0.5, which still holds
/// between primaries. Gate 2 %.
#[test]
fn wall_friction_effect_sets_the_sliding_deceleration_against_walls() {
    let mu_w = 0.2;
    let fx = Effects {
        wall_friction: Some(WallFriction { friction: mu_w }),
        ..Effects::default()
    };
    let mut on = sphere_on_plate(0.5, 0.0, fx);
    let mut off = sphere_on_plate(0.5, 0.0, Effects::default());
    // Sliding lasts 2 v / (7 μ g): 0.073 s at μ = 0.2, 0.029 s at 0.5; sample its first 0.02 s.
    let dt = on.options.dt.unwrap();
    let every = (0.002 / dt).round() as u64;
    let a_on = -slope(&speeds(&mut on, 10, every)[1..]);
    let a_off = -slope(&speeds(&mut off, 10, every)[1..]);
    println!("sliding deceleration with the effect {a_on:.4}, without {a_off:.4} m/s²");
    assert!(rel(a_on, mu_w * G) < 0.02, "{a_on} vs {}", mu_w * G);
    assert!(rel(a_off, 0.5 * G) < 0.02, "{a_off}");
    // Primary–primary pairs keep the base friction.
    let ball = dembpm_solver::scene::MaterialId(0);
    assert_eq!(on.interactions.get(ball, ball).unwrap().sliding_friction, 0.5);
}

/// `viscosity`: the axial oscillation of a free bonded pair decays with the logarithmic decrement
/// 2πζ/√(1 − ζ²) of the effect's ζ (tests/bonds_energy.rs checks the same for a bond model's own
/// damping); without the effect it does not decay.
#[test]
fn viscosity_effect_damps_bonds_with_its_damping_ratio() {
    let zeta = 0.1;
    let decrements = |effects: Effects| {
        let mut s = pair(bond_pair::UNBREAKABLE, 0.0, Frame::PLAIN, 2e-9);
        s.scene.effects = effects;
        Effects::apply(&mut s.scene).unwrap();
        s.scene.particles.velocity[s.q] = DVec3::new(0.05, 0.0, 0.0);
        let cpu = CpuBackend::new(Some(1)).unwrap();
        let mut u = Vec::new();
        for _ in 0..8_000 {
            cpu.advance(&mut s.scene, 1).unwrap();
            u.push((s.position(s.q) - s.position(s.p)).length() - L0);
        }
        let peaks: Vec<f64> = (1..u.len() - 1)
            .filter(|&k| u[k] > u[k - 1] && u[k] >= u[k + 1])
            .map(|k| u[k])
            .collect();
        assert!(peaks.len() >= 3, "{} maxima", peaks.len());
        peaks.windows(2).map(|w| (w[0] / w[1]).ln()).collect::<Vec<f64>>()
    };
    let expected = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
    let on = decrements(Effects {
        viscosity: Some(Viscosity { damping: zeta }),
        ..Effects::default()
    });
    for d in &on {
        assert!(rel(*d, expected) < 1e-3, "decrement {d}, expected {expected}");
    }
    for d in decrements(Effects::default()) {
        assert!(d.abs() < 1e-6, "undamped decrement {d}");
    }
}

/// `plasticity`: a micro-cracking bond pulled apart slowly carries at most f_p·E_b·ε_break·A in
/// tension (a plateau instead of cracks) and still breaks at ε_break of total strain; without the
/// effect the force reaches the yield stress Y·A (above the cap) before its first crack.
#[test]
fn plasticity_effect_caps_the_bond_force_and_keeps_the_breakage_strain() {
    let (e_b, eps_b) = (1e9, 3e-3);
    let y = 0.9 * e_b * eps_b;
    let law = BondLaw::Microcracking(
        CrackLimits::from_numbers(&[
            ("yield_stress", y),
            ("weakening", 0.5),
            ("breakage_strain", eps_b),
        ])
        .unwrap(),
    );
    let area = std::f64::consts::PI * D_B * D_B / 4.0;
    let pull = |effects: Effects| {
        let mut s = pair(law, 0.0, Frame::PLAIN, 2e-9);
        s.scene.effects = effects;
        Effects::apply(&mut s.scene).unwrap();
        // q moves away at 0.1 m/s: ε_break = 3e-3 of L₀ = 2 mm is reached after 6e-5 s.
        s.prescribe(s.p, DVec3::ZERO, DVec3::ZERO);
        s.prescribe(s.q, DVec3::new(0.1, 0.0, 0.0), DVec3::ZERO);
        let cpu = CpuBackend::new(Some(1)).unwrap();
        let mut peak: f64 = 0.0;
        let mut broke_at = None;
        for _ in 0..400 {
            cpu.advance(&mut s.scene, 100).unwrap();
            peak = peak.max(s.load_on(s.q).0.x.abs());
            if broke_at.is_none() && !s.scene.bonds.intact[0] {
                broke_at = Some((s.position(s.q) - s.position(s.p)).length() / L0 - 1.0);
            }
        }
        (
            peak,
            broke_at.expect("the bond breaks"),
            s.scene.bonds.microcracks,
        )
    };
    let f_p = 0.5;
    let (peak_on, strain_on, cracks_on) = pull(Effects {
        plasticity: Some(Plasticity { fraction: f_p }),
        ..Effects::default()
    });
    let (peak_off, _, cracks_off) = pull(Effects::default());
    let cap = f_p * e_b * eps_b * area;
    println!("peak with the cap {peak_on:.4} N (cap {cap:.4}), without {peak_off:.4} N; breaks at strain {strain_on:.5}");
    assert!(rel(peak_on, cap) < 1e-3, "{peak_on} vs cap {cap}");
    assert_eq!(cracks_on, 0, "the cap lies below the yield stress: no crack");
    // Sampled every 100 steps of 2e-7 m: the break strain is seen within one sample of ε_break.
    assert!(
        (strain_on - eps_b).abs() < 2e-7 / L0 + 1e-9,
        "breaks at {strain_on}"
    );
    assert!(
        peak_off > 0.99 * y * area && cracks_off > 0,
        "without: {peak_off}, {cracks_off} cracks"
    );
}

/// A small LF single-particle test (D = 1 mm) with the given effects; `speed` in m/s.
fn small_spt(effects: Effects, speed: f64, max_displacement: f64) -> SptRun {
    let agg = generate_lf(&LfParams {
        diameter: 1.0e-3,
        ..Default::default()
    })
    .unwrap();
    let config = SptConfig {
        speed,
        max_displacement,
        ..Default::default()
    };
    lf_spt(&agg, effects, config, 1)
}

/// `coating`: exactly the bonds whose two primaries both lie at r ≥ R − t (counted here from the
/// generator's positions) take the stiffened model, and the initial loading is stiffer.
#[test]
fn coating_effect_stiffens_the_outer_shell_and_the_initial_loading() {
    let coating = Coating {
        thickness: 0.35,
        stiffening: 3.0,
    };
    let on = small_spt(
        Effects {
            coating: Some(coating),
            ..Effects::default()
        },
        0.4,
        0.03e-3,
    );
    let off = small_spt(Effects::default(), 0.4, 0.03e-3);
    let agg = generate_lf(&LfParams {
        diameter: 1.0e-3,
        ..Default::default()
    })
    .unwrap();
    let inner = 0.5e-3 * (1.0 - coating.thickness);
    let in_shell = |k: u32| agg.positions[k as usize].length() >= inner;
    let expected = agg
        .bonds
        .iter()
        .filter(|&&(i, j, _)| in_shell(i) && in_shell(j))
        .count();
    let base = off.scene.bond_models[0].youngs;
    let stiff = (0..on.scene.bonds.len())
        .filter(|&k| on.scene.bond_models[on.scene.bonds.model[k].index()].youngs == 3.0 * base)
        .count();
    println!(
        "{stiff} of {} bonds in the shell (expected {expected})",
        agg.bonds.len()
    );
    assert!(expected > 0 && expected < agg.bonds.len());
    assert_eq!(stiff, expected);
    let force_at = |mut run: SptRun| {
        finish_on_cpu(std::slice::from_mut(&mut run));
        run.result().samples.last().unwrap().force
    };
    let (f_on, f_off) = (force_at(on), force_at(off));
    println!("force at 0.03 mm: coated {f_on:.4} N, plain {f_off:.4} N");
    // Measured 1.15×: at this depth the Hertz contacts at the plates carry part of the
    // compliance, which the coating does not change.
    assert!(f_on > 1.08 * f_off, "{f_on} vs {f_off}");
}

/// Each scene-level effect on the GPU against the CPU: the validation.md agreement scene (an LF
/// agglomerate of 1.4 mm crushed fast between plates), plate forces within 1e-3 of the peak until
/// the first break; `size_spread` as the same rig on a spread agglomerate (the generator acts on
/// the CPU, the GPU sees unequal primaries). compliance and adhesion are compared in their own
/// files.
#[test]
fn scene_effects_agree_between_cpu_and_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("scene effects agreement") else {
        return;
    };
    let agg = |size_cv: f64| {
        generate_lf(&LfParams {
            diameter: 1.4e-3,
            seed: 3,
            size_cv,
            ..LfParams::default()
        })
        .unwrap()
    };
    let spread = Effects {
        size_spread: Some(SizeSpread { cv: 0.2 }),
        ..Effects::default()
    };
    let cases = [
        ("size_spread", spread),
        (
            "rolling",
            Effects {
                rolling: Some(Rolling { friction: 0.1 }),
                ..Effects::default()
            },
        ),
        (
            "wall_friction",
            Effects {
                wall_friction: Some(WallFriction { friction: 0.2 }),
                ..Effects::default()
            },
        ),
        (
            "viscosity",
            Effects {
                viscosity: Some(Viscosity { damping: 0.1 }),
                ..Effects::default()
            },
        ),
        (
            "plasticity",
            Effects {
                plasticity: Some(Plasticity { fraction: 0.5 }),
                ..Effects::default()
            },
        ),
        (
            "coating",
            Effects {
                coating: Some(Coating {
                    thickness: 0.3,
                    stiffening: 3.0,
                }),
                ..Effects::default()
            },
        ),
    ];
    for (name, effects) in cases {
        let config = SptConfig {
            speed: 3.0,
            initial_gap: 0.0,
            ..SptConfig::default()
        };
        let run = lf_spt(&agg(effects.size_cv()), effects, config, 5);
        let (hc, _) = plate_history(&mut CpuBackend::new(Some(1)).unwrap(), &run, 30, 100);
        let (hg, _) = plate_history(&mut gpu, &run, 30, 100);
        let (worst, peak, compared) = worst_before_first_break(&hc, &hg);
        println!(
            "{name}: peak {peak:.4e} N, worst {worst:.2e} over {compared} samples before the first break"
        );
        assert!(peak > 0.0 && compared >= 3, "{name}: too little to compare");
        assert!(worst < 1e-3, "{name}: forces differ by {worst:e} of the peak");
    }
}
