//! Conservation and convergence of two-body impacts on the CPU backend (validation.md, "Particle
//! impact": "linear and angular momentum conserved to round-off in every two-body case; halving Δt
//! reduces the Hertz errors about fourfold").

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{Material, ParticleId, Scene, WallId};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::{rel_err, Hertz};
use dembpm_tests::impact::{
    interaction, material, pair_overlap, particle_force, plate_normal_force, plate_overlap, rigid,
    run_impact, sphere_on_plate, sphere_pair, Body, Impact,
};

const A: ParticleId = ParticleId(0);
const B: ParticleId = ParticleId(1);

/// Momentum drift allowed, relative to the momentum scale of the case: round-off of a few
/// thousand steps of f64 arithmetic (each step rounds at ~1e-16).
const ROUND_OFF: f64 = 1e-12;

fn backend() -> CpuBackend {
    CpuBackend::new(Some(1)).expect("a one-thread pool")
}

fn glass() -> Material {
    material("glass", 2800.0, 48e9, 0.20)
}

/// Runs one two-body impact and returns the worst drift of linear and angular momentum (about a
/// point away from both bodies), relative to Σ m|v| and Σ (|x − o| m|v| + I|ω|) at the start, and
/// the largest relative change of a spin (to show which cases exchanged angular momentum).
fn momentum_drift(mut scene: Scene) -> (f64, f64, f64) {
    let origin = DVec3::new(0.3, -0.2, 0.5);
    let p = &scene.particles;
    let angular = |p: &dembpm_solver::scene::Particles| {
        (0..p.len())
            .map(|i| {
                (p.position[i] - origin).cross(p.mass[i] * p.velocity[i])
                    + p.inertia[i] * p.angular_velocity[i]
            })
            .sum::<DVec3>()
    };
    let (p0, l0) = (p.linear_momentum(), angular(p));
    let p_scale: f64 = (0..p.len()).map(|i| p.mass[i] * p.velocity[i].length()).sum();
    let l_scale: f64 = (0..p.len())
        .map(|i| {
            (p.position[i] - origin).length() * p.mass[i] * p.velocity[i].length()
                + p.inertia[i] * p.angular_velocity[i].length()
        })
        .sum();
    let w0 = p.angular_velocity.clone();
    let (mut dp, mut dl): (f64, f64) = (0.0, 0.0);
    let got = run_impact(
        &backend(),
        &mut scene,
        pair_overlap(A, B),
        particle_force(B),
        |s| {
            dp = dp.max((s.particles.linear_momentum() - p0).length() / p_scale);
            dl = dl.max((angular(&s.particles) - l0).length() / l_scale);
        },
        50_000,
    )
    .expect("impact runs");
    assert!(got.contact_steps > 100, "the impact must be resolved");
    let spin_change = (0..w0.len())
        .map(|i| (got.angular_velocity[i] - w0[i]).length() / w0[i].length().max(1.0))
        .fold(0.0, f64::max);
    (dp, dl, spin_change)
}

#[test]
fn two_body_impacts_conserve_momentum() {
    // The pair force is applied equal and opposite, and the torques on i and j, r_i'n × (−F_t) and
    // (−r_j'n) × F_t, cancel the orbital moment (x_j − x_i) × F_t because r_i' + r_j' = |x_j − x_i|;
    // rolling torques are opposite by construction. Leap-frog keeps Σ x_{n+1} × m v_{n+1/2} + I ω
    // exactly as Σ x_n × m v_{n+1/2} + I ω, so both momenta are conserved to round-off.
    // Time step: t_c/1000 of the normal approach speed of each case.
    let al = material("Al alloy", 2700.0, 70e9, 0.33);
    let steel = material("steel", 7850.0, 210e9, 0.30);
    let mut cases: Vec<(&str, Scene)> = Vec::new();

    // Case 1 (glass, head-on, e = 1).
    let (r, v) = (0.01, 10.0);
    let h = Hertz::spheres(&glass(), r, &glass(), r);
    let dt = h.contact_time(2.0 * v) / 1000.0;
    let gap = 3.37 * 2.0 * v * dt;
    cases.push((
        "head-on glass",
        sphere_pair(
            &glass(),
            &glass(),
            interaction(1.0, 0.0, 0.0),
            [
                Body::at(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r).moving(DVec3::X * v),
                Body::at(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r).moving(-DVec3::X * v),
            ],
            dt,
        ),
    ));

    // Case 7 (counter-rotating pair with friction, e = 0.5).
    let (r, v, w) = (0.1, 0.2, 3.0);
    let h = Hertz::spheres(&al, r, &al, r);
    let dt = h.contact_time(2.0 * v) / 1000.0;
    let gap = 3.37 * 2.0 * v * dt;
    cases.push((
        "counter-rotating Al",
        sphere_pair(
            &al,
            &al,
            interaction(0.5, 0.4, 0.0),
            [
                Body::at(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r)
                    .moving(DVec3::X * v)
                    .spinning(DVec3::Z * w),
                Body::at(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r)
                    .moving(-DVec3::X * v)
                    .spinning(-DVec3::Z * w),
            ],
            dt,
        ),
    ));

    // An oblique, off-centre impact of unequal spheres of different materials, both spinning about
    // skew axes, with sliding and rolling friction: every force and torque term is active.
    let (ra, rb) = (0.004, 0.0025);
    let h = Hertz::spheres(&glass(), ra, &steel, rb);
    let dir = DVec3::new(1.0, 0.45, -0.3).normalize();
    let va = DVec3::new(1.5, 0.2, 0.1);
    let vb = DVec3::new(-1.0, 0.4, -0.2);
    let v_n = (va - vb).dot(dir);
    let dt = h.contact_time(v_n) / 1000.0;
    // Start so that the centres would be r_a + r_b apart along `dir` a few steps later.
    let t_hit = 5.3 * dt;
    let xb = DVec3::new(0.01, 0.02, -0.01);
    let xa = xb - dir * (ra + rb) - (va - vb) * t_hit;
    cases.push((
        "oblique glass–steel",
        sphere_pair(
            &glass(),
            &steel,
            interaction(0.6, 0.3, 0.05),
            [
                Body::at(xa, ra)
                    .moving(va)
                    .spinning(DVec3::new(40.0, -120.0, 75.0)),
                Body::at(xb, rb)
                    .moving(vb)
                    .spinning(DVec3::new(-300.0, 20.0, 160.0)),
            ],
            dt,
        ),
    ));

    for (name, scene) in cases {
        let (dp, dl, spin_change) = momentum_drift(scene);
        println!(
            "{name}: relative drift of linear momentum {dp:.2e}, angular momentum {dl:.2e}; spin change {spin_change:.2e}"
        );
        if name.starts_with("oblique") {
            // Friction and rolling resistance must have acted, or the case tests nothing new.
            assert!(
                spin_change > 1e-2,
                "{name}: the spins hardly changed ({spin_change:e})"
            );
        }
        assert!(
            dp < ROUND_OFF,
            "{name}: linear momentum drifted by {dp:e} (relative)"
        );
        assert!(
            dl < ROUND_OFF,
            "{name}: angular momentum drifted by {dl:e} (relative)"
        );
    }
}

/// Relative errors of δ_max, F_max and t_c against the formulas, at Δt = t_c/steps.
fn hertz_errors(steps: f64, on_plane: bool) -> [f64; 3] {
    let (h, got, v): (Hertz, Impact, f64) = if on_plane {
        // Case 2, Al alloy onto a rigid plane at 0.2 m/s.
        let mat = material("Al alloy", 2699.0, 70e9, 0.30);
        let (r, v) = (0.1, 0.2);
        let h = Hertz::sphere_wall(&mat, r, &rigid("rigid plane"));
        let dt = h.contact_time(v) / steps;
        let body = Body::at(DVec3::new(0.0, 0.0, r + 3.37 * v * dt), r).moving(-DVec3::Z * v);
        let mut scene = sphere_on_plate(
            &mat,
            &rigid("rigid plane"),
            interaction(1.0, 0.0, 0.0),
            body,
            DVec3::Z,
            dt,
        );
        let w = WallId(0);
        let got = run_impact(
            &backend(),
            &mut scene,
            plate_overlap(A, w),
            plate_normal_force(w),
            |_| {},
            100_000,
        )
        .expect("impact runs");
        (h, got, v)
    } else {
        // Case 1, glass spheres head-on at ±10 m/s.
        let (r, v) = (0.01, 10.0);
        let h = Hertz::spheres(&glass(), r, &glass(), r);
        let dt = h.contact_time(2.0 * v) / steps;
        let gap = 3.37 * 2.0 * v * dt;
        let mut scene = sphere_pair(
            &glass(),
            &glass(),
            interaction(1.0, 0.0, 0.0),
            [
                Body::at(DVec3::new(-r - 0.5 * gap, 0.0, 0.0), r).moving(DVec3::X * v),
                Body::at(DVec3::new(r + 0.5 * gap, 0.0, 0.0), r).moving(-DVec3::X * v),
            ],
            dt,
        );
        let got = run_impact(
            &backend(),
            &mut scene,
            pair_overlap(A, B),
            particle_force(B),
            |_| {},
            100_000,
        )
        .expect("impact runs");
        (h, got, 2.0 * v)
    };
    [
        rel_err(got.max_overlap, h.max_overlap(v)),
        rel_err(got.max_force, h.max_force(v)),
        rel_err(got.duration(), h.contact_time(v)),
    ]
}

#[test]
fn halving_dt_reduces_hertz_errors_fourfold() {
    // Leap-frog is second order: with e = 1 no force depends on the (half-step) velocity, so the
    // global error of positions and velocities falls as Δt². The probe removes the other error
    // sources: the peaks are refined by a parabola through the three largest samples (sampling
    // error O(Δt³)), the contact start is the zero of the exact free-flight line, and the end is
    // the zero of the free rebound line extrapolated back from after separation. What is left is the
    // integration error, so halving Δt must divide each error by about 2² = 4. The band 3–5 allows
    // for the non-smooth entry into contact (the force ∝ δ^{3/2} has no bounded second derivative
    // at δ = 0), which adds a higher-order, phase-dependent term; the contact starts 3.37 steps
    // after t = 0 at every resolution, so that phase is the same throughout.
    // Time steps: t_c/50, t_c/100, t_c/200 (errors of 1e-4 … 1e-5, far above round-off).
    for (name, on_plane) in [("case 1 glass pair", false), ("case 2 Al onto plane", true)] {
        let errs: Vec<[f64; 3]> = [50.0, 100.0, 200.0]
            .iter()
            .map(|&n| hertz_errors(n, on_plane))
            .collect();
        for (k, what) in ["δ_max", "F_max", "t_c"].iter().enumerate() {
            let e: Vec<f64> = errs.iter().map(|x| x[k]).collect();
            let ratios = [e[0] / e[1], e[1] / e[2]];
            println!(
                "{name}: {what} errors at t_c/50, /100, /200: {:.3e}, {:.3e}, {:.3e}; ratios {:.3}, {:.3}",
                e[0], e[1], e[2], ratios[0], ratios[1]
            );
            assert!(
                e[2] > 1e-9,
                "{name}: {what} error {} too small to show an order",
                e[2]
            );
            for q in ratios {
                assert!(
                    (3.0..=5.0).contains(&q),
                    "{name}: halving Δt divided the {what} error by {q}, not ≈ 4"
                );
            }
        }
    }
}
