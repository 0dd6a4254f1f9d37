//! The pair table: interaction properties for each pair of materials, and the contact constants
//! derived from them once (physics.md §2).

use super::ids::MaterialId;
use super::material::Material;
use crate::error::{in_range, non_negative, SolverError};
use crate::model::restitution::damping_ratio_for_restitution;
use serde::{Deserialize, Serialize};

/// What a user sets for a pair of materials.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interaction {
    /// Coefficient of restitution e of a normal impact, in [0.1, 1] (the range the e → β map covers).
    pub restitution: f64,
    /// Sliding (Coulomb) friction μ_s.
    pub sliding_friction: f64,
    /// Rolling friction μ_r (0 = off).
    pub rolling_friction: f64,
    /// Contact pressure p_y [Pa] at which the softer body yields (Thornton's elastic–perfectly-
    /// plastic limit, model/hertz_mindlin.rs); 0 = the plain Hertz law at any overlap.
    pub yield_pressure: f64,
}

impl Interaction {
    pub fn new(restitution: f64, sliding: f64, rolling: f64) -> Result<Self, SolverError> {
        in_range("restitution", restitution, 0.1, 1.0)?;
        non_negative("sliding_friction", sliding)?;
        non_negative("rolling_friction", rolling)?;
        Ok(Interaction {
            restitution,
            sliding_friction: sliding,
            rolling_friction: rolling,
            yield_pressure: 0.0,
        })
    }

    /// The same interaction with the contacts yielding at the pressure `p_y` [Pa] (0: never).
    pub fn with_yield_pressure(self, p_y: f64) -> Result<Self, SolverError> {
        non_negative("yield_pressure", p_y)?;
        Ok(Interaction {
            yield_pressure: p_y,
            ..self
        })
    }
}

/// Constants of one material pair, ready for the contact law.
#[derive(Copy, Clone, Debug, PartialEq, Default)]
pub struct PairConstants {
    /// E*: 1/E* = (1−ν_i²)/E_i + (1−ν_j²)/E_j
    pub e_star: f64,
    /// G*: 1/G* = (2−ν_i)/G_i + (2−ν_j)/G_j
    pub g_star: f64,
    /// β ≤ 0, mapped from e so that the Hertz law rebounds with e (model/restitution.rs).
    pub beta: f64,
    pub mu_s: f64,
    pub mu_r: f64,
    /// √(S_t/S_n) = √(4G*/E*): turns the normal damping coefficient into the tangential one.
    pub tangential_ratio: f64,
    /// The yield pressure p_y [Pa] (0: the contact never yields).
    pub yield_pressure: f64,
    /// δ_y/R* = (π p_y / 2E*)²: the overlap at which the Hertz pressure at the centre reaches
    /// p_y, per unit of R* (0 when the contact never yields).
    pub yield_ratio: f64,
}

impl PairConstants {
    pub fn new(a: &Material, b: &Material, inter: &Interaction) -> Self {
        let e_star = 1.0 / (a.normal_compliance() + b.normal_compliance());
        let g_star = 1.0 / (a.shear_compliance() + b.shear_compliance());
        PairConstants {
            e_star,
            g_star,
            tangential_ratio: (4.0 * g_star / e_star).sqrt(),
            beta: damping_ratio_for_restitution(inter.restitution),
            mu_s: inter.sliding_friction,
            mu_r: inter.rolling_friction,
            yield_pressure: inter.yield_pressure,
            yield_ratio: (std::f64::consts::PI * inter.yield_pressure / (2.0 * e_star)).powi(2),
        }
    }
}

/// Symmetric table of interactions between materials, indexed by material ids.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct PairTable {
    n: usize,
    entries: Vec<Option<Interaction>>,
}

impl PairTable {
    fn slot(&self, a: MaterialId, b: MaterialId) -> usize {
        a.index() * self.n + b.index()
    }

    /// Grows the table to `n` materials, keeping what was set.
    pub fn resize(&mut self, n: usize) {
        if n <= self.n {
            return;
        }
        let mut entries = vec![None; n * n];
        for a in 0..self.n {
            for b in 0..self.n {
                entries[a * n + b] = self.entries[a * self.n + b];
            }
        }
        self.n = n;
        self.entries = entries;
    }

    pub fn set(&mut self, a: MaterialId, b: MaterialId, inter: Interaction) {
        self.resize(a.index().max(b.index()) + 1);
        let (ab, ba) = (self.slot(a, b), self.slot(b, a));
        self.entries[ab] = Some(inter);
        self.entries[ba] = Some(inter);
    }

    pub fn get(&self, a: MaterialId, b: MaterialId) -> Option<Interaction> {
        if a.index() >= self.n || b.index() >= self.n {
            return None;
        }
        self.entries[self.slot(a, b)]
    }

    /// Derives the contact constants of every defined pair; undefined pairs stay `None` and are
    /// reported by scene validation when a contact between them is possible.
    pub fn constants(&self, materials: &[Material]) -> Vec<Option<PairConstants>> {
        let n = materials.len();
        let mut out = vec![None; n * n];
        for a in 0..n {
            for b in 0..n {
                if let Some(inter) = self.get(MaterialId(a as u32), MaterialId(b as u32)) {
                    out[a * n + b] = Some(PairConstants::new(&materials[a], &materials[b], &inter));
                }
            }
        }
        out
    }
}
