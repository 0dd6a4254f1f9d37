//! The time-step advisor (physics.md §4): the smallest of the Rayleigh time, the bond oscillation
//! time and a Hertz contact time estimate, with the name of the term that limits.

use crate::scene::Scene;
use serde::Serialize;

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DtReport {
    /// min over particles of π r √(ρ/G) / (0.1631 ν + 0.8766)
    pub rayleigh: f64,
    /// 2 √(m_min / k_max) over bonds (None without bonds)
    pub bond: Option<f64>,
    /// Hertz contact duration of the fastest possible impact (None when nothing moves)
    pub hertz: Option<f64>,
    /// The smallest of the terms: the critical time step.
    pub critical: f64,
    /// "rayleigh", "bond" or "hertz"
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
    let terms = [("rayleigh", rayleigh), ("bond", bond), ("hertz", hertz)];
    let (limiting, critical) =
        terms.iter().cloned().fold(
            ("rayleigh", f64::INFINITY),
            |acc, t| if t.1 < acc.1 { t } else { acc },
        );
    DtReport {
        rayleigh,
        bond: bond.is_finite().then_some(bond),
        hertz: hertz.is_finite().then_some(hertz),
        critical,
        limiting,
    }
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
}
