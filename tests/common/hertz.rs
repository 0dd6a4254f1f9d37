//! Hertz reference formulas of validation.md ("Hertz reference formulas"), computed from the
//! material constants with the definitions of physics.md §2, independently of the solver's code.

use dembpm_solver::scene::Material;

/// Ratio of the Hertz contact time to δ_max / v (validation.md: t_c = 2.943275 δ_max / v).
pub const CONTACT_TIME_FACTOR: f64 = 2.943275;

/// Sphere mass m = ρ (4/3) π r³.
pub fn sphere_mass(density: f64, radius: f64) -> f64 {
    density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3)
}

/// G = E / (2(1+ν))
pub fn shear_modulus(m: &Material) -> f64 {
    m.youngs / (2.0 * (1.0 + m.poisson))
}

/// The effective quantities of one contact.
#[derive(Copy, Clone, Debug)]
pub struct Hertz {
    pub e_star: f64,
    pub g_star: f64,
    pub r_star: f64,
    pub m_star: f64,
}

/// (1−ν²)/E; zero for a rigid material (E = ∞).
fn normal_term(m: &Material) -> f64 {
    if m.youngs.is_infinite() {
        0.0
    } else {
        (1.0 - m.poisson * m.poisson) / m.youngs
    }
}

/// (2−ν)/G; zero for a rigid material.
fn shear_term(m: &Material) -> f64 {
    if m.youngs.is_infinite() {
        0.0
    } else {
        (2.0 - m.poisson) / shear_modulus(m)
    }
}

impl Hertz {
    /// Two spheres: R* = r_a r_b/(r_a + r_b), m* = m_a m_b/(m_a + m_b).
    pub fn spheres(a: &Material, r_a: f64, b: &Material, r_b: f64) -> Self {
        let (m_a, m_b) = (sphere_mass(a.density, r_a), sphere_mass(b.density, r_b));
        Hertz {
            e_star: 1.0 / (normal_term(a) + normal_term(b)),
            g_star: 1.0 / (shear_term(a) + shear_term(b)),
            r_star: r_a * r_b / (r_a + r_b),
            m_star: m_a * m_b / (m_a + m_b),
        }
    }

    /// A sphere against a wall: R* = r, m* = m, the wall's material enters E* and G*.
    pub fn sphere_wall(particle: &Material, r: f64, wall: &Material) -> Self {
        Hertz {
            e_star: 1.0 / (normal_term(particle) + normal_term(wall)),
            g_star: 1.0 / (shear_term(particle) + shear_term(wall)),
            r_star: r,
            m_star: sphere_mass(particle.density, r),
        }
    }

    /// F = (4/3) E* √R* δ^{3/2}
    pub fn force(&self, delta: f64) -> f64 {
        4.0 / 3.0 * self.e_star * self.r_star.sqrt() * delta.powf(1.5)
    }

    /// Overlap at which the elastic force equals `force`.
    pub fn overlap_for_force(&self, force: f64) -> f64 {
        (3.0 * force / (4.0 * self.e_star * self.r_star.sqrt())).powf(2.0 / 3.0)
    }

    /// δ_max = (15 m* v² / (16 E* √R*))^{2/5} for approach speed v.
    pub fn max_overlap(&self, v: f64) -> f64 {
        (15.0 * self.m_star * v * v / (16.0 * self.e_star * self.r_star.sqrt())).powf(0.4)
    }

    /// F_max = (4/3) E* √R* δ_max^{3/2}
    pub fn max_force(&self, v: f64) -> f64 {
        self.force(self.max_overlap(v))
    }

    /// t_c = 2.943275 δ_max / v
    pub fn contact_time(&self, v: f64) -> f64 {
        CONTACT_TIME_FACTOR * self.max_overlap(v) / v
    }

    /// Contact radius a = √(R* δ).
    pub fn contact_radius(&self, delta: f64) -> f64 {
        (self.r_star * delta).sqrt()
    }

    /// Tangential stiffness S_t = 8 G* a.
    pub fn tangential_stiffness(&self, delta: f64) -> f64 {
        8.0 * self.g_star * self.contact_radius(delta)
    }
}

/// Relative error |got − want| / |want|.
pub fn rel_err(got: f64, want: f64) -> f64 {
    (got - want).abs() / want.abs()
}
