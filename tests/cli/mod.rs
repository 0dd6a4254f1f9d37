//! Running the built `dembpm` binary from the end-to-end tests of the script front end.
//!
//! The binary is the one of the same build profile, next to the test executable's folder
//! (`target/release/dembpm` for `cargo test --release`). `cargo test` does not build it; CI builds
//! it with `cargo build --release --workspace --all-targets` before testing.

// Each test file uses a different part of these helpers.
#![allow(dead_code)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;
use std::time::SystemTime;

/// The eight effects of the effect library, as discrepancy.md names them (the registry is checked
/// against this list, not read from itself).
pub const EFFECT_NAMES: [&str; 8] = [
    "compliance",
    "rolling",
    "plasticity",
    "viscosity",
    "coating",
    "adhesion",
    "size_spread",
    "wall_friction",
];

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The newest modification time of the files the binary was built from, as listed in the
/// dep-info file cargo writes beside it (`dembpm.d`: `target: source source ...`).
fn newest_source(bin: &Path) -> SystemTime {
    let depinfo = std::fs::read_to_string(bin.with_extension("d")).unwrap_or_default();
    let sources = depinfo.split_once(": ").map_or("", |(_, s)| s);
    // Paths are separated by blanks; a blank inside a path is escaped with a backslash.
    let sources = sources.replace("\\ ", "\u{0}");
    sources
        .split_whitespace()
        .map(|p| p.replace('\u{0}', " "))
        .filter_map(|p| std::fs::metadata(p).and_then(|m| m.modified()).ok())
        .max()
        .unwrap_or(SystemTime::UNIX_EPOCH)
}

/// `cargo test` does not build the binary of another package, so the tests check that it exists
/// and is not older than its sources instead of silently testing a stale build.
pub fn binary() -> PathBuf {
    static CHECKED: OnceLock<PathBuf> = OnceLock::new();
    CHECKED
        .get_or_init(|| {
            // target/<profile>/deps/<test> → target/<profile>/dembpm
            let exe = std::env::current_exe().expect("the test knows where it runs");
            let profile_dir = exe
                .parent()
                .and_then(Path::parent)
                .expect("tests run from target/<profile>/deps");
            let bin = profile_dir.join(format!("dembpm{}", std::env::consts::EXE_SUFFIX));
            let built = std::fs::metadata(&bin).and_then(|m| m.modified());
            let build = "build it first: cargo build --release -p dembpm (CI: --workspace --all-targets)";
            match built {
                Err(_) => panic!("{} is missing: {build}", bin.display()),
                Ok(t) if t < newest_source(&bin) => {
                    panic!("{} is older than its sources: {build}", bin.display())
                }
                Ok(_) => bin,
            }
        })
        .clone()
}

/// A fresh, empty folder for one test.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("dembpm-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("temp folder is writable");
    dir
}

pub struct Output {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Output {
    pub fn all(&self) -> String {
        format!("{}{}", self.stdout, self.stderr)
    }
}

/// Runs `dembpm ARGS` in `cwd` with `input` on stdin. The library is found from the binary's
/// location as in normal use (DEMBPM_STDLIB is cleared), and HOME points into `cwd` so the REPL's
/// history stays there.
pub fn dembpm(args: &[&str], cwd: &Path, input: &str) -> Output {
    let mut child = Command::new(binary())
        .args(args)
        .current_dir(cwd)
        .env_remove("DEMBPM_STDLIB")
        .env("HOME", cwd)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    child
        .stdin
        .take()
        .expect("stdin is piped")
        .write_all(input.as_bytes())
        .expect("input is written");
    let out = child.wait_with_output().expect("the binary finishes");
    Output {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

/// Starts `dembpm args` in `cwd`, waits until `ready()` holds (at most `limit`), then sends it
/// SIGKILL: a real kill in the middle of a run. Fails if the run ends before `ready()`.
pub fn kill_when(args: &[&str], cwd: &Path, limit: std::time::Duration, ready: impl Fn() -> bool) {
    let mut child = Command::new(binary())
        .args(args)
        .current_dir(cwd)
        .env_remove("DEMBPM_STDLIB")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let start = std::time::Instant::now();
    while !ready() {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it could be killed"
        );
        assert!(start.elapsed() < limit, "the run was not ready within {limit:?}");
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    child.kill().expect("the run is killed");
    child.wait().unwrap();
}

/// Writes `source` as `dir/name` and runs it with `dembpm script` and `extra` arguments, output
/// into `dir/out`.
pub fn script(dir: &Path, name: &str, source: &str, extra: &[&str]) -> Output {
    std::fs::write(dir.join(name), source).expect("script is written");
    let mut args = vec!["script", name, "--out", "out"];
    args.extend_from_slice(extra);
    dembpm(&args, dir, "")
}

pub fn manifest(out_dir: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out_dir.join("manifest.json")).expect("the run wrote a manifest");
    serde_json::from_str(&text).expect("the manifest is JSON")
}

/// A stand-in for a measured curve, built like ../shared/data/spt_mean_2.0-2.5mm.csv: every 5 µm
/// over `points` points, a loading branch F = peak·(0.4 s^1.5 + 0.6 s) with s = x / reach, then
/// the broken particle's `after` force. Written as `dir/measured.csv`.
pub fn measured_curve(dir: &Path, peak: f64, reach: f64, after: f64, points: usize) -> PathBuf {
    let mut text = String::from("displacement_m,force_N\n");
    for k in 0..points {
        let x = k as f64 * 5.0e-6;
        let s = x / reach;
        let f = if s <= 1.0 {
            peak * (0.4 * s.powf(1.5) + 0.6 * s)
        } else {
            after
        };
        text.push_str(&format!("{x:e},{f}\n"));
    }
    let path = dir.join("measured.csv");
    std::fs::write(&path, text).unwrap();
    path
}

/// Rhai lines that define `m` (Poraver), `steel` and `bm` (an elastic bond of 1 MPa strengths):
/// the start of the batch, sweep and soak scripts that compress small LF agglomerates.
pub const PORAVER_STEEL_BOND: &str = r#"let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
let bm = bond_model("elastic", #{ youngs: 502.0 * MPa, poisson: 0.2, tensile_strength: 1.0 * MPa,
                                  shear_strength: 1.0 * MPa });
"#;

/// Force balance of a multi-particle compression: the punch's force is carried by the bottom plate
/// and, through friction, by the cylinder wall (a small bed's weight is negligible), so
/// punch − bottom − wall stays within `tolerance` of the punch force at every sample where the
/// punch carries at least `loaded` of its peak. Returns the peak punch force and the wall's
/// largest share [N].
pub fn assert_forces_balance(
    punch: &[f64],
    bottom: &[f64],
    wall: &[f64],
    loaded: f64,
    tolerance: f64,
) -> (f64, f64) {
    let peak = punch.iter().copied().fold(0.0, f64::max);
    let mut checked = 0;
    for k in 0..punch.len() {
        if punch[k] >= loaded * peak {
            let rest = punch[k] - bottom[k] - wall[k];
            assert!(
                rest.abs() <= tolerance * punch[k],
                "sample {k}: punch {} bottom {} wall {}",
                punch[k],
                bottom[k],
                wall[k]
            );
            checked += 1;
        }
    }
    assert!(checked > 5, "{checked} loaded samples");
    (peak, wall.iter().copied().fold(0.0, f64::max))
}
