//! The validation.md cases marked "GPU too", on the GPU backend: Chung & Ooi tests 1–4 and 7,
//! and the two-particle bond cases (linear loads and breakage).
//! Each case is checked against its closed form with the gates of validation.md (the same as on
//! the CPU: f32 arithmetic is far inside them), and against the CPU backend running the same
//! scene, which measures what f32 costs.
//!
//! The impacts run at Δt = t_c/1000 (t_c: the undamped Hertz contact time of the approach speed),
//! with no gravity.
//!
//! Gates of the CPU comparison. An overlap is a difference of lengths of the size of the radii,
//! r_i + r_j − |x_j − x_i|, so in f32 it carries an absolute error of a few ulp of R = r_i + r_j
//! (the radius itself is rounded to f32): a relative error of about 4ε₃₂·R/δ_max, with
//! ε₃₂ = 2⁻²⁴. That is 2e-5 for the glass spheres of case 1 and 5e-4 for the 0.1 m sphere of
//! case 2, whose peak overlap is only 5e-4 of its radius. On top, a thousand steps of f32
//! velocity updates add ~1e-5. So δ_max, F_max and the rebound speed agree within
//! 1e-5 + 4ε₃₂·R/δ_max, the contact duration within one step. The oblique impacts (case 4) add
//! the f32 tangential spring, rounded by up to ε₃₂ of itself in each of ~1000 steps: even adding
//! up linearly that stays below 1000ε₃₂ = 6e-5, the gate of case 4.

#[path = "bond_pair/mod.rs"]
mod bond_pair;
mod gpu_support;

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::gpu::GpuBackend;
use dembpm_solver::scene::{Material, ParticleId, Scene, WallId};
use dembpm_solver::DVec3;
use dembpm_tests::hertz::{rel_err, Hertz};
use dembpm_tests::impact::{
    interaction, material, pair_overlap, particle_force, plate_normal_force, plate_overlap, rigid,
    run_impact, run_impact_with, sphere_on_plate, sphere_pair, Body, Impact,
};

const HERTZ_GATE: f64 = 5e-3;
const RESTITUTION_GATE: f64 = 1e-3;
/// ε₃₂ = 2⁻²⁴, the unit round-off of f32.
const EPS32: f64 = 5.960_464_477_539_063e-8;
/// GPU against CPU: outcomes of oblique impacts (tangential springs in f32).
const OBLIQUE_AGREEMENT_GATE: f64 = 1000.0 * EPS32;
const STEPS_PER_CONTACT: f64 = 1000.0;
/// Initial gap in steps of relative travel.
const LEAD_STEPS: f64 = 3.37;
const A: ParticleId = ParticleId(0);
const B: ParticleId = ParticleId(1);
const PLATE: WallId = WallId(0);

fn cpu() -> CpuBackend {
    CpuBackend::new(Some(1)).expect("a one-thread pool")
}

/// Two equal spheres on the x axis meeting head-on at ±v, spinning with ±ω about z.
fn head_on(mat: &Material, r: f64, v: f64, spin: f64, e: f64, mu: f64) -> (Scene, Hertz) {
    let h = Hertz::spheres(mat, r, mat, r);
    let dt = h.contact_time(2.0 * v) / STEPS_PER_CONTACT;
    let half_gap = 0.5 * LEAD_STEPS * 2.0 * v * dt;
    let bodies = [
        Body::at(DVec3::new(-r - half_gap, 0.0, 0.0), r)
            .moving(DVec3::X * v)
            .spinning(DVec3::Z * spin),
        Body::at(DVec3::new(r + half_gap, 0.0, 0.0), r)
            .moving(-DVec3::X * v)
            .spinning(-DVec3::Z * spin),
    ];
    (sphere_pair(mat, mat, interaction(e, mu, 0.0), bodies, dt), h)
}

/// A sphere of radius r hitting the rigid plate z = 0 with velocity v (v.z < 0).
fn onto_plane(mat: &Material, r: f64, v: DVec3, e: f64, mu: f64) -> (Scene, Hertz) {
    let wall = rigid("rigid plane");
    let h = Hertz::sphere_wall(mat, r, &wall);
    let dt = h.contact_time(-v.z) / STEPS_PER_CONTACT;
    let body = Body::at(DVec3::new(0.0, 0.0, r + LEAD_STEPS * -v.z * dt), r).moving(v);
    (
        sphere_on_plate(mat, &wall, interaction(e, mu, 0.0), body, DVec3::Z, dt),
        h,
    )
}

fn gpu_pair_impact(gpu: &mut GpuBackend, scene: &mut Scene) -> Impact {
    run_impact_with(
        |s| gpu.advance(s, 1),
        scene,
        pair_overlap(A, B),
        particle_force(B),
        |_| {},
        20_000,
    )
    .expect("impact runs on the GPU")
}

fn cpu_pair_impact(scene: &mut Scene) -> Impact {
    run_impact(
        &cpu(),
        scene,
        pair_overlap(A, B),
        particle_force(B),
        |_| {},
        20_000,
    )
    .expect("impact runs")
}

fn gpu_plane_impact(gpu: &mut GpuBackend, scene: &mut Scene) -> Impact {
    run_impact_with(
        |s| gpu.advance(s, 1),
        scene,
        plate_overlap(A, PLATE),
        plate_normal_force(PLATE),
        |_| {},
        20_000,
    )
    .expect("impact runs on the GPU")
}

fn cpu_plane_impact(scene: &mut Scene) -> Impact {
    run_impact(
        &cpu(),
        scene,
        plate_overlap(A, PLATE),
        plate_normal_force(PLATE),
        |_| {},
        20_000,
    )
    .expect("impact runs")
}

/// Gate of the GPU–CPU agreement of an impact whose contact spans radii summing to `reach`.
fn agreement_gate(reach: f64, max_overlap: f64) -> f64 {
    1e-5 + 4.0 * EPS32 * reach / max_overlap
}

/// δ_max, F_max and t_c against the formulas (gate 0.5 %) and against the CPU's impact (gate
/// `agreement_gate`); returns the worst relative difference from the CPU.
fn check_impact(case: &str, gpu: &Impact, cpu: &Impact, h: &Hertz, v: f64, reach: f64) -> f64 {
    let want = [h.max_overlap(v), h.max_force(v), h.contact_time(v)];
    let got = [gpu.max_overlap, gpu.max_force, gpu.duration()];
    let cpu_got = [cpu.max_overlap, cpu.max_force, cpu.duration()];
    let mut worst: f64 = 0.0;
    for (k, name) in ["δ_max", "F_max", "t_c"].iter().enumerate() {
        let err = rel_err(got[k], want[k]);
        let vs_cpu = rel_err(got[k], cpu_got[k]);
        println!("{case}: {name} GPU {:.7e}, CPU {:.7e}, formula {:.7e}; GPU−formula {err:.2e}, GPU−CPU {vs_cpu:.2e}", got[k], cpu_got[k], want[k]);
        assert!(
            err < HERTZ_GATE,
            "{case}: {name} = {} differs from the Hertz value {} by {err:.2e}",
            got[k],
            want[k]
        );
        // The duration is interpolated on the step grid: it may differ by a fraction of a step.
        let gate = if k == 2 {
            gpu.dt / want[k]
        } else {
            agreement_gate(reach, want[0])
        };
        assert!(
            vs_cpu < gate,
            "{case}: {name} on the GPU differs from the CPU by {vs_cpu:.2e}"
        );
        if k < 2 {
            worst = worst.max(vs_cpu);
        }
    }
    worst
}

#[test]
fn case1_head_on_spheres_on_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("case1") else {
        return;
    };
    let (r, v) = (0.01, 10.0);
    let mut worst: f64 = 0.0;
    for mat in [
        material("glass", 2800.0, 48e9, 0.20),
        material("limestone", 2500.0, 20e9, 0.25),
    ] {
        let (scene, h) = head_on(&mat, r, v, 0.0, 1.0, 0.0);
        let (mut on_gpu, mut on_cpu) = (scene.clone(), scene);
        let g = gpu_pair_impact(&mut gpu, &mut on_gpu);
        let c = cpu_pair_impact(&mut on_cpu);
        let case = format!("case 1 {}", mat.name);
        worst = worst.max(check_impact(&case, &g, &c, &h, 2.0 * v, 2.0 * r));
        for (k, sign) in [(0, -1.0), (1, 1.0)] {
            let e = sign * g.velocity[k].x / v;
            let vs_cpu = rel_err(g.velocity[k].x, c.velocity[k].x);
            println!("{case}: rebound e of sphere {k} = {e:.8}, GPU−CPU {vs_cpu:.2e}");
            assert!((e - 1.0).abs() < 1e-4, "{case}: sphere {k} rebounds with e = {e}");
            assert!(vs_cpu < agreement_gate(2.0 * r, h.max_overlap(2.0 * v)));
            worst = worst.max(vs_cpu);
        }
    }
    println!("case 1: worst GPU−CPU relative difference {worst:.2e}");
}

#[test]
fn case2_sphere_onto_plane_on_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("case2") else {
        return;
    };
    let (r, v) = (0.1, 0.2);
    let mut worst: f64 = 0.0;
    for mat in [
        material("Al alloy", 2699.0, 70e9, 0.30),
        material("Mg alloy", 1800.0, 40e9, 0.35),
    ] {
        let (scene, h) = onto_plane(&mat, r, -DVec3::Z * v, 1.0, 0.0);
        let (mut on_gpu, mut on_cpu) = (scene.clone(), scene);
        let g = gpu_plane_impact(&mut gpu, &mut on_gpu);
        let c = cpu_plane_impact(&mut on_cpu);
        let case = format!("case 2 {}", mat.name);
        worst = worst.max(check_impact(&case, &g, &c, &h, v, r));
        let e = g.velocity[0].z / v;
        let vs_cpu = rel_err(g.velocity[0].z, c.velocity[0].z);
        println!("{case}: rebound e = {e:.8}, GPU−CPU {vs_cpu:.2e}");
        assert!((e - 1.0).abs() < 1e-4, "{case}: rebound e = {e}");
        assert!(vs_cpu < agreement_gate(r, h.max_overlap(v)));
        worst = worst.max(vs_cpu);
    }
    println!("case 2: worst GPU−CPU relative difference {worst:.2e}");
}

/// Steps that cover the lead, a whole (damped or undamped) contact and a few steps of free flight.
const IMPACT_STEPS: u64 = 1100;

/// Runs `scenes` as one GPU batch and each alone on the CPU, `IMPACT_STEPS` steps.
fn batch_on_both(gpu: &mut GpuBackend, scenes: &[Scene]) -> (Vec<Scene>, Vec<Scene>) {
    let mut on_gpu = scenes.to_vec();
    gpu.advance_batch(&mut on_gpu, IMPACT_STEPS)
        .expect("batch runs on the GPU");
    let mut on_cpu = scenes.to_vec();
    for s in on_cpu.iter_mut() {
        cpu().advance(s, IMPACT_STEPS).expect("runs on the CPU");
    }
    for s in on_gpu.iter().chain(&on_cpu) {
        assert_eq!(
            s.particles.force[0],
            DVec3::ZERO,
            "the impact is over after {IMPACT_STEPS} steps"
        );
    }
    (on_gpu, on_cpu)
}

#[test]
fn case3_restitution_batch_on_gpu() {
    // R = 2.5 mm onto a rigid plane at 3.9 m/s, e from 0.1 to 1, two materials: fourteen scenes
    // in one batch. The rebound e equals the input within 1e-3.
    let Some(mut gpu) = gpu_support::gpu_backend("case3") else {
        return;
    };
    let (r, v) = (2.5e-3, 3.9);
    let mut scenes = Vec::new();
    let mut inputs = Vec::new();
    for mat in [
        material("aluminium oxide", 4000.0, 380e9, 0.23),
        material("cast iron", 7000.0, 100e9, 0.25),
    ] {
        for e in [0.1, 0.2, 0.4, 0.6, 0.8, 0.95, 1.0] {
            let (scene, h) = onto_plane(&mat, r, -DVec3::Z * v, e, 0.0);
            scenes.push(scene);
            inputs.push((mat.name.clone(), e, h.max_overlap(v)));
        }
    }
    let (on_gpu, on_cpu) = batch_on_both(&mut gpu, &scenes);
    let (mut worst_e, mut worst_cpu): (f64, f64) = (0.0, 0.0);
    for (k, (name, e, d_max)) in inputs.iter().enumerate() {
        let got = on_gpu[k].particles.velocity[0];
        let measured = got.z / v;
        let vs_cpu = rel_err(got.z, on_cpu[k].particles.velocity[0].z);
        println!("case 3 {name}: input e = {e}, GPU e = {measured:.6}, GPU−CPU {vs_cpu:.2e}");
        assert!(
            (measured - e).abs() < RESTITUTION_GATE,
            "case 3 {name}: input e = {e}, rebound e = {measured}"
        );
        assert!(
            vs_cpu < agreement_gate(r, *d_max),
            "case 3 {name} e = {e}: GPU−CPU {vs_cpu:.2e}"
        );
        assert_eq!(on_gpu[k].particles.angular_velocity[0], DVec3::ZERO);
        assert_eq!(got.x, 0.0);
        worst_e = worst_e.max((measured - e).abs());
        worst_cpu = worst_cpu.max(vs_cpu);
    }
    println!("case 3: worst |e − e_input| = {worst_e:.2e}, worst GPU−CPU {worst_cpu:.2e}");
}

const MU4: f64 = 0.092;
const E4: f64 = 0.98;
const R4: f64 = 2.5e-3;
const V4: f64 = 3.9;

/// e_t, ω' about t̂ × n̂, recoil angle θ' of the contact point and e_n after an oblique impact.
fn oblique(scene: &Scene, theta: f64) -> [f64; 4] {
    let v0 = DVec3::new(V4 * theta.sin(), 0.0, -V4 * theta.cos());
    let (v1, w1) = (scene.particles.velocity[0], scene.particles.angular_velocity[0]);
    let v_cp = v1 + w1.cross(-R4 * DVec3::Z);
    [
        v1.x / v0.x,
        w1.dot(DVec3::X.cross(DVec3::Z)),
        v_cp.x.atan2(v1.z),
        v1.z / -v0.z,
    ]
}

#[test]
fn case4_oblique_impacts_batch_on_gpu() {
    // Al oxide sphere at 3.9 m/s, θ from the normal, e = 0.98, μ = 0.092, one batch of all angles.
    // θ ≥ 35° is gross sliding, where rigid-body theory is exact (derivation in chung_ooi.rs):
    // e_t = 1 − μ(1+e)cot θ, ω' = −(5/2)μ(1+e)v cos θ/R, tan θ' = (tan θ − 3.5μ(1+e))/e; gates
    // 0.5 % and 0.2°. Below, the Mindlin spring decides; there the GPU is compared with the CPU.
    let Some(mut gpu) = gpu_support::gpu_backend("case4") else {
        return;
    };
    let angles = [10.0, 20.0, 30.0, 35.0, 40.0, 50.0, 60.0, 70.0, 80.0, 85.0];
    let alumina = material("aluminium oxide", 4000.0, 380e9, 0.23);
    let scenes: Vec<Scene> = angles
        .iter()
        .map(|deg: &f64| {
            let th = deg.to_radians();
            onto_plane(
                &alumina,
                R4,
                DVec3::new(V4 * th.sin(), 0.0, -V4 * th.cos()),
                E4,
                MU4,
            )
            .0
        })
        .collect();
    let (on_gpu, on_cpu) = batch_on_both(&mut gpu, &scenes);
    let k = MU4 * (1.0 + E4);
    let mut worst: f64 = 0.0;
    for (i, deg) in angles.iter().enumerate() {
        let th = deg.to_radians();
        let g = oblique(&on_gpu[i], th);
        let c = oblique(&on_cpu[i], th);
        let vs_cpu = [
            rel_err(g[0], c[0]),
            rel_err(g[1], c[1]),
            (g[2] - c[2]).abs(),
            rel_err(g[3], c[3]),
        ];
        println!(
            "case 4 θ = {deg}°: GPU e_t {:.5}, ω' {:.2} rad/s, θ' {:.3}°, e_n {:.5}; GPU−CPU {:.1e}",
            g[0],
            g[1],
            g[2].to_degrees(),
            g[3],
            vs_cpu.iter().cloned().fold(0.0, f64::max)
        );
        assert!(
            vs_cpu.iter().all(|&d| d < OBLIQUE_AGREEMENT_GATE),
            "θ = {deg}°: GPU−CPU {vs_cpu:?}"
        );
        worst = vs_cpu.iter().cloned().fold(worst, f64::max);
        if *deg >= 35.0 {
            let e_t = 1.0 - k / th.tan();
            let omega = -2.5 * k * V4 * th.cos() / R4;
            let recoil = ((th.tan() - 3.5 * k) / E4).atan();
            assert!(
                rel_err(g[0], e_t) < 5e-3,
                "θ = {deg}°: e_t = {}, theory {e_t}",
                g[0]
            );
            assert!(
                rel_err(g[1], omega) < 5e-3,
                "θ = {deg}°: ω' = {}, theory {omega}",
                g[1]
            );
            assert!(
                (g[2] - recoil).abs().to_degrees() < 0.2,
                "θ = {deg}°: θ' = {}°",
                g[2].to_degrees()
            );
            assert!((g[3] - E4).abs() < RESTITUTION_GATE, "θ = {deg}°: e_n = {}", g[3]);
        }
    }
    println!("case 4: worst GPU−CPU difference {worst:.2e}");
}

#[test]
fn case7_counter_rotating_pair_on_gpu() {
    // Two Al spheres R = 0.1 m at ±0.2 m/s spinning ±ω₀ about z: the contact-point velocities are
    // equal, so no tangential force arises. In f32 the cancellation is exact too (the two lever
    // arms and spins are equal and opposite bit for bit); the gate is f32 round-off, 1e-6.
    let Some(mut gpu) = gpu_support::gpu_backend("case7") else {
        return;
    };
    let mat = material("Al alloy", 2700.0, 70e9, 0.33);
    let (r, v, w0, e, mu) = (0.1, 0.2, 3.0, 0.5, 0.4);
    let (scene, h) = head_on(&mat, r, v, w0, e, mu);
    let (mut on_gpu, mut on_cpu) = (scene.clone(), scene);
    let scale = v + w0 * r;
    let (mut worst_vt, mut worst_spin): (f64, f64) = (0.0, 0.0);
    let got = run_impact_with(
        |s| gpu.advance(s, 1),
        &mut on_gpu,
        pair_overlap(A, B),
        particle_force(B),
        |s| {
            let p = &s.particles;
            for (k, sign) in [(0, 1.0), (1, -1.0)] {
                worst_spin = worst_spin.max((p.angular_velocity[k] - sign * w0 * DVec3::Z).length() / w0);
                worst_vt = worst_vt.max(p.velocity[k].y.abs().max(p.velocity[k].z.abs()) / scale);
            }
        },
        20_000,
    )
    .expect("impact runs on the GPU");
    let cpu_got = cpu_pair_impact(&mut on_cpu);
    let rebound = got.velocity[1].x / v;
    let vs_cpu = rel_err(got.velocity[1].x, cpu_got.velocity[1].x);
    println!("case 7: worst |v_t|/(v+ω₀R) = {worst_vt:.2e}, spin change {worst_spin:.2e}, rebound e {rebound:.6}, GPU−CPU {vs_cpu:.2e}");
    assert!(
        worst_vt <= 1e-6 && worst_spin <= 1e-6,
        "tangential motion appeared"
    );
    assert!((rebound - e).abs() < RESTITUTION_GATE, "rebound e = {rebound}");
    assert!(
        vs_cpu < agreement_gate(2.0 * r, h.max_overlap(2.0 * v)),
        "GPU−CPU {vs_cpu:.2e}"
    );
    assert!(
        rel_err(got.velocity[0].x, -got.velocity[1].x) < 1e-7,
        "momentum: {:?}",
        got.velocity
    );
}

// ---------------------------------------------------------------------------------------------
// Bonds (validation.md "Bonds"): the set-ups of bonds_linear.rs and bonds_breakage.rs, run on the
// GPU and on the CPU. Δt = 1e-8 s; the linear cases run 101 steps, so the bond has seen 100
// increments. Gate 1e-4 relative against the closed forms (validation.md), and the same against
// the CPU; the strain comes from exact integer squares of the grid positions (bond.wgsl), the
// increments of the springs in f32.

const BOND_DT: f64 = 1e-8;
const BOND_STEPS: u64 = 101;
const BOND_GATE: f64 = 1e-4;

/// A linear case: q moves at `v` (set-up axes) and p, q turn at ∓`w`/2.
struct BondCase {
    name: &'static str,
    v: DVec3,
    w: DVec3,
    /// Expected (force on q, torque on q, torque on p) for the frame-free set-up.
    expect: fn(&bond_pair::Closed) -> (DVec3, DVec3, DVec3),
    /// Scale of the loads the errors are measured on.
    scale: fn(&bond_pair::Closed) -> f64,
}

fn loaded_time() -> f64 {
    (BOND_STEPS - 1) as f64 * BOND_DT
}

fn bond_cases() -> Vec<BondCase> {
    let t = loaded_time();
    let (du, theta) = (2e-6, 1e-3);
    vec![
        BondCase {
            name: "tension",
            v: DVec3::X * du / t,
            w: DVec3::ZERO,
            expect: |c| (-c.k_n * 2e-6 * DVec3::X, DVec3::ZERO, DVec3::ZERO),
            scale: |c| c.k_n * 2e-6,
        },
        BondCase {
            name: "compression",
            v: -DVec3::X * du / t,
            w: DVec3::ZERO,
            expect: |c| (c.k_n * 2e-6 * DVec3::X, DVec3::ZERO, DVec3::ZERO),
            scale: |c| c.k_n * 2e-6,
        },
        BondCase {
            name: "bending",
            v: DVec3::ZERO,
            w: DVec3::Z * theta / t,
            expect: |c| {
                (
                    DVec3::ZERO,
                    -c.k_bend * 1e-3 * DVec3::Z,
                    c.k_bend * 1e-3 * DVec3::Z,
                )
            },
            scale: |c| c.k_bend * 1e-3 / bond_pair::L0,
        },
        BondCase {
            name: "torsion",
            v: DVec3::ZERO,
            w: DVec3::X * theta / t,
            expect: |c| (DVec3::ZERO, -c.k_tor * 1e-3 * DVec3::X, c.k_tor * 1e-3 * DVec3::X),
            scale: |c| c.k_tor * 1e-3 / bond_pair::L0,
        },
    ]
}

fn gpu_advance(gpu: &mut GpuBackend, pair: &mut bond_pair::Pair, steps: u64) {
    gpu.advance(&mut pair.scene, steps)
        .expect("bond pair advances on the GPU");
}

#[test]
fn linear_bond_loads_on_gpu() {
    let Some(mut gpu) = gpu_support::gpu_backend("linear bonds") else {
        return;
    };
    let c = bond_pair::closed();
    let mut worst: f64 = 0.0;
    let mut worst_cpu: f64 = 0.0;
    for case in bond_cases() {
        for frame in bond_pair::Frame::all() {
            let mut runs = Vec::new();
            for on_gpu in [true, false] {
                let mut s = bond_pair::pair(bond_pair::UNBREAKABLE, 0.0, frame, BOND_DT);
                let (p, q) = (s.p, s.q);
                s.prescribe(p, DVec3::ZERO, -0.5 * case.w);
                s.prescribe(q, case.v, 0.5 * case.w);
                if on_gpu {
                    gpu_advance(&mut gpu, &mut s, BOND_STEPS);
                } else {
                    s.advance(BOND_STEPS);
                }
                let (f_q, t_q) = s.load_on(q);
                let (_, t_p) = s.load_on(p);
                runs.push((f_q, t_q, t_p));
            }
            let (want_f, want_tq, want_tp) = (case.expect)(&c);
            let scale = (case.scale)(&c);
            let g = runs[0];
            let err = [
                (g.0 - want_f).length() / scale,
                (g.1 - want_tq).length() / (scale * bond_pair::L0),
                (g.2 - want_tp).length() / (scale * bond_pair::L0),
            ];
            let e = err.iter().cloned().fold(0.0, f64::max);
            let h = runs[1];
            let vs_cpu = [
                (g.0 - h.0).length() / scale,
                (g.1 - h.1).length() / (scale * bond_pair::L0),
                (g.2 - h.2).length() / (scale * bond_pair::L0),
            ]
            .iter()
            .cloned()
            .fold(0.0, f64::max);
            println!(
                "{} (rotated {}, swapped {}): error {e:.2e}, GPU−CPU {vs_cpu:.2e}",
                case.name,
                frame.rotation != glam::DQuat::IDENTITY,
                frame.swap
            );
            assert!(
                e < BOND_GATE,
                "{}: loads on the GPU {g:?}, expected ({want_f:?}, {want_tq:?}, {want_tp:?})",
                case.name
            );
            assert!(vs_cpu < BOND_GATE, "{}: GPU {g:?}, CPU {h:?}", case.name);
            worst = worst.max(e);
            worst_cpu = worst_cpu.max(vs_cpu);
        }
    }
    println!("linear bonds: worst relative error {worst:.2e}, worst GPU−CPU {worst_cpu:.2e}");
}

#[test]
fn shear_bond_load_on_gpu() {
    // q moves sideways by δ = 1e-5 L: F_t = k_t δ on the GPU as on the CPU (the closed form and its
    // geometric split are checked in bonds_linear.rs; here the two backends are compared).
    let Some(mut gpu) = gpu_support::gpu_backend("shear bond") else {
        return;
    };
    let c = bond_pair::closed();
    let delta = 2e-8;
    let mut worst: f64 = 0.0;
    for frame in bond_pair::Frame::all() {
        let mut loads = Vec::new();
        for on_gpu in [true, false] {
            let mut s = bond_pair::pair(bond_pair::UNBREAKABLE, 0.0, frame, BOND_DT);
            let (p, q) = (s.p, s.q);
            s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
            s.prescribe(q, DVec3::new(0.0, delta / loaded_time(), 0.0), DVec3::ZERO);
            if on_gpu {
                gpu_advance(&mut gpu, &mut s, BOND_STEPS);
            } else {
                s.advance(BOND_STEPS);
            }
            loads.push(s.load_on(q));
        }
        let f_t = c.k_t * delta;
        let shear = loads[0].0.y.abs();
        let e = rel_err(shear, f_t);
        let vs_cpu = (loads[0].0 - loads[1].0).length() / f_t;
        let couple = (loads[0].1.z - f_t * bond_pair::L0 / 2.0).abs() / (f_t * bond_pair::L0 / 2.0);
        println!("shear (rotated {}, swapped {}): |F_t| error {e:.2e}, couple error {couple:.2e}, GPU−CPU {vs_cpu:.2e}", frame.rotation != glam::DQuat::IDENTITY, frame.swap);
        assert!(e < BOND_GATE && couple < BOND_GATE && vs_cpu < BOND_GATE);
        worst = worst.max(e).max(vs_cpu).max(couple);
    }
    println!("shear bond: worst {worst:.2e}");
}

/// Ramps the pair (q moving at `v`, the particles turning at ∓`w`/2) for `steps` steps on the
/// GPU, one advance per step when `every_step` (to follow the events), and on the CPU likewise.
/// Returns the two pairs and, per step, (normal force on q, event count) of each.
fn ramp_on_both(
    gpu: &mut GpuBackend,
    law: dembpm_solver::scene::BondLaw,
    seed: u64,
    v: DVec3,
    w: DVec3,
    steps: u64,
) -> ([bond_pair::Pair; 2], [Vec<(f64, u32)>; 2]) {
    let make = || {
        let mut s = bond_pair::pair(law, 0.0, bond_pair::Frame::PLAIN, BOND_DT);
        s.scene.options.seed = seed;
        let (p, q) = (s.p, s.q);
        s.prescribe(p, DVec3::ZERO, -0.5 * w);
        s.prescribe(q, v, 0.5 * w);
        s
    };
    let (mut g, mut c) = (make(), make());
    let (mut hg, mut hc) = (Vec::new(), Vec::new());
    let cpu = cpu();
    for _ in 0..steps {
        gpu_advance(gpu, &mut g, 1);
        cpu.advance(&mut c.scene, 1).expect("runs on the CPU");
        hg.push((-g.load_on(g.q).0.x, g.scene.bonds.events[0]));
        hc.push((-c.load_on(c.q).0.x, c.scene.bonds.events[0]));
    }
    ([g, c], [hg, hc])
}

#[test]
fn elastic_bond_breaks_in_the_same_step_on_gpu() {
    // Each mode ramped alone to its strength (the ramps of bonds_breakage.rs: the limit falls 0.37
    // of a step past a step, far more than f32 moves it): the same step, mode and ratio.
    use dembpm_solver::scene::{BondLaw, ElasticLimits};
    let Some(mut gpu) = gpu_support::gpu_backend("bond breakage") else {
        return;
    };
    let c = bond_pair::closed();
    let (sigma, tau) = (5e6, 3e6);
    let law = BondLaw::Elastic(ElasticLimits {
        tensile_strength: sigma,
        shear_strength: tau,
    });
    let per = 1000.37 * BOND_DT;
    let r = 0.5 * bond_pair::D_B;
    let ramps = [
        ("tension", DVec3::X * sigma * c.area / c.k_n / per, DVec3::ZERO),
        (
            "bending",
            DVec3::ZERO,
            DVec3::Z * sigma * c.inertia / r / c.k_bend / per,
        ),
        ("shear", DVec3::Y * tau * c.area / c.k_t / per, DVec3::ZERO),
        (
            "torsion",
            DVec3::ZERO,
            DVec3::X * tau * c.polar / r / c.k_tor / per,
        ),
    ];
    for (name, v, w) in ramps {
        let mut runs = Vec::new();
        for on_gpu in [true, false] {
            let mut s = bond_pair::pair(law, 0.0, bond_pair::Frame::PLAIN, BOND_DT);
            let (p, q) = (s.p, s.q);
            s.prescribe(p, DVec3::ZERO, -0.5 * w);
            s.prescribe(q, v, 0.5 * w);
            if on_gpu {
                gpu_advance(&mut gpu, &mut s, 1005);
            } else {
                s.advance(1005);
            }
            assert_eq!(s.scene.bonds.breaks.len(), 1, "{name}: one break");
            runs.push(s.scene.bonds.breaks[0].clone());
        }
        let (g, h) = (&runs[0], &runs[1]);
        println!(
            "{name}: GPU broke at step {} ({:?}, ratio {:.6}), CPU at step {} ({:?}, ratio {:.6})",
            g.step, g.mode, g.ratio, h.step, h.mode, h.ratio
        );
        assert_eq!(
            (g.step, g.mode, g.bond, g.a, g.b),
            (h.step, h.mode, h.bond, h.a, h.b),
            "{name}"
        );
        assert_eq!(g.time, h.time);
        assert!(rel_err(g.ratio, h.ratio) < BOND_GATE, "{name}: ratio");
        let mid = (DVec3::from_array(g.midpoint) - DVec3::from_array(h.midpoint)).length();
        assert!(mid < 1e-9 * bond_pair::L0, "{name}: midpoint off by {mid:e} m");
    }
}

#[test]
fn microcracks_match_the_cpu_on_gpu() {
    // The micro-cracking tension ramp of bonds_breakage.rs: the same seed must give the same
    // cracks in the same steps on both backends (U is drawn bit for bit alike; a crack decision
    // could differ only within f32 round-off of the yield stress, ~1 Pa against 5 kPa per step),
    // the same break, and the released energy within the bond gate.
    use dembpm_solver::scene::{BondLaw, CrackLimits};
    let Some(mut gpu) = gpu_support::gpu_backend("micro-cracks") else {
        return;
    };
    let law = BondLaw::Microcracking(CrackLimits {
        yield_stress: 0.5e6,
        compression_ratio: 1.0,
        shear_yield_stress: f64::INFINITY,
        weakening: 0.9,
        breakage_strain: 5e-3,
        plastic_fraction: 0.0,
    });
    let ramp = 1.0037e-8;
    let steps = (5e-3 * bond_pair::L0 / ramp) as u64 + 3;
    let (pairs, hist) = ramp_on_both(&mut gpu, law, 1234, DVec3::X * ramp / BOND_DT, DVec3::ZERO, steps);
    let c = bond_pair::closed();
    let scale = 0.5e6 * c.area;
    let mut worst: f64 = 0.0;
    for (k, (g, h)) in hist[0].iter().zip(&hist[1]).enumerate() {
        assert_eq!(
            g.1, h.1,
            "step {k}: {} cracks on the GPU, {} on the CPU",
            g.1, h.1
        );
        worst = worst.max((g.0 - h.0).abs() / scale);
    }
    let (bg, bc) = (&pairs[0].scene.bonds, &pairs[1].scene.bonds);
    println!(
        "micro-cracks: GPU {} ({:.6e} J), CPU {} ({:.6e} J); worst force difference {worst:.2e} of Y·A; breaks at steps {:?} / {:?}",
        bg.microcracks,
        bg.microcrack_energy,
        bc.microcracks,
        bc.microcrack_energy,
        bg.breaks.iter().map(|b| b.step).collect::<Vec<_>>(),
        bc.breaks.iter().map(|b| b.step).collect::<Vec<_>>()
    );
    assert!(bc.microcracks > 10);
    assert_eq!(bg.microcracks, bc.microcracks);
    assert!(worst < BOND_GATE);
    assert!(rel_err(bg.microcrack_energy, bc.microcrack_energy) < BOND_GATE);
    assert_eq!(bg.breaks.len(), 1);
    assert_eq!(
        (bg.breaks[0].step, bg.breaks[0].mode),
        (bc.breaks[0].step, bc.breaks[0].mode)
    );
}
