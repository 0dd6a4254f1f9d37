//! The registry of bond laws (physics.md §3): each law's name, its parameter struct, its GPU code,
//! and the one dispatch from a law to its function. Twin of shaders/model/bond_laws.wgsl.
//!
//! # Adding a bond law
//! 1. `model/bond_<name>.rs`: the parameter struct with [`parameters!`](crate::parameters) and the
//!    law `fn(&Limits, &Trial, &BondConstants) -> LawResult`; `pub mod` it in `model/mod.rs`.
//! 2. `shaders/model/bond_<name>.wgsl`: the WGSL struct with the same fields and the same law;
//!    list the file in `gpu/shader.rs` `MODELS`.
//! 3. Here: a [`BondLaw`] variant holding the struct, its entry in [`BOND_LAWS`], an arm in
//!    each `match` (the compiler lists the missing ones), and its field in [`BondModelGpu`].
//! 4. In bond_laws.wgsl: the same field in `BondModel` and a `case` in `bond_law`.
//!
//! Scripts (`bond_model("<name>", #{...})`), `dembpm info` and the docs pick the law up from the
//! registry; the interpreter holds no key of its own. Adding a parameter to an existing law is one
//! line in its `parameters!` block, one field in its WGSL struct, and its use in the two laws.

use super::bond_elastic::{bond_elastic, ElasticLimits, ElasticLimitsGpu};
use super::bond_elastoplastic::{bond_elastoplastic, PlasticLimits, PlasticLimitsGpu};
use super::bond_frame::{BondConstants, LawResult, Trial};
use super::bond_microcracking::{bond_microcracking, CrackLimits, CrackLimitsGpu, CrackStream};
use super::params::{keys, Inputs, Param, Parameters, Value};
use crate::error::SolverError;
use crate::scene::BondModel;
use serde::{Deserialize, Serialize};

/// The bond material models, each with its own parameter struct.
#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum BondLaw {
    /// Linear; breaks when σ ≥ σ_max or τ ≥ τ_max (model/bond_elastic.rs).
    Elastic(ElasticLimits),
    /// Elastic–perfectly-plastic in the normal direction; breaks on total strain
    /// (model/bond_elastoplastic.rs).
    Elastoplastic(PlasticLimits),
    /// Micro-cracking elastic–plastic (Rotter, Dosta & Düster 2023; model/bond_microcracking.rs).
    Microcracking(CrackLimits),
}

/// One registered law.
#[derive(Copy, Clone, Debug)]
pub struct LawEntry {
    /// The name scripts use: `bond_model("microcracking", ...)`.
    pub name: &'static str,
    pub doc: &'static str,
    pub params: &'static [Param],
}

/// Every bond law; a law's GPU code is its index here.
pub const BOND_LAWS: [LawEntry; 3] = [
    LawEntry {
        name: "elastic",
        doc: "linear in all four modes, brittle at a tensile or shear strength",
        params: ElasticLimits::PARAMS,
    },
    LawEntry {
        name: "elastoplastic",
        doc: "elastic–perfectly-plastic normal stress, breaks on total strain",
        params: PlasticLimits::PARAMS,
    },
    LawEntry {
        name: "microcracking",
        doc:
            "micro-cracks above the yield stress with counter-based random weakening, breaks on total strain",
        params: CrackLimits::PARAMS,
    },
];

impl BondLaw {
    /// The law registered as `name`, read and checked from `given`.
    pub fn from_inputs(name: &str, given: &Inputs) -> Result<BondLaw, SolverError> {
        Ok(match name {
            "elastic" => BondLaw::Elastic(ElasticLimits::from_inputs(given)?),
            "elastoplastic" => BondLaw::Elastoplastic(PlasticLimits::from_inputs(given)?),
            "microcracking" => BondLaw::Microcracking(CrackLimits::from_inputs(given)?),
            _ => return Err(unknown_law(name)),
        })
    }

    pub fn name(&self) -> &'static str {
        self.entry().name
    }

    /// The law's code on the GPU (shaders/model/bond_laws.wgsl `bond_law`).
    pub fn code(&self) -> u32 {
        match self {
            BondLaw::Elastic(_) => 0,
            BondLaw::Elastoplastic(_) => 1,
            BondLaw::Microcracking(_) => 2,
        }
    }

    pub fn entry(&self) -> &'static LawEntry {
        &BOND_LAWS[self.code() as usize]
    }

    /// (key, value) of the law's parameters.
    pub fn values(&self) -> Vec<(&'static str, f64)> {
        match self {
            BondLaw::Elastic(l) => l.values(),
            BondLaw::Elastoplastic(l) => l.values(),
            BondLaw::Microcracking(l) => l.values(),
        }
    }

    /// The law's result for one trial state; `stream` feeds the micro-cracks.
    #[inline(always)]
    pub fn apply(&self, stream: &CrackStream, t: &Trial, c: &BondConstants) -> LawResult {
        match self {
            BondLaw::Elastic(l) => bond_elastic(l.tensile_strength, l.shear_strength, t, c),
            BondLaw::Elastoplastic(l) => bond_elastoplastic(l, t, c),
            BondLaw::Microcracking(l) => bond_microcracking(l, stream, t, c),
        }
    }
}

fn unknown_law(name: &str) -> SolverError {
    let known: Vec<&str> = BOND_LAWS.iter().map(|l| l.name).collect();
    SolverError::invalid(
        "model",
        format!("`{name}`"),
        &format!("unknown bond model; known models: {}", known.join(", ")),
    )
}

/// The registered law called `name`.
pub fn law_entry(name: &str) -> Result<&'static LawEntry, SolverError> {
    BOND_LAWS
        .iter()
        .find(|l| l.name == name)
        .ok_or_else(|| unknown_law(name))
}

/// The parameters every bond model has besides its law's.
pub const BOND_COMMON: [Param; 3] = [
    Param {
        key: "youngs",
        unit: "Pa",
        fallback: super::params::Fallback::Required,
        accepts: super::params::Accepts::Positive,
        doc: "E_b: Young's modulus of the bond",
    },
    Param {
        key: "poisson",
        unit: "1",
        fallback: super::params::Fallback::Required,
        // The range materials accept: ν < 0.5 keeps the bond's bulk modulus finite.
        accepts: super::params::Accepts::Closed(0.0, 0.499_999),
        doc: "ν_b: Poisson ratio of the bond",
    },
    Param {
        key: "damping",
        unit: "1",
        fallback: super::params::Fallback::Value(0.0),
        accepts: super::params::Accepts::NonNegative,
        doc: "ζ: viscous damping ratio of the four bond springs (model/bond_damping.rs); 0 = off",
    },
];

impl BondModel {
    /// Every parameter a bond model of law `name` takes: the common ones, then the law's.
    pub fn params(name: &str) -> Result<Vec<Param>, SolverError> {
        Ok(BOND_COMMON
            .iter()
            .chain(law_entry(name)?.params)
            .copied()
            .collect())
    }

    /// A bond model of law `name` from the values given (unknown keys rejected beforehand with
    /// [`BondModel::params`]).
    pub fn from_inputs(name: &str, given: &Inputs) -> Result<BondModel, SolverError> {
        let common = |k: usize| f64::read(&BOND_COMMON[k], given.get(BOND_COMMON[k].key).copied());
        Ok(BondModel {
            youngs: common(0)?,
            poisson: common(1)?,
            damping: common(2)?,
            law: BondLaw::from_inputs(name, given)?,
        })
    }
}

impl BondModel {
    /// [`BondModel::from_inputs`] from (key, number) pairs: Rust callers (the paper presets, the
    /// benchmarks) get the checks a script gets.
    pub fn from_numbers(name: &str, pairs: &[(&str, f64)]) -> Result<BondModel, SolverError> {
        let given: Inputs = pairs
            .iter()
            .map(|&(k, x)| (k.to_string(), super::params::Input::Number(x)))
            .collect();
        let known = keys(&BondModel::params(name)?);
        if let Some(k) = given.keys().find(|k| !known.contains(&k.as_str())) {
            return Err(SolverError::invalid(k, name, "not a key of this bond model"));
        }
        BondModel::from_inputs(name, &given)
    }
}

/// f32 twin of [`BondModel`] (shaders/model/bond_laws.wgsl): the law's code and, side by side,
/// the parameter struct of every law, of which only the coded one is filled.
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct BondModelGpu {
    pub youngs: f32,
    pub poisson: f32,
    pub damping: f32,
    pub law: u32,
    pub elastic: ElasticLimitsGpu,
    pub elastoplastic: PlasticLimitsGpu,
    pub microcracking: CrackLimitsGpu,
}

impl BondModelGpu {
    pub const FIELDS: &'static [&'static str] = &[
        "youngs",
        "poisson",
        "damping",
        "law",
        "elastic",
        "elastoplastic",
        "microcracking",
    ];
}

impl From<&BondModel> for BondModelGpu {
    fn from(m: &BondModel) -> Self {
        let base = BondModelGpu {
            youngs: m.youngs as f32,
            poisson: m.poisson as f32,
            damping: m.damping as f32,
            law: m.law.code(),
            ..Default::default()
        };
        match &m.law {
            BondLaw::Elastic(l) => BondModelGpu {
                elastic: l.to_gpu(),
                ..base
            },
            BondLaw::Elastoplastic(l) => BondModelGpu {
                elastoplastic: l.to_gpu(),
                ..base
            },
            BondLaw::Microcracking(l) => BondModelGpu {
                microcracking: l.to_gpu(),
                ..base
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Input;

    fn inputs(pairs: &[(&str, f64)]) -> Inputs {
        pairs
            .iter()
            .map(|&(k, x)| (k.to_string(), Input::Number(x)))
            .collect()
    }

    #[test]
    fn codes_index_the_registry_and_names_round_trip() {
        for (code, entry) in BOND_LAWS.iter().enumerate() {
            // Every law with all its keys set: numbers to 0.5, flags to true.
            let given: Inputs = entry
                .params
                .iter()
                .map(|p| {
                    let v = match p.accepts {
                        crate::model::params::Accepts::Flag => Input::Flag(true),
                        _ => Input::Number(0.5),
                    };
                    (p.key.to_string(), v)
                })
                .collect();
            let law = BondLaw::from_inputs(entry.name, &given).unwrap();
            assert_eq!(law.code() as usize, code);
            assert_eq!(law.name(), entry.name);
            assert_eq!(law.values().len(), entry.params.len());
        }
        assert!(BondLaw::from_inputs("brittle", &Inputs::new())
            .unwrap_err()
            .to_string()
            .contains("known models: elastic, elastoplastic, microcracking"));
    }

    #[test]
    fn a_model_reads_common_and_law_keys() {
        let given = inputs(&[
            ("youngs", 1e9),
            ("poisson", 0.3),
            ("yield_stress", 1e6),
            ("weakening", 0.5),
            ("breakage_strain", 0.003),
        ]);
        let m = BondModel::from_inputs("microcracking", &given).unwrap();
        assert_eq!(m.damping, 0.0);
        let BondLaw::Microcracking(l) = m.law else {
            panic!("wrong law")
        };
        assert_eq!(l.shear_yield_stress, f64::INFINITY);
        assert_eq!(l.compression_ratio, 1.0);
        let mut bad = given.clone();
        bad.insert("poisson".into(), Input::Number(0.5));
        assert!(BondModel::from_inputs("microcracking", &bad)
            .unwrap_err()
            .to_string()
            .contains("`poisson`: 0.5"));
        assert_eq!(
            keys(&BondModel::params("elastic").unwrap()),
            [
                "youngs",
                "poisson",
                "damping",
                "tensile_strength",
                "shear_strength"
            ]
        );
    }
}
