//! Bond failure and micro-cracking (validation.md "Bonds", breakage rows): each mode ramped alone
//! on a fixed pair must break within one step of its closed-form limit and log the right mode;
//! micro-cracks occur only above the yield stress, draw the counter-based numbers keyed by
//! (seed, bond, event count), and repeat exactly for the same seed and any thread count.
//!
//! Time step Δt = 1e-8 s; each ramp reaches its limit in about a thousand steps, so "within one
//! step" means within 0.1 % of the limit. The loads of a step belong to the positions at its start,
//! the time a break is logged with.

mod bond_pair;

use bond_pair::*;
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::model::counter_rng::uniform;
use dembpm_solver::scene::{BondLaw, BreakRecord, CrackLimits, ElasticLimits, FailureMode, PlasticLimits};
use glam::DVec3;

const DT: f64 = 1e-8;

/// Ramps a fixed pair with q moving at `v` and the two particles turning at ∓`w`/2 (set-up axes),
/// until one step past the step at which the load `rate`·t first reaches `limit`. Returns the pair
/// and its single break.
fn ramp_to_break(law: BondLaw, v: DVec3, w: DVec3, rate: f64, limit: f64) -> (Pair, BreakRecord) {
    let mut s = pair(law, 0.0, Frame::PLAIN, DT);
    let (p, q) = (s.p, s.q);
    s.prescribe(p, DVec3::ZERO, -0.5 * w);
    s.prescribe(q, v, 0.5 * w);
    let predicted = (limit / (rate * DT)).ceil() as u64;
    s.advance(predicted + 2);
    assert_eq!(s.scene.bonds.breaks.len(), 1, "exactly one break");
    let rec = s.scene.bonds.breaks[0].clone();
    // The load when the break was logged passed the limit; one step earlier it had not.
    let at_break = rate * rec.time;
    assert!(at_break >= limit, "broke below the limit: {at_break} < {limit}");
    assert!(
        rate * (rec.time - DT) < limit,
        "broke one step late: {} ≥ {limit}",
        rate * (rec.time - DT)
    );
    assert!(rel(rec.time, rec.step as f64 * DT) < 1e-12);
    assert!(!s.scene.bonds.intact[0]);
    (s, rec)
}

/// After a break the bond carries nothing, also when the particles come back to their initial
/// distance: broken bonds are never revived.
fn stays_broken(mut s: Pair) {
    let (p, q) = (s.p, s.q);
    let back = s.position(q) - DVec3::new(L0, 0.0, 0.0);
    s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
    s.prescribe(q, -back / (100.0 * DT), DVec3::ZERO);
    s.advance(100);
    assert_eq!(s.scene.bonds.breaks.len(), 1);
    assert!(!s.scene.bonds.intact[0]);
    for i in [p, q] {
        assert_eq!(s.scene.particles.force[i], DVec3::ZERO);
        assert_eq!(s.scene.particles.torque[i], DVec3::ZERO);
    }
}

#[test]
fn elastic_bond_breaks_in_tension_at_sigma_max_a() {
    let c = closed();
    let sigma_max = 5e6;
    let law = BondLaw::Elastic(ElasticLimits {
        tensile_strength: sigma_max,
        shear_strength: 1e30,
    });
    // σ_max A is reached at Δu = 1e-5 m: ~1000 steps.
    let speed = 1e-5 / (1000.37 * DT);
    let limit = sigma_max * c.area;
    let (s, rec) = ramp_to_break(
        law,
        DVec3::new(speed, 0.0, 0.0),
        DVec3::ZERO,
        c.k_n * speed,
        limit,
    );
    assert_eq!(rec.mode, FailureMode::Tension);
    assert!(rel(rec.ratio, c.k_n * speed * rec.time / limit) < 1e-9);
    assert_eq!((rec.bond, rec.a, rec.b), (0, 0, 1));
    let mid = DVec3::from_array(rec.midpoint);
    assert_close(
        "midpoint",
        mid,
        DVec3::new(0.5 * (L0 + speed * rec.time), 0.0, 0.0),
        1e-9,
        L0,
    );
    stays_broken(s);
}

#[test]
fn elastic_bond_breaks_in_bending_at_sigma_max_i_over_r() {
    let c = closed();
    let sigma_max = 5e6;
    let law = BondLaw::Elastic(ElasticLimits {
        tensile_strength: sigma_max,
        shear_strength: 1e30,
    });
    let limit = sigma_max * c.inertia / (0.5 * D_B);
    let rate = limit / c.k_bend / (1000.37 * DT);
    let (s, rec) = ramp_to_break(law, DVec3::ZERO, rate * DVec3::Z, c.k_bend * rate, limit);
    assert_eq!(rec.mode, FailureMode::Bending);
    assert!(rel(rec.ratio, c.k_bend * rate * rec.time / limit) < 1e-9);
    stays_broken(s);
}

#[test]
fn elastic_bond_breaks_in_shear_at_tau_max_a() {
    let c = closed();
    // A small τ_max keeps the shear ramp at δ/L ≈ 1e-4, where the linear theory holds to 1e-8.
    let tau_max = 4e4;
    let law = BondLaw::Elastic(ElasticLimits {
        tensile_strength: 1e30,
        shear_strength: tau_max,
    });
    let limit = tau_max * c.area;
    let speed = limit / c.k_t / (1000.37 * DT);
    let (s, rec) = ramp_to_break(
        law,
        DVec3::new(0.0, speed, 0.0),
        DVec3::ZERO,
        c.k_t * speed,
        limit,
    );
    assert_eq!(rec.mode, FailureMode::Shear);
    assert!(rel(rec.ratio, c.k_t * speed * rec.time / limit) < 1e-7);
    stays_broken(s);
}

#[test]
fn elastic_bond_breaks_in_torsion_at_tau_max_j_over_r() {
    let c = closed();
    let tau_max = 5e6;
    let law = BondLaw::Elastic(ElasticLimits {
        tensile_strength: 1e30,
        shear_strength: tau_max,
    });
    let limit = tau_max * c.polar / (0.5 * D_B);
    let rate = limit / c.k_tor / (1000.37 * DT);
    let (s, rec) = ramp_to_break(law, DVec3::ZERO, rate * DVec3::X, c.k_tor * rate, limit);
    assert_eq!(rec.mode, FailureMode::Torsion);
    assert!(rel(rec.ratio, c.k_tor * rate * rec.time / limit) < 1e-9);
    stays_broken(s);
}

const YIELD: f64 = 2e6;

fn elastoplastic() -> BondLaw {
    BondLaw::Elastoplastic(PlasticLimits {
        yield_stress: YIELD,
        compression_ratio: 1.5,
        breakage_strain: 5e-3,
        compression_breakage_strain: Some(4e-3),
        shear_cap: false,
    })
}

#[test]
fn elastoplastic_bond_flows_at_yield_and_breaks_at_the_breakage_strain() {
    let c = closed();
    for (sign, yield_force, eps_break, mode) in [
        (1.0, YIELD * c.area, 5e-3, FailureMode::Tension),
        (-1.0, -1.5 * YIELD * c.area, 4e-3, FailureMode::Compression),
    ] {
        let speed = eps_break * L0 / (1000.37 * DT);
        let mut s = pair(elastoplastic(), 0.0, Frame::PLAIN, DT);
        let (p, q) = (s.p, s.q);
        s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
        s.prescribe(q, DVec3::new(sign * speed, 0.0, 0.0), DVec3::ZERO);
        // Beyond the yield strain (0.4 % in tension, 0.3 % in compression) the force stays at the
        // yield force.
        s.advance(900);
        let (f_q, _) = s.load_on(q);
        assert!(
            rel(-f_q.x, yield_force) < 1e-9,
            "plateau {} vs {yield_force}",
            -f_q.x
        );
        s.advance(200);
        let b = &s.scene.bonds.breaks;
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].mode, mode);
        let eps = speed * b[0].time / L0;
        assert!(
            eps >= eps_break && speed * (b[0].time - DT) / L0 < eps_break,
            "broke at ε = {eps}"
        );
        assert!(rel(b[0].ratio, eps / eps_break) < 1e-9);
        stays_broken(s);
    }
}

fn microcracking(shear_yield_stress: f64) -> BondLaw {
    BondLaw::Microcracking(CrackLimits {
        yield_stress: 0.5e6,
        compression_ratio: 1.0,
        shear_yield_stress,
        weakening: 0.9,
        breakage_strain: 5e-3,
        plastic_fraction: 0.0,
    })
}

/// Displacement of q per step in the micro-cracking ramps [m]; its stress increment E_b·RAMP/L₀
/// is no integer fraction of the yield stress, so no step lands exactly on it.
const RAMP: f64 = 1.0037e-8;

/// Normal force (tension positive) and event count after each step of a tension ramp of a
/// micro-cracking bond, up to its break.
fn crack_history(seed: u64) -> (Pair, Vec<(f64, u32)>) {
    let mut s = pair(microcracking(f64::INFINITY), 0.0, Frame::PLAIN, DT);
    s.scene.options.seed = seed;
    let (p, q) = (s.p, s.q);
    s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
    s.prescribe(q, DVec3::new(RAMP / DT, 0.0, 0.0), DVec3::ZERO);
    let mut history = Vec::new();
    while s.scene.bonds.breaks.is_empty() {
        s.advance(1);
        history.push((-s.load_on(q).0.x, s.scene.bonds.events[0]));
    }
    (s, history)
}

#[test]
fn microcracks_only_above_the_yield_stress_with_the_keyed_numbers() {
    let c = closed();
    let (y, w, seed) = (0.5e6, 0.9, 1234);
    let (s, history) = crack_history(seed);
    // The strain increment of a step as a stress increment.
    let d_sigma = E_B * RAMP / L0;
    let (mut prev_force, mut prev_events, mut released, mut elastic_steps) = (0.0, 0, 0.0, 0);
    for (k, &(force, events)) in history[1..history.len() - 1].iter().enumerate() {
        let sigma_trial = prev_force / c.area + d_sigma;
        let expect = if sigma_trial > y {
            assert_eq!(events, prev_events + 1, "step {k}: a crack above yield");
            let sigma_new = sigma_trial * w * uniform(seed, 0, prev_events);
            released += 0.5 * c.area * L0 * (sigma_trial.powi(2) - sigma_new.powi(2)) / E_B;
            sigma_new * c.area
        } else {
            assert_eq!(events, prev_events, "step {k}: no crack at or below yield");
            elastic_steps += usize::from(events == 0);
            sigma_trial * c.area
        };
        assert!(
            (force - expect).abs() < 1e-9 * y * c.area,
            "step {k}: force {force}, expected {expect}"
        );
        (prev_force, prev_events) = (force, events);
    }
    // The first crack came at the first step above the yield stress.
    assert_eq!(elastic_steps, (y / d_sigma).floor() as usize);
    let b = &s.scene.bonds;
    assert!(b.microcracks > 10, "only {} cracks", b.microcracks);
    assert_eq!(b.microcracks, b.events[0] as u64);
    assert!(rel(b.microcrack_energy, released) < 1e-9);
    // The ramp ends at the breakage strain, as for the elastoplastic bond.
    let rec = &b.breaks[0];
    assert_eq!(rec.mode, FailureMode::Tension);
    let eps = RAMP / DT * rec.time / L0;
    assert!(eps >= 5e-3 && eps - RAMP / L0 < 5e-3, "broke at ε = {eps}");
}

#[test]
fn shear_microcracks_only_above_the_shear_yield_stress() {
    let c = closed();
    let y_s = 2e4;
    let mut s = pair(microcracking(y_s), 0.0, Frame::PLAIN, DT);
    let (p, q) = (s.p, s.q);
    s.prescribe(p, DVec3::ZERO, DVec3::ZERO);
    // G δ/L grows by d_tau per step: about 200 steps to Y_s.
    let d_tau = 100.37;
    let step = d_tau * L0 / c.g;
    s.prescribe(q, DVec3::new(0.0, step / DT, 0.0), DVec3::ZERO);
    let mut first_crack = None;
    for k in 0..400u64 {
        s.advance(1);
        if first_crack.is_none() && s.scene.bonds.events[0] > 0 {
            first_crack = Some(k);
        }
    }
    // Step k (from 0) sees k increments; the first crack comes with the first k·Δτ > Y_s (the
    // geometric shortening of ξ, O((δ/L)²) ≈ 1e-9, is far below one increment).
    assert_eq!(first_crack, Some((y_s / d_tau).floor() as u64 + 1));
    assert!(s.scene.bonds.microcracks >= 2);
    assert!(s.scene.bonds.microcrack_energy > 0.0);
    assert_eq!(s.scene.bonds.plastic_strain[0], 0.0);
}

#[test]
fn same_seed_same_cracks_other_seed_other_cracks() {
    let (_, a) = crack_history(99);
    let (_, b) = crack_history(99);
    let (_, c) = crack_history(100);
    assert_eq!(a, b);
    assert_ne!(a, c);
    assert!(a.last().unwrap().1 > 0 && c.last().unwrap().1 > 0);
}

/// Many micro-cracking pairs pulled at different rates: the break log, in bond order within a
/// step, and the crack totals are bit-identical on one and on two threads.
#[test]
fn break_log_and_crack_totals_do_not_depend_on_threads() {
    let build = || {
        let mut s = pair(microcracking(f64::INFINITY), 0.0, Frame::PLAIN, DT);
        let m = s.scene.particles.material[0];
        let model = s.scene.bonds.model[0];
        for k in 1..1200 {
            let x = DVec3::new(0.0, 0.0, 4e-3 * k as f64);
            let i = s.scene.add_sphere(x, RADIUS, m).unwrap();
            let j = s
                .scene
                .add_sphere(x + DVec3::new(L0, 0.0, 0.0), RADIUS, m)
                .unwrap();
            s.scene.add_bond(i, j, D_B, model).unwrap();
        }
        let n = s.scene.particles.len();
        for i in 0..n {
            s.scene.particles.fixed[i] = true;
            if i % 2 == 1 {
                // Rates spread by the golden ratio's fractional parts: breaks at many steps.
                let spread = 1.0 + 0.3 * ((i / 2) as f64 * 0.618_033_988_75).fract();
                s.scene.particles.velocity[i] = DVec3::new(2e-8 / DT * spread, 0.0, 0.0);
            }
        }
        s.scene.options.seed = 5;
        s.scene
    };
    let run = |threads: usize| {
        let mut scene = build();
        CpuBackend::new(Some(threads))
            .unwrap()
            .advance(&mut scene, 450)
            .unwrap();
        scene
    };
    let (one, two) = (run(1), run(2));
    let b = &one.bonds;
    assert!(
        b.breaks.len() > 100 && b.breaks.len() < 1200,
        "{} breaks",
        b.breaks.len()
    );
    assert!(b.microcracks > 1000);
    assert_eq!(b.breaks, two.bonds.breaks);
    assert_eq!(
        (b.microcracks, b.microcrack_energy.to_bits()),
        (two.bonds.microcracks, two.bonds.microcrack_energy.to_bits())
    );
    assert_eq!(b.force_on_a, two.bonds.force_on_a);
    assert!(b
        .breaks
        .windows(2)
        .all(|w| (w[0].step, w[0].bond) < (w[1].step, w[1].bond)));
}
