//! Conservation by a free bonded pair (validation.md "Bonds", physics.md §3–4): an undamped
//! elastic bond neither creates nor destroys energy, and no bond ever changes the total linear or
//! angular momentum; the damping switch removes energy at the rate its damping ratio sets.

mod bond_pair;

use bond_pair::*;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::counter_rng::uniform;
use dembpm_solver::scene::Scene;
use glam::DVec3;

/// Elastic energy of bond 0 from the state of its last step:
/// F_n²/(2k_n) + k_t|ξ|²/2 + |M_tor|²/(2k_tor) + |M_bend|²/(2k_bend), with the solver's own
/// stored normal force (tension positive along the stored axis) and springs.
fn bond_energy(scene: &Scene) -> f64 {
    let c = closed();
    let b = &scene.bonds;
    let f_n = b.force_on_a[0].dot(b.axis[0]);
    0.5 * (f_n * f_n / c.k_n
        + c.k_t * b.shear[0].length_squared()
        + b.torsion[0].length_squared() / c.k_tor
        + b.bending[0].length_squared() / c.k_bend)
}

/// Kinetic energy across a step, Σ ½m v⁻·v⁺ + ½I ω⁻·ω⁺ with the half-step velocities before
/// and after it: for a linear system under leap-frog this plus the potential energy at the step's
/// positions is exactly conserved, so what remains measures the bond law itself.
fn kinetic_across(scene: &Scene, v_before: &[DVec3], w_before: &[DVec3]) -> f64 {
    let p = &scene.particles;
    (0..p.len())
        .map(|i| {
            0.5 * p.mass[i] * v_before[i].dot(p.velocity[i])
                + 0.5 * p.inertia[i] * w_before[i].dot(p.angular_velocity[i])
        })
        .sum()
}

/// An undamped free pair with a relative velocity in every direction, relative spins about every axis, and
/// the rigid motion `tumble` (angular velocity of the whole pair about its centre) on top.
fn free_pair(dt: f64, tumble: DVec3) -> Pair {
    let mut s = pair(UNBREAKABLE, 0.0, Frame::PLAIN, dt);
    let p = &mut s.scene.particles;
    let centre = DVec3::new(0.5 * L0, 0.0, 0.0);
    let rigid = |x: DVec3| DVec3::new(0.01, -0.02, 0.03) + tumble.cross(x - centre);
    p.velocity[0] = rigid(p.position[0]) + DVec3::new(-0.02, 0.03, -0.01);
    p.velocity[1] = rigid(p.position[1]) + DVec3::new(0.02, -0.03, 0.01);
    p.angular_velocity[0] = tumble + DVec3::new(200.0, 100.0, -300.0);
    p.angular_velocity[1] = tumble + DVec3::new(-100.0, 300.0, 200.0);
    s
}

/// Runs `steps` steps and returns the energy (kinetic across each step plus the bond's elastic
/// energy at its positions) after each step but the first.
fn energy_history(s: &mut Pair, steps: usize) -> Vec<f64> {
    let backend = CpuBackend::new(Some(1)).unwrap();
    backend.advance(&mut s.scene, 1).unwrap();
    (0..steps)
        .map(|_| {
            let (v, w) = (
                s.scene.particles.velocity.clone(),
                s.scene.particles.angular_velocity.clone(),
            );
            backend.advance(&mut s.scene, 1).unwrap();
            kinetic_across(&s.scene, &v, &w) + bond_energy(&s.scene)
        })
        .collect()
}

/// Largest deviation of the energy from its first value over 2e-4 s (about 50 periods of the
/// axial mode, T = 2π√(m/(2k_n)) ≈ 4.1 µs), relative to that value.
fn energy_deviation(dt: f64, tumble: DVec3) -> f64 {
    let mut s = free_pair(dt, tumble);
    let h = energy_history(&mut s, (2e-4 / dt) as usize);
    h.iter().map(|e| (e - h[0]).abs()).fold(0.0, f64::max) / h[0]
}

/// Δt = 2e-9 s: ω_max Δt ≈ 0.006 for the stiffest mode (shear with a common rotation of both
/// particles, ω² = k_t(1/m* + L²/(2I)), ω ≈ 3.2e6 rad/s), 1/90 of the advisor's default step.
/// For a linear system leap-frog conserves the energy measured here exactly; what remains comes
/// from the rotating bond frame and is second order in Δt. Measured: 8.6e-11 (at rest) and 7.2e-11
/// (tumbling, relative to a total dominated by the tumble); gate 1e-8. The gate also separates the
/// time-centred increments from increments split about the current axis, whose first-order error
/// drifts by 1.4e-7 here.
#[test]
fn undamped_elastic_pair_conserves_energy() {
    for tumble in [DVec3::ZERO, DVec3::new(0.0, 1500.0, 2000.0)] {
        let dev = energy_deviation(2e-9, tumble);
        assert!(dev < 1e-8, "tumble {tumble:?}: energy deviates by {dev:.3e}");
    }
}

/// Halving Δt cuts the energy error about fourfold (measured 3.4×): the bond scheme is second
/// order like the integrator.
#[test]
fn energy_error_is_second_order_in_dt() {
    let coarse = energy_deviation(4e-9, DVec3::ZERO);
    let fine = energy_deviation(2e-9, DVec3::ZERO);
    assert!(
        coarse / fine > 3.0,
        "halving Δt reduced the error only {:.2}×",
        coarse / fine
    );
}

/// A pseudo-random vector with components uniform in (−scale, scale).
fn random_vec(seed: u64, stream: u32, scale: f64) -> DVec3 {
    let u = |c: u32| scale * (2.0 * uniform(seed, stream, c) - 1.0);
    DVec3::new(u(0), u(1), u(2))
}

/// Linear and angular momentum (about the scene origin, away from the pair) of a free pair with
/// random velocities and spins stay constant to round-off, with and without damping. Bond forces
/// are equal and opposite and the shear couple cancels their moment, so under leap-frog
/// Σ x × m v + I ω is conserved exactly in exact arithmetic. Δt = 2e-9 s, 20 000 steps; gate 1e-12
/// of the momentum scales Σ m|v| and Σ (|x| m|v| + I|ω|). Measured: 4e-15.
#[test]
fn free_pair_conserves_linear_and_angular_momentum() {
    for (seed, damping) in [(1, 0.0), (2, 0.3)] {
        let frame = Frame {
            origin: DVec3::new(1e-3, -2e-3, 0.5e-3),
            ..Frame::PLAIN
        };
        let mut s = pair(UNBREAKABLE, damping, frame, 2e-9);
        let p = &mut s.scene.particles;
        for i in 0..2 {
            p.velocity[i] = random_vec(seed, i as u32, 0.3);
            p.angular_velocity[i] = random_vec(seed, 10 + i as u32, 1e3);
        }
        let scale_p: f64 = (0..2).map(|i| p.mass[i] * p.velocity[i].length()).sum();
        let scale_l: f64 = (0..2)
            .map(|i| {
                p.position[i].length() * p.mass[i] * p.velocity[i].length()
                    + p.inertia[i] * p.angular_velocity[i].length()
            })
            .sum();
        let (p0, l0) = (p.linear_momentum(), p.angular_momentum());
        CpuBackend::new(Some(1))
            .unwrap()
            .advance(&mut s.scene, 20_000)
            .unwrap();
        let p = &s.scene.particles;
        assert!(s.scene.bonds.force_on_a[0].length() > 0.0);
        let dp = (p.linear_momentum() - p0).length() / scale_p;
        let dl = (p.angular_momentum() - l0).length() / scale_l;
        assert!(dp < 1e-12, "linear momentum changed by {dp:.3e} of its scale");
        assert!(dl < 1e-12, "angular momentum changed by {dl:.3e} of its scale");
    }
}

/// With damping ratio ζ the axial oscillation of a free pair decays with the logarithmic
/// decrement 2πζ/√(1 − ζ²) between successive maxima of L − L₀ (m* ü = −k_n u − 2ζ√(m* k_n) u̇).
/// Δt = 2e-9 s, about 2000 steps per period; gate 1e-3 relative on the decrement (measured 8e-5).
#[test]
fn damping_ratio_sets_the_logarithmic_decrement() {
    let zeta = 0.05;
    let mut s = pair(UNBREAKABLE, zeta, Frame::PLAIN, 2e-9);
    s.scene.particles.velocity[s.q] = DVec3::new(0.05, 0.0, 0.0);
    let backend = CpuBackend::new(Some(1)).unwrap();
    let mut u = Vec::new();
    for _ in 0..12_000 {
        backend.advance(&mut s.scene, 1).unwrap();
        u.push((s.position(s.q) - s.position(s.p)).length() - L0);
    }
    let peaks: Vec<f64> = (1..u.len() - 1)
        .filter(|&k| u[k] > u[k - 1] && u[k] >= u[k + 1])
        .map(|k| u[k])
        .collect();
    assert!(peaks.len() >= 4, "{} maxima", peaks.len());
    let expected = 2.0 * std::f64::consts::PI * zeta / (1.0 - zeta * zeta).sqrt();
    for w in peaks.windows(2) {
        let decrement = (w[0] / w[1]).ln();
        assert!(
            rel(decrement, expected) < 1e-3,
            "decrement {decrement}, expected {expected}"
        );
    }
    // The bond's other modes stay at rest: only the axial spring and dashpot acted.
    assert_eq!(s.scene.bonds.shear[0], DVec3::ZERO);
}
