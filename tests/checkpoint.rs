//! Checkpoint and restart of a whole scene (`s.save_checkpoint(path)`, `load_checkpoint(path)`):
//! particles, bonds with their micro-crack state, contacts with their tangential history, moving
//! walls, time, step and seed. On the CPU the continuation is bit-identical to a run that never
//! stopped, also after a real SIGKILL; on the GPU it stays closer to the uninterrupted run than the
//! two backends are to each other. Bad files are refused with their cause.

mod cli;

use cli::{dembpm, kill_when, scratch, script};
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A bonded agglomerate (micro-cracking bonds, so the counter-based random numbers matter)
/// crushed between two plates. `mode`: "whole" runs 6000 steps; "first" runs 3000 and saves
/// half.ckpt; "second" loads `from` and runs 3000 more. The end state goes to end.ckpt and
/// positions.csv.
const CRUSH: &str = r#"let mode = arg("mode", "whole");
let s = if mode == "second" { load_checkpoint(arg("from", "")) } else {
    let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
    let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
    let bm = bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: 0.5 * MPa,
                                            weakening: 0.5, breakage_strain: 0.002 });
    let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm, seed: 3 });
    let s = scene(#{ seed: 5 });
    s.interaction(m, m, #{ restitution: 0.5, sliding_friction: 0.5, rolling_friction: 0.05 });
    s.interaction(m, steel, #{ restitution: 0.5, sliding_friction: 0.3 });
    s.add_agglomerate(agg, #{ position: vec3(0, 0, 0.4 * mm) });
    s.add_plate(#{ point: vec3(0, 0, 0), normal: vec3(0, 0, 1), material: steel });
    let top = s.add_plate(#{ point: vec3(0, 0, 0.8 * mm), normal: vec3(0, 0, -1), material: steel });
    top.velocity = vec3(0, 0, -0.3);
    s.dt = 0.2 * s.critical_dt();
    s
};
if mode == "first" {
    s.step(3000);
    s.save_checkpoint(out("half.ckpt"));
} else {
    s.step(if mode == "whole" { 6000 } else { 3000 });
    s.save_checkpoint(out("end.ckpt"));
    let rows = [];
    for i in 0..s.particle_count { let p = s.particle(i).position; rows.push([p.x, p.y, p.z]); }
    write_csv(out("positions.csv"), ["x_m", "y_m", "z_m"], rows);
    print(`${s.steps} steps, ${s.microcracks} microcracks, ${s.intact_bonds()} intact bonds`);
}
"#;

fn run(dir: &Path, out: &str, backend: &str, extra: &[&str]) -> cli::Output {
    let mut args = vec!["script", "crush.rhai", "--out", out, "--backend", backend];
    args.extend_from_slice(extra);
    dembpm(&args, dir, "")
}

/// Runs CRUSH whole and in two halves on `backend`; returns the folder and what the second half
/// printed, or None without a GPU (which fails the test under DEMBPM_REQUIRE_GPU=1).
fn whole_and_halves(name: &str, backend: &str) -> Option<(PathBuf, String)> {
    let dir = scratch(name);
    std::fs::write(dir.join("crush.rhai"), CRUSH).unwrap();
    let whole = run(&dir, "whole", backend, &[]);
    let required = std::env::var("DEMBPM_REQUIRE_GPU").is_ok_and(|v| v == "1");
    if backend == "gpu" && whole.code != 0 && whole.stderr.contains("no GPU adapter") && !required {
        println!("skipped, no GPU adapter: {}", whole.stderr);
        return None;
    }
    assert_eq!(whole.code, 0, "{}", whole.all());
    let first = run(&dir, "first", backend, &["--set", "mode=first"]);
    assert_eq!(first.code, 0, "{}", first.all());
    let second = run(
        &dir,
        "second",
        backend,
        &["--set", "mode=second", "--set", "from=first/half.ckpt"],
    );
    assert_eq!(second.code, 0, "{}", second.all());
    assert!(second.stdout.contains("6000 steps"), "{}", second.stdout);
    Some((dir, second.stdout))
}

fn positions(path: &Path) -> Vec<[f64; 3]> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|x| x.parse().unwrap()).collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

fn largest_difference(a: &[[f64; 3]], b: &[[f64; 3]]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .flat_map(|(p, q)| (0..3).map(move |k| (p[k] - q[k]).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn a_scene_restarted_from_its_checkpoint_goes_on_bit_for_bit_on_the_cpu() {
    let (dir, stdout) = whole_and_halves("checkpoint-cpu", "cpu").expect("the CPU backend is there");
    let whole = std::fs::read(dir.join("whole/end.ckpt")).unwrap();
    let resumed = std::fs::read(dir.join("second/end.ckpt")).unwrap();
    assert!(
        whole == resumed,
        "the restarted scene differs from the uninterrupted one"
    );
    // The stretch after the restart cracked and broke bonds: their state went through the file.
    let cracks: u64 = stdout
        .split(" microcracks")
        .next()
        .unwrap()
        .rsplit(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(cracks > 0, "{}", stdout);
    assert!(!stdout.contains(", 53 intact bonds"), "bonds broke: {}", stdout);
}

#[test]
fn on_the_gpu_a_restart_stays_closer_to_the_uninterrupted_run_than_the_backends_are() {
    let Some((gpu, _)) = whole_and_halves("checkpoint-gpu", "gpu") else {
        return;
    };
    let (cpu, _) = whole_and_halves("checkpoint-gpu-cpu", "cpu").unwrap();
    let on_gpu = positions(&gpu.join("whole/positions.csv"));
    let restart = largest_difference(&on_gpu, &positions(&gpu.join("second/positions.csv")));
    let backends = largest_difference(&on_gpu, &positions(&cpu.join("whole/positions.csv")));
    println!("largest position difference: restart {restart:e} m, CPU against GPU {backends:e} m");
    assert!(
        restart <= backends,
        "restart {restart:e} m, backends {backends:e} m"
    );
}

/// A script that steps in chunks, saving a checkpoint after each, and starts from the checkpoint
/// when there is one: the pattern of a long run that must survive being killed.
const LOOP: &str = r#"let ck = out("run.ckpt");
let s = if file_exists(ck) { load_checkpoint(ck) } else {
BUILD
};
while s.steps < 10000 {
    s.step(500);
    s.save_checkpoint(ck);
}
s.save_checkpoint(out("end.ckpt"));
"#;

#[test]
fn a_killed_run_resumes_from_its_checkpoint_to_the_uninterrupted_state() {
    let build = CRUSH.split("let s = if mode").nth(1).unwrap();
    let build = build
        .split_once("} else {")
        .unwrap()
        .1
        .split("\n};")
        .next()
        .unwrap();
    let source = LOOP.replace("BUILD", build);
    let whole = scratch("checkpoint-loop-whole");
    let done = script(&whole, "loop.rhai", &source, &["--backend", "cpu"]);
    assert_eq!(done.code, 0, "{}", done.all());

    let cut = scratch("checkpoint-loop-cut");
    std::fs::write(cut.join("loop.rhai"), &source).unwrap();
    let args = ["script", "loop.rhai", "--out", "out", "--backend", "cpu"];
    let checkpoint = cut.join("out/run.ckpt");
    kill_when(&args, &cut, Duration::from_secs(60), || checkpoint.exists());
    assert!(!cut.join("out/end.ckpt").exists(), "killed in the middle");
    let resumed = dembpm(&args, &cut, "");
    assert_eq!(resumed.code, 0, "{}", resumed.all());
    assert!(
        std::fs::read(whole.join("out/end.ckpt")).unwrap()
            == std::fs::read(cut.join("out/end.ckpt")).unwrap(),
        "the resumed run ends in another state than the uninterrupted one"
    );
}

#[test]
fn bad_checkpoint_files_are_refused_with_their_cause() {
    let (dir, _) = whole_and_halves("checkpoint-bad", "cpu").unwrap();
    let good = std::fs::read(dir.join("first/half.ckpt")).unwrap();
    let mut other_version = good.clone();
    other_version[16] ^= 0x20;
    let cases: [(&str, Vec<u8>, &str); 3] = [
        (
            "curve.csv",
            b"displacement_m,force_N\n0,0\n".to_vec(),
            "not a dembpm checkpoint",
        ),
        ("cut.ckpt", good[..good.len() - 100].to_vec(), "truncated"),
        ("old.ckpt", other_version, "written by dembpm"),
    ];
    for (name, bytes, cause) in cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        let r = script(
            &dir,
            "load.rhai",
            &format!("let s = load_checkpoint(\"{name}\");"),
            &[],
        );
        assert_eq!(r.code, 1, "{}", r.all());
        assert!(
            r.stderr.contains("load_checkpoint:")
                && r.stderr.contains(name)
                && r.stderr.contains(cause)
                && r.stderr.contains("line 1"),
            "{name}: {}",
            r.stderr
        );
    }
}

/// scripts/mpt.rhai at test size (checkpointed after every sample: `--checkpoint-every 0`).
const MPT_SETTINGS: [&str; 7] = [
    "count=3",
    "diameter=0.8",
    "cylinder_diameter=2.0",
    "max_strain=0.3",
    "settle_time=0.003",
    "speed=0.5",
    "frame_every=0.05",
];

fn mpt_args(extra: &[&'static str]) -> Vec<String> {
    mpt_args_on("cpu", "0", extra)
}

/// scripts/mpt.rhai at test size on `backend`, checkpointed every `every` seconds.
fn mpt_args_on(backend: &str, every: &str, extra: &[&'static str]) -> Vec<String> {
    let script = cli::repo().join("scripts/mpt.rhai");
    let mut args: Vec<String> = [
        "script",
        &script.to_string_lossy(),
        "--out",
        "out",
        "--backend",
        backend,
        "--checkpoint-every",
        every,
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for s in MPT_SETTINGS.iter().chain(extra) {
        args.extend(["--set".to_string(), s.to_string()]);
    }
    args
}

fn run_mpt(dir: &Path, extra: &[&'static str]) -> cli::Output {
    let args = mpt_args(extra);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    dembpm(&args, dir, "")
}

/// The multi-particle test killed with SIGKILL in the middle of its compression goes on from its
/// checkpoint without settling again, and ends with the stress–strain curve of a test that was
/// never interrupted, bit for bit. A checkpoint of other settings is refused.
#[test]
fn a_killed_multi_particle_test_goes_on_from_its_checkpoint() {
    let whole = scratch("checkpoint-mpt-whole");
    let done = run_mpt(&whole, &[]);
    assert_eq!(done.code, 0, "{}", done.all());
    let expected = std::fs::read_to_string(whole.join("out/mpt_curve.csv")).unwrap();
    assert!(
        expected.lines().skip(1).any(|l| !l.ends_with(",0")),
        "the punch carries load: {expected}"
    );

    let cut = scratch("checkpoint-mpt-cut");
    let args = mpt_args(&[]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let checkpoint = cut.join("out/mpt.ckpt");
    kill_when(&args, &cut, Duration::from_secs(300), || checkpoint.exists());
    assert!(!cut.join("out/mpt_curve.csv").exists(), "killed in the middle");
    let resumed = run_mpt(&cut, &[]);
    assert_eq!(resumed.code, 0, "{}", resumed.all());
    assert!(
        resumed.stderr.contains("mpt: going on from"),
        "{}",
        resumed.stderr
    );
    assert_eq!(
        std::fs::read_to_string(cut.join("out/mpt_curve.csv")).unwrap(),
        expected
    );
    // The VTK series goes on: the frames written before the kill stay, and the index lists the
    // frames of the uninterrupted run, numbers and times alike.
    let index = |dir: &Path| std::fs::read_to_string(dir.join("out/frame.pvd")).unwrap();
    assert!(index(&whole).matches("<DataSet").count() > 6, "{}", index(&whole));
    assert_eq!(index(&cut), index(&whole));

    let other = run_mpt(&cut, &["seed=2"]);
    assert_eq!(other.code, 1, "{}", other.all());
    assert!(other.stderr.contains("other settings"), "{}", other.stderr);
    let fresh = run_mpt(&cut, &["max_strain=0.01", "fresh=true"]);
    assert_eq!(fresh.code, 0, "{}", fresh.all());
}

/// On the GPU the compression reads back only the walls and the bond tallies between frames and
/// checkpoints (GpuBackend::advance_lean), and everything else only for them. A run that reads
/// the whole state back at every sample (a checkpoint after each, and frames) and one that reads it
/// back once, at its end, must give the same curves, bit for bit: reading back changes nothing on
/// the device, and the tallies count what the whole state shows.
#[test]
fn on_the_gpu_reading_the_whole_state_back_at_every_sample_changes_nothing() {
    let run = |name: &str, every: &str, frames: &'static str| {
        let dir = scratch(name);
        // Pressed far enough that bonds break (101 of them on the CPU).
        let args = mpt_args_on("gpu", every, &["max_strain=0.6", frames]);
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        (dembpm(&args, &dir, ""), dir)
    };
    let (synced, every) = run("mpt-gpu-synced", "0", "frame_every=0.05");
    let required = std::env::var("DEMBPM_REQUIRE_GPU").is_ok_and(|v| v == "1");
    if synced.code != 0 && synced.stderr.contains("no GPU adapter") && !required {
        println!("skipped, no GPU: {}", synced.stderr);
        return;
    }
    assert_eq!(synced.code, 0, "{}", synced.all());
    let (lean, once) = run("mpt-gpu-lean", "1e9", "frame_every=1");
    assert_eq!(lean.code, 0, "{}", lean.all());
    let frames = |dir: &Path| std::fs::read_to_string(dir.join("out/frame.pvd")).unwrap();
    assert!(
        frames(&every).matches("<DataSet").count() > 6,
        "{}",
        frames(&every)
    );
    let read = |dir: &Path, file: &str| std::fs::read_to_string(dir.join("out").join(file)).unwrap();
    let bonds = read(&once, "mpt_bonds.csv");
    assert!(
        bonds.lines().skip(1).any(|l| !l.ends_with(",0")),
        "bonds break: {bonds}"
    );
    for file in [
        "mpt_curve.csv",
        "mpt_forces.csv",
        "mpt_bottom.csv",
        "mpt_bonds.csv",
    ] {
        assert_eq!(read(&every, file), read(&once, file), "{file}");
    }
}
