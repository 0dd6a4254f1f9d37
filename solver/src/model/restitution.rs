//! Mapping a coefficient of restitution e to the damping ratio β of the Hertz law (physics.md §2).
//!
//! The plain β = ln e / √(ln²e + π²) is exact for a linear spring only. For the Hertz spring with
//! the damping 2√(5/6)·β·√(S_n m*)·v_n the rebound is still independent of the impact speed (the
//! law is self-similar), so one dimensionless impact decides e(β):
//!
//!   ü = −u^{3/2} − √5·|β|·u^{1/4}·u̇,   u(0) = 0, u̇(0) = 1,   e = −u̇ at separation,
//!
//! obtained with δ = L·u, t = T·τ, L^{5/2} = m* v²/K, K = (4/3)E*√R*. The net normal force is not
//! allowed to pull (the default of the contact law), so separation is where it would turn
//! attractive; from there on the sphere coasts. We invert e(β) by bisection on this ODE, which is
//! monotone in β, and cache the results (few distinct e per scene).

use std::sync::Mutex;

/// β (≤ 0) that makes a Hertz impact rebound with restitution `e` ∈ (0, 1].
pub fn damping_ratio_for_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    static CACHE: Mutex<Vec<(u64, f64)>> = Mutex::new(Vec::new());
    let key = e.to_bits();
    if let Some(&(_, b)) = CACHE.lock().unwrap().iter().find(|(k, _)| *k == key) {
        return b;
    }
    // e(β) falls monotonically from 1 at β = 0; |β| = 3 already gives e < 0.05.
    let (mut lo, mut hi) = (0.0_f64, 3.0_f64);
    for _ in 0..50 {
        let mid = 0.5 * (lo + hi);
        if hertz_restitution(mid) > e {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let beta = -0.5 * (lo + hi);
    let mut cache = CACHE.lock().unwrap();
    if cache.len() > 256 {
        cache.clear();
    }
    cache.push((key, beta));
    beta
}

/// The plain linear-spring formula, kept for comparison with codes that use it.
pub fn linear_spring_beta(e: f64) -> f64 {
    let l = e.ln();
    l / (l * l + std::f64::consts::PI.powi(2)).sqrt()
}

/// Rebound restitution of the dimensionless Hertz impact with damping ratio |β| = `abs_beta`.
pub fn hertz_restitution(abs_beta: f64) -> f64 {
    let c = 5.0_f64.sqrt() * abs_beta;
    let accel = |u: f64, v: f64| -> f64 {
        let up = u.max(0.0);
        let f = up * up.sqrt() + c * up.sqrt().sqrt() * v;
        -f.max(0.0)
    };
    // RK4 in τ; the contact lasts about 3.2 units, so 2e-4 gives ~16k steps (error ≪ 1e-6).
    let h = 2.0e-4;
    let (mut u, mut v) = (0.0_f64, 1.0_f64);
    for _ in 0..200_000 {
        let (k1u, k1v) = (v, accel(u, v));
        let (k2u, k2v) = (v + 0.5 * h * k1v, accel(u + 0.5 * h * k1u, v + 0.5 * h * k1v));
        let (k3u, k3v) = (v + 0.5 * h * k2v, accel(u + 0.5 * h * k2u, v + 0.5 * h * k2v));
        let (k4u, k4v) = (v + h * k3v, accel(u + h * k3u, v + h * k3v));
        let un = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
        let vn = v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        // Separated: back at zero overlap, or moving apart with the net force gone (it coasts).
        if un <= 0.0 || (vn < 0.0 && accel(un, vn) == 0.0) {
            return -vn;
        }
        u = un;
        v = vn;
    }
    -v
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn undamped_rebounds_fully() {
        assert!((hertz_restitution(0.0) - 1.0).abs() < 1e-6);
        assert_eq!(damping_ratio_for_restitution(1.0), 0.0);
    }

    #[test]
    fn inversion_round_trips() {
        for &e in &[0.1, 0.2, 0.5, 0.8, 0.95, 0.999] {
            let b = damping_ratio_for_restitution(e);
            assert!(b < 0.0);
            assert!((hertz_restitution(-b) - e).abs() < 1e-9, "e = {e}");
        }
    }

    #[test]
    fn linear_formula_differs_for_hertz() {
        // The reason for the inversion: the linear formula under-damps a Hertz contact.
        let e = 0.5;
        let got = hertz_restitution(-linear_spring_beta(e));
        assert!(got > e + 0.03, "linear β gives e = {got}");
    }
}
