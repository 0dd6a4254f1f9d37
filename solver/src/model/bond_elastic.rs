//! The elastic bond law (physics.md §3, model 1): linear in all four modes, brittle failure when
//! σ = F_n,tension/A + |M_bend|(d_b/2)/I reaches σ_max or τ = |F_t|/A + |M_tor|(d_b/2)/J reaches τ_max.

use super::bond_frame::{BondConstants, BondLoads, BondSection, Failure, LawResult, Trial};
use crate::scene::FailureMode;

/// The four stress terms of the breakage criteria [Pa]. Compression does not count towards σ.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondStresses {
    /// max(F_n, 0)/A
    pub tension: f64,
    /// |M_bend|(d_b/2)/I
    pub bending: f64,
    /// |F_t|/A
    pub shear: f64,
    /// |M_tor|(d_b/2)/J
    pub torsion: f64,
}

impl BondStresses {
    #[inline(always)]
    pub fn new(loads: &BondLoads, s: &BondSection) -> Self {
        BondStresses {
            tension: loads.f_n.max(0.0) * s.inv_area,
            bending: loads.m_bend.length() * s.bending_stress,
            shear: loads.f_t.length() * s.inv_area,
            torsion: loads.m_tor.length() * (0.5 * s.bending_stress),
        }
    }

    /// σ
    pub fn normal(&self) -> f64 {
        self.tension + self.bending
    }

    /// τ
    pub fn tangential(&self) -> f64 {
        self.shear + self.torsion
    }
}

crate::parameters! {
    /// Strengths of one elastic bond class (`BondLaw::Elastic`).
    pub struct ElasticLimits / ElasticLimitsGpu {
        /// σ_max: tensile strength (tension plus bending)
        tensile_strength: f64 = Required, "Pa", Positive;
        /// τ_max: shear strength (shear plus torsion)
        shear_strength: f64 = Required, "Pa", Positive;
    }
}

/// True when both criteria hold by a margin that squares can decide: σ < σ_max exactly, as
/// b|M_b| < σ_max − t with both sides squared, and τ < τ_max by (s + q)² ≤ 2(s² + q²) < τ_max².
/// The intact bond, by far the common case, then needs none of the three square roots; a bond
/// near its strengths takes [`BondStresses`] as before.
#[inline(always)]
fn surely_intact(loads: &BondLoads, s: &BondSection, tensile_strength: f64, shear_strength: f64) -> bool {
    let room = tensile_strength - loads.f_n.max(0.0) * s.inv_area;
    let bending = loads.m_bend.length_squared() * (s.bending_stress * s.bending_stress);
    let shear = loads.f_t.length_squared() * (s.inv_area * s.inv_area);
    let torsion = loads.m_tor.length_squared() * (0.25 * s.bending_stress * s.bending_stress);
    room > 0.0 && bending < room * room && 2.0 * (shear + torsion) < shear_strength * shear_strength
}

/// One step of an elastic bond with strengths σ_max (`tensile_strength`) and τ_max
/// (`shear_strength`). When both criteria are met the one passed by the larger ratio is the failure;
/// the mode is the larger of its two terms (tension or bending for σ, shear or torsion for τ).
#[inline(always)]
pub fn bond_elastic(tensile_strength: f64, shear_strength: f64, t: &Trial, c: &BondConstants) -> LawResult {
    let ok = LawResult::intact(t.strain, 0.0, &t.springs, c);
    if surely_intact(&ok.loads, &c.section, tensile_strength, shear_strength) {
        return ok;
    }
    let s = BondStresses::new(&ok.loads, &c.section);
    if s.normal() < tensile_strength && s.tangential() < shear_strength {
        return ok;
    }
    let ratio_sigma = s.normal() / tensile_strength;
    let ratio_tau = s.tangential() / shear_strength;
    let failure = if ratio_sigma >= ratio_tau {
        let mode = if s.tension >= s.bending {
            FailureMode::Tension
        } else {
            FailureMode::Bending
        };
        Failure {
            mode,
            ratio: ratio_sigma,
        }
    } else {
        let mode = if s.shear >= s.torsion {
            FailureMode::Shear
        } else {
            FailureMode::Torsion
        };
        Failure {
            mode,
            ratio: ratio_tau,
        }
    };
    LawResult::failed(failure, 0.0, &t.springs)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bond_frame::BondSprings;
    use glam::DVec3;

    const SIGMA_MAX: f64 = 5e6;
    const TAU_MAX: f64 = 3e6;

    fn constants() -> BondConstants {
        BondConstants::new(1e9, 1e9 / 2.6, 2e-3, 2e-3)
    }

    fn run(strain: f64, springs: BondSprings) -> LawResult {
        bond_elastic(
            SIGMA_MAX,
            TAU_MAX,
            &Trial {
                strain,
                plastic_strain: 0.0,
                springs,
            },
            &constants(),
        )
    }

    #[test]
    fn loads_are_linear_below_the_strengths() {
        let c = constants();
        let springs = BondSprings {
            shear: DVec3::new(0.0, 1e-7, 0.0),
            torsion: DVec3::new(1e-4, 0.0, 0.0),
            bending: DVec3::new(0.0, 0.0, -2e-4),
        };
        let r = run(1e-4, springs);
        assert_eq!(r.failure, None);
        assert!((r.loads.f_n - c.k_n * 1e-4 * c.length0).abs() < 1e-12 * r.loads.f_n);
        assert_eq!(r.loads.f_t, c.k_t * springs.shear);
        assert_eq!(
            (r.loads.m_tor, r.loads.m_bend),
            (springs.torsion, springs.bending)
        );
    }

    #[test]
    fn each_mode_fails_at_its_closed_form_load() {
        let c = constants();
        let s = c.section;
        let r = 0.5 * s.diameter;
        let over = 1.0 + 1e-9;
        // Tension: F_n = σ_max A.
        let strain = SIGMA_MAX * s.area / (c.k_n * c.length0);
        assert_eq!(run(strain / over, BondSprings::default()).failure, None);
        let f = run(strain * over, BondSprings::default()).failure.unwrap();
        assert_eq!(f.mode, FailureMode::Tension);
        assert!((f.ratio - over).abs() < 1e-12);
        // Compression alone never breaks an elastic bond.
        assert_eq!(run(-10.0 * strain, BondSprings::default()).failure, None);
        // Bending: M_b = σ_max I/(d_b/2).
        let m = SIGMA_MAX * s.inertia / r;
        let bend = |m: f64| BondSprings {
            bending: DVec3::new(0.0, m, 0.0),
            ..Default::default()
        };
        assert_eq!(run(0.0, bend(m / over)).failure, None);
        assert_eq!(
            run(0.0, bend(m * over)).failure.unwrap().mode,
            FailureMode::Bending
        );
        // Shear: F_t = τ_max A.
        let xi = TAU_MAX * s.area / c.k_t;
        let shear = |x: f64| BondSprings {
            shear: DVec3::new(0.0, 0.0, x),
            ..Default::default()
        };
        assert_eq!(run(0.0, shear(xi / over)).failure, None);
        assert_eq!(
            run(0.0, shear(xi * over)).failure.unwrap().mode,
            FailureMode::Shear
        );
        // Torsion: M_t = τ_max J/(d_b/2).
        let m = TAU_MAX * s.polar / r;
        let twist = |m: f64| BondSprings {
            torsion: DVec3::new(m, 0.0, 0.0),
            ..Default::default()
        };
        assert_eq!(run(0.0, twist(m / over)).failure, None);
        assert_eq!(
            run(0.0, twist(m * over)).failure.unwrap().mode,
            FailureMode::Torsion
        );
    }

    #[test]
    fn combined_loads_add_within_each_criterion() {
        let c = constants();
        let s = c.section;
        // 60 % of σ_max from tension and 50 % from bending: σ fails, tension dominates.
        let strain = 0.6 * SIGMA_MAX * s.area / (c.k_n * c.length0);
        let springs = BondSprings {
            bending: DVec3::new(0.0, 0.5 * SIGMA_MAX * s.inertia / (0.5 * s.diameter), 0.0),
            ..Default::default()
        };
        let f = run(strain, springs).failure.unwrap();
        assert_eq!(f.mode, FailureMode::Tension);
        assert!((f.ratio - 1.1).abs() < 1e-12);
    }

    /// The square-root-free test never calls a bond intact that the stresses break, and it
    /// decides every bond whose τ lies below τ_max/√2 (where (s + q)² ≤ 2(s² + q²) < τ_max²).
    #[test]
    fn the_quick_test_agrees_with_the_stresses() {
        let c = constants();
        let s = c.section;
        let mut rng = crate::agglomerate::Rng::new(7);
        let (mut quick, mut exact_only) = (0, 0);
        for _ in 0..20_000 {
            let u: [f64; 6] = std::array::from_fn(|_| 2.0 * rng.next_f64() - 1.0);
            // Each load up to 0.8 times what breaks the bond alone.
            let scale = |limit: f64, per_load: f64| 0.8 * limit / per_load;
            let tau_f = scale(TAU_MAX, s.inv_area);
            let sigma_m = scale(SIGMA_MAX, s.bending_stress);
            let loads = BondLoads {
                f_n: u[0] * scale(SIGMA_MAX, s.inv_area),
                f_t: DVec3::new(0.0, u[1], u[2]) * tau_f,
                m_tor: DVec3::new(u[3] * scale(TAU_MAX, 0.5 * s.bending_stress), 0.0, 0.0),
                m_bend: DVec3::new(0.0, u[4], u[5]) * sigma_m,
            };
            let st = BondStresses::new(&loads, &s);
            let holds = st.normal() < SIGMA_MAX && st.tangential() < TAU_MAX;
            let sure = surely_intact(&loads, &s, SIGMA_MAX, TAU_MAX);
            assert!(
                !sure || holds,
                "{loads:?}: quick says intact, stresses say broken"
            );
            if st.normal() < SIGMA_MAX && st.tangential() < TAU_MAX / 2f64.sqrt() * (1.0 - 1e-12) {
                assert!(sure, "{loads:?}: well within the strengths");
            }
            quick += sure as u32;
            exact_only += (holds && !sure) as u32;
        }
        // Both branches ran.
        assert!(
            quick > 2000 && exact_only > 200,
            "{quick} quick, {exact_only} exact only"
        );
    }
}
