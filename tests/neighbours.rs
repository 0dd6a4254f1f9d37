//! Neighbour search (physics.md §5, §2 "History"): on seeded random packings the Verlet list and
//! the contact pass find exactly the touching pairs and particle–wall contacts that an O(N²) brute
//! force finds, at every step, while the particles and walls move and the lists are rebuilt; and a
//! contact's tangential spring survives a rebuild.
//!
//! Time step: 0.1 of the critical step the solver's advisor reports for each scene.

use std::collections::{BTreeMap, BTreeSet};

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::timestep;
use dembpm_solver::scene::{Material, Scene, Wall, WallShape};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::Hertz;
use dembpm_tests::impact::{interaction, material};
use dembpm_tests::packing::{random_packing, PackingSpec};
use dembpm_tests::rng::SplitMix64;

/// A soft material, so random packings with small overlaps and speeds of 1 m/s stay tame.
fn soft() -> Material {
    material("soft", 1000.0, 1e7, 0.3)
}

#[derive(Copy, Clone, Debug)]
enum Walls {
    None,
    /// Six plates on the faces of the box; the top one moves down.
    Box,
    /// A cylinder around the packing, a floor, and a lid bounded to a disk that moves down.
    Cylinder,
}

#[derive(Copy, Clone, Debug)]
struct Case {
    seed: u64,
    count: usize,
    r_min: f64,
    r_max: f64,
    /// Box edge [m].
    size: f64,
    walls: Walls,
    /// Verlet skin; `None` = the scene's default.
    skin: Option<f64>,
}

fn build(case: &Case) -> Scene {
    let (lo, hi) = (DVec3::ZERO, DVec3::splat(case.size));
    let spec = PackingSpec {
        count: case.count,
        r_min: case.r_min,
        r_max: case.r_max,
        lo,
        hi,
        max_overlap: 0.01,
        clustered: 0.7,
    };
    let mut spheres = random_packing(case.seed, &spec);
    assert!(
        spheres.len() > case.count * 9 / 10,
        "packing too dense: {} of {}",
        spheres.len(),
        case.count
    );
    let c = DVec3::splat(0.5 * case.size);
    let r_cyl = 0.45 * case.size;
    if let Walls::Cylinder = case.walls {
        // Keep the spheres inside the cylinder, allowing the packing's small overlaps with it.
        spheres.retain(|&(x, r)| (x - c).truncate().length() + r <= r_cyl + 0.01 * r);
    }
    let mut scene = Scene::new();
    let m = scene.add_material(soft());
    let w = scene.add_material(material("wall", 7850.0, 2e11, 0.3));
    scene.set_interaction(m, m, interaction(0.5, 0.3, 0.01)).unwrap();
    scene.set_interaction(m, w, interaction(0.5, 0.3, 0.01)).unwrap();
    let mut rng = SplitMix64::new(case.seed ^ 0xA5A5);
    for (x, r) in spheres {
        let id = scene.add_sphere(x, r, m).unwrap();
        scene.particles.velocity[id.index()] = rng.unit_vector() * rng.range(0.2, 1.0);
        scene.particles.angular_velocity[id.index()] = rng.unit_vector() * rng.range(0.0, 100.0);
    }
    let plate = |point: DVec3, normal: DVec3, radius: Option<f64>| WallShape::Plate {
        point,
        normal,
        radius,
    };
    match case.walls {
        Walls::None => {}
        Walls::Box => {
            for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
                scene
                    .add_wall(plate(c - 0.5 * case.size * axis, axis, None), w)
                    .unwrap();
                scene
                    .add_wall(plate(c + 0.5 * case.size * axis, -axis, None), w)
                    .unwrap();
            }
            // The last plate (the top) moves down.
            let top = scene.walls.len() - 1;
            scene.walls[top].velocity = DVec3::new(0.0, 0.0, -0.5);
        }
        Walls::Cylinder => {
            let axis_base = DVec3::new(c.x, c.y, 0.0);
            scene
                .add_wall(
                    WallShape::Cylinder {
                        base: axis_base,
                        axis: DVec3::Z,
                        radius: r_cyl,
                        height: case.size,
                    },
                    w,
                )
                .unwrap();
            scene.add_wall(plate(axis_base, DVec3::Z, None), w).unwrap();
            scene
                .add_wall(
                    plate(axis_base + DVec3::Z * case.size, -DVec3::Z, Some(0.3 * case.size)),
                    w,
                )
                .unwrap();
            scene.walls[2].velocity = DVec3::new(0.0, 0.0, -0.5);
        }
    }
    scene.options.skin = case.skin;
    scene.options.dt = Some(0.1 * timestep::advise(&scene).critical);
    scene
}

/// All touching pairs i < j by brute force: r_i + r_j > |x_j − x_i| (compared squared, like the
/// contact test of the force pass, so both agree on exact ties).
fn brute_pairs(x: &[DVec3], r: &[f64]) -> BTreeSet<(u32, u32)> {
    let mut out = BTreeSet::new();
    for i in 0..x.len() {
        for j in i + 1..x.len() {
            let reach = r[i] + r[j];
            if (x[j] - x[i]).length_squared() < reach * reach {
                out.insert((i as u32, j as u32));
            }
        }
    }
    out
}

/// Whether a sphere touches a wall (physics.md §1): a plate when the centre lies less than r in
/// front of the plane (and not more than r behind it) with its foot inside the disk, if bounded; a
/// cylinder when the centre lies within its height and less than r from the mantle.
fn brute_wall_touch(wall: &Wall, x: DVec3, r: f64) -> bool {
    match wall.shape {
        WallShape::Plate {
            point,
            normal,
            radius,
        } => {
            let s = (x - point).dot(normal);
            let foot = x - s * normal;
            s < r && s >= -r && radius.is_none_or(|rd| (foot - point).length_squared() <= rd * rd)
        }
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => {
            let rel = x - base;
            let h = rel.dot(axis);
            let d = (rel - h * axis).length();
            (0.0..=height).contains(&h) && d > 0.0 && r - (radius - d) > 0.0
        }
    }
}

fn brute_walls(x: &[DVec3], r: &[f64], walls: &[Wall]) -> BTreeSet<(u32, u32)> {
    let mut out = BTreeSet::new();
    for i in 0..x.len() {
        for (w, wall) in walls.iter().enumerate() {
            if brute_wall_touch(wall, x[i], r[i]) {
                out.insert((i as u32, w as u32));
            }
        }
    }
    out
}

/// Touching entries reported by the last force pass; panics on a duplicate.
fn listed(ii: &[u32], jj: &[u32], touching: &[bool]) -> BTreeSet<(u32, u32)> {
    let mut out = BTreeSet::new();
    for k in 0..ii.len() {
        if touching[k] {
            assert!(
                out.insert((ii[k], jj[k])),
                "contact ({}, {}) listed twice",
                ii[k],
                jj[k]
            );
        }
    }
    out
}

fn check_case(case: &Case, steps: usize) {
    let mut scene = build(case);
    let cpu = CpuBackend::new(Some(2)).expect("a two-thread pool");
    let (mut pair_total, mut wall_total) = (0usize, 0usize);
    let mut rebuild_steps = 0usize;
    for step in 0..steps {
        // The contact pass of a step uses the positions and wall placement the step starts from.
        let x = scene.particles.position.clone();
        let walls = scene.walls.clone();
        let builds = scene.contacts.builds;
        cpu.advance(&mut scene, 1).expect("step");
        rebuild_steps += (scene.contacts.builds > builds) as usize;
        let r = &scene.particles.radius;
        let want = brute_pairs(&x, r);
        let pairs = &scene.contacts.pairs;
        let got = listed(&pairs.i, &pairs.j, &pairs.touching);
        if got != want {
            let missing: Vec<_> = want.difference(&got).take(5).collect();
            let extra: Vec<_> = got.difference(&want).take(5).collect();
            panic!("{case:?}, step {step}: pairs missing {missing:?}, extra {extra:?}");
        }
        assert_eq!(pairs.contact_count(), want.len());
        let want_w = brute_walls(&x, r, &walls);
        let wl = &scene.contacts.walls;
        let got_w = listed(&wl.particle, &wl.wall, &wl.touching);
        assert_eq!(
            got_w, want_w,
            "{case:?}, step {step}: particle–wall contacts differ"
        );
        pair_total += want.len();
        wall_total += want_w.len();
    }
    println!(
        "{case:?}: {} particles, {steps} steps, {rebuild_steps} list builds, {:.1} touching pairs and {:.1} wall contacts per step",
        scene.particles.len(),
        pair_total as f64 / steps as f64,
        wall_total as f64 / steps as f64
    );
    // The property is only tested if there were contacts and the lists were rebuilt on the way.
    assert!(pair_total > steps, "{case:?}: too few contacts to test anything");
    assert!(rebuild_steps >= 4, "{case:?}: only {rebuild_steps} list builds");
    if !matches!(case.walls, Walls::None) {
        assert!(wall_total > steps, "{case:?}: too few wall contacts");
    }
}

#[test]
fn verlet_list_finds_exactly_the_touching_pairs() {
    let mm = 1e-3;
    let cases = [
        // Monodisperse, few particles, no walls.
        Case {
            seed: 1,
            count: 80,
            r_min: mm,
            r_max: mm,
            size: 12.0 * mm,
            walls: Walls::None,
            skin: None,
        },
        // Mildly polydisperse in a closed box with a moving lid.
        Case {
            seed: 2,
            count: 500,
            r_min: 0.5 * mm,
            r_max: mm,
            size: 12.0 * mm,
            walls: Walls::Box,
            skin: None,
        },
        // Size ratio 5 in a cylinder with a floor and a moving disk lid; a thin skin (frequent
        // rebuilds).
        Case {
            seed: 3,
            count: 900,
            r_min: 0.2 * mm,
            r_max: mm,
            size: 12.0 * mm,
            walls: Walls::Cylinder,
            skin: Some(0.02 * mm),
        },
        // Many particles, a thick skin (long-lived lists with many non-touching candidates).
        Case {
            seed: 4,
            count: 1500,
            r_min: 0.8 * mm,
            r_max: 1.2 * mm,
            size: 25.0 * mm,
            walls: Walls::Box,
            skin: Some(0.6 * mm),
        },
    ];
    for case in &cases {
        check_case(case, 200);
    }
}

/// Three spheres pressed into contact with tangential motion: a free pair squeezed together by
/// opposite external forces while sliding past each other, and a sphere pressed onto a plate while
/// moving along it. `speed` sets the tangential velocities: slow ones stick (the spring ξ grows and
/// oscillates elastically), fast ones slide (ξ is held at the Coulomb limit).
fn sheared_contacts(speed: f64) -> (Scene, Hertz, Hertz) {
    let r = 1e-3;
    let f = 0.05;
    let mat = material("glassy", 2500.0, 5e9, 0.25);
    let wall_mat = material("wall", 7850.0, 2e11, 0.3);
    let mut scene = Scene::new();
    let m = scene.add_material(mat.clone());
    let w = scene.add_material(wall_mat.clone());
    // e = 1: no damping, so the normal force is the Hertz force of the overlap.
    scene.set_interaction(m, m, interaction(1.0, 0.3, 0.0)).unwrap();
    scene.set_interaction(m, w, interaction(1.0, 0.3, 0.0)).unwrap();
    let pair = Hertz::spheres(&mat, r, &mat, r);
    let wall = Hertz::sphere_wall(&mat, r, &wall_mat);
    let d_pair = pair.overlap_for_force(f);
    let d_wall = wall.overlap_for_force(f);
    let a = scene
        .add_sphere(DVec3::new(-r + 0.5 * d_pair, 0.0, 0.01), r, m)
        .unwrap();
    let b = scene
        .add_sphere(DVec3::new(r - 0.5 * d_pair, 0.0, 0.01), r, m)
        .unwrap();
    let c = scene.add_sphere(DVec3::new(0.0, 0.0, r - d_wall), r, m).unwrap();
    scene.particles.external_force[a.index()] = DVec3::X * f;
    scene.particles.external_force[b.index()] = -DVec3::X * f;
    scene.particles.external_force[c.index()] = -DVec3::Z * f;
    scene.particles.velocity[a.index()] = DVec3::new(0.0, -speed, 0.3 * speed);
    scene.particles.velocity[b.index()] = DVec3::new(0.0, speed, -0.3 * speed);
    scene.particles.velocity[c.index()] = DVec3::new(speed, 0.5 * speed, 0.0);
    scene
        .add_wall(
            WallShape::Plate {
                point: DVec3::ZERO,
                normal: DVec3::Z,
                radius: None,
            },
            w,
        )
        .unwrap();
    scene.options.dt = Some(0.1 * timestep::advise(&scene).critical);
    (scene, pair, wall)
}

/// Tangential springs by contact: pairs (i, j) and walls (particle, wall + 1000).
fn springs(s: &Scene) -> BTreeMap<(u32, u32), DVec3> {
    let p = &s.contacts.pairs;
    let w = &s.contacts.walls;
    let mut out = BTreeMap::new();
    for k in 0..p.len() {
        if p.touching[k] {
            out.insert((p.i[k], p.j[k]), p.tangential[k]);
        }
    }
    for k in 0..w.len() {
        if w.touching[k] {
            out.insert((w.particle[k], w.wall[k] + 1000), w.tangential[k]);
        }
    }
    out
}

fn state(s: &Scene) -> Vec<DVec3> {
    let p = &s.particles;
    p.position
        .iter()
        .chain(&p.velocity)
        .chain(&p.angular_velocity)
        .cloned()
        .collect()
}

#[test]
fn tangential_history_survives_a_rebuild() {
    // Run the same scene twice; in the second run force a list rebuild halfway. The rebuilt list
    // must carry every spring ξ over by pair, so both runs stay bit-identical. A third run that
    // drops the springs at the same moment must differ: the comparison does see the history.
    let cpu = CpuBackend::new(Some(1)).expect("a one-thread pool");
    // The sliding case is taken while both contacts still slide, at speeds where one step of
    // tangential travel alone, S_t·v_t·Δt, stays below μF_n: a sliding contact that lost its
    // spring would stick for a step, so the history matters there too.
    for (regime, speed, half) in [("sticking", 1e-4, 300), ("sliding", 0.1, 30)] {
        let (mut reference, pair, wall) = sheared_contacts(speed);
        let (mut rebuilt, _, _) = sheared_contacts(speed);
        let (mut forgetful, _, _) = sheared_contacts(speed);
        for s in [&mut reference, &mut rebuilt, &mut forgetful] {
            cpu.advance(s, half - 1).expect("first half");
        }
        // The springs of the next step belong to the positions it starts from.
        let x = rebuilt.particles.position.clone();
        for s in [&mut reference, &mut rebuilt, &mut forgetful] {
            cpu.advance(s, 1).expect("first half");
        }
        let before = springs(&rebuilt);
        assert_eq!(before.len(), 2, "{regime}: both contacts must be closed");
        for (key, xi) in &before {
            assert!(
                xi.length() > 0.0,
                "{regime}: contact {key:?} has no tangential spring to keep"
            );
        }
        // Sliding means the spring sits at the Coulomb limit: S_t|ξ| = μ F_n (e = 1, F_n elastic).
        let d_pair = 2.0 * 1e-3 - (x[1] - x[0]).length();
        let d_wall = 1e-3 - x[2].z;
        for (key, h, d) in [((0, 1), pair, d_pair), ((2, 1000), wall, d_wall)] {
            let ratio = h.tangential_stiffness(d) * before[&key].length() / (0.3 * h.force(d));
            println!("{regime}: contact {key:?}: S_t|ξ|/(μF_n) = {ratio:.6}");
            if regime == "sliding" {
                assert!(
                    (ratio - 1.0).abs() < 1e-9,
                    "{regime}: contact {key:?} is not sliding ({ratio})"
                );
            } else {
                assert!(
                    ratio < 0.99,
                    "{regime}: contact {key:?} is not sticking ({ratio})"
                );
            }
        }

        let builds = rebuilt.contacts.builds;
        rebuilt.contacts.valid = false;
        cpu.advance(&mut rebuilt, 1).expect("rebuild step");
        cpu.advance(&mut reference, 1).expect("step");
        assert_eq!(
            rebuilt.contacts.builds,
            builds + 1,
            "{regime}: the rebuild did not happen"
        );
        assert_eq!(
            springs(&rebuilt),
            springs(&reference),
            "{regime}: springs changed across the rebuild"
        );

        for k in 0..forgetful.contacts.pairs.len() {
            forgetful.contacts.pairs.tangential[k] = DVec3::ZERO;
        }
        for k in 0..forgetful.contacts.walls.len() {
            forgetful.contacts.walls.tangential[k] = DVec3::ZERO;
        }
        cpu.advance(&mut forgetful, 1).expect("step");

        for s in [&mut reference, &mut rebuilt, &mut forgetful] {
            cpu.advance(s, half).expect("second half");
        }
        assert_eq!(
            state(&rebuilt),
            state(&reference),
            "{regime}: the forced rebuild changed the motion"
        );
        assert_ne!(
            state(&forgetful),
            state(&reference),
            "{regime}: dropping the springs went unnoticed"
        );
    }
}
