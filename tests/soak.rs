//! Long and wide runs: a million steps of a small compression scene with the process's memory
//! sampled (it must stay flat), and a batch of 64 tests of which one cannot run, whose other 63
//! results are those of the batch without it.

mod cli;

use cli::{binary, scratch, script};
use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};

/// A 0.8 mm LF agglomerate (20 primaries, micro-cracking bonds) between two plates under gravity,
/// the upper one closing at 2 mm/s: 10⁶ steps in ten calls of 10⁵, a line after each (and one
/// call more, during which the last line is sampled).
const SOAK: &str = r#"let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
let bm = bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: 1.0 * MPa,
                                        weakening: 0.5, breakage_strain: 0.0033 });
let s = scene();
s.add_agglomerate(agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm }),
                  #{ position: vec3(0.0, 0.0, 0.45 * mm) });
s.add_plate(#{ point: vec3(0, 0, 0), normal: vec3(0, 0, 1), material: steel });
let top = s.add_plate(#{ point: vec3(0.0, 0.0, 0.9 * mm), normal: vec3(0, 0, -1), material: steel });
top.velocity = vec3(0.0, 0.0, -0.002);
let c = #{ restitution: 0.5, sliding_friction: 0.5 };
s.interaction(m, m, c);
s.interaction(m, steel, c);
s.gravity = vec3(0, 0, -9.81);
s.dt = 0.1 * s.critical_dt();
for k in 0..10 { s.step(100000); print(`done ${k + 1} ${s.steps}`); }
// More steps after the last line, so that the process still runs when its memory is read.
s.step(100000);
"#;

/// The resident memory of process `pid` [kB].
fn rss_kb(pid: u32) -> u64 {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).expect("the process runs");
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next()?.parse().ok())
        .expect("VmRSS in /proc/PID/status")
}

#[test]
fn a_million_steps_keep_the_memory_flat() {
    let dir = scratch("soak-steps");
    std::fs::write(dir.join("soak.rhai"), SOAK).unwrap();
    let mut child = Command::new(binary())
        .args(["script", "soak.rhai", "--out", "out", "--backend", "cpu"])
        .current_dir(&dir)
        .env_remove("DEMBPM_STDLIB")
        // A lone small scene: one thread, as a batch worker runs it.
        .env("RAYON_NUM_THREADS", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary starts");
    let pid = child.id();
    let mut samples = Vec::new();
    let mut lines = BufReader::new(child.stdout.take().unwrap()).lines();
    for line in lines.by_ref() {
        let line = line.unwrap();
        if line.starts_with("done ") {
            samples.push((line, rss_kb(pid)));
        }
    }
    let out = child.wait_with_output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    println!("RSS after each 10⁵ steps [kB]: {samples:?}");
    assert_eq!(samples.len(), 10, "{samples:?}");
    assert!(samples[9].0.ends_with(" 1000000"), "{samples:?}");
    // Allocation settles in the first calls (thread pool, contact lists); from the second sample on
    // the memory may not grow by more than allocator noise.
    let settled = samples[1].1;
    let last = samples[9].1;
    assert!(
        last <= settled + settled / 20 + 1024,
        "memory grew from {settled} kB to {last} kB over 8·10⁵ steps: {samples:?}"
    );
}

/// 64 tests of 0.8 mm agglomerates (seeds 1–64); number 20 has no contact between its materials,
/// so the solver refuses to run it.
/// After cli::PORAVER_STEEL_BOND.
const WIDE: &str = r#"let runs = [];
for k in 0..64 {
    let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm, seed: k + 1 });
    let run = #{ agglomerate: agg, plate_material: steel, speed: 1.0, max_displacement: 0.01 * mm,
                 sample_spacing: 0.5e-6 };
    if k != 20 { run.contact = #{ restitution: 0.5, sliding_friction: 0.5 }; }
    runs.push(run);
}
let all = run_spt_batch(runs);
let without = runs;
without.remove(20);
let rest = run_spt_batch(without);
print(`in the batch: ${all[20].error}`);
all.remove(20);
let same = 0;
for k in 0..63 {
    if !("error" in all[k]) && all[k].curve.y == rest[k].curve.y && all[k].steps == rest[k].steps { same += 1; }
}
print(`same: ${same} of 63`);
"#;

#[test]
fn one_failing_scene_in_a_batch_of_64_leaves_the_others_alone() {
    let dir = scratch("soak-wide");
    let source = format!("{}{WIDE}", cli::PORAVER_STEEL_BOND);
    let run = script(&dir, "wide.rhai", &source, &["--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(
        run.stdout.contains("in the batch: no interaction defined"),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("same: 63 of 63"), "{}", run.stdout);
}
