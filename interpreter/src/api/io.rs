//! Files and draws for long studies that must survive an interruption: `read_json`, `write_json`,
//! `file_exists`, `remove_file`, `create_dir`, `csv_appender(path, columns)` with `.rows` and `.add_row(row)`,
//! `write_csv(path, columns, rows)`, `read_csv(path)` and `counter_uniform(seed, a, b, c, d)`.
//!
//! A sweep or a swarm resumes from what these leave on disk, so they are written for exactness:
//! numbers go to text in their shortest round-trip form and come back bit for bit, a checkpoint is
//! replaced atomically, a CSV row is on disk when `add_row` returns, and a random number is a pure
//! function of its key, so a resumed run needs no generator state.

use crate::context::RunContext;
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::{as_number, shown};
use dembpm_solver::model::counter_rng::philox4x32;
use dembpm_solver::output::csv::CsvAppender;
use dembpm_solver::output::format_f64;
use rhai::plugin::*;
use rhai::{Array, Map, INT};
use std::path::Path;
use std::sync::{Arc, Mutex, MutexGuard};

/// A CSV file being extended row by row; clones share the file.
#[derive(Clone, Debug)]
pub struct CsvRows {
    file: Arc<Mutex<Rows>>,
}

#[derive(Debug)]
struct Rows {
    appender: CsvAppender,
    /// The rows in the file: those found when it was opened, then those added.
    all: Vec<Vec<f64>>,
}

impl CsvRows {
    fn lock(&self) -> MutexGuard<'_, Rows> {
        // A panic caught while the rows were held leaves plain data behind: keep using it.
        self.file.lock().unwrap_or_else(|e| e.into_inner())
    }
}

fn texts(ctx: &NativeCallContext, what: &str, list: &Array) -> ScriptResult<Vec<String>> {
    list.iter()
        .enumerate()
        .map(|(k, v)| {
            v.clone().into_string().map_err(|_| {
                script_error(format!(
                    "{what}: element {k} must be a string, got {}",
                    shown(ctx.engine(), v)
                ))
            })
        })
        .collect()
}

fn numbers_array(values: &[f64]) -> Array {
    values.iter().map(|&v| v.into()).collect()
}

/// Checkpoints are rewritten after every step of a long study: writing a sibling file and renaming
/// it over the old one means an interruption leaves either the old or the new file, never half.
fn replace_atomically(path: &Path, text: &str) -> std::io::Result<()> {
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".partial");
    std::fs::write(&tmp, text)?;
    std::fs::rename(&tmp, path)
}

/// One CSV field: numbers in their exact form, text as it is (it cannot be quoted here, so
/// characters that would need quoting are refused).
fn csv_field(ctx: &NativeCallContext, row: usize, col: usize, v: &Dynamic) -> ScriptResult<String> {
    if let Ok(i) = v.as_int() {
        return Ok(i.to_string());
    }
    if let Some(x) = as_number(v) {
        return Ok(format_f64(x));
    }
    match v.clone().into_string() {
        Ok(s) if !s.contains([',', '"', '\n', '\r']) => Ok(s),
        Ok(s) => Err(script_error(format!(
            "write_csv: row {row}, column {col}: {s:?} contains a comma, quote or line break"
        ))),
        Err(_) => Err(script_error(format!(
            "write_csv: row {row}, column {col} must be a number or a string, got {}",
            shown(ctx.engine(), v)
        ))),
    }
}

/// A counter word of a draw: the key parts must fit the generator's 32-bit words.
fn word(name: &str, value: INT) -> ScriptResult<u32> {
    u32::try_from(value).map_err(|_| {
        script_error(format!(
            "counter_uniform: `{name}` = {value}: must lie in [0, 4294967295]"
        ))
    })
}

#[export_module]
pub mod functions {
    use super::*;

    /// The name scripts see for a CSV file opened by `csv_appender`.
    #[allow(non_camel_case_types, dead_code)]
    pub type csv_appender = CsvRows;

    /// Any JSON value: a map for an object, an array, a number, a string, a bool, `()` for null.
    /// Numbers are parsed exactly (floats stay floats, integers integers).
    #[rhai_fn(return_raw)]
    pub fn read_json(ctx: NativeCallContext, path: &str) -> ScriptResult<Dynamic> {
        let text =
            std::fs::read_to_string(path).map_err(|e| script_error(format!("read_json: {path}: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        // The engine's own JSON reader parses numbers with the correctly rounded float parser and
        // accepts an object only: wrapping the file in one admits every JSON value.
        let wrapped = format!("{{\"value\": {text}\n}}");
        let mut map = ctx
            .engine()
            .parse_json(&wrapped, true)
            .map_err(|e| script_error(format!("read_json: {path}: not valid JSON ({e})")))?;
        Ok(map.remove("value").unwrap_or(Dynamic::UNIT))
    }

    /// Writes a map, array, number, string or bool as indented JSON, replacing the file
    /// atomically. Non-finite numbers are refused: JSON has no spelling for them.
    #[rhai_fn(return_raw)]
    pub fn write_json(ctx: NativeCallContext, path: &str, value: Dynamic) -> ScriptResult<()> {
        let json = rhai::serde::from_dynamic::<serde_json::Value>(&value).map_err(|_| {
            script_error(format!(
                "write_json: {path}: the value must be a number, string, bool, array or map, got {}",
                shown(ctx.engine(), &value)
            ))
        })?;
        if text_has_null(&json) {
            return Err(script_error(format!(
                "write_json: {path}: the value holds NaN, an infinity or (): JSON cannot represent them"
            )));
        }
        let text = serde_json::to_string_pretty(&json).or_script()? + "\n";
        let run = RunContext::of(&ctx);
        let file = run.write_path("write_json", path)?;
        replace_atomically(&file, &text).map_err(|e| script_error(format!("write_json: {path}: {e}")))?;
        run.wrote(&file);
        Ok(())
    }

    /// Writes text as it is (a report, a note), replacing the file atomically.
    #[rhai_fn(return_raw)]
    pub fn write_text(ctx: NativeCallContext, path: &str, text: &str) -> ScriptResult<()> {
        let run = RunContext::of(&ctx);
        let file = run.write_path("write_text", path)?;
        replace_atomically(&file, text).map_err(|e| script_error(format!("write_text: {path}: {e}")))?;
        run.wrote(&file);
        Ok(())
    }

    pub fn file_exists(path: &str) -> bool {
        Path::new(path).is_file()
    }

    /// Creates a folder and any missing parents; one that exists already is fine.
    #[rhai_fn(return_raw)]
    pub fn create_dir(ctx: NativeCallContext, path: &str) -> ScriptResult<()> {
        let dir = RunContext::of(&ctx).write_path("create_dir", path)?;
        std::fs::create_dir_all(dir).map_err(|e| script_error(format!("create_dir: {path}: {e}")))
    }

    /// Removes a file; `true` if there was one.
    #[rhai_fn(return_raw)]
    pub fn remove_file(ctx: NativeCallContext, path: &str) -> ScriptResult<bool> {
        match std::fs::remove_file(RunContext::of(&ctx).write_path("remove_file", path)?) {
            Ok(()) => Ok(true),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(false),
            Err(e) => Err(script_error(format!("remove_file: {path}: {e}"))),
        }
    }

    /// Opens `path` for adding rows under the header `columns`: a missing file is created, an
    /// existing one with the same header is continued (a row cut short by an interruption is
    /// dropped), one with another header is an error.
    #[rhai_fn(return_raw)]
    pub fn csv_appender(ctx: NativeCallContext, path: &str, columns: Array) -> ScriptResult<CsvRows> {
        let columns = texts(&ctx, "csv_appender columns", &columns)?;
        let run = RunContext::of(&ctx);
        let file = run.write_path("csv_appender", path)?;
        let appender =
            CsvAppender::resume(&file, &columns).map_err(|e| script_error(format!("csv_appender: {e}")))?;
        run.wrote(&file);
        let all = appender.existing_rows().to_vec();
        Ok(CsvRows {
            file: Arc::new(Mutex::new(Rows { appender, all })),
        })
    }

    /// The rows in the file, each an array of floats.
    #[rhai_fn(get = "rows", pure)]
    pub fn rows(table: &mut CsvRows) -> Array {
        table
            .lock()
            .all
            .iter()
            .map(|r| Dynamic::from_array(numbers_array(r)))
            .collect()
    }

    /// Appends one row of numbers (one per column); it is on disk when this returns.
    #[rhai_fn(return_raw)]
    pub fn add_row(ctx: NativeCallContext, table: &mut CsvRows, row: Array) -> ScriptResult<()> {
        let values = numbers_or_nan(&ctx, &row)?;
        let mut rows = table.lock();
        rows.appender.append(&values).or_script()?;
        rows.all.push(values);
        Ok(())
    }

    #[rhai_fn(name = "to_string", name = "to_debug", pure)]
    pub fn csv_text(table: &mut CsvRows) -> String {
        let rows = table.lock();
        format!(
            "csv_appender({}, {} rows)",
            rows.appender.path().display(),
            rows.all.len()
        )
    }

    /// Writes a whole table at once, replacing the file: `columns` names the header, each row is
    /// an array of numbers and strings (e.g. a parameter name and its ranking).
    #[rhai_fn(return_raw)]
    pub fn write_csv(ctx: NativeCallContext, path: &str, columns: Array, rows: Array) -> ScriptResult<()> {
        let header = texts(&ctx, "write_csv columns", &columns)?;
        let mut text = header.join(",") + "\n";
        for (r, row) in rows.iter().enumerate() {
            let cells = row.clone().try_cast::<Array>().ok_or_else(|| {
                script_error(format!(
                    "write_csv: row {r} must be an array, got {}",
                    shown(ctx.engine(), row)
                ))
            })?;
            if cells.len() != header.len() {
                return Err(script_error(format!(
                    "write_csv: row {r} has {} values for {} columns",
                    cells.len(),
                    header.len()
                )));
            }
            let fields = cells
                .iter()
                .enumerate()
                .map(|(c, v)| csv_field(&ctx, r, c, v))
                .collect::<ScriptResult<Vec<_>>>()?;
            text.push_str(&(fields.join(",") + "\n"));
        }
        let run = RunContext::of(&ctx);
        let file = run.write_path("write_csv", path)?;
        replace_atomically(&file, &text).map_err(|e| script_error(format!("write_csv: {path}: {e}")))?;
        run.wrote(&file);
        Ok(())
    }

    /// A whole CSV table as text: `#{ columns, rows }`, each row an array of its fields (trimmed,
    /// unquoted: the format `write_csv` writes), so a script can check and convert each value and
    /// name the row it came from. Row k (from 0) is line k + 2 of the file: a blank line inside
    /// the table is a row of the wrong width, not skipped.
    #[rhai_fn(return_raw)]
    pub fn read_csv(ctx: NativeCallContext, path: &str) -> ScriptResult<Map> {
        let text =
            std::fs::read_to_string(path).map_err(|e| script_error(format!("read_csv: {path}: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        let fields = |line: &str| -> Vec<String> { line.split(',').map(|f| f.trim().to_string()).collect() };
        let mut lines = text.trim_end().lines();
        let header = fields(lines.next().unwrap_or("").trim_start_matches('\u{feff}'));
        if header.iter().all(String::is_empty) {
            return Err(script_error(format!("read_csv: {path}: no header line")));
        }
        if let Some(k) = (1..header.len()).find(|&k| header[..k].contains(&header[k])) {
            return Err(script_error(format!(
                "read_csv: {path}: column {:?} appears twice in the header",
                header[k]
            )));
        }
        let mut rows = Array::new();
        for (k, line) in lines.enumerate() {
            let row = fields(line);
            if row.len() != header.len() {
                return Err(script_error(format!(
                    "read_csv: {path}:{}: {} fields for the {} columns of the header",
                    k + 2,
                    row.len(),
                    header.len()
                )));
            }
            rows.push(Dynamic::from_array(row.into_iter().map(Dynamic::from).collect()));
        }
        let mut table = Map::new();
        table.insert(
            "columns".into(),
            Dynamic::from_array(header.into_iter().map(Dynamic::from).collect()),
        );
        table.insert("rows".into(), Dynamic::from_array(rows));
        Ok(table)
    }

    /// U uniform in the open interval (0, 1), a pure function of (seed, a, b, c, d): e.g. (seed,
    /// iteration, particle, dimension, purpose). 53 random bits from one Philox4x32-10 block.
    #[rhai_fn(return_raw)]
    pub fn counter_uniform(seed: INT, a: INT, b: INT, c: INT, d: INT) -> ScriptResult<f64> {
        let seed = u64::try_from(seed)
            .map_err(|_| script_error(format!("counter_uniform: `seed` = {seed}: must be >= 0")))?;
        let counter = [word("a", a)?, word("b", b)?, word("c", c)?, word("d", d)?];
        let out = philox4x32(counter, [seed as u32, (seed >> 32) as u32]);
        // 32 bits of one word and the top 21 of the next make a 53-bit integer m; (m + ½)/2^53
        // is the midpoint of one of 2^53 equal cells, so 0 and 1 never occur.
        let m = (u64::from(out[0]) << 21) | u64::from(out[1] >> 11);
        Ok((m as f64 + 0.5) / (1u64 << 53) as f64)
    }
}

/// A JSON tree holds `null` where the script value held NaN, an infinity or `()`.
fn text_has_null(v: &serde_json::Value) -> bool {
    match v {
        serde_json::Value::Null => true,
        serde_json::Value::Array(a) => a.iter().any(text_has_null),
        serde_json::Value::Object(m) => m.values().any(text_has_null),
        _ => false,
    }
}

/// A row for a numeric CSV: numbers as they are; `()` (a result a failed run did not produce)
/// becomes NaN, which the file spells `NaN` and reads back as NaN.
fn numbers_or_nan(ctx: &NativeCallContext, row: &Array) -> ScriptResult<Vec<f64>> {
    row.iter()
        .enumerate()
        .map(|(k, v)| match as_number(v) {
            Some(x) => Ok(x),
            None if v.is_unit() => Ok(f64::NAN),
            None => Err(script_error(format!(
                "add_row: element {k} must be a number or (), got {}",
                shown(ctx.engine(), v)
            ))),
        })
        .collect()
}
