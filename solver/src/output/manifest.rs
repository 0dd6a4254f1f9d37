//! A JSON record of how a run was made — program version, script, arguments,
//! seed, compute backend, timing and the files it produced — written next to
//! the results so that any output can be traced back and reproduced.

use super::{io_error, OutputError, Result};
use serde::{Deserialize, Serialize};
use serde_json::{Map, Value};
use std::path::Path;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

/// Description of one run. Missing fields read back as their defaults, so
/// manifests from older versions stay readable.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(default)]
pub struct Manifest {
    pub program: String,
    pub version: String,
    /// Path of the script that was run, if any.
    pub script: Option<String>,
    /// The command line as given.
    pub arguments: Vec<String>,
    /// Named script parameters after defaults and overrides were applied.
    pub parameters: Map<String, Value>,
    pub seed: Option<u64>,
    /// Compute backend, e.g. `cpu` or `gpu`.
    pub backend: String,
    /// Name of the GPU adapter, when one was used.
    pub adapter: Option<String>,
    /// Start time, RFC 3339 in UTC to the second.
    pub started_utc: String,
    /// Wall-clock duration of the run, s.
    pub wall_s: f64,
    /// Files written by the run.
    pub outputs: Vec<String>,
    /// Anything else worth keeping (summary results, tolerances, …).
    pub extra: Map<String, Value>,
    /// When the manifest was created, for measuring `wall_s`.
    #[serde(skip)]
    clock: Option<Instant>,
}

impl Manifest {
    /// A manifest for a run starting now on `backend`.
    pub fn new(backend: impl Into<String>) -> Self {
        Manifest {
            program: "dembpm".into(),
            version: env!("CARGO_PKG_VERSION").into(),
            backend: backend.into(),
            started_utc: rfc3339_utc(SystemTime::now()),
            clock: Some(Instant::now()),
            ..Default::default()
        }
    }

    /// Adds a produced file, once, however often it is rewritten.
    pub fn record_output(&mut self, path: impl AsRef<Path>) {
        let name = path.as_ref().display().to_string();
        if !self.outputs.contains(&name) {
            self.outputs.push(name);
        }
    }

    /// Sets `wall_s` to the time elapsed since [`Manifest::new`]; it may be
    /// called repeatedly, for example before each intermediate write.
    pub fn stop_clock(&mut self) {
        if let Some(start) = self.clock {
            self.wall_s = start.elapsed().as_secs_f64();
        }
    }

    /// The manifest as indented JSON.
    pub fn to_json(&self) -> String {
        // Only maps with string keys and plain values are involved, which
        // serde_json always manages to serialise.
        serde_json::to_string_pretty(self).expect("manifest is serialisable") + "\n"
    }

    /// Writes the manifest as indented JSON.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        if !self.wall_s.is_finite() {
            return Err(OutputError::Invalid(format!(
                "wall time {} is not finite",
                self.wall_s
            )));
        }
        std::fs::write(path, self.to_json()).map_err(io_error(path))
    }

    /// Reads a manifest written by [`Manifest::write`].
    pub fn read(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(io_error(path))?;
        serde_json::from_str(&text).map_err(|source| OutputError::Json {
            path: path.to_path_buf(),
            source,
        })
    }
}

/// Formats a time as `YYYY-MM-DDThh:mm:ssZ`, dropping fractions of a second.
pub fn rfc3339_utc(time: SystemTime) -> String {
    let seconds = match time.duration_since(UNIX_EPOCH) {
        Ok(after) => after.as_secs() as i64,
        // Round down, so 0.5 s before the epoch is 23:59:59 of the day before.
        Err(before) => {
            let d = before.duration();
            -(d.as_secs() as i64) - i64::from(d.subsec_nanos() > 0)
        }
    };
    rfc3339_from_unix(seconds)
}

/// Formats seconds since 1970-01-01T00:00:00Z (leap seconds not counted, as
/// in Unix time) as an RFC 3339 UTC timestamp.
pub fn rfc3339_from_unix(seconds: i64) -> String {
    let days = seconds.div_euclid(86_400);
    let of_day = seconds.rem_euclid(86_400);
    let (year, month, day) = civil_from_days(days);
    format!(
        "{year:04}-{month:02}-{day:02}T{:02}:{:02}:{:02}Z",
        of_day / 3600,
        of_day / 60 % 60,
        of_day % 60
    )
}

/// Converts days since 1970-01-01 to a proleptic Gregorian (year, month, day).
///
/// The count is moved to start on 1 March of year 0, so that the leap day is
/// the last day of each shifted year and every irregularity sits at the end
/// of a block: 400-year cycles of 146 097 days, centuries of 36 524 days (the
/// fourth one day longer), four-year blocks of 1 461 days (the last one of a
/// century one day shorter, except in the fourth century) and years of 365
/// days (the fourth one day longer). Capping each quotient absorbs the extra
/// day into the block it belongs to.
fn civil_from_days(days: i64) -> (i64, u32, u32) {
    const DAYS_TO_MARCH_1_YEAR_0: i64 = 719_468;
    let shifted = days + DAYS_TO_MARCH_1_YEAR_0;
    let cycle = shifted.div_euclid(146_097);
    let in_cycle = shifted.rem_euclid(146_097);
    let century = (in_cycle / 36_524).min(3);
    let in_century = in_cycle - century * 36_524;
    let block = in_century / 1_461;
    let in_block = in_century - block * 1_461;
    let year_in_block = (in_block / 365).min(3);
    let day_of_year = in_block - year_in_block * 365;
    let march_based_year = 400 * cycle + 100 * century + 4 * block + year_in_block;

    // First day of each month, counted from 1 March.
    const MONTH_STARTS: [i64; 12] = [0, 31, 61, 92, 122, 153, 184, 214, 245, 275, 306, 337];
    let index = MONTH_STARTS
        .iter()
        .rposition(|&start| start <= day_of_year)
        .unwrap_or(0);
    let day = (day_of_year - MONTH_STARTS[index] + 1) as u32;
    // Index 0 is March; indices 10 and 11 are January and February of the
    // following calendar year.
    let month = (index as u32 + 2) % 12 + 1;
    let year = march_based_year + i64::from(index >= 10);
    (year, month, day)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn known_timestamps() {
        let cases = [
            (0, "1970-01-01T00:00:00Z"),
            (951_782_400, "2000-02-29T00:00:00Z"),
            (951_868_799, "2000-02-29T23:59:59Z"),
            (951_868_800, "2000-03-01T00:00:00Z"),
            (1_709_208_000, "2024-02-29T12:00:00Z"),
            (4_107_542_400, "2100-03-01T00:00:00Z"),
            (253_402_300_799, "9999-12-31T23:59:59Z"),
            (-1, "1969-12-31T23:59:59Z"),
            (-62_135_596_800, "0001-01-01T00:00:00Z"),
        ];
        for (seconds, expected) in cases {
            assert_eq!(rfc3339_from_unix(seconds), expected, "{seconds}");
        }
    }

    #[test]
    fn system_time_is_rounded_down() {
        let t = UNIX_EPOCH + Duration::from_millis(951_782_400_999);
        assert_eq!(rfc3339_utc(t), "2000-02-29T00:00:00Z");
        let before = UNIX_EPOCH - Duration::from_millis(500);
        assert_eq!(rfc3339_utc(before), "1969-12-31T23:59:59Z");
    }

    /// Walks the calendar one day at a time and checks every date against the
    /// block arithmetic, across several 400-year cycles either side of 1970.
    #[test]
    fn agrees_with_day_by_day_counting() {
        fn length(year: i64, month: u32) -> u32 {
            let leap = (year % 4 == 0 && year % 100 != 0) || year % 400 == 0;
            match month {
                2 if leap => 29,
                2 => 28,
                4 | 6 | 9 | 11 => 30,
                _ => 31,
            }
        }
        let start = -3 * 146_097; // 1200 years before 1970
        let (mut y, mut m, mut d) = civil_from_days(start);
        assert_eq!((y, m, d), (770, 1, 1));
        for days in start..start + 6 * 146_097 {
            assert_eq!(civil_from_days(days), (y, m, d), "{days}");
            d += 1;
            if d > length(y, m) {
                d = 1;
                m += 1;
                if m > 12 {
                    m = 1;
                    y += 1;
                }
            }
        }
    }

    #[test]
    fn manifest_round_trip() {
        let dir = std::env::temp_dir().join(format!("dembpm-output-manifest-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("manifest.json");

        let mut m = Manifest::new("cpu");
        m.script = Some("examples/beam.rhai".into());
        m.arguments = vec!["run".into(), "examples/beam.rhai".into()];
        m.parameters.insert("E_Pa".into(), 2.1e11.into());
        m.seed = Some(u64::MAX);
        m.adapter = Some("Test \"adapter\"".into());
        m.record_output("out/a.csv");
        m.record_output("out/a.csv");
        m.record_output("out/b.vtu");
        m.extra.insert("peak_force_N".into(), 12.5.into());
        m.stop_clock();
        m.write(&path).unwrap();

        let back = Manifest::read(&path).unwrap();
        assert_eq!(back.program, "dembpm");
        assert_eq!(back.version, env!("CARGO_PKG_VERSION"));
        assert_eq!(back.script, m.script);
        assert_eq!(back.arguments, m.arguments);
        assert_eq!(back.parameters, m.parameters);
        assert_eq!(back.seed, Some(u64::MAX));
        assert_eq!(back.backend, "cpu");
        assert_eq!(back.adapter, m.adapter);
        assert_eq!(back.started_utc, m.started_utc);
        assert_eq!(back.wall_s, m.wall_s);
        assert_eq!(back.outputs, vec!["out/a.csv", "out/b.vtu"]);
        assert_eq!(back.extra, m.extra);
        assert!(m.wall_s >= 0.0);
        assert_eq!(m.started_utc.len(), 20);
        assert!(m.started_utc.ends_with('Z'));

        std::fs::write(&path, "{\"program\": \"dembpm\"}").unwrap();
        let sparse = Manifest::read(&path).unwrap();
        assert!(sparse.outputs.is_empty() && sparse.seed.is_none());
        std::fs::write(&path, "{").unwrap();
        assert!(matches!(Manifest::read(&path), Err(OutputError::Json { .. })));
    }
}
