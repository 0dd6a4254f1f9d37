//! Blow-up checks (solver/src/health.rs): a run that goes wrong stops with an error naming the
//! likely cause, and bad input is rejected or caught — never a panic, never a hang. Every case
//! runs on the CPU and on the GPU backend.

mod gpu_support;

use std::panic::{catch_unwind, AssertUnwindSafe};

use dembpm_solver::backend::Backend;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::timestep;
use dembpm_solver::scene::{
    BondLaw, BondModel, ElasticLimits, Interaction, Material, MaterialId, Scene, WallShape,
};
use dembpm_solver::{DVec3, SolverError};
use dembpm_tests::impact::{interaction, material, rigid, sphere_on_plate, sphere_pair, Body};
use dembpm_tests::packing::{random_packing, PackingSpec};

fn glass() -> Material {
    material("glass", 2800.0, 48e9, 0.20)
}

/// Runs `f`, failing the test if it panics.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or_else(|_| panic!("{what}: the solver panicked"))
}

/// Runs `case` on the CPU backend (one thread) and on the GPU backend (where there is an adapter;
/// gpu_support decides whether its absence fails the test).
fn on_each_backend(test: &str, mut case: impl FnMut(&str, &mut dyn Backend)) {
    let mut cpu = CpuBackend::new(Some(1)).expect("a one-thread pool");
    case("cpu", &mut cpu);
    if let Some(mut gpu) = gpu_support::gpu_backend(test) {
        case("gpu", &mut gpu);
    }
}

/// Fails unless `r` is a blow-up whose cause names every one of `parts`.
fn expect_cause(what: &str, r: Result<(), SolverError>, parts: &[&str]) {
    let cause = blow_up_cause(what, r);
    for part in parts {
        assert!(
            cause.contains(part),
            "{what}: the cause does not name `{part}`: {cause}"
        );
    }
}

/// The cause of a blow-up, or a failure naming what came instead.
fn blow_up_cause(what: &str, r: Result<(), SolverError>) -> String {
    match r {
        Err(SolverError::BlowUp {
            cause, what: detail, ..
        }) => {
            println!("{what}: {detail}; cause: {cause}");
            cause
        }
        other => panic!("{what}: expected a blow-up, got {other:?}"),
    }
}

/// 400 glass spheres of 0.8–1 mm, clustered so that many touch, under gravity.
fn packing() -> Scene {
    let spec = PackingSpec {
        count: 400,
        r_min: 0.8e-3,
        r_max: 1e-3,
        lo: DVec3::ZERO,
        hi: DVec3::splat(10e-3),
        max_overlap: 0.005,
        clustered: 0.9,
    };
    let mut scene = Scene::new();
    let m = scene.add_material(glass());
    scene.set_interaction(m, m, interaction(0.5, 0.3, 0.0)).unwrap();
    for (x, r) in random_packing(5, &spec) {
        scene.add_sphere(x, r, m).unwrap();
    }
    scene.options.gravity = DVec3::new(0.0, 0.0, -9.81);
    scene
}

#[test]
fn too_large_time_step_is_named() {
    on_each_backend("too_large_time_step_is_named", |backend, b| {
        println!("on the {backend} backend");
        // Ten times the critical step in a packing, fifty times in a head-on pair at 1 m/s: the
        // explicit integration is unstable and the error must say that the time step is too large.
        // The same packing at 0.1 of the critical step runs.
        let mut good = packing();
        good.options.dt = Some(0.1 * timestep::advise(&good).critical);
        no_panic("packing at 0.1 Δt_crit", || b.advance(&mut good, 1000)).expect("a stable time step runs");

        let mut bad = packing();
        bad.options.dt = Some(10.0 * timestep::advise(&bad).critical);
        expect_cause(
            "packing at 10 Δt_crit",
            no_panic("packing", || b.advance(&mut bad, 1000)),
            &["time step too large", "dt ="],
        );

        let r = 1e-3;
        let bodies = [
            Body::at(DVec3::new(-1.1 * r, 0.0, 0.0), r).moving(DVec3::X),
            Body::at(DVec3::new(1.1 * r, 0.0, 0.0), r).moving(-DVec3::X),
        ];
        let mut pair = sphere_pair(&glass(), &glass(), interaction(0.5, 0.3, 0.0), bodies, 1.0);
        pair.options.dt = Some(50.0 * timestep::advise(&pair).critical);
        expect_cause(
            "pair at 50 Δt_crit",
            no_panic("pair", || b.advance(&mut pair, 1000)),
            &["time step too large"],
        );
    });
}

#[test]
fn big_initial_overlap_is_named() {
    on_each_backend("big_initial_overlap_is_named", |backend, b| {
        println!("on the {backend} backend");
        // Spheres placed 80 % of a radius into each other (or into a rigid plate) at a sound time
        // step (0.1 of the critical step): the stored elastic energy launches them faster than the
        // health check allows. By the time the check runs the overlap has opened, so the error must
        // still name the overlap the contact passes saw, not blame the time step or "unknown".
        let r = 1e-3;
        let overlap = 0.8;
        let bodies = [
            Body::at(DVec3::new(-r * (1.0 - 0.5 * overlap), 0.0, 0.0), r),
            Body::at(DVec3::new(r * (1.0 - 0.5 * overlap), 0.0, 0.0), r),
        ];
        let mut pair = sphere_pair(&glass(), &glass(), interaction(0.5, 0.3, 0.0), bodies, 1.0);
        pair.options.dt = Some(0.1 * timestep::advise(&pair).critical);
        expect_cause(
            "pair overlapping by 80 %",
            no_panic("pair", || b.advance(&mut pair, 500)),
            &["large overlap", "80.0 %"],
        );

        let body = Body::at(DVec3::new(0.0, 0.0, r * (1.0 - overlap)), r);
        let mut wall = glass_on_plate(body);
        wall.options.dt = Some(0.1 * timestep::advise(&wall).critical);
        expect_cause(
            "sphere 80 % into a plate",
            no_panic("plate", || b.advance(&mut wall, 500)),
            &["large overlap", "80.0 %"],
        );
    });
}

/// A glass sphere above a rigid plate facing +z.
fn glass_on_plate(body: Body) -> Scene {
    sphere_on_plate(
        &glass(),
        &rigid("rigid"),
        interaction(0.5, 0.3, 0.0),
        body,
        DVec3::Z,
        1.0,
    )
}

/// A small valid scene: two spheres about to meet above a plate.
fn small_scene() -> Scene {
    let r = 1e-3;
    let bodies = [
        Body::at(DVec3::new(-1.1 * r, 0.0, 2.0 * r), r).moving(DVec3::X),
        Body::at(DVec3::new(1.1 * r, 0.0, 2.0 * r), r).moving(-DVec3::X),
    ];
    let mut s = sphere_pair(&glass(), &glass(), interaction(0.5, 0.3, 0.0), bodies, 1.0);
    let steel = s.add_material(material("steel", 7850.0, 2.1e11, 0.3));
    s.set_interaction(MaterialId(0), steel, interaction(0.5, 0.3, 0.0))
        .unwrap();
    s.add_wall(
        WallShape::Plate {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            radius: None,
        },
        steel,
    )
    .unwrap();
    s.options.dt = Some(0.1 * timestep::advise(&s).critical);
    s
}

/// A change written straight into a scene.
type Edit = fn(&mut Scene);

fn expect_invalid(what: &str, key: &str, r: Result<impl std::fmt::Debug, SolverError>) {
    match r {
        Err(SolverError::InvalidInput { key: k, .. }) if k == key => {}
        other => panic!("{what}: expected the input `{key}` to be rejected, got {other:?}"),
    }
}

#[test]
fn nan_input_is_rejected_or_caught() {
    let nan = f64::NAN;
    let nan3 = DVec3::new(0.0, nan, 0.0);

    // Rejected where it is entered.
    no_panic("materials", || {
        expect_invalid("NaN density", "density", Material::new("x", nan, 1e9, 0.3));
        expect_invalid(
            "NaN Young's modulus",
            "youngs",
            Material::new("x", 1000.0, nan, 0.3),
        );
        expect_invalid(
            "NaN Poisson ratio",
            "poisson",
            Material::new("x", 1000.0, 1e9, nan),
        );
        expect_invalid("NaN restitution", "restitution", Interaction::new(nan, 0.3, 0.0));
        expect_invalid(
            "NaN friction",
            "sliding_friction",
            Interaction::new(0.5, nan, 0.0),
        );
        expect_invalid(
            "NaN rolling friction",
            "rolling_friction",
            Interaction::new(0.5, 0.3, nan),
        );
    });
    no_panic("scene building", || {
        let mut s = small_scene();
        expect_invalid(
            "NaN position",
            "position",
            s.add_sphere(nan3, 1e-3, MaterialId(0)),
        );
        expect_invalid(
            "NaN radius",
            "radius",
            s.add_sphere(DVec3::ZERO, nan, MaterialId(0)),
        );
        let plate = |point, normal| WallShape::Plate {
            point,
            normal,
            radius: None,
        };
        expect_invalid(
            "NaN plate point",
            "point",
            s.add_wall(plate(nan3, DVec3::Z), MaterialId(0)),
        );
        expect_invalid(
            "NaN plate normal",
            "normal",
            s.add_wall(plate(DVec3::ZERO, nan3), MaterialId(0)),
        );
    });

    on_each_backend("nan_input_is_rejected_or_caught", |backend, b| {
        println!("on the {backend} backend");
        // Settings written into the scene: rejected when the run starts.
        let settings: [(&str, &str, Edit); 5] = [
            ("NaN time step", "dt", |s| s.options.dt = Some(f64::NAN)),
            ("NaN gravity", "gravity", |s| {
                s.options.gravity = DVec3::new(0.0, 0.0, f64::NAN)
            }),
            ("NaN skin", "skin", |s| s.options.skin = Some(f64::NAN)),
            ("NaN local damping", "local_damping", |s| {
                s.options.local_damping = f64::NAN
            }),
            ("NaN wall velocity", "wall velocity", |s| {
                s.walls[0].velocity = DVec3::new(f64::NAN, 0.0, 0.0)
            }),
        ];
        for (what, key, set) in settings {
            let mut s = small_scene();
            set(&mut s);
            expect_invalid(what, key, no_panic(what, || b.advance(&mut s, 100)));
        }

        // State written into the particle columns (as a blow-up would leave it): caught by the health
        // check, which names the non-finite value. An infinite speed must not hang the list build.
        let states: [(&str, Edit); 5] = [
            ("NaN velocity", |s| {
                s.particles.velocity[0] = DVec3::new(f64::NAN, 0.0, 0.0)
            }),
            ("infinite velocity", |s| {
                s.particles.velocity[0] = DVec3::new(f64::INFINITY, 0.0, 0.0)
            }),
            ("NaN spin", |s| {
                s.particles.angular_velocity[1] = DVec3::new(0.0, 0.0, f64::NAN)
            }),
            ("NaN external force", |s| {
                s.particles.external_force[1] = DVec3::new(0.0, f64::NAN, 0.0)
            }),
            ("NaN position", |s| {
                s.particles.position[1] = DVec3::new(f64::NAN, 0.0, 0.0)
            }),
        ];
        for (what, set) in states {
            let mut s = small_scene();
            set(&mut s);
            let r = no_panic(what, || b.advance(&mut s, 100));
            match r {
                Err(SolverError::BlowUp { what: detail, .. }) => {
                    assert!(
                        detail.contains("non-finite"),
                        "{what}: the error does not name the NaN: {detail}"
                    )
                }
                other => panic!("{what}: expected the health check to stop the run, got {other:?}"),
            }
        }
    });
}

#[test]
fn a_wall_driven_through_a_particle_is_named() {
    on_each_backend("a_wall_driven_through_a_particle_is_named", |backend, b| {
        println!("on the {backend} backend");
        // A sphere on a fixed plate, a second plate driven down onto it at 20 m/s, four hundred
        // times the speed of a compression test: the plates squeeze the sphere until it is
        // pushed out through one of them, and the error must blame the wall motion, not the time
        // step.
        let r = 1e-3;
        let body = Body::at(DVec3::new(0.0, 0.0, r), r);
        let mut s = glass_on_plate(body);
        let top = WallShape::Plate {
            point: DVec3::new(0.0, 0.0, 2.05 * r),
            normal: -DVec3::Z,
            radius: None,
        };
        let w = s.add_wall(top, MaterialId(1)).unwrap();
        s.walls[w.index()].velocity = DVec3::new(0.0, 0.0, -20.0);
        s.options.dt = Some(0.1 * timestep::advise(&s).critical);
        expect_cause(
            "plate at 20 m/s",
            no_panic("plate", || b.advance(&mut s, 20_000)),
            &["wall motion", "pushed through plate"],
        );
    });
}

#[test]
fn a_bond_of_zero_length_is_rejected() {
    let mut s = Scene::new();
    let m = s.add_material(glass());
    let at = DVec3::new(1e-3, 2e-3, 3e-3);
    let a = s.add_sphere(at, 1e-3, m).unwrap();
    let c = s.add_sphere(at, 1e-3, m).unwrap();
    let model = s.add_bond_model(BondModel {
        youngs: 1e9,
        poisson: 0.3,
        law: BondLaw::Elastic(ElasticLimits {
            tensile_strength: 1e6,
            shear_strength: 1e6,
        }),
        damping: 0.0,
    });
    match no_panic("bond", || s.add_bond(a, c, 0.5e-3, model)) {
        Err(SolverError::InvalidInput { key, reason, .. }) => {
            assert_eq!(key, "b");
            assert!(reason.contains("must not coincide"), "{reason}");
        }
        other => panic!("a zero-length bond must be refused, got {other:?}"),
    }
}
