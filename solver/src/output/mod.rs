//! Result files: CSV tables, VTK frames for ParaView and a JSON run manifest.
//!
//! Everything here works on plain slices and numbers rather than on the
//! scene types, so that the file formats can be tested on their own and do not
//! have to change whenever the simulation state is reorganised.

pub mod csv;
pub mod manifest;
pub mod vtk;

use std::path::{Path, PathBuf};

/// Failure while writing or reading a result file.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The operating system refused an operation on `path`.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// A text file could not be understood; `line` counts from 1.
    #[error("{}:{line}: {message}", path.display())]
    Parse {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// The data handed to a writer is inconsistent (lengths, indices, shapes).
    #[error("{0}")]
    Invalid(String),
    /// A JSON document could not be produced or read back.
    #[error("{}: {source}", path.display())]
    Json {
        path: PathBuf,
        #[source]
        source: serde_json::Error,
    },
}

/// Result type of this module.
pub type Result<T> = std::result::Result<T, OutputError>;

/// Attaches the path to an I/O error, because a bare "permission denied" is
/// useless when a run writes dozens of files.
pub(crate) fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Displays an `f64` so that parsing the text gives back the identical value.
///
/// Rust's shortest round-trip formatting is used in both branches; exponent
/// notation is chosen only for very large or very small magnitudes, where the
/// plain form would spell out hundreds of zeros. Being a `Display` wrapper, it
/// lets large files be written without a temporary string per number.
#[derive(Debug, Clone, Copy)]
pub struct Exact(pub f64);

impl std::fmt::Display for Exact {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e15).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// [`Exact`] as a string.
pub fn format_f64(x: f64) -> String {
    Exact(x).to_string()
}

#[cfg(test)]
mod tests {
    use super::format_f64;

    #[test]
    fn formatted_numbers_round_trip_exactly() {
        let values = [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            -2.5e-9,
            6.02214076e23,
            f64::MIN_POSITIVE,
            f64::MAX,
            5e-324,
            123456789.125,
        ];
        for v in values {
            let text = format_f64(v);
            let back: f64 = text.parse().unwrap();
            assert_eq!(back.to_bits(), v.to_bits(), "{v} -> {text}");
            assert!(text.len() < 30, "{text}");
        }
    }

    #[test]
    fn non_finite_values_parse_back() {
        for v in [f64::INFINITY, f64::NEG_INFINITY] {
            assert_eq!(format_f64(v).parse::<f64>().unwrap(), v);
        }
        assert!(format_f64(f64::NAN).parse::<f64>().unwrap().is_nan());
    }
}
