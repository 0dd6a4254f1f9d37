//! Materials of particles and walls (physics.md §1–2).

use crate::error::{in_range, positive, SolverError};
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Material {
    pub name: String,
    /// ρ [kg/m³]
    pub density: f64,
    /// E [Pa]; `f64::INFINITY` makes a rigid wall material (its compliance terms vanish).
    pub youngs: f64,
    /// ν [-]
    pub poisson: f64,
}

impl Material {
    pub fn new(name: &str, density: f64, youngs: f64, poisson: f64) -> Result<Self, SolverError> {
        positive("density", density)?;
        if youngs.is_nan() || youngs <= 0.0 {
            return Err(SolverError::invalid("youngs", youngs, "must be > 0"));
        }
        // ν < 0.5 keeps the bulk modulus finite; auxetic materials (ν < 0) are not granular media.
        in_range("poisson", poisson, 0.0, 0.499_999)?;
        Ok(Material {
            name: name.to_string(),
            density,
            youngs,
            poisson,
        })
    }

    /// G = E / (2(1+ν))
    pub fn shear_modulus(&self) -> f64 {
        self.youngs / (2.0 * (1.0 + self.poisson))
    }

    /// The compliance term (1−ν²)/E of 1/E*.
    pub fn normal_compliance(&self) -> f64 {
        (1.0 - self.poisson * self.poisson) / self.youngs
    }

    /// The compliance term (2−ν)/G of 1/G*.
    pub fn shear_compliance(&self) -> f64 {
        (2.0 - self.poisson) / self.shear_modulus()
    }
}

/// Positive-check helper reused by builders: a sphere radius must be finite and > 0.
pub fn check_radius(radius: f64) -> Result<f64, SolverError> {
    positive("radius", radius)
}
