//! The time-step advisor (physics.md §4): the smallest of the Rayleigh time, the bond oscillation
//! time, a damped-bond term and a Hertz contact time estimate, with the name of the term that
//! limits.
//!
//! # Damped bonds
//!
//! The bond dashpots (model/bond_damping.rs) act on the half-step velocities of leap-frog, i.e.
//! explicitly. For one oscillator of frequency ω and damping ratio ξ that scheme is stable for
//! ωΔt ≤ 2(√(1+ξ²) − ξ); for the linearised bonded system with mass matrix M, stiffness K and
//! damping C the condition is that M − ΔtC/2 − Δt²K/4 stays positive definite. Both K and C are
//! sums over bonds and springs of rank-one terms k gg^T, where g holds the lever of the spring on
//! each of its two particles; with (a + b)² ≤ 2a² + 2b² every such term splits into one per
//! particle, so in mass-scaled coordinates
//!
//! ```text
//!   Λ_K,i = 2 Σ_{bonds of i} (k_n/m_i + k_t (1/m_i + (L₀/2)²/I_i) + (k_tor + k_bend)/I_i)
//! ```
//!
//! and the same sum Λ_C,i of the dashpot coefficients bound K and C on particle i (a Gershgorin-
//! type bound: each spring group's directions are orthogonal with equal lever, and the shear
//! force acts at L/2, so its contact point has the inverse mass 1/m + (L/2)²/I on each side).
//! Stability then holds if every particle has ΔtΛ_C,i/2 + Δt²Λ_K,i/4 ≤ 1, i.e.
//! Δt ≤ t_i·(√(1+ξ_i²) − ξ_i) with t_i = 2/√Λ_K,i and ξ_i = Λ_C,i/(2√Λ_K,i).
//!
//! The undamped bond term 2√(m_min/k_n) is not that bound: it is a nominal period the safety
//! factor of the caller (0.1 of the critical step in the rigs) is calibrated against, and the
//! Gershgorin bound of an agglomerate particle with ~13 bonds is about 9 times smaller. Taking the
//! rigorous bound as the damped term would therefore cut the step by that factor as soon as any
//! damping is switched on, ζ → 0 included. The damped term chosen here instead multiplies the
//! bond term of each particle (the smallest 2√(m_min/k_n) over its bonds) by the factor by which
//! its dashpots shorten its stable step, √(1+ξ_i²) − ξ_i, and takes the smallest over particles:
//!
//! * it keeps, for every damping ratio, exactly the stability margin the safety factor gives the
//!   undamped bond term (Δt = s·t_old·f ≤ t_i·f ⇔ s·t_old ≤ t_i, whatever ξ);
//! * as ζ → 0 it tends to the bond term from below, without a jump;
//! * it is only reported (and only limits) when some bond model has damping > 0, so with ζ = 0
//!   everywhere the critical step is bit-identical to the advisor without it.

use crate::model::bond_damping::shear_inertia;
use crate::model::bond_frame::BondConstants;
use crate::scene::Scene;
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DtReport {
    /// min over particles of π r √(ρ/G) / (0.1631 ν + 0.8766)
    pub rayleigh: f64,
    /// 2 √(m_min / k_max) over bonds (None without bonds)
    pub bond: Option<f64>,
    /// min over particles of the bond term of a particle times √(1+ξ²) − ξ, ξ the damping ratio of
    /// its bond springs and dashpots (module comment; None unless some bond model is damped)
    pub bond_damping: Option<f64>,
    /// Hertz contact duration of the fastest possible impact (None when nothing moves)
    pub hertz: Option<f64>,
    /// The smallest of the terms: the critical time step.
    pub critical: f64,
    /// "rayleigh", "bond", "bond_damping" or "hertz"
    pub limiting: &'static str,
}

/// Rayleigh wave time of one sphere.
pub fn rayleigh_time(radius: f64, density: f64, shear_modulus: f64, poisson: f64) -> f64 {
    std::f64::consts::PI * radius * (density / shear_modulus).sqrt() / (0.1631 * poisson + 0.8766)
}

/// Hertz contact duration 2.868 (m*² / (R* E*² v))^{1/5} of an impact at speed v.
pub fn hertz_contact_time(m_star: f64, r_star: f64, e_star: f64, v: f64) -> f64 {
    2.868 * (m_star * m_star / (r_star * e_star * e_star * v)).powf(0.2)
}

pub fn advise(scene: &Scene) -> DtReport {
    let p = &scene.particles;
    let mats = &scene.materials;
    let mut rayleigh = f64::INFINITY;
    let mut hertz = f64::INFINITY;
    let v_max = p.velocity.iter().map(|v| v.length()).fold(0.0, f64::max)
        + scene
            .walls
            .iter()
            .map(|w| w.velocity.length())
            .fold(0.0, f64::max);
    for i in 0..p.len() {
        let m = &mats[p.material[i].index()];
        rayleigh = rayleigh.min(rayleigh_time(
            p.radius[i],
            m.density,
            m.shear_modulus(),
            m.poisson,
        ));
        if v_max > 0.0 {
            // Worst case: two such spheres meeting at twice the largest speed.
            let e_star = 1.0 / (2.0 * m.normal_compliance());
            let t = hertz_contact_time(0.5 * p.mass[i], 0.5 * p.radius[i], e_star, 2.0 * v_max);
            hertz = hertz.min(t);
        }
    }
    let mut bond = f64::INFINITY;
    let b = &scene.bonds;
    for k in 0..b.len() {
        let model = &scene.bond_models[b.model[k].index()];
        let area = std::f64::consts::PI * b.diameter[k].powi(2) / 4.0;
        let k_n = model.youngs * area / b.length0[k];
        let m_min = p.mass[b.a[k] as usize].min(p.mass[b.b[k] as usize]);
        bond = bond.min(2.0 * (m_min / k_n).sqrt());
    }
    let bond_damping = damped_bond_time(scene);
    let terms = [
        ("rayleigh", rayleigh),
        ("bond", bond),
        ("bond_damping", bond_damping),
        ("hertz", hertz),
    ];
    let (limiting, critical) =
        terms.iter().cloned().fold(
            ("rayleigh", f64::INFINITY),
            |acc, t| if t.1 < acc.1 { t } else { acc },
        );
    DtReport {
        rayleigh,
        bond: bond.is_finite().then_some(bond),
        bond_damping: bond_damping.is_finite().then_some(bond_damping),
        hertz: hertz.is_finite().then_some(hertz),
        critical,
        limiting,
    }
}

/// Per-particle sums of the bond springs' and dashpots' mass-scaled coefficients.
#[derive(Copy, Clone, Debug, Default, PartialEq)]
struct ParticleBounds {
    /// Λ_K/2 = Σ k/(mass or inertia at the lever) [1/s²]
    stiffness: f64,
    /// Λ_C/2 = Σ c/(mass or inertia at the lever) [1/s]
    damping: f64,
    /// The smallest 2√(m_min/k_n) over the particle's bonds [s]
    bond: f64,
}

/// The damped-bond term of the module comment; infinite when no bond model is damped.
fn damped_bond_time(scene: &Scene) -> f64 {
    if !scene.bond_models.iter().any(|m| m.damping > 0.0) {
        return f64::INFINITY;
    }
    let p = &scene.particles;
    let b = &scene.bonds;
    let mut per = vec![
        ParticleBounds {
            bond: f64::INFINITY,
            ..Default::default()
        };
        p.len()
    ];
    for k in 0..b.len() {
        let model = &scene.bond_models[b.model[k].index()];
        let c = BondConstants::new(model.youngs, model.shear_modulus(), b.diameter[k], b.length0[k]);
        let (i, j) = (b.a[k] as usize, b.b[k] as usize);
        let (m_a, m_b, i_a, i_b) = (p.mass[i], p.mass[j], p.inertia[i], p.inertia[j]);
        let m_star = m_a * m_b / (m_a + m_b);
        let i_star = i_a * i_b / (i_a + i_b);
        let m_t = shear_inertia(m_star, i_star, c.length0);
        // The dashpot coefficients of model/bond_damping.rs.
        let eta = |k: f64, inertia: f64| 2.0 * model.damping * (k * inertia).sqrt();
        let (c_n, c_t) = (eta(c.k_n, m_star), eta(c.k_t, m_t));
        let (c_tor, c_bend) = (eta(c.k_tor, i_star), eta(c.k_bend, i_star));
        let bond = 2.0 * (m_a.min(m_b) / c.k_n).sqrt();
        let lever = (0.5 * c.length0).powi(2);
        for (q, m, inertia) in [(i, m_a, i_a), (j, m_b, i_b)] {
            let t = 1.0 / m + lever / inertia;
            let e = &mut per[q];
            e.stiffness += c.k_n / m + c.k_t * t + (c.k_tor + c.k_bend) / inertia;
            e.damping += c_n / m + c_t * t + (c_tor + c_bend) / inertia;
            e.bond = e.bond.min(bond);
        }
    }
    per.iter()
        .filter(|e| e.stiffness > 0.0)
        .map(|e| {
            // ξ = Λ_C/(2√Λ_K) with Λ = 2 × the sums.
            let xi = e.damping / (2.0 * e.stiffness).sqrt();
            e.bond * damped_step_factor(xi)
        })
        .fold(f64::INFINITY, f64::min)
}

/// √(1+ξ²) − ξ, the factor by which a dashpot of damping ratio ξ on the half-step velocity
/// shortens the stable leap-frog step 2/ω of an oscillator; written 1/(√(1+ξ²) + ξ), which has no
/// cancellation for large ξ.
pub fn damped_step_factor(xi: f64) -> f64 {
    1.0 / ((1.0 + xi * xi).sqrt() + xi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rayleigh_matches_formula() {
        // Glass sphere R = 10 mm: G = 48e9/2.4 = 20 GPa.
        let t = rayleigh_time(0.01, 2800.0, 20e9, 0.2);
        let expect = std::f64::consts::PI * 0.01 * (2800.0f64 / 20e9).sqrt() / (0.1631 * 0.2 + 0.8766);
        assert_eq!(t, expect);
        assert!(t > 1e-6 && t < 1e-4);
    }

    /// Leap-frog with the dashpot on the half-step velocity, x'' = −ω²x − 2ξωx', is bounded just
    /// below Δt = (2/ω)(√(1+ξ²) − ξ) and grows just above it.
    #[test]
    fn damped_step_factor_is_the_leap_frog_limit() {
        let omega = 3.0;
        for xi in [0.0, 0.1, 0.5, 1.0, 4.0] {
            let limit = 2.0 / omega * damped_step_factor(xi);
            let run = |dt: f64| {
                let (mut x, mut v) = (1.0f64, 0.0f64);
                for _ in 0..20_000 {
                    v += dt * (-omega * omega * x - 2.0 * xi * omega * v);
                    x += dt * v;
                    if x.abs() > 1e12 {
                        break;
                    }
                }
                x.abs() + v.abs() * dt
            };
            assert!(run(0.99 * limit) < 100.0, "ξ = {xi}: unstable below the limit");
            assert!(run(1.01 * limit) > 1e6, "ξ = {xi}: stable above the limit");
        }
    }

    fn bonded_pair(damping: f64) -> Scene {
        use crate::scene::{BondLaw, BondModel, ElasticLimits, Material};
        use glam::DVec3;
        let mut s = Scene::new();
        let m = s.add_material(Material::new("m", 400.0, 502e6, 0.2).unwrap());
        let a = s.add_sphere(DVec3::ZERO, 0.125e-3, m).unwrap();
        let b = s.add_sphere(DVec3::new(0.25e-3, 0.0, 0.0), 0.125e-3, m).unwrap();
        let model = s.add_bond_model(BondModel {
            youngs: 502e6,
            poisson: 0.2,
            law: BondLaw::Elastic(ElasticLimits {
                tensile_strength: 1e9,
                shear_strength: 1e9,
            }),
            damping,
        });
        s.add_bond(a, b, 0.2e-3, model).unwrap();
        s
    }

    #[test]
    fn undamped_bonds_leave_the_critical_step_as_it_was() {
        let s = bonded_pair(0.0);
        let r = advise(&s);
        assert_eq!(r.bond_damping, None);
        let m = s.particles.mass[0];
        let k_n = 502e6 * std::f64::consts::PI * (0.2e-3f64).powi(2) / 4.0 / 0.25e-3;
        assert_eq!(r.bond, Some(2.0 * (m / k_n).sqrt()));
        assert_eq!(r.critical, r.rayleigh.min(r.bond.unwrap()));
    }

    /// For one bond of a pair of equal spheres: ξ = Λ_C/(2√Λ_K) from the per-particle sums, the
    /// term is the bond term times √(1+ξ²) − ξ, and it tends to the bond term as ζ → 0.
    #[test]
    fn damped_term_shortens_the_bond_term_by_the_damping_factor() {
        let mut last = f64::INFINITY;
        for zeta in [1e-9, 0.05, 0.2, 0.5, 1.0] {
            let s = bonded_pair(zeta);
            let r = advise(&s);
            let (bond, damped) = (r.bond.unwrap(), r.bond_damping.unwrap());
            let (m, i) = (s.particles.mass[0], s.particles.inertia[0]);
            let c = BondConstants::new(502e6, 502e6 / 2.4, 0.2e-3, 0.25e-3);
            let lever = (0.125e-3f64).powi(2);
            let t = 1.0 / m + lever / i;
            let k_sum = c.k_n / m + c.k_t * t + (c.k_tor + c.k_bend) / i;
            let m_t = 1.0 / (2.0 / m + 2.0 * lever / i);
            let eta = |k: f64, inertia: f64| 2.0 * zeta * (k * inertia).sqrt();
            let c_sum = eta(c.k_n, m / 2.0) / m
                + eta(c.k_t, m_t) * t
                + (eta(c.k_tor, i / 2.0) + eta(c.k_bend, i / 2.0)) / i;
            let xi = 2.0 * c_sum / (2.0 * (2.0 * k_sum).sqrt());
            let want = bond * (((1.0 + xi * xi).sqrt()) - xi);
            assert!(
                (damped - want).abs() < 1e-12 * want,
                "ζ = {zeta}: {damped} vs {want}"
            );
            assert!(damped < last);
            last = damped;
            if zeta < 1e-6 {
                assert!((bond - damped) < 1e-8 * bond);
            }
            assert_eq!(r.critical, damped.min(r.rayleigh));
            if r.critical == damped {
                assert_eq!(r.limiting, "bond_damping");
            }
        }
    }
}
