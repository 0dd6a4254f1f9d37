//! Model parameters described once: each model's parameter struct is declared with
//! [`parameters!`], which writes the struct, its f32 twin for the GPU (same field names, so the
//! WGSL struct nests the same fields), and a [`Parameters`] impl holding every key with its unit,
//! default, accepted range and description. Scripts, the paper presets, the benchmarks and
//! `dembpm info` all read and check a model's values through that one description, so a key, a
//! default or a range is never typed twice.

use crate::error::SolverError;
use std::collections::BTreeMap;

/// What a parameter takes when a user leaves it out.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Fallback {
    /// The user must give it.
    Required,
    Value(f64),
    /// The criterion it sets is switched off (an infinite limit, or no value).
    Off,
}

/// The values a parameter accepts.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Accepts {
    /// A finite number > 0.
    Positive,
    /// A finite number ≥ 0.
    NonNegative,
    /// A finite number in [lo, hi].
    Closed(f64, f64),
    /// A finite number in (lo, hi).
    Open(f64, f64),
    /// A finite number ≥ lo.
    AtLeast(f64),
    /// true or false.
    Flag,
}

impl Accepts {
    fn check(self, key: &str, x: f64) -> Result<f64, SolverError> {
        let (ok, reason) = match self {
            Accepts::Positive => (x > 0.0, "must be a finite number > 0".to_string()),
            Accepts::NonNegative => (x >= 0.0, "must be a finite number >= 0".to_string()),
            Accepts::Closed(lo, hi) => (x >= lo && x <= hi, format!("must lie in [{lo}, {hi}]")),
            Accepts::Open(lo, hi) => (x > lo && x < hi, format!("must lie in ({lo}, {hi})")),
            Accepts::AtLeast(lo) => (x >= lo, format!("must be a finite number >= {lo}")),
            Accepts::Flag => (true, String::new()),
        };
        if ok && x.is_finite() {
            Ok(x)
        } else {
            Err(SolverError::invalid(key, x, &reason))
        }
    }

    /// The range as `dembpm info` and the docs print it.
    pub fn text(self) -> String {
        match self {
            Accepts::Positive => "> 0".into(),
            Accepts::NonNegative => ">= 0".into(),
            Accepts::Closed(lo, hi) => format!("[{lo}, {hi}]"),
            Accepts::Open(lo, hi) => format!("({lo}, {hi})"),
            Accepts::AtLeast(lo) => format!(">= {lo}"),
            Accepts::Flag => "true or false".into(),
        }
    }
}

/// One parameter of a model.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Param {
    /// The key scripts write.
    pub key: &'static str,
    /// SI unit ("1" for dimensionless numbers).
    pub unit: &'static str,
    pub fallback: Fallback,
    pub accepts: Accepts,
    pub doc: &'static str,
}

/// A value as a user gave it.
#[derive(Copy, Clone, Debug, PartialEq)]
pub enum Input {
    Number(f64),
    Flag(bool),
}

/// The values given for one model, by key (the caller has already rejected unknown keys: see
/// [`Parameters::KEYS`]).
pub type Inputs = BTreeMap<String, Input>;

/// The types a parameter can have, and how each reads, checks and goes to the GPU.
pub trait Value: Sized {
    /// The f32-world twin of the value (shaders/: f32 or u32).
    type Gpu: bytemuck::Pod + Default + std::fmt::Debug + PartialEq;
    fn read(p: &Param, given: Option<Input>) -> Result<Self, SolverError>;
    fn gpu(&self) -> Self::Gpu;
    /// The value as a number for reports (a flag is 0 or 1, an absent value NaN).
    fn number(&self) -> f64;
}

fn number_of(p: &Param, given: Input) -> Result<f64, SolverError> {
    match given {
        Input::Number(x) => p.accepts.check(p.key, x),
        Input::Flag(b) => Err(SolverError::invalid(p.key, b, "must be a number")),
    }
}

fn missing(p: &Param) -> SolverError {
    SolverError::MissingKey(p.key.to_string())
}

/// A limit in f32: an infinite one (a criterion switched off) becomes the largest f32, which no
/// stress exceeds and which the device can hold without special values.
pub fn limit(x: f64) -> f32 {
    (x as f32).min(f32::MAX)
}

impl Value for f64 {
    type Gpu = f32;
    fn read(p: &Param, given: Option<Input>) -> Result<Self, SolverError> {
        match (given, p.fallback) {
            (Some(g), _) => number_of(p, g),
            (None, Fallback::Value(x)) => Ok(x),
            (None, Fallback::Off) => Ok(f64::INFINITY),
            (None, Fallback::Required) => Err(missing(p)),
        }
    }
    fn gpu(&self) -> f32 {
        limit(*self)
    }
    fn number(&self) -> f64 {
        *self
    }
}

/// An optional value: on the GPU ≤ 0 stands for none.
impl Value for Option<f64> {
    type Gpu = f32;
    fn read(p: &Param, given: Option<Input>) -> Result<Self, SolverError> {
        match (given, p.fallback) {
            (Some(g), _) => number_of(p, g).map(Some),
            (None, Fallback::Value(x)) => Ok(Some(x)),
            (None, Fallback::Off) => Ok(None),
            (None, Fallback::Required) => Err(missing(p)),
        }
    }
    fn gpu(&self) -> f32 {
        self.map_or(0.0, limit)
    }
    fn number(&self) -> f64 {
        self.unwrap_or(f64::NAN)
    }
}

impl Value for bool {
    type Gpu = u32;
    fn read(p: &Param, given: Option<Input>) -> Result<Self, SolverError> {
        match (given, p.fallback) {
            (Some(Input::Flag(b)), _) => Ok(b),
            (Some(Input::Number(x)), _) => Err(SolverError::invalid(p.key, x, "must be true or false")),
            (None, Fallback::Value(x)) => Ok(x != 0.0),
            (None, Fallback::Off) => Ok(false),
            (None, Fallback::Required) => Err(missing(p)),
        }
    }
    fn gpu(&self) -> u32 {
        *self as u32
    }
    fn number(&self) -> f64 {
        *self as u8 as f64
    }
}

/// A model's parameter struct (written by [`parameters!`]).
pub trait Parameters: Sized {
    /// Every parameter, in field order.
    const PARAMS: &'static [Param];
    /// The f32 twin (same field names as the WGSL struct of the same model).
    type Gpu: bytemuck::Pod;
    /// Reads and checks every field; a value out of range names its key and the value.
    fn from_inputs(given: &Inputs) -> Result<Self, SolverError>;
    fn to_gpu(&self) -> Self::Gpu;
    /// (key, value) of every field, for manifests and reports.
    fn values(&self) -> Vec<(&'static str, f64)>;

    /// The struct with every fallback: fails when a parameter is required.
    fn fallbacks() -> Result<Self, SolverError> {
        Self::from_inputs(&Inputs::new())
    }

    /// Builds the struct from (key, number) pairs, checked like a script's values: the way Rust
    /// callers (paper presets, benchmarks, tests) get the same validation.
    fn from_numbers(pairs: &[(&str, f64)]) -> Result<Self, SolverError> {
        let given = pairs
            .iter()
            .map(|&(k, x)| (k.to_string(), Input::Number(x)))
            .collect();
        Self::from_inputs(&given)
    }
}

/// The parameter of `params` named `key` (the macro's lookup; the key is always there).
pub fn param(params: &'static [Param], key: &str) -> &'static Param {
    params
        .iter()
        .find(|p| p.key == key)
        .expect("the macro lists every field")
}

/// Declares a model's parameter struct, its GPU twin and its [`Parameters`] description.
///
/// ```ignore
/// parameters! {
///     /// What the model is.
///     pub struct CrackLimits / CrackLimitsGpu {
///         /// Y: the tensile yield stress.
///         yield_stress: f64 = Required, "Pa", Positive;
///     }
/// }
/// ```
#[macro_export]
macro_rules! parameters {
    (
        $(#[$meta:meta])*
        pub struct $name:ident / $gpu:ident {
            $(
                $(#[doc = $doc:literal])*
                $field:ident : $ty:ty = $fallback:expr, $unit:literal, $accepts:expr;
            )*
        }
    ) => {
        $(#[$meta])*
        #[derive(Copy, Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
        pub struct $name {
            $( $(#[doc = $doc])* pub $field: $ty, )*
        }

        #[doc = concat!("f32 twin of [`", stringify!($name), "`] (the WGSL struct of the same name).")]
        #[repr(C)]
        #[derive(Copy, Clone, Debug, Default, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
        pub struct $gpu {
            $( pub $field: <$ty as $crate::model::params::Value>::Gpu, )*
        }

        impl $gpu {
            /// Field names in order (the layout test compares them with WGSL's).
            pub const FIELDS: &'static [&'static str] = &[$(stringify!($field)),*];
        }

        impl $crate::gpu::probe::WgslType for $gpu {
            fn wgsl() -> String {
                stringify!($name).into()
            }
        }

        impl $crate::model::params::Parameters for $name {
            const PARAMS: &'static [$crate::model::params::Param] = {
                #[allow(unused_imports)]
                use $crate::model::params::{Accepts::*, Fallback::*};
                &[$($crate::model::params::Param {
                    key: stringify!($field),
                    unit: $unit,
                    fallback: $fallback,
                    accepts: $accepts,
                    doc: concat!($($doc),*),
                }),*]
            };
            type Gpu = $gpu;

            fn from_inputs(
                given: &$crate::model::params::Inputs,
            ) -> Result<Self, $crate::SolverError> {
                use $crate::model::params::{param, Value};
                Ok($name {
                    $( $field: <$ty as Value>::read(
                        param(Self::PARAMS, stringify!($field)),
                        given.get(stringify!($field)).copied(),
                    )?, )*
                })
            }

            fn to_gpu(&self) -> $gpu {
                use $crate::model::params::Value;
                $gpu { $( $field: self.$field.gpu(), )* }
            }

            fn values(&self) -> Vec<(&'static str, f64)> {
                use $crate::model::params::Value;
                vec![$((stringify!($field), self.$field.number())),*]
            }
        }
    };
}

/// The keys of a parameter list, in order.
pub fn keys(params: &[Param]) -> Vec<&'static str> {
    params.iter().map(|p| p.key).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    parameters! {
        /// A test model.
        pub struct Probe / ProbeGpu {
            /// a required stress
            stress: f64 = Required, "Pa", Positive;
            /// a ratio with a default
            ratio: f64 = Value(0.5), "1", Closed(0.0, 1.0);
            /// off unless given
            cap: Option<f64> = Off, "1", Positive;
            flag: bool = Value(0.0), "1", Flag;
        }
    }

    #[test]
    fn values_are_read_checked_and_defaulted() {
        let p = Probe::from_numbers(&[("stress", 2.0)]).unwrap();
        assert_eq!(
            p,
            Probe {
                stress: 2.0,
                ratio: 0.5,
                cap: None,
                flag: false
            }
        );
        let e = Probe::from_numbers(&[("stress", 2.0), ("ratio", 1.5)]).unwrap_err();
        assert_eq!(
            e.to_string(),
            "invalid value for `ratio`: 1.5 (must lie in [0, 1])"
        );
        assert!(Probe::fallbacks().unwrap_err().to_string().contains("`stress`"));
        let inf = Probe::from_numbers(&[("stress", f64::INFINITY)]).unwrap_err();
        assert!(inf.to_string().contains("`stress`: inf"));
        let mut given = Inputs::new();
        given.insert("stress".into(), Input::Flag(true));
        assert!(Probe::from_inputs(&given).is_err());
    }

    #[test]
    fn the_gpu_twin_keeps_fields_and_switches_off_limits() {
        let p = Probe {
            stress: f64::INFINITY,
            ratio: 0.25,
            cap: None,
            flag: true,
        };
        assert_eq!(
            p.to_gpu(),
            ProbeGpu {
                stress: f32::MAX,
                ratio: 0.25,
                cap: 0.0,
                flag: 1
            }
        );
        assert_eq!(ProbeGpu::FIELDS, keys(Probe::PARAMS).as_slice());
        assert_eq!(Probe::PARAMS[1].doc, " a ratio with a default");
    }
}
