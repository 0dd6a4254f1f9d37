//! The micro-cracking elastic–plastic bond law (physics.md §3, model 3; Rotter, Dosta & Düster 2023).
//!
//! Elastic until the normal stress σ_n = E_b(ε − ε_p) exceeds the yield stress Y in tension (or c·Y in
//! compression, c = 1 being the spec's symmetric |σ_n| > Y). Then
//! a micro-crack drops the stress to σ_n·w·U, with weakening factor w and U uniform in (0, 1) from
//! the counter-based generator; the drop is realised by moving the plastic strain, so the crack
//! is permanent and later loading starts from the weakened state. The shear spring cracks likewise:
//! ξ_b *= w·U when the shear stress G_b|ξ_b|/L₀ exceeds Y_s. At most one crack per mode and step;
//! each crack draws the next number of the bond's stream. The bond breaks when ε ≥ ε_break.
//! With `plastic_fraction` f_p > 0 the tensile normal stress is first capped at f_p·E_b·ε_break by
//! the elastoplastic return mapping (the `plasticity` effect); cracks then test the capped stress.

use super::bond_elastoplastic::{return_mapping, strain_failure};
use super::bond_frame::{BondConstants, LawResult, Trial};
use super::counter_rng::uniform;

crate::parameters! {
    /// Parameters of one micro-cracking bond class (`BondLaw::Microcracking`).
    pub struct CrackLimits / CrackLimitsGpu {
        /// Y: tensile yield stress
        yield_stress: f64 = Required, "Pa", Positive;
        /// c: compressive yield stress c·Y (brittle bonds crack more easily in tension; 1 is the symmetric |σ_n| > Y of physics.md §3)
        compression_ratio: f64 = Value(1.0), "1", Positive;
        /// Y_s: shear yield stress; none: shear never cracks
        shear_yield_stress: f64 = Off, "Pa", Positive;
        /// w: a crack drops the stress to σ·w·U
        weakening: f64 = Required, "1", Closed(0.0, 1.0);
        /// ε_break: breakage strain in tension
        breakage_strain: f64 = Required, "1", Positive;
        /// f_p: tensile stress capped at f_p·E_b·ε_break by a return mapping (the `plasticity` effect); 0 = off
        plastic_fraction: f64 = Value(0.0), "1", Closed(0.0, 0.95);
    }
}

/// Where the random numbers of a bond come from: U = uniform(seed, bond, events + cracks so far).
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub struct CrackStream {
    pub seed: u64,
    pub bond: u32,
    /// Micro-cracks of this bond before this step.
    pub events: u32,
}

#[inline(always)]
pub fn bond_microcracking(
    limits: &CrackLimits,
    stream: &CrackStream,
    t: &Trial,
    c: &BondConstants,
) -> LawResult {
    if let Some(f) = strain_failure(t.strain, limits.breakage_strain, None) {
        return LawResult::failed(f, t.plastic_strain, &t.springs);
    }
    let mut plastic_strain = t.plastic_strain;
    let mut springs = t.springs;
    let mut cracks = 0;
    let mut released = 0.0;
    let draw = |cracks: u32| uniform(stream.seed, stream.bond, stream.events.wrapping_add(cracks));
    if limits.plastic_fraction > 0.0 {
        // Perfectly plastic above the cap in tension only; unloading is elastic from the kept ε_p.
        let cap = limits.plastic_fraction * c.youngs * limits.breakage_strain;
        plastic_strain = return_mapping(t.strain, plastic_strain, c.youngs, cap, f64::INFINITY);
    }

    let sigma = c.youngs * (t.strain - plastic_strain);
    let limit = if sigma >= 0.0 {
        limits.yield_stress
    } else {
        limits.compression_ratio * limits.yield_stress
    };
    if sigma.abs() > limit {
        let sigma_new = sigma * limits.weakening * draw(cracks);
        plastic_strain = t.strain - sigma_new / c.youngs;
        // Normal spring energy F²/(2k_n) = σ²AL₀/(2E_b), before minus after.
        released += 0.5 * c.section.area * c.length0 * (sigma * sigma - sigma_new * sigma_new) / c.youngs;
        cracks += 1;
    }
    let tau = c.shear_modulus * springs.shear.length() * c.inv_length0;
    if tau > limits.shear_yield_stress {
        let factor = limits.weakening * draw(cracks);
        released += 0.5 * c.k_t * springs.shear.length_squared() * (1.0 - factor * factor);
        springs.shear *= factor;
        cracks += 1;
    }
    LawResult {
        cracks,
        released,
        ..LawResult::intact(t.strain, plastic_strain, &springs, c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bond_frame::{BondLoads, BondSprings};
    use crate::scene::FailureMode;
    use glam::DVec3;

    const Y: f64 = 2e6;

    fn constants() -> BondConstants {
        BondConstants::new(1e9, 1e9 / 2.6, 2e-3, 2e-3)
    }

    fn limits() -> CrackLimits {
        CrackLimits {
            yield_stress: Y,
            compression_ratio: 1.0,
            shear_yield_stress: 1e6,
            weakening: 0.8,
            breakage_strain: 0.01,
            plastic_fraction: 0.0,
        }
    }

    const STREAM: CrackStream = CrackStream {
        seed: 42,
        bond: 7,
        events: 3,
    };

    #[test]
    fn elastic_below_the_yield_stresses() {
        let c = constants();
        let springs = BondSprings {
            shear: DVec3::new(0.0, 0.99e6 * c.length0 / c.shear_modulus, 0.0),
            ..Default::default()
        };
        let t = Trial {
            strain: 0.99 * Y / c.youngs,
            plastic_strain: 0.0,
            springs,
        };
        let r = bond_microcracking(&limits(), &STREAM, &t, &c);
        assert_eq!((r.cracks, r.released, r.plastic_strain), (0, 0.0, 0.0));
        assert_eq!(r.shear, springs.shear);
        let t = Trial {
            strain: -0.99 * Y / c.youngs,
            ..t
        };
        assert_eq!(bond_microcracking(&limits(), &STREAM, &t, &c).cracks, 0);
    }

    #[test]
    fn a_crack_drops_the_stress_to_w_u_and_releases_the_spring_energy() {
        let c = constants();
        let l = limits();
        let springs = BondSprings {
            shear: DVec3::new(0.0, 0.0, 2e6 * c.length0 / c.shear_modulus),
            ..Default::default()
        };
        for strain in [1.5 * Y / c.youngs, -1.5 * Y / c.youngs] {
            let t = Trial {
                strain,
                plastic_strain: 0.0,
                springs,
            };
            let r = bond_microcracking(&l, &STREAM, &t, &c);
            assert_eq!(r.cracks, 2);
            let (u0, u1) = (uniform(42, 7, 3), uniform(42, 7, 4));
            let sigma = c.youngs * strain;
            let sigma_new = sigma * l.weakening * u0;
            assert!((r.loads.f_n - sigma_new * c.section.area).abs() < 1e-9 * sigma.abs() * c.section.area);
            assert!((r.shear - springs.shear * l.weakening * u1).length() < 1e-15 * springs.shear.length());
            // Released energy: stored energy before minus after, from the energy of the loads.
            let before = BondLoads::elastic(strain, 0.0, &springs, &c).energy(&c);
            let after = r.loads.energy(&c);
            assert!((r.released - (before - after)).abs() < 1e-12 * before);
        }
    }

    #[test]
    fn breaks_at_the_breakage_strain_only() {
        let c = constants();
        let t = Trial {
            strain: 0.01,
            plastic_strain: 0.0,
            springs: BondSprings::default(),
        };
        let f = bond_microcracking(&limits(), &STREAM, &t, &c).failure.unwrap();
        assert_eq!((f.mode, f.ratio), (FailureMode::Tension, 1.0));
        let t = Trial { strain: -0.5, ..t };
        assert_eq!(bond_microcracking(&limits(), &STREAM, &t, &c).failure, None);
    }

    /// The `plasticity` effect: tension above f_p·E_b·ε_break flows (ε_p grows, the stress stays
    /// at the cap, no crack since the cap is below Y), unloading is elastic with the full modulus,
    /// and the bond still breaks at ε_break of total strain.
    #[test]
    fn the_plastic_cap_holds_the_tensile_stress_and_unloads_elastically() {
        let c = constants();
        // Cap 0.15 · 1e9 · 0.01 = 1.5 MPa, below Y = 2 MPa.
        let l = CrackLimits {
            plastic_fraction: 0.15,
            ..limits()
        };
        let cap = 0.15 * c.youngs * l.breakage_strain;
        let t = Trial {
            strain: 0.004,
            plastic_strain: 0.0,
            springs: BondSprings::default(),
        };
        let r = bond_microcracking(&l, &STREAM, &t, &c);
        assert_eq!(r.cracks, 0);
        assert!((c.youngs * (t.strain - r.plastic_strain) - cap).abs() < 1e-9 * cap);
        assert!((r.loads.f_n - cap * c.section.area).abs() < 1e-9 * cap * c.section.area);
        // Unloading by Δε = 1e-3 from the flowed state drops the stress by E·Δε.
        let back = Trial {
            strain: 0.003,
            plastic_strain: r.plastic_strain,
            ..t
        };
        let u = bond_microcracking(&l, &STREAM, &back, &c);
        assert_eq!(u.plastic_strain, r.plastic_strain);
        assert!((c.youngs * (back.strain - u.plastic_strain) - (cap - 1e6)).abs() < 1e-6 * cap);
        // Without the cap the same trial cracks; with it the bond still breaks at ε_break.
        assert_eq!(bond_microcracking(&limits(), &STREAM, &t, &c).cracks, 1);
        let at_break = Trial { strain: 0.01, ..t };
        assert!(bond_microcracking(&l, &STREAM, &at_break, &c).failure.is_some());
    }
}
