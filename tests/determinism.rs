//! The CPU backend gives bit-identical results for any thread count (solver/src/cpu: forces are
//! computed per contact slot and gathered per particle in a fixed order, with no racy sums).
//!
//! Scene: 3150 polydisperse spheres falling and colliding in an open box of five plates,
//! with gravity, sliding and rolling friction and damping. Time step: 0.1 of the critical step
//! the solver's advisor reports. Run with one and with two threads and compared bit for bit.

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::timestep;
use dembpm_solver::scene::{Scene, WallShape};
use dembpm_solver::DVec3;
use dembpm_tests::impact::{interaction, material};
use dembpm_tests::rng::SplitMix64;

const MM: f64 = 1e-3;

fn settling_box() -> Scene {
    // A jittered lattice of 15 × 15 × 14 spheres, gaps of a few tenths of a millimetre, random
    // velocities and spins: collisions start at once and gravity packs the bed onto the floor.
    let (nx, ny, nz) = (15, 15, 14);
    let pitch = 2.45 * MM;
    let size = DVec3::new(nx as f64 * pitch, ny as f64 * pitch, (nz as f64 + 2.0) * pitch);
    let mut scene = Scene::new();
    let grain = scene.add_material(material("grain", 1000.0, 1e7, 0.3));
    let steel = scene.add_material(material("steel", 7850.0, 2.1e11, 0.3));
    scene
        .set_interaction(grain, grain, interaction(0.5, 0.5, 0.05))
        .unwrap();
    scene
        .set_interaction(grain, steel, interaction(0.4, 0.3, 0.02))
        .unwrap();
    let mut rng = SplitMix64::new(99);
    for k in 0..nz {
        for j in 0..ny {
            for i in 0..nx {
                let r = rng.range(0.9 * MM, 1.2 * MM);
                let jitter = rng.unit_vector() * rng.range(0.0, 0.5 * pitch - r);
                let x = DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * pitch + jitter;
                let id = scene.add_sphere(x, r, grain).unwrap();
                scene.particles.velocity[id.index()] = rng.unit_vector() * rng.range(0.0, 0.1);
                scene.particles.angular_velocity[id.index()] = rng.unit_vector() * rng.range(0.0, 200.0);
            }
        }
    }
    let plate = |point: DVec3, normal: DVec3| WallShape::Plate {
        point,
        normal,
        radius: None,
    };
    scene.add_wall(plate(DVec3::ZERO, DVec3::Z), steel).unwrap();
    for (point, normal) in [
        (DVec3::ZERO, DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (size, -DVec3::X),
        (size, -DVec3::Y),
    ] {
        scene.add_wall(plate(point, normal), steel).unwrap();
    }
    scene.options.gravity = DVec3::new(0.0, 0.0, -9.81);
    scene.options.dt = Some(0.1 * timestep::advise(&scene).critical);
    scene
}

/// Every bit of the state a user can read: particle positions, velocities, spins, wall forces and
/// moments.
fn fingerprint(s: &Scene) -> Vec<u64> {
    let p = &s.particles;
    let vectors = p
        .position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .chain(s.walls.iter().map(|w| &w.force))
        .chain(s.walls.iter().map(|w| &w.moment));
    vectors.flat_map(|v| v.to_array()).map(f64::to_bits).collect()
}

#[test]
fn one_and_two_threads_agree_bit_for_bit() {
    let mut one = settling_box();
    let mut two = one.clone();
    let (cpu1, cpu2) = (
        CpuBackend::new(Some(1)).unwrap(),
        CpuBackend::new(Some(2)).unwrap(),
    );
    assert_eq!(cpu2.threads(), 2);
    let mut contacts = 0;
    let mut wall_contacts = 0;
    for chunk in 0..10 {
        cpu1.advance(&mut one, 600).expect("one thread");
        cpu2.advance(&mut two, 600).expect("two threads");
        let (a, b) = (fingerprint(&one), fingerprint(&two));
        let first = a.iter().zip(&b).position(|(x, y)| x != y);
        assert!(
            first.is_none(),
            "after {} steps the runs differ at value {:?}",
            600 * (chunk + 1),
            first
        );
        contacts = contacts.max(one.contacts.pairs.contact_count());
        wall_contacts = wall_contacts.max(one.contacts.walls.touching.iter().filter(|&&t| t).count());
    }
    println!(
        "{} particles, {} steps, {} list builds, up to {contacts} touching pairs and {wall_contacts} wall contacts",
        one.particles.len(),
        one.steps,
        one.contacts.builds
    );
    // The comparison means something only if the parallel passes did real work.
    assert!(one.particles.len() > 2500);
    assert!(contacts > 500, "only {contacts} contacts");
    assert!(wall_contacts > 50, "only {wall_contacts} wall contacts");
    assert!(one.contacts.builds > 3);
    assert!(one.walls[0].normal_force() > 0.0, "nothing reached the floor");
}
