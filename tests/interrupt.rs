//! Ctrl-C (SIGINT, as a terminal sends it): `dembpm script` stops a long simulation or a busy
//! script, keeps what it had written, writes its manifest with `stopped_by: interrupt` and exits
//! with 130; the REPL drops the running command and the session goes on with its variables.

mod cli;

use cli::{binary, manifest, scratch};
use std::io::{BufRead, BufReader, Write};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A lone sphere stepped for ten billion steps (hours), after writing one file.
const LONG_STEP: &str = r#"let glass = material("glass", #{ density: 2500.0, youngs: 50.0 * GPa, poisson: 0.2 });
let s = scene();
s.add_sphere(#{ position: vec3(0, 0, 0), radius: 1.0 * mm, material: glass });
s.dt = 1.0e-7;
write_csv(out("before.csv"), ["a"], [[1.0]]);
s.step(10000000000);
write_csv(out("after.csv"), ["a"], [[2.0]]);
"#;

/// A script that never ends and runs no simulation.
const BUSY_LOOP: &str = r#"write_csv(out("before.csv"), ["a"], [[1.0]]);
let x = 0;
loop { x += 1; }
"#;

fn start(dir: &Path, name: &str, source: &str) -> Child {
    std::fs::write(dir.join(name), source).unwrap();
    Command::new(binary())
        .args(["script", name, "--out", "out", "--backend", "cpu"])
        .current_dir(dir)
        .env_remove("DEMBPM_STDLIB")
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts")
}

fn interrupt(child: &Child) {
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    assert!(status.is_ok_and(|s| s.success()), "SIGINT is sent");
}

/// Waits until `path` exists (the script reached its long part), then a little longer.
fn wait_for(path: &Path, child: &mut Child) {
    let start = Instant::now();
    while !path.exists() {
        assert!(child.try_wait().unwrap().is_none(), "the script ended early");
        assert!(
            start.elapsed() < Duration::from_secs(60),
            "{} never appeared",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    std::thread::sleep(Duration::from_millis(300));
}

/// Runs `source`, interrupts it once `out/before.csv` exists, checks how it stopped and returns its
/// folder.
fn stopped_by_ctrl_c(name: &str, source: &str, line: usize) -> std::path::PathBuf {
    let dir = scratch(&format!("interrupt-{name}"));
    let mut child = start(&dir, &format!("{name}.rhai"), source);
    wait_for(&dir.join("out/before.csv"), &mut child);
    let sent = Instant::now();
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(sent.elapsed() < Duration::from_secs(10), "it stopped at once");
    assert_eq!(out.status.code(), Some(130), "{stderr}");
    assert!(stderr.contains("interrupted by Ctrl-C"), "{stderr}");
    assert!(stderr.contains(&format!("line {line}")), "{stderr}");
    let m = manifest(&dir.join("out"));
    assert_eq!(m["extra"]["stopped_by"], "interrupt", "{m}");
    let outputs = m.to_string();
    assert!(
        outputs.contains("before.csv"),
        "the files written so far are listed: {m}"
    );
    assert!(dir.join("out/before.csv").exists());
    assert!(
        !dir.join("out/after.csv").exists(),
        "nothing ran after the interruption"
    );
    dir
}

#[test]
fn ctrl_c_stops_a_long_simulation_and_writes_the_manifest() {
    stopped_by_ctrl_c("step", LONG_STEP, 6);
}

/// A single-particle test slow enough to be interrupted in the middle of its curve.
const LONG_SPT: &str = r#"let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
let bm = bond_model("elastic", #{ youngs: 502.0 * MPa, poisson: 0.2, tensile_strength: 2.0 * MPa, shear_strength: 2.0 * MPa });
let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm });
write_csv(out("before.csv"), ["a"], [[1.0]]);
let r = run_spt(#{ agglomerate: agg, plate_material: steel, speed: 0.002, initial_gap: 0.0,
                   max_displacement: 0.3 * mm, sample_spacing: 0.1 * um,
                   contact: #{ restitution: 0.5, sliding_friction: 0.5 } });
write_csv(out("after.csv"), ["a"], [[2.0]]);
"#;

/// The curve so far of a single test stopped by Ctrl-C is written, and listed in the manifest.
#[test]
fn ctrl_c_in_a_single_particle_test_keeps_the_curve_so_far() {
    let dir = stopped_by_ctrl_c("spt", LONG_SPT, 6);
    let text = std::fs::read_to_string(dir.join("out/spt_interrupted.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("displacement_m,force_N,bottom_force_N,intact_bonds")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert!(rows.len() >= 2, "samples before the interruption: {text}");
    assert!(
        rows.windows(2).all(|w| w[1][0] > w[0][0]),
        "the displacement grows: {text}"
    );
    assert!(rows.last().unwrap()[0] < 0.3e-3, "stopped before its end: {text}");
    let m = manifest(&dir.join("out"));
    assert!(m.to_string().contains("spt_interrupted.csv"), "{m}");
}

#[test]
fn ctrl_c_stops_a_script_that_runs_no_simulation() {
    stopped_by_ctrl_c("loop", BUSY_LOOP, 3);
}

#[test]
fn ctrl_c_in_the_repl_cancels_the_command_and_keeps_the_session() {
    let dir = scratch("interrupt-repl");
    let mut repl = Command::new(binary())
        .args(["repl", "--out", "out", "--backend", "cpu"])
        .current_dir(&dir)
        .env_remove("DEMBPM_STDLIB")
        .env("HOME", &dir)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the REPL starts");
    let mut input = repl.stdin.take().unwrap();
    let mut output = BufReader::new(repl.stdout.take().unwrap());
    // Everything of LONG_STEP up to the long step, then a line that says the step has begun.
    let setup: String = LONG_STEP.lines().take(4).map(|l| format!("{l}\n")).collect();
    write!(input, "{setup}print(\"stepping\");\ns.step(10000000000);\n").unwrap();
    input.flush().unwrap();
    let mut line = String::new();
    while !line.contains("stepping") {
        line.clear();
        assert!(output.read_line(&mut line).unwrap() > 0, "the REPL ended early");
    }
    std::thread::sleep(Duration::from_millis(300));
    interrupt(&repl);
    write!(input, "print(`alive, t > 0: ${{s.time > 0.0}}`);\nexit\n").unwrap();
    drop(input);
    let mut rest = String::new();
    std::io::Read::read_to_string(&mut output, &mut rest).unwrap();
    let out = repl.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "the session ends normally: {stderr}");
    assert!(stderr.contains("interrupted by Ctrl-C"), "{stderr}");
    assert!(
        rest.contains("alive, t > 0: true"),
        "the session goes on with its scene: {rest}"
    );
}

/// Eight small tests in batches of two.
const SWEEP: &str = r#"import "lf" as lf;
import "sweep" as sweep;
let rig = #{ diameter: 1.0 * mm, max_displacement: 0.1 * mm, speed: 0.5 };
let sets = sweep::grid(#{ youngs: [300.0e6, 400.0e6, 500.0e6, 600.0e6], breakage_strain: [0.003, 0.004] });
sweep::run(sets, |batch| lf::spt_batch(batch, rig),
    #{ outputs: ["breakage_force", "bonds_broken"], file: out("sweep.csv"), batch: 2 });
"#;

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// A sweep stopped by Ctrl-C in the middle of a batch records that batch neither as rows nor as
/// failures, and its rerun ends with the file of an uninterrupted sweep.
#[test]
fn a_sweep_stopped_by_ctrl_c_resumes_to_the_uninterrupted_result() {
    let whole = scratch("interrupt-sweep-whole");
    let cut = scratch("interrupt-sweep-cut");
    let done = start(&whole, "sweep.rhai", SWEEP).wait_with_output().unwrap();
    assert_eq!(
        done.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let mut child = start(&cut, "sweep.rhai", SWEEP);
    let csv = cut.join("out/sweep.csv");
    let begun = Instant::now();
    while rows(&csv) < 2 {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        assert!(begun.elapsed() < Duration::from_secs(120), "no rows appeared");
        std::thread::sleep(Duration::from_millis(5));
    }
    interrupt(&child);
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let kept = rows(&csv);
    assert!(
        kept < 8 && kept.is_multiple_of(2),
        "whole batches only: {kept} rows"
    );
    assert!(
        !cut.join("out/sweep_failed.json").exists(),
        "an interruption is not a failure"
    );
    let resumed = start(&cut, "sweep.rhai", SWEEP).wait_with_output().unwrap();
    assert_eq!(
        resumed.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap(),
        std::fs::read_to_string(whole.join("out/sweep.csv")).unwrap()
    );
}
