//! Comma-separated tables whose header names carry units, e.g.
//! `displacement_m,force_N`, so a file stays self-describing when it is
//! opened in a spreadsheet or plotted months later.

use super::{format_f64, io_error, OutputError, Result};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// A small in-memory table: named columns and rows of equal width.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    pub columns: Vec<String>,
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    /// An empty table with the given column names (units in the names).
    pub fn new<S: AsRef<str>>(columns: &[S]) -> Self {
        Table {
            columns: columns.iter().map(|c| c.as_ref().to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Adds a row, refusing one whose width differs from the header, because
    /// a ragged CSV silently shifts values into the wrong columns downstream.
    pub fn push(&mut self, row: &[f64]) -> Result<()> {
        check_width(row, self.columns.len())?;
        self.rows.push(row.to_vec());
        Ok(())
    }

    /// The values of the column called `name`, if there is one.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let index = self.columns.iter().position(|c| c == name)?;
        Some(self.rows.iter().map(|r| r[index]).collect())
    }

    /// The whole table as CSV text, header first.
    pub fn to_csv(&self) -> Result<String> {
        let mut text = header_line(&self.columns)?;
        for row in &self.rows {
            check_width(row, self.columns.len())?;
            text.push_str(&row_line(row));
        }
        Ok(text)
    }

    /// Writes the table to `path`, replacing any previous file.
    pub fn write(&self, path: impl AsRef<Path>) -> Result<()> {
        let path = path.as_ref();
        let text = self.to_csv()?;
        std::fs::write(path, text).map_err(io_error(path))
    }
}

/// Appends rows to a CSV file one at a time, so a long parameter sweep keeps
/// every finished result even if it is interrupted, and can be resumed.
///
/// Each row is handed to the operating system in a single write before
/// [`CsvAppender::append`] returns, so a crash of the program cannot lose a
/// row that was reported as written.
#[derive(Debug)]
pub struct CsvAppender {
    path: PathBuf,
    file: File,
    width: usize,
    existing: Vec<Vec<f64>>,
}

impl CsvAppender {
    /// Starts a new file with the given header, replacing any previous one.
    pub fn create<S: AsRef<str>>(path: impl AsRef<Path>, columns: &[S]) -> Result<Self> {
        let path = path.as_ref().to_path_buf();
        let header = header_line(columns)?;
        let mut file = File::create(&path).map_err(io_error(&path))?;
        file.write_all(header.as_bytes()).map_err(io_error(&path))?;
        Ok(CsvAppender {
            path,
            file,
            width: columns.len(),
            existing: Vec::new(),
        })
    }

    /// Continues the file at `path` if it exists, otherwise creates it.
    ///
    /// An existing file must have exactly this header; a different header
    /// means the file belongs to another study, and appending to it would mix
    /// incompatible results, so that is an error. Rows already present are
    /// available from [`CsvAppender::existing_rows`] so the caller can skip
    /// the work they represent. A last line without its newline is taken to
    /// be a row cut short by an interruption and is removed.
    pub fn resume<S: AsRef<str>>(path: impl AsRef<Path>, columns: &[S]) -> Result<Self> {
        let path = path.as_ref();
        let text = match std::fs::read_to_string(path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Self::create(path, columns),
            Err(e) => return Err(io_error(path)(e)),
        };
        if text.trim().is_empty() {
            return Self::create(path, columns);
        }
        let complete_len = text.rfind('\n').map_or(0, |i| i + 1);
        let existing = parse_existing(path, &text[..complete_len], columns)?;
        let file = OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io_error(path))?;
        file.set_len(complete_len as u64).map_err(io_error(path))?;
        let mut appender = CsvAppender {
            path: path.to_path_buf(),
            file,
            width: columns.len(),
            existing,
        };
        if complete_len == 0 {
            // Only a header fragment survived; start the file afresh.
            let header = header_line(columns)?;
            appender.write_raw(&header)?;
        } else {
            use std::io::Seek;
            appender
                .file
                .seek(std::io::SeekFrom::End(0))
                .map_err(io_error(path))?;
        }
        Ok(appender)
    }

    /// Rows that were already in the file when it was resumed.
    pub fn existing_rows(&self) -> &[Vec<f64>] {
        &self.existing
    }

    /// The file being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Writes one row; it is in the file when this returns.
    pub fn append(&mut self, row: &[f64]) -> Result<()> {
        check_width(row, self.width)?;
        self.write_raw(&row_line(row))
    }

    fn write_raw(&mut self, text: &str) -> Result<()> {
        self.file
            .write_all(text.as_bytes())
            .and_then(|_| self.file.flush())
            .map_err(io_error(&self.path))
    }
}

/// Reads a two-column numeric file such as a measured force–displacement
/// curve exported from a spreadsheet or a test machine.
///
/// Accepted: an optional header line (recognised because none of its fields
/// is a number), values separated by commas or by blanks/tabs, blank lines,
/// and lines starting with `#`. Any other problem is reported with its line
/// number, since such files are usually edited by hand.
pub fn read_two_columns(path: impl AsRef<Path>) -> Result<(Vec<f64>, Vec<f64>)> {
    let path = path.as_ref();
    let text = std::fs::read_to_string(path).map_err(io_error(path))?;
    let (mut xs, mut ys) = (Vec::new(), Vec::new());
    let mut seen_content = false;
    for (index, line) in text.lines().enumerate() {
        let line = strip_noise(line, index);
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields = split_fields(line);
        let first_content = !seen_content;
        seen_content = true;
        if first_content && fields.iter().all(|f| f.parse::<f64>().is_err()) {
            continue;
        }
        let values = parse_fields(path, index + 1, &fields, 2)?;
        xs.push(values[0]);
        ys.push(values[1]);
    }
    if xs.is_empty() {
        return Err(OutputError::Parse {
            path: path.to_path_buf(),
            line: text.lines().count().max(1),
            message: "no data rows".into(),
        });
    }
    Ok((xs, ys))
}

/// Removes surrounding blanks, and a byte-order mark at the very start, which
/// some spreadsheet programs put in front of exported files.
fn strip_noise(line: &str, index: usize) -> &str {
    let line = if index == 0 {
        line.trim_start_matches('\u{feff}')
    } else {
        line
    };
    line.trim()
}

/// Splits on commas when the line has any, otherwise on runs of whitespace.
fn split_fields(line: &str) -> Vec<&str> {
    if line.contains(',') {
        line.split(',').map(str::trim).collect()
    } else {
        line.split_whitespace().collect()
    }
}

fn parse_fields(path: &Path, line: usize, fields: &[&str], width: usize) -> Result<Vec<f64>> {
    let error = |message: String| OutputError::Parse {
        path: path.to_path_buf(),
        line,
        message,
    };
    if fields.len() != width {
        return Err(error(format!("expected {width} values, found {}", fields.len())));
    }
    fields
        .iter()
        .enumerate()
        .map(|(column, field)| {
            field
                .parse::<f64>()
                .map_err(|_| error(format!("bad number {field:?} in column {}", column + 1)))
        })
        .collect()
}

fn parse_existing<S: AsRef<str>>(path: &Path, text: &str, columns: &[S]) -> Result<Vec<Vec<f64>>> {
    let expected: Vec<&str> = columns.iter().map(|c| c.as_ref().trim()).collect();
    let mut lines = text.lines().enumerate();
    if let Some((index, header)) = lines.next() {
        let found: Vec<&str> = split_fields(strip_noise(header, index));
        if found != expected {
            return Err(OutputError::Parse {
                path: path.to_path_buf(),
                line: 1,
                message: format!(
                    "header {:?} does not match the expected {:?}",
                    found.join(","),
                    expected.join(",")
                ),
            });
        }
    }
    let mut rows = Vec::new();
    for (index, line) in lines {
        let line = line.trim();
        if !line.is_empty() {
            rows.push(parse_fields(
                path,
                index + 1,
                &split_fields(line),
                expected.len(),
            )?);
        }
    }
    Ok(rows)
}

/// Column names are written unquoted, so they must not contain the characters
/// that would need quoting.
fn header_line<S: AsRef<str>>(columns: &[S]) -> Result<String> {
    if columns.is_empty() {
        return Err(OutputError::Invalid("a table needs at least one column".into()));
    }
    let mut names = Vec::with_capacity(columns.len());
    for name in columns {
        let name = name.as_ref().trim();
        if name.is_empty() || name.contains([',', '"', '\n', '\r']) {
            return Err(OutputError::Invalid(format!(
                "column name {name:?} is empty or contains a comma, quote or line break"
            )));
        }
        names.push(name);
    }
    Ok(names.join(",") + "\n")
}

fn row_line(row: &[f64]) -> String {
    let fields: Vec<String> = row.iter().map(|&v| format_f64(v)).collect();
    fields.join(",") + "\n"
}

fn check_width(row: &[f64], width: usize) -> Result<()> {
    if row.len() == width {
        Ok(())
    } else {
        Err(OutputError::Invalid(format!(
            "row has {} values but the table has {width} columns",
            row.len()
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("dembpm-output-csv-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("data.csv")
    }

    #[test]
    fn table_writes_header_and_exact_values() {
        let path = scratch("table");
        let mut table = Table::new(&["displacement_m", "force_N"]);
        table.push(&[0.0, 0.0]).unwrap();
        table.push(&[1.0 / 3.0, -2.5e-9]).unwrap();
        assert!(table.push(&[1.0]).is_err());
        table.write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.starts_with("displacement_m,force_N\n"));
        let (x, y) = read_two_columns(&path).unwrap();
        assert_eq!(x, vec![0.0, 1.0 / 3.0]);
        assert_eq!(y, vec![0.0, -2.5e-9]);
        assert_eq!(table.column("force_N").unwrap(), y);
        assert!(table.column("nothing").is_none());
    }

    #[test]
    fn bad_column_names_are_refused() {
        assert!(Table::new(&["a,b"]).to_csv().is_err());
        assert!(Table::new::<&str>(&[]).to_csv().is_err());
    }

    #[test]
    fn appender_resumes_and_drops_a_cut_row() {
        let path = scratch("resume");
        {
            let mut a = CsvAppender::create(&path, &["k_N_per_m", "peak_N"]).unwrap();
            a.append(&[1.0, 2.0]).unwrap();
            a.append(&[3.0, 4.0]).unwrap();
            assert!(a.append(&[1.0, 2.0, 3.0]).is_err());
        }
        // Simulate an interruption halfway through a row.
        let mut f = OpenOptions::new().append(true).open(&path).unwrap();
        f.write_all(b"5.0,6").unwrap();
        drop(f);

        let mut a = CsvAppender::resume(&path, &["k_N_per_m", "peak_N"]).unwrap();
        assert_eq!(a.existing_rows(), &[vec![1.0, 2.0], vec![3.0, 4.0]]);
        a.append(&[5.0, 6.5]).unwrap();
        drop(a);
        let text = std::fs::read_to_string(&path).unwrap();
        assert_eq!(text, "k_N_per_m,peak_N\n1,2\n3,4\n5,6.5\n");
    }

    #[test]
    fn appender_refuses_a_foreign_header() {
        let path = scratch("foreign");
        std::fs::write(&path, "time_s,energy_J\n1,2\n").unwrap();
        let err = CsvAppender::resume(&path, &["k_N_per_m", "peak_N"]).unwrap_err();
        assert!(err.to_string().contains(":1:"), "{err}");
        // The file is left untouched.
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "time_s,energy_J\n1,2\n");
    }

    #[test]
    fn appender_creates_missing_or_empty_files() {
        let path = scratch("missing");
        let _ = std::fs::remove_file(&path);
        let mut a = CsvAppender::resume(&path, &["x_m"]).unwrap();
        assert!(a.existing_rows().is_empty());
        a.append(&[0.5]).unwrap();
        drop(a);
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x_m\n0.5\n");

        std::fs::write(&path, "").unwrap();
        drop(CsvAppender::resume(&path, &["x_m"]).unwrap());
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "x_m\n");
    }

    #[test]
    fn reader_accepts_common_layouts() {
        let path = scratch("layouts");
        std::fs::write(
            &path,
            "\u{feff}# measured\nstrain\tstress_Pa\n0 0\n\n1e-3\t2.5e6\r\n",
        )
        .unwrap();
        let (x, y) = read_two_columns(&path).unwrap();
        assert_eq!(x, vec![0.0, 1e-3]);
        assert_eq!(y, vec![0.0, 2.5e6]);

        std::fs::write(&path, "1, 2\n3 ,4\n").unwrap();
        assert_eq!(read_two_columns(&path).unwrap(), (vec![1.0, 3.0], vec![2.0, 4.0]));
    }

    #[test]
    fn reader_reports_the_line_of_a_bad_value() {
        let path = scratch("bad");
        std::fs::write(&path, "x,y\n1,2\n3,oops\n").unwrap();
        let err = read_two_columns(&path).unwrap_err();
        match &err {
            OutputError::Parse { line, message, .. } => {
                assert_eq!(*line, 3);
                assert!(message.contains("oops"), "{message}");
            }
            other => panic!("unexpected {other}"),
        }
        std::fs::write(&path, "1,2\n3,4,5\n").unwrap();
        assert!(matches!(
            read_two_columns(&path),
            Err(OutputError::Parse { line: 2, .. })
        ));
        std::fs::write(&path, "x,y\n").unwrap();
        assert!(read_two_columns(&path).is_err());
        assert!(read_two_columns(path.with_extension("absent")).is_err());
    }
}
