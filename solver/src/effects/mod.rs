//! The effect library (discrepancy.md, "Effect library"): physical effects that a calibrated
//! model may lack, each off by default and each one or two parameters. This file is the registry
//! of the family: names, parameter structs, what each does to a scene, and where it acts.
//!
//! An effect is a switch on existing machinery wherever it can be: `rolling` and `wall_friction`
//! set interaction coefficients, `viscosity` and `plasticity` set bond-law parameters, `coating`
//! stiffens the bond models of the outer shell of an agglomerate, `size_spread` is a generator
//! option. Only `adhesion` (the contact law, model/hertz_mindlin.rs) and `compliance` (a wall motion,
//! scene/walls.rs) add physics of their own, each with its WGSL twin.
//!
//! # Adding an effect
//! 1. Its parameter struct below with [`parameters!`](crate::parameters), a field in [`Effects`],
//!    its entry in [`EFFECTS`] and an arm in [`Effects::set`] and [`Effects::active`].
//! 2. What it does: in [`Effects::apply`] when it transforms a scene, or where its physics lives.
//! 3. A signature test that fails with the effect off (tests/effects.rs).
//!
//! Scripts (`effects: #{ name: #{ key: value } }` on scenes and rigs), `dembpm info --effects` and
//! the run manifest read the registry; the interpreter keeps no key of its own.

use crate::error::SolverError;
use crate::model::params::{Inputs, Param, Parameters};
use crate::scene::{BondLaw, Interaction, MaterialId, Scene};
use serde::{Deserialize, Serialize};

crate::parameters! {
    /// A series spring between crosshead and plate (scene/walls.rs `WallMotion::Spring`).
    pub struct Compliance / ComplianceGpu {
        /// k_m: stiffness of the machine between crosshead and plate
        stiffness: f64 = Required, "N/m", Positive;
    }
}

crate::parameters! {
    /// Rolling resistance between primaries and between primaries and walls (physics.md §2).
    pub struct Rolling / RollingGpu {
        /// μ_r: rolling friction coefficient of every interaction
        friction: f64 = Required, "1", NonNegative;
    }
}

crate::parameters! {
    /// Tensile plastic cap of micro-cracking bonds (model/bond_microcracking.rs `plastic_fraction`).
    pub struct Plasticity / PlasticityGpu {
        /// f_p: the tensile normal stress is capped at f_p·E_b·ε_break
        fraction: f64 = Required, "1", Open(0.0, 0.95);
    }
}

crate::parameters! {
    /// Viscous damping of all bond springs (model/bond_damping.rs).
    pub struct Viscosity / ViscosityGpu {
        /// ζ: damping ratio of the four bond springs
        damping: f64 = Required, "1", Closed(0.0, 1.0);
    }
}

crate::parameters! {
    /// A continuous outer shell: bonds with both centres at r ≥ R − t are stiffer.
    pub struct Coating / CoatingGpu {
        /// t/R: shell thickness as a fraction of the agglomerate radius R
        thickness: f64 = Required, "1", Open(0.0, 0.5);
        /// s: factor on the Young's modulus of the shell's bonds (same breakage strain)
        stiffening: f64 = Required, "1", AtLeast(1.0);
    }
}

crate::parameters! {
    /// Attraction of touching primaries whose bond broke (model/hertz_mindlin.rs).
    pub struct Adhesion / AdhesionGpu {
        /// F_ad: constant attractive normal force while the pair overlaps
        force: f64 = Required, "N", Positive;
    }
}

crate::parameters! {
    /// Log-normal primary diameters (agglomerate generators).
    pub struct SizeSpread / SizeSpreadGpu {
        /// cv: coefficient of variation of the primary diameter (median: the nominal diameter)
        cv: f64 = Required, "1", Open(0.0, 0.5);
    }
}

crate::parameters! {
    /// Sliding friction between primaries and the walls, replacing the base value.
    pub struct WallFriction / WallFrictionGpu {
        /// μ_w: sliding friction coefficient against plates and cylinders
        friction: f64 = Required, "1", NonNegative;
    }
}

/// The effects switched on in a model: each `None` (off) unless set.
#[derive(Copy, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Effects {
    pub compliance: Option<Compliance>,
    pub rolling: Option<Rolling>,
    pub plasticity: Option<Plasticity>,
    pub viscosity: Option<Viscosity>,
    pub coating: Option<Coating>,
    pub adhesion: Option<Adhesion>,
    pub size_spread: Option<SizeSpread>,
    pub wall_friction: Option<WallFriction>,
}

/// One registered effect.
#[derive(Copy, Clone, Debug)]
pub struct EffectEntry {
    /// The name scripts and reports use.
    pub name: &'static str,
    pub doc: &'static str,
    /// How it shows in a force–displacement curve (discrepancy.md).
    pub signature: &'static str,
    pub params: &'static [Param],
}

/// Every effect, in the order of discrepancy.md.
pub const EFFECTS: [EffectEntry; 8] = [
    EffectEntry {
        name: "compliance",
        doc: "the plate hangs on a spring k_m (damping ratio 1) from the crosshead; displacement is crosshead travel",
        signature: "softer apparent loading growing with force; forward snap of the plate at each large drop",
        params: Compliance::PARAMS,
    },
    EffectEntry {
        name: "rolling",
        doc: "rolling resistance μ_r between primaries and between primaries and walls",
        signature: "stiffer post-crack response, less rearrangement of fragments",
        params: Rolling::PARAMS,
    },
    EffectEntry {
        name: "plasticity",
        doc: "tensile stress of micro-cracking bonds capped at f_p·E_b·ε_break (return mapping), breakage on total strain",
        signature: "loading curve bends and flattens before the peak",
        params: Plasticity::PARAMS,
    },
    EffectEntry {
        name: "viscosity",
        doc: "viscous damping ratio ζ of all four bond springs (dashpots at ζ times each spring's critical value, model/bond_damping.rs)",
        signature: "force rises with plate speed",
        params: Viscosity::PARAMS,
    },
    EffectEntry {
        name: "coating",
        doc: "bonds with both centres at r ≥ R − t get Young's modulus × s: the coating acts as a continuous shell",
        signature: "initial stiffness higher and held longer; earlier first breaks in the shell",
        params: Coating::PARAMS,
    },
    EffectEntry {
        name: "adhesion",
        doc: "touching primaries whose bond broke attract with F_ad; the Coulomb limit uses max(F_n + F_ad, 0)",
        signature: "force after the break stays higher; fragments hold together",
        params: Adhesion::PARAMS,
    },
    EffectEntry {
        name: "size_spread",
        doc: "primary diameters drawn log-normal (median: nominal diameter, coefficient of variation cv)",
        signature: "more scatter between replicates, earlier micro-cracks",
        params: SizeSpread::PARAMS,
    },
    EffectEntry {
        name: "wall_friction",
        doc: "sliding friction μ_w between primaries and the walls replaces the base value",
        signature: "SPT: lateral spreading held at the plates; MPT: bottom force below punch force, growing with strain",
        params: WallFriction::PARAMS,
    },
];

fn unknown(name: &str) -> SolverError {
    let known: Vec<&str> = EFFECTS.iter().map(|e| e.name).collect();
    SolverError::invalid(
        "effects",
        format!("`{name}`"),
        &format!("unknown effect; known effects: {}", known.join(", ")),
    )
}

/// The registered effect called `name`.
pub fn effect_entry(name: &str) -> Result<&'static EffectEntry, SolverError> {
    EFFECTS
        .iter()
        .find(|e| e.name == name)
        .ok_or_else(|| unknown(name))
}

impl Effects {
    /// Switches effect `name` on with the values given (checked by its parameter struct).
    pub fn set(&mut self, name: &str, given: &Inputs) -> Result<(), SolverError> {
        match name {
            "compliance" => self.compliance = Some(Compliance::from_inputs(given)?),
            "rolling" => self.rolling = Some(Rolling::from_inputs(given)?),
            "plasticity" => self.plasticity = Some(Plasticity::from_inputs(given)?),
            "viscosity" => self.viscosity = Some(Viscosity::from_inputs(given)?),
            "coating" => self.coating = Some(Coating::from_inputs(given)?),
            "adhesion" => self.adhesion = Some(Adhesion::from_inputs(given)?),
            "size_spread" => self.size_spread = Some(SizeSpread::from_inputs(given)?),
            "wall_friction" => self.wall_friction = Some(WallFriction::from_inputs(given)?),
            _ => return Err(unknown(name)),
        }
        Ok(())
    }

    /// The effects switched on, in registry order, with their (key, value) pairs.
    pub fn active(&self) -> Vec<(&'static str, Vec<(&'static str, f64)>)> {
        let values = [
            self.compliance.map(|p| p.values()),
            self.rolling.map(|p| p.values()),
            self.plasticity.map(|p| p.values()),
            self.viscosity.map(|p| p.values()),
            self.coating.map(|p| p.values()),
            self.adhesion.map(|p| p.values()),
            self.size_spread.map(|p| p.values()),
            self.wall_friction.map(|p| p.values()),
        ];
        EFFECTS
            .iter()
            .zip(values)
            .filter_map(|(e, v)| v.map(|v| (e.name, v)))
            .collect()
    }

    /// The agglomerate generators' `size_cv` (`LfParams::size_cv`, `HfParams::size_cv`) these
    /// effects ask for: the `size_spread` cv, or 0 (equal primaries) when it is off.
    pub fn size_cv(&self) -> f64 {
        self.size_spread.map_or(0.0, |s| s.cv)
    }

    pub fn is_empty(&self) -> bool {
        *self == Effects::default()
    }

    /// These effects with those of `over` switched on as well (`over` wins where both set one).
    pub fn merged(&self, over: &Effects) -> Effects {
        Effects {
            compliance: over.compliance.or(self.compliance),
            rolling: over.rolling.or(self.rolling),
            plasticity: over.plasticity.or(self.plasticity),
            viscosity: over.viscosity.or(self.viscosity),
            coating: over.coating.or(self.coating),
            adhesion: over.adhesion.or(self.adhesion),
            size_spread: over.size_spread.or(self.size_spread),
            wall_friction: over.wall_friction.or(self.wall_friction),
        }
    }

    /// Applies the scene's effects that transform its models: interaction coefficients (`rolling`;
    /// `wall_friction` for pairs of a wall's material with another), bond models (`viscosity`,
    /// `plasticity`) and the contact law's adhesion. Idempotent: rigs run it before they choose
    /// the time step (bond damping enters the advisor), and every first advance runs it again for
    /// scenes built by hand. `coating` (agglomerate placement, rig/place.rs), `compliance` (the
    /// SPT plate) and `size_spread` (the generators, through [`Effects::size_cv`]) act where they
    /// belong.
    pub fn apply(scene: &mut Scene) -> Result<(), SolverError> {
        let fx = scene.effects;
        let wall_materials: Vec<MaterialId> = scene.walls.iter().map(|w| w.material).collect();
        fx.apply_to(scene, &wall_materials)
    }

    fn apply_to(&self, scene: &mut Scene, wall_materials: &[MaterialId]) -> Result<(), SolverError> {
        // Interactions are only rewritten when an effect changes them.
        let n = if self.rolling.is_some() || self.wall_friction.is_some() {
            scene.materials.len()
        } else {
            0
        };
        for a in 0..n {
            for b in a..n {
                let (ma, mb) = (MaterialId(a as u32), MaterialId(b as u32));
                let Some(mut inter) = scene.interactions.get(ma, mb) else {
                    continue;
                };
                if let Some(r) = self.rolling {
                    inter.rolling_friction = r.friction;
                }
                let wall_pair = wall_materials.contains(&ma) != wall_materials.contains(&mb);
                if let (Some(w), true) = (self.wall_friction, wall_pair) {
                    inter.sliding_friction = w.friction;
                }
                let inter =
                    Interaction::new(inter.restitution, inter.sliding_friction, inter.rolling_friction)?
                        .with_yield_pressure(inter.yield_pressure)?;
                scene.set_interaction(ma, mb, inter)?;
            }
        }
        for m in scene.bond_models.iter_mut() {
            if let Some(v) = self.viscosity {
                m.damping = v.damping;
            }
            if let (Some(p), BondLaw::Microcracking(l)) = (self.plasticity, &mut m.law) {
                l.plastic_fraction = p.fraction;
            }
        }
        if let Some(a) = self.adhesion {
            scene.options.adhesion_force = a.force;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Input;

    #[test]
    fn every_effect_has_one_or_two_parameters_and_sets_by_name() {
        for e in &EFFECTS {
            assert!((1..=2).contains(&e.params.len()), "{}", e.name);
            let mut fx = Effects::default();
            let given: Inputs = e
                .params
                .iter()
                .map(|p| (p.key.to_string(), Input::Number(0.2)))
                .collect();
            let given = if e.name == "coating" {
                let mut g = given;
                g.insert("stiffening".into(), Input::Number(2.0));
                g
            } else {
                given
            };
            fx.set(e.name, &given).unwrap();
            let active = fx.active();
            assert_eq!(active.len(), 1);
            assert_eq!(active[0].0, e.name);
            assert_eq!(effect_entry(e.name).unwrap().name, e.name);
        }
        assert!(Effects::default()
            .set("magic", &Inputs::new())
            .unwrap_err()
            .to_string()
            .contains("known effects: compliance, rolling"));
        assert!(effect_entry("magic").is_err());
    }
}
