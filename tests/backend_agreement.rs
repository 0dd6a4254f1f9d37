//! The same scene on the CPU and the GPU backend (validation.md "Backend agreement"): the wall
//! force histories that rigs record must agree.
//!
//! Scene: 288 frictional spheres (r = 0.96–1 mm, a jittered lattice) in a box of six steel
//! plates under gravity, the lid pressing down at 0.05 m/s; Δt = 2 µs (≈ 0.06 of the Rayleigh
//! time), 2000 steps, forces sampled every 100 steps by separate advances (so the device state is
//! also carried across advances). The histories are compared against the largest force of the run:
//! gate 1e-3. Granular packings are chaotic, so f32 round-off (≈ 1e-7 per step) grows as contacts
//! open and close; over this horizon it stays far below the gate (the test prints the measured
//! difference).

mod gpu_support;

use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{Interaction, Material, Scene, WallShape};
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

const STEPS: u64 = 2000;
const SAMPLE: u64 = 100;
const GATE: f64 = 1e-3;

fn scene() -> Scene {
    let mut s = Scene::new();
    let grain = s.add_material(Material::new("grain", 2500.0, 5e7, 0.3).unwrap());
    let steel = s.add_material(Material::new("steel", 7850.0, 210e9, 0.3).unwrap());
    s.set_interaction(grain, grain, Interaction::new(0.5, 0.5, 0.0).unwrap())
        .unwrap();
    s.set_interaction(grain, steel, Interaction::new(0.5, 0.3, 0.0).unwrap())
        .unwrap();
    // A 6 × 6 × 8 lattice of spacing 2 mm, radii 0.96–1 mm and centres jittered by up to 0.02 mm
    // (seeded), resting on the bottom plate in a square box of four plates.
    let mut rng = SplitMix64::new(7);
    let (a, n, layers) = (2e-3, 6, 8);
    for k in 0..layers {
        for j in 0..n {
            for i in 0..n {
                let x = DVec3::new((i as f64 + 0.5) * a, (j as f64 + 0.5) * a, (k as f64 + 0.5) * a);
                let r = rng.range(0.96e-3, 1e-3);
                s.add_sphere(x + rng.in_box(DVec3::splat(-2e-5), DVec3::splat(2e-5)), r, grain)
                    .unwrap();
            }
        }
    }
    let side = n as f64 * a;
    let plate = |point: DVec3, normal: DVec3| WallShape::Plate {
        point,
        normal,
        radius: None,
    };
    s.add_wall(plate(DVec3::ZERO, DVec3::Z), steel).unwrap();
    let lid = s
        .add_wall(
            plate(DVec3::new(0.0, 0.0, layers as f64 * a - 0.02e-3), -DVec3::Z),
            steel,
        )
        .unwrap();
    for (point, normal) in [
        (DVec3::ZERO, DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::splat(side), -DVec3::X),
        (DVec3::splat(side), -DVec3::Y),
    ] {
        s.add_wall(plate(point, normal), steel).unwrap();
    }
    s.walls[lid.index()].velocity = DVec3::new(0.0, 0.0, -0.05);
    s.options.gravity = DVec3::new(0.0, 0.0, -9.81);
    s.options.dt = Some(2e-6);
    s
}

/// Per sample: normal force on the bottom plate, the lid and one side plate.
fn history(backend: &mut dyn Backend, mut s: Scene) -> Vec<[f64; 3]> {
    (0..STEPS / SAMPLE)
        .map(|_| {
            backend.advance(&mut s, SAMPLE).expect("scene advances");
            [
                s.walls[0].normal_force(),
                s.walls[1].normal_force(),
                s.walls[2].normal_force(),
            ]
        })
        .collect()
}

#[test]
fn plate_forces_agree_between_cpu_and_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("backend agreement") else {
        return;
    };
    let base = scene();
    println!("{} particles", base.particles.len());
    let on_cpu = history(&mut CpuBackend::new(Some(1)).unwrap(), base.clone());
    let on_gpu = history(&mut gpu, base);
    let peak = on_cpu.iter().flat_map(|s| s.iter().cloned()).fold(0.0, f64::max);
    assert!(peak > 0.0, "the walls feel the packing");
    let mut worst: f64 = 0.0;
    for (k, (c, g)) in on_cpu.iter().zip(&on_gpu).enumerate() {
        let d = (0..3).map(|w| (c[w] - g[w]).abs() / peak).fold(0.0, f64::max);
        println!(
            "step {:5}: CPU {:.6e} {:.6e} {:.6e} | GPU {:.6e} {:.6e} {:.6e} | {d:.1e}",
            (k as u64 + 1) * SAMPLE,
            c[0],
            c[1],
            c[2],
            g[0],
            g[1],
            g[2]
        );
        worst = worst.max(d);
    }
    println!("worst difference / peak force: {worst:.2e} (gate {GATE:e})");
    assert!(worst < GATE);
}

/// Particles on a sparse lattice (no contact candidates at first) streaming towards the centre:
/// the pair lists grow on the device far beyond the room made at upload, so the device pauses,
/// the lists grow and the run goes on from the same step. The result must match the CPU's.
#[test]
fn lists_outgrow_their_room_and_the_run_goes_on() {
    let Some(mut gpu) = gpu_support::gpu_backend("growing lists") else {
        return;
    };
    let mut s = Scene::new();
    let m = s.add_material(Material::new("grain", 2500.0, 1e9, 0.3).unwrap());
    s.set_interaction(m, m, Interaction::new(0.5, 0.3, 0.0).unwrap())
        .unwrap();
    // Gaps of 0.3 mm, beyond the default skin (0.2 mm); a uniform compression closes them all
    // at once after about 130 steps, and the impacts (e = 0.5) last about 16 steps.
    let (r, a, n) = (1e-3, 2.3e-3, 12);
    let centre = DVec3::splat(0.5 * (n - 1) as f64 * a);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let x = DVec3::new(i as f64, j as f64, k as f64) * a;
                let p = s.add_sphere(x, r, m).unwrap();
                s.particles.velocity[p.index()] = (centre - x) * 2000.0;
            }
        }
    }
    s.options.dt = Some(5e-7);
    let steps = 200;
    let energy = s.particles.kinetic_energy();
    let mut on_cpu = s.clone();
    CpuBackend::new(Some(1))
        .unwrap()
        .advance(&mut on_cpu, steps)
        .unwrap();
    let mut on_gpu = s;
    Backend::advance(&mut gpu, &mut on_gpu, steps).unwrap();
    let (pc, pg) = (&on_cpu.contacts.pairs, &on_gpu.contacts.pairs);
    println!(
        "{} particles, pairs at the end: CPU {}, GPU {}; touching: CPU {}, GPU {}",
        n * n * n,
        pc.len(),
        pg.len(),
        pc.contact_count(),
        pg.contact_count()
    );
    assert!(pg.len() > 4000, "the lists grew from none to {}", pg.len());
    assert_eq!(
        (pc.offsets.clone(), pc.j.clone()),
        (pg.offsets.clone(), pg.j.clone()),
        "the same pairs"
    );
    let (ec, eg) = (
        on_cpu.particles.kinetic_energy(),
        on_gpu.particles.kinetic_energy(),
    );
    println!("kinetic energy: start {energy:.6e} J, end CPU {ec:.6e} J, GPU {eg:.6e} J");
    assert!(ec < 0.5 * energy, "the particles collided");
    assert!((ec - eg).abs() < 1e-5 * ec);
    let worst = (0..on_cpu.particles.len())
        .map(|i| (on_cpu.particles.position[i] - on_gpu.particles.position[i]).length() / r)
        .fold(0.0, f64::max);
    println!("largest position difference: {worst:.2e} radii");
    assert!(worst < 1e-5);
    assert_eq!(on_gpu.steps, steps);
}

/// A velocity set on the host between two advances reaches the device (the resident state is
/// replaced when the host scene differs from what the last advance wrote back).
#[test]
fn host_changes_between_advances_are_seen() {
    let Some(mut gpu) = gpu_support::gpu_backend("host changes") else {
        return;
    };
    let base = scene();
    let run = |backend: &mut dyn Backend| {
        let mut s = base.clone();
        backend.advance(&mut s, 50).unwrap();
        s.particles.velocity[7] = DVec3::new(0.3, 0.0, 0.0);
        s.walls[1].velocity = DVec3::new(0.0, 0.0, -0.2);
        backend.advance(&mut s, 50).unwrap();
        s
    };
    let (c, g) = (run(&mut CpuBackend::new(Some(1)).unwrap()), run(&mut gpu));
    let d = (c.particles.position[7] - g.particles.position[7]).length();
    println!(
        "particle 7 moved {:.3e} m on the CPU, {:.3e} m on the GPU; they differ by {d:.2e} m",
        (c.particles.position[7] - base.particles.position[7]).length(),
        (g.particles.position[7] - base.particles.position[7]).length()
    );
    assert!(d < 1e-9);
    assert!((c.walls[1].displacement - g.walls[1].displacement).length() < 1e-12);
}

/// A time step far above the critical one blows the scene up on both backends, with the same
/// diagnosis.
#[test]
fn a_blow_up_is_reported_like_on_the_cpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("blow-up") else {
        return;
    };
    let mut s = scene();
    s.options.dt = Some(2e-3);
    let cpu_err = CpuBackend::new(Some(1))
        .unwrap()
        .advance(&mut s.clone(), 200)
        .unwrap_err();
    let gpu_err = Backend::advance(&mut gpu, &mut s, 200).unwrap_err();
    println!("CPU: {cpu_err}\nGPU: {gpu_err}");
    let cause = |e: &dembpm_solver::SolverError| match e {
        dembpm_solver::SolverError::BlowUp { cause, .. } => cause.split(':').next().unwrap_or("").to_string(),
        other => panic!("not a blow-up: {other}"),
    };
    assert_eq!(cause(&cpu_err), cause(&gpu_err));
}

/// validation.md "Backend agreement": an LF agglomerate (D = 1.4 mm, Poraver primaries of
/// 0.25 mm, micro-cracking bonds with the paper's LF parameters) compressed between two steel
/// plates. The top plate moves at 3 m/s, sixty times the rig's speed, so that the first breaks
/// come within 3000 steps (this compares backends, it is not a quasi-static test). Gates: plate
/// forces within 1e-3 of the peak force until the first bond breaks, and the same first breaks
/// (bond, step and mode) on both backends.
#[test]
fn agglomerate_compression_agrees_until_the_first_breaks() {
    use dembpm_solver::agglomerate::{generate_lf, LfParams};
    use dembpm_solver::effects::Effects;
    use dembpm_solver::rig::spt::SptConfig;
    use dembpm_tests::spt::{
        assert_same_first_breaks, lf_spt, plate_history, print_histories, worst_before_first_break,
    };
    let Some(mut gpu) = gpu_support::gpu_backend("agglomerate agreement") else {
        return;
    };
    let agg = generate_lf(&LfParams {
        diameter: 1.4e-3,
        seed: 3,
        ..LfParams::default()
    })
    .expect("LF agglomerate");
    let config = SptConfig {
        speed: 3.0,
        initial_gap: 0.0,
        ..SptConfig::default()
    };
    let run = lf_spt(&agg, Effects::default(), config, 5);
    println!(
        "{} particles, {} bonds, Δt = {:.3e} s",
        run.scene.particles.len(),
        run.scene.bonds.len(),
        run.scene.options.dt.unwrap()
    );
    let (sample, samples) = (100, 30);
    let (hc, bc) = plate_history(&mut CpuBackend::new(Some(1)).unwrap(), &run, samples, sample);
    let (hg, bg) = plate_history(&mut gpu, &run, samples, sample);
    print_histories(["top [N]", "bottom [N]"], &hc, &hg, sample);
    let (worst, peak, _) = worst_before_first_break(&hc, &hg);
    println!(
        "peak force {peak:.4e} N; worst difference before the first break {worst:.2e}; breaks CPU {}, GPU {}",
        bc.len(),
        bg.len()
    );
    for k in 0..bc.len().min(bg.len()).min(5) {
        println!(
            "break {k}: CPU bond {} step {} {:?} | GPU bond {} step {} {:?}",
            bc[k].bond, bc[k].step, bc[k].mode, bg[k].bond, bg[k].step, bg[k].mode
        );
    }
    assert!(
        peak > 0.0 && worst < 1e-3,
        "forces differ by {worst:e} of the peak"
    );
    assert_same_first_breaks(&bc, &bg);
}

/// Scenes of a batch share the device but never interact: two copies of the box scene on top of
/// each other (same coordinates) and a free-flying sphere pair, as one batch, must each match the
/// scene run alone on the CPU. A fourth scene with a far too large time step blows up: the error
/// names it, and the others still run all their steps.
#[test]
fn batched_scenes_never_interact() {
    let Some(mut gpu) = gpu_support::gpu_backend("batch") else {
        return;
    };
    let mut pair = Scene::new();
    let m = pair.add_material(Material::new("glass", 2800.0, 48e9, 0.2).unwrap());
    pair.set_interaction(m, m, Interaction::new(0.8, 0.3, 0.0).unwrap())
        .unwrap();
    for (x, v) in [(-1.1e-2, 1.0), (1.1e-2, -1.0)] {
        let p = pair.add_sphere(DVec3::new(x, 2e-3, 5e-3), 1e-2, m).unwrap();
        pair.particles.velocity[p.index()] = DVec3::new(v, 0.0, 0.0);
    }
    pair.options.dt = Some(2e-7);
    let mut shifted = scene();
    shifted.walls[1].velocity = DVec3::new(0.0, 0.0, -0.2);
    let mut broken = scene();
    broken.options.dt = Some(2e-3);
    let steps = 300;
    let mut batch = vec![scene(), shifted, pair, broken];
    let alone: Vec<Scene> = batch[..3]
        .iter()
        .map(|s| {
            let mut s = s.clone();
            CpuBackend::new(Some(1)).unwrap().advance(&mut s, steps).unwrap();
            s
        })
        .collect();
    let err = Backend::advance_batch(&mut gpu, &mut batch, steps).unwrap_err();
    println!("batch error: {err}");
    assert!(err.to_string().contains("scene 3 of the batch"), "{err}");
    for (k, (g, c)) in batch.iter().zip(&alone).enumerate() {
        assert_eq!(g.steps, steps, "scene {k} ran all steps");
        let scale = c.particles.radius[0];
        let d = (0..c.particles.len())
            .map(|i| (g.particles.position[i] - c.particles.position[i]).length())
            .fold(0.0, f64::max);
        println!(
            "scene {k}: {} particles, largest position difference from running alone on the CPU {:.2e} radii",
            c.particles.len(),
            d / scale
        );
        assert!(d < 1e-5 * scale);
    }
    assert!(batch[3].steps < steps);
}
