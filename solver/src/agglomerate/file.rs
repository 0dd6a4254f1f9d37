//! Versioned JSON file format for agglomerates.
//!
//! ```text
//! {
//!   "format": "dembpm-agglomerate",    // fixed name, checked on load
//!   "version": 1,                      // format version, checked on load
//!   "length_unit": "m",                // lengths are SI metres
//!   "model": "lf" | "hf",
//!   "diameter": "2.28e-3",             // nominal outer diameter D
//!   "seed": 1,                         // generator seed (u64)
//!   "max_overlap_ratio": "…",          // largest initial overlap / smaller radius
//!   "particle_count": 484,             // redundant, checked on load
//!   "bond_count": 3180,                // redundant, checked on load
//!   "kinds": ["core", "coating", …],   // one per primary
//!   "radii": ["1.25e-4", …],           // one per primary
//!   "positions": [["x", "y", "z"], …], // one per primary, relative to the centre
//!   "bonds": [[i, j, "core" | "coating"], …]   // i < j, sorted
//! }
//! ```
//!
//! Real numbers are written as JSON *strings* holding the shortest decimal that converts back to
//! the same `f64` (e.g. `"1.25e-4"`). The reason is exactness: the JSON number parser of
//! `serde_json` (without its optional `float_roundtrip` feature) is not correctly rounded and
//! returns a neighbouring `f64` for roughly one value in ten of the 17-digit numbers a packing
//! produces, which would break bit-identical reloads. Rust's `str::parse::<f64>` (like Python's
//! `float()`) is correctly rounded, so the strings round-trip exactly. When reading, plain JSON
//! numbers are accepted too (for hand-written files), with the parser's precision.

use std::fmt;
use std::path::Path;

use glam::DVec3;
use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use super::{Agglomerate, AgglomerateError, AgglomerateModel, BondClass, PrimaryKind};

/// Value of the `format` field.
pub const FORMAT_NAME: &str = "dembpm-agglomerate";
/// Version written by [`Agglomerate::save`] and the only one [`Agglomerate::load`] accepts.
pub const FORMAT_VERSION: u64 = 1;

/// An `f64` stored as an exactly round-tripping decimal string.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Real(f64);

impl Serialize for Real {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        // `{:e}` without a precision prints the shortest representation that parses back to the
        // same bits.
        s.serialize_str(&format!("{:e}", self.0))
    }
}

impl<'de> Deserialize<'de> for Real {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Real;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a real number as a decimal string or a JSON number")
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Real, E> {
                v.trim()
                    .parse::<f64>()
                    .map(Real)
                    .map_err(|_| E::custom(format!("`{v}` is not a real number")))
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Real, E> {
                Ok(Real(v))
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Real, E> {
                Ok(Real(v as f64))
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Real, E> {
                Ok(Real(v as f64))
            }
        }
        d.deserialize_any(V)
    }
}

/// Just the identifying fields, read first so that a foreign or newer file is rejected with a
/// precise message instead of a confusing layout error.
#[derive(Deserialize)]
struct Header {
    format: String,
    version: u64,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FileV1 {
    format: String,
    version: u64,
    length_unit: String,
    model: AgglomerateModel,
    diameter: Real,
    seed: u64,
    max_overlap_ratio: Real,
    particle_count: usize,
    bond_count: usize,
    kinds: Vec<PrimaryKind>,
    radii: Vec<Real>,
    positions: Vec<[Real; 3]>,
    bonds: Vec<(u32, u32, BondClass)>,
}

fn json_err(origin: &str) -> impl Fn(serde_json::Error) -> AgglomerateError + '_ {
    move |source| AgglomerateError::Json {
        origin: origin.to_string(),
        source,
    }
}

/// Writes one JSON array with one element per line, which keeps files readable and diffable.
fn push_array<T: Serialize>(
    out: &mut String,
    key: &str,
    items: impl Iterator<Item = T>,
    last: bool,
) -> Result<(), serde_json::Error> {
    out.push_str(&format!("  \"{key}\": ["));
    let mut first = true;
    for item in items {
        out.push_str(if first { "\n    " } else { ",\n    " });
        out.push_str(&serde_json::to_string(&item)?);
        first = false;
    }
    out.push_str(if first { "]" } else { "\n  ]" });
    out.push_str(if last { "\n" } else { ",\n" });
    Ok(())
}

impl Agglomerate {
    /// Serialises to the version-1 JSON text described in the module documentation.
    pub fn to_json_string(&self) -> Result<String, AgglomerateError> {
        self.write_json().map_err(json_err("memory"))
    }

    fn write_json(&self) -> Result<String, serde_json::Error> {
        use serde_json::to_string as js;
        let header = [
            ("format", js(FORMAT_NAME)?),
            ("version", js(&FORMAT_VERSION)?),
            ("length_unit", js("m")?),
            ("model", js(&self.model)?),
            ("diameter", js(&Real(self.diameter))?),
            ("seed", js(&self.seed)?),
            ("max_overlap_ratio", js(&Real(self.max_overlap_ratio))?),
            ("particle_count", js(&self.particle_count())?),
            ("bond_count", js(&self.bond_count())?),
        ];
        let mut out = String::from("{\n");
        for (key, value) in header {
            out.push_str(&format!("  \"{key}\": {value},\n"));
        }
        push_array(&mut out, "kinds", self.kinds.iter(), false)?;
        push_array(&mut out, "radii", self.radii.iter().map(|&r| Real(r)), false)?;
        push_array(
            &mut out,
            "positions",
            self.positions.iter().map(|p| [Real(p.x), Real(p.y), Real(p.z)]),
            false,
        )?;
        push_array(&mut out, "bonds", self.bonds.iter(), true)?;
        out.push_str("}\n");
        Ok(out)
    }

    /// Parses version-1 JSON text (the inverse of [`Agglomerate::to_json_string`]).
    pub fn from_json_str(text: &str) -> Result<Agglomerate, AgglomerateError> {
        Self::parse(text, "a string")
    }

    fn parse(text: &str, origin: &str) -> Result<Agglomerate, AgglomerateError> {
        let header: Header = serde_json::from_str(text).map_err(json_err(origin))?;
        if header.format != FORMAT_NAME {
            return Err(AgglomerateError::WrongFormat {
                origin: origin.to_string(),
                found: header.format,
            });
        }
        if header.version != FORMAT_VERSION {
            return Err(AgglomerateError::UnsupportedVersion {
                origin: origin.to_string(),
                found: header.version,
            });
        }
        let f: FileV1 = serde_json::from_str(text).map_err(json_err(origin))?;
        if f.length_unit != "m" {
            return Err(AgglomerateError::InvalidData(format!(
                "length_unit `{}` is not supported (only `m`)",
                f.length_unit
            )));
        }
        let a = Agglomerate {
            model: f.model,
            diameter: f.diameter.0,
            seed: f.seed,
            positions: f
                .positions
                .iter()
                .map(|p| DVec3::new(p[0].0, p[1].0, p[2].0))
                .collect(),
            radii: f.radii.iter().map(|r| r.0).collect(),
            kinds: f.kinds,
            bonds: f.bonds,
            max_overlap_ratio: f.max_overlap_ratio.0,
        };
        if f.particle_count != a.particle_count() || f.bond_count != a.bond_count() {
            return Err(AgglomerateError::InvalidData(format!(
                "header says {} particles and {} bonds, the arrays hold {} and {}",
                f.particle_count,
                f.bond_count,
                a.particle_count(),
                a.bond_count()
            )));
        }
        a.validate()?;
        Ok(a)
    }

    /// Writes the agglomerate to `path` (version-1 JSON).
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), AgglomerateError> {
        let path = path.as_ref();
        let text = self.to_json_string()?;
        std::fs::write(path, text).map_err(|source| AgglomerateError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads an agglomerate from `path`, rejecting other formats and versions.
    pub fn load(path: impl AsRef<Path>) -> Result<Agglomerate, AgglomerateError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| AgglomerateError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, &format!("file `{}`", path.display()))
    }
}
