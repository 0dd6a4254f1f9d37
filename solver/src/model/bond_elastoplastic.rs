//! The elastic–perfectly-plastic bond law (physics.md §3, model 2).
//!
//! The normal stress σ_n = E_b(ε − ε_p) is kept within [−c·Y, Y] by moving the plastic strain ε_p
//! (a return mapping: plastic flow only while the trial stress lies outside the limits, so
//! unloading is elastic with the full modulus). Shear, torsion and bending stay elastic; the shear
//! stress |F_t|/A may be capped at Y. The bond breaks on total strain: ε ≥ ε_break, or ε ≤ −ε_break,c
//! when a compressive breakage strain is given.

use super::bond_frame::{BondConstants, Failure, LawResult, Trial};
use crate::scene::FailureMode;

crate::parameters! {
    /// Limits of one elastoplastic bond class (`BondLaw::Elastoplastic`).
    pub struct PlasticLimits / PlasticLimitsGpu {
        /// Y: tensile yield stress
        yield_stress: f64 = Required, "Pa", Positive;
        /// c: the compressive yield stress is c·Y
        compression_ratio: f64 = Required, "1", Positive;
        /// ε_break: breakage strain in tension
        breakage_strain: f64 = Required, "1", Positive;
        /// ε_break,c: breakage strain in compression (a positive number); none: compression never breaks
        compression_breakage_strain: Option<f64> = Off, "1", Positive;
        /// cap the shear stress |F_t|/A at Y
        shear_cap: bool = Value(0.0), "1", Flag;
    }
}

/// Failure by total strain, tension or compression.
pub fn strain_failure(
    strain: f64,
    breakage_strain: f64,
    compression_breakage_strain: Option<f64>,
) -> Option<Failure> {
    if strain >= breakage_strain {
        return Some(Failure {
            mode: FailureMode::Tension,
            ratio: strain / breakage_strain,
        });
    }
    match compression_breakage_strain {
        Some(limit) if strain <= -limit => Some(Failure {
            mode: FailureMode::Compression,
            ratio: -strain / limit,
        }),
        _ => None,
    }
}

/// ε_p after the return mapping of the trial stress E_b(ε − ε_p) onto [−c·Y, Y].
pub fn return_mapping(
    strain: f64,
    plastic_strain: f64,
    youngs: f64,
    yield_tension: f64,
    yield_compression: f64,
) -> f64 {
    let sigma = youngs * (strain - plastic_strain);
    if sigma > yield_tension {
        strain - yield_tension / youngs
    } else if sigma < -yield_compression {
        strain + yield_compression / youngs
    } else {
        plastic_strain
    }
}

#[inline(always)]
pub fn bond_elastoplastic(limits: &PlasticLimits, t: &Trial, c: &BondConstants) -> LawResult {
    if let Some(f) = strain_failure(
        t.strain,
        limits.breakage_strain,
        limits.compression_breakage_strain,
    ) {
        return LawResult::failed(f, t.plastic_strain, &t.springs);
    }
    let y = limits.yield_stress;
    let plastic_strain = return_mapping(
        t.strain,
        t.plastic_strain,
        c.youngs,
        y,
        limits.compression_ratio * y,
    );
    let mut springs = t.springs;
    if limits.shear_cap {
        // Perfectly plastic in shear as well: the spring is shortened to the capped force, so
        // unloading in shear starts from the cap.
        let cap = y * c.section.area;
        let f_t = c.k_t * springs.shear.length();
        if f_t > cap {
            springs.shear *= cap / f_t;
        }
    }
    LawResult::intact(t.strain, plastic_strain, &springs, c)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bond_frame::BondSprings;
    use glam::DVec3;

    const Y: f64 = 2e6;

    fn constants() -> BondConstants {
        BondConstants::new(1e9, 1e9 / 2.6, 2e-3, 2e-3)
    }

    fn limits(shear_cap: bool) -> PlasticLimits {
        PlasticLimits {
            yield_stress: Y,
            compression_ratio: 3.0,
            breakage_strain: 0.01,
            compression_breakage_strain: Some(0.05),
            shear_cap,
        }
    }

    fn step(strain: f64, plastic_strain: f64) -> LawResult {
        let t = Trial {
            strain,
            plastic_strain,
            springs: BondSprings::default(),
        };
        bond_elastoplastic(&limits(false), &t, &constants())
    }

    #[test]
    fn yields_in_tension_and_unloads_elastically() {
        let c = constants();
        let a = c.section.area;
        let eps_y = Y / c.youngs;
        // Elastic up to yield.
        let r = step(0.5 * eps_y, 0.0);
        assert_eq!(r.plastic_strain, 0.0);
        // Loaded to three times the yield strain: the stress stays at Y.
        let r = step(3.0 * eps_y, 0.0);
        assert!((r.loads.f_n - Y * a).abs() < 1e-9 * Y * a);
        assert!((r.plastic_strain - 2.0 * eps_y).abs() < 1e-15);
        // Unloading by Δε lowers the stress by E Δε: the full modulus.
        let back = step(2.5 * eps_y, r.plastic_strain);
        assert_eq!(back.plastic_strain, r.plastic_strain);
        assert!((back.loads.f_n - (Y - c.youngs * 0.5 * eps_y) * a).abs() < 1e-9 * Y * a);
        // Back at zero strain the bond is in compression by the permanent strain.
        let zero = step(0.0, r.plastic_strain);
        assert!((zero.loads.f_n + 2.0 * Y * a).abs() < 1e-9 * Y * a);
    }

    #[test]
    fn yields_in_compression_at_c_times_y() {
        let c = constants();
        let r = step(-10.0 * Y / c.youngs, 0.0);
        assert!((r.loads.f_n + 3.0 * Y * c.section.area).abs() < 1e-9 * Y * c.section.area);
    }

    #[test]
    fn breaks_at_the_breakage_strains() {
        assert_eq!(step(0.01 * (1.0 - 1e-12), 0.0).failure, None);
        let f = step(0.01 * (1.0 + 1e-9), 0.0).failure.unwrap();
        assert_eq!(f.mode, FailureMode::Tension);
        assert!((f.ratio - 1.0 - 1e-9).abs() < 1e-12);
        assert_eq!(step(-0.049, 0.0).failure, None);
        assert_eq!(step(-0.05, 0.0).failure.unwrap().mode, FailureMode::Compression);
    }

    #[test]
    fn shear_cap_limits_the_shear_stress() {
        let c = constants();
        let springs = BondSprings {
            shear: DVec3::new(0.0, 3.0 * Y * c.section.area / c.k_t, 0.0),
            ..Default::default()
        };
        let t = Trial {
            strain: 0.0,
            plastic_strain: 0.0,
            springs,
        };
        let free = bond_elastoplastic(&limits(false), &t, &c);
        assert!((free.loads.f_t.length() - 3.0 * Y * c.section.area).abs() < 1e-9 * Y * c.section.area);
        let capped = bond_elastoplastic(&limits(true), &t, &c);
        assert!((capped.loads.f_t.length() - Y * c.section.area).abs() < 1e-9 * Y * c.section.area);
        assert!(capped.shear.y > 0.0 && capped.shear.x == 0.0);
    }
}
