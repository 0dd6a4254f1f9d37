//! Batches spread over MPI ranks (docs/cluster.md): a swarm gives the same results on 1 and on 3
//! ranks, every rank is listed by `dembpm info` and the manifest, and a rank killed in the middle
//! of a resumable study ends the job with a message naming the rank and the batch; the relaunch
//! finishes the study without repeating a finished run, with the uninterrupted result.
//!
//! Needs a binary built with `--features mpi` and Open MPI's `mpirun`. Without them the MPI tests
//! are skipped with a note, unless DEMBPM_REQUIRE_MPI=1 (CI's MPI pass) makes that a failure.

mod cli;

use cli::{binary, dembpm, manifest, measured_curve, repo, scratch, Output};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

fn info() -> String {
    dembpm(&["info"], &std::env::temp_dir(), "").stdout
}

/// Whether the MPI tests can run here; a failure instead of a skip where they are required.
fn mpi_ready(test: &str) -> bool {
    let built = info().contains("mpi: built in");
    let launcher = Command::new("mpirun")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if built && launcher {
        return true;
    }
    let why = if built {
        "no mpirun"
    } else {
        "the binary is built without --features mpi"
    };
    assert!(
        std::env::var("DEMBPM_REQUIRE_MPI").map_or(true, |v| v != "1"),
        "{test}: MPI is required (DEMBPM_REQUIRE_MPI=1) but {why}"
    );
    eprintln!("{test}: skipped, {why}");
    false
}

/// `mpirun -n RANKS dembpm ARGS` in `cwd`. Open MPI refuses root without the two variables (CI
/// runs as root), and containers often forbid the cross-process copy its shared memory uses.
fn mpirun(ranks: usize, args: &[&str], cwd: &Path) -> Command {
    let mut c = Command::new("mpirun");
    c.args(["-n", &ranks.to_string(), "--oversubscribe"])
        .arg(binary())
        .args(args)
        .current_dir(cwd)
        .env_remove("DEMBPM_STDLIB")
        .env("OMPI_ALLOW_RUN_AS_ROOT", "1")
        .env("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1")
        .env("OMPI_MCA_btl_vader_single_copy_mechanism", "none");
    c
}

fn finished(c: &mut Command) -> Output {
    let out = c.stdin(Stdio::null()).output().expect("mpirun starts");
    Output {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&read(path)).expect("JSON")
}

/// The per-rank run counts the manifest records.
fn runs_per_rank(out: &Path) -> Vec<u64> {
    manifest(out)["extra"]["mpi_runs_per_rank"]
        .as_array()
        .expect("a job's manifest records the runs per rank")
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect()
}

#[test]
fn info_says_whether_mpi_is_built_in() {
    let text = info();
    let line = text
        .lines()
        .find(|l| l.starts_with("mpi:"))
        .expect("info has an mpi line");
    assert!(
        line.contains("built in") || line.contains("not built in"),
        "{line}"
    );
}

/// The JSON line of `bench spread` in `out`.
fn spread_figures(out: &Output) -> serde_json::Value {
    let line = out
        .stdout
        .lines()
        .find(|l| l.contains("\"spread-2\""))
        .unwrap_or_else(|| panic!("{}", out.all()));
    serde_json::from_str(line).expect("one JSON object per line")
}

const SPREAD: [&str; 7] = ["bench", "spread", "--count", "2", "--repeats", "1", "--json"];

#[test]
fn the_spread_bench_prints_its_figures() {
    let out = dembpm(&SPREAD, &std::env::temp_dir(), "");
    assert_eq!(out.code, 0, "{}", out.all());
    let f = spread_figures(&out);
    assert_eq!(f["extra"]["scenes"], 2);
    assert!(f["wall_s"].as_f64().is_some_and(|w| w > 0.0), "{f}");
    assert!(f["steps"].as_u64().is_some_and(|s| s > 0), "{f}");
}

#[test]
fn the_spread_bench_deals_its_batch_over_the_ranks() {
    if !mpi_ready("spread bench") {
        return;
    }
    let out = finished(&mut mpirun(2, &SPREAD, &std::env::temp_dir()));
    assert_eq!(out.code, 0, "{}", out.all());
    let f = spread_figures(&out);
    assert_eq!(f["extra"]["runs_per_rank"], serde_json::json!([1, 1]), "{f}");
}

/// The test-sized swarm of scripts/calibrate.rhai (3 particles: each iteration is a batch of 3).
const SWARM: [&str; 10] = [
    "--set",
    "diameter=0.8",
    "--set",
    "max_displacement=0.06",
    "--set",
    "particles=3",
    "--set",
    "iterations=2",
    "--set",
    "max_evaluations=10",
];

fn swarm_args<'a>(out: &'a str, calibrate: &'a str) -> Vec<&'a str> {
    let mut args = vec!["script", calibrate, "--backend", "cpu", "--out", out];
    args.extend_from_slice(&SWARM);
    args
}

/// A result file without what depends on the clock.
fn untimed(mut v: serde_json::Value) -> serde_json::Value {
    match &mut v {
        serde_json::Value::Object(m) => {
            for key in ["seconds", "simulations_per_s", "wall_s"] {
                m.remove(key);
            }
            for x in m.values_mut() {
                *x = untimed(x.take());
            }
        }
        serde_json::Value::Array(a) => {
            for x in a.iter_mut() {
                *x = untimed(x.take());
            }
        }
        _ => {}
    }
    v
}

/// convergence.csv without its timing column (the last).
fn untimed_rows(text: &str) -> Vec<String> {
    text.lines()
        .map(|l| l.rsplit_once(',').map_or(l, |(rest, _)| rest).to_string())
        .collect()
}

#[test]
fn a_swarm_gives_the_same_results_on_one_and_on_three_ranks() {
    if !mpi_ready("swarm") {
        return;
    }
    let dir = scratch("cluster-swarm");
    // A 0.8 mm particle's curve: 3 N at 0.04 mm, then 0.2 N.
    measured_curve(&dir, 3.0, 0.04e-3, 0.2, 13);
    let calibrate = repo().join("scripts/calibrate.rhai");
    let calibrate = calibrate.to_str().unwrap();
    let mut one = swarm_args("one", calibrate);
    one.extend(["--set", "data=measured.csv"]);
    let alone = dembpm(&one, &dir, "");
    assert_eq!(alone.code, 0, "{}", alone.all());
    let mut three = swarm_args("three", calibrate);
    three.extend(["--set", "data=measured.csv"]);
    let job = finished(&mut mpirun(3, &three, &dir));
    assert_eq!(job.code, 0, "{}", job.all());

    assert_eq!(
        read(&dir.join("one/fit_curve.csv")),
        read(&dir.join("three/fit_curve.csv"))
    );
    assert_eq!(
        untimed_rows(&read(&dir.join("one/convergence.csv"))),
        untimed_rows(&read(&dir.join("three/convergence.csv")))
    );
    for file in ["fitted.json", "fit_checkpoint.json"] {
        assert_eq!(
            untimed(json(&dir.join("one").join(file))),
            untimed(json(&dir.join("three").join(file))),
            "{file}"
        );
    }
    // The swarm's batches were dealt out: every rank ran a share.
    let dealt = runs_per_rank(&dir.join("three"));
    assert_eq!(dealt.len(), 3);
    assert!(dealt.iter().all(|&n| n > 0), "runs per rank {dealt:?}");
    let ranks = &manifest(&dir.join("three"))["extra"]["mpi_ranks"];
    assert_eq!(ranks.as_array().map(|a| a.len()), Some(3), "{ranks}");
    assert_eq!(ranks[2]["backend"], "cpu");
}

#[test]
fn info_lists_every_rank_under_mpirun() {
    if !mpi_ready("info") {
        return;
    }
    let out = finished(&mut mpirun(2, &["info"], &std::env::temp_dir()));
    assert_eq!(out.code, 0, "{}", out.all());
    assert!(out.stdout.contains("mpi: 2 ranks"), "{}", out.stdout);
    for rank in 0..2 {
        assert!(out.stdout.contains(&format!("rank {rank} on ")), "{}", out.stdout);
    }
    // Two ranks on one host split its cores and take its adapters in turn.
    assert!(out.stdout.contains("local rank 1 of 2"), "{}", out.stdout);
}

/// The one-at-a-time study of scripts/sensitivity.rhai: 7 runs in batches of 3, 3 and 1, large
/// enough to be killed in the middle of one (on two cores: about a second to set a batch up,
/// three to run it).
fn study_args<'a>(out: &'a str, sensitivity: &'a str) -> Vec<&'a str> {
    vec![
        "script",
        sensitivity,
        "--backend",
        "cpu",
        "--out",
        out,
        "--set",
        "diameter=1.2",
        "--set",
        "max_displacement=0.3",
        "--set",
        "parameters=youngs,density,breakage_strain",
        "--set",
        "batch=3",
        // Slow enough that a batch outlasts the moment the test kills a rank in it.
        "--set",
        "speed=0.25",
    ]
}

const STUDY_RUNS: usize = 7;

fn rows(path: &Path) -> usize {
    std::fs::read_to_string(path).map_or(0, |t| t.lines().count().saturating_sub(1))
}

/// The process of `rank` that `mpirun` (pid `launcher`) started, found by its environment.
fn rank_process(launcher: u32, rank: usize) -> Option<u32> {
    let want = format!("OMPI_COMM_WORLD_RANK={rank}");
    std::fs::read_dir("/proc").ok()?.flatten().find_map(|entry| {
        let pid: u32 = entry.file_name().to_str()?.parse().ok()?;
        let stat = std::fs::read_to_string(entry.path().join("stat")).ok()?;
        // pid (comm) state ppid ...: the parent follows the closing parenthesis.
        let parent: u32 = stat.rsplit_once(')')?.1.split_whitespace().nth(1)?.parse().ok()?;
        let environ = std::fs::read(entry.path().join("environ")).ok()?;
        let has_rank = environ.split(|&b| b == 0).any(|v| v == want.as_bytes());
        (parent == launcher && has_rank).then_some(pid)
    })
}

fn kill(pid: u32) {
    let status = Command::new("kill").args(["-KILL", &pid.to_string()]).status();
    assert!(status.is_ok_and(|s| s.success()), "rank process {pid} is killed");
}

#[test]
fn a_killed_rank_names_itself_and_the_batch_and_the_relaunch_finishes_the_study() {
    if !mpi_ready("killed rank") {
        return;
    }
    let dir = scratch("cluster-kill");
    let sensitivity = repo().join("scripts/sensitivity.rhai");
    let sensitivity = sensitivity.to_str().unwrap();
    let alone = dembpm(&study_args("alone", sensitivity), &dir, "");
    assert_eq!(alone.code, 0, "{}", alone.all());

    let runs = dir.join("cut/oat_runs.csv");
    let mut job: Child = mpirun(3, &study_args("cut", sensitivity), &dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("mpirun starts");
    let start = Instant::now();
    // Once the first batch is written the second one is out: kill rank 2 while it works on it.
    while rows(&runs) < 3 {
        assert!(
            job.try_wait().unwrap().is_none(),
            "the study ended before a rank could be killed"
        );
        assert!(start.elapsed() < Duration::from_secs(300), "no batch finished");
        std::thread::sleep(Duration::from_millis(5));
    }
    // Rank 0 builds the next batch's agglomerates before dealing it out, then the batch runs for
    // some three seconds (measured 2026-12-18): 1.5 s in, it is out. A kill that comes before the
    // batch is dealt out is named as such (below), so erring early is safe; late is not.
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(
        rows(&runs),
        3,
        "the second batch finished before a rank could be killed"
    );
    kill(rank_process(job.id(), 2).expect("rank 2 runs under mpirun"));
    let out = job.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_ne!(out.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("rank 2"),
        "the launcher names the dead rank: {stderr}"
    );
    // Mostly the kill lands in the second batch; should the machine be slow to deal it out,
    // rank 0 names the first one, finished.
    assert!(
        stderr.contains("while batch 2 (3 runs over 3 ranks) was out; ranks")
            || stderr.contains("the last one dealt out, batch 1 (3 runs over 3 ranks), had finished"),
        "rank 0 names the batch: {stderr}"
    );
    let kept = rows(&runs);
    assert_eq!(kept, 3, "only the first batch had finished");

    let relaunch = finished(&mut mpirun(3, &study_args("cut", sensitivity), &dir));
    assert_eq!(relaunch.code, 0, "{}", relaunch.all());
    assert_eq!(read(&runs), read(&dir.join("alone/oat_runs.csv")));
    assert_eq!(
        read(&dir.join("cut/sensitivity.csv")),
        read(&dir.join("alone/sensitivity.csv"))
    );
    let dealt: u64 = runs_per_rank(&dir.join("cut")).iter().sum();
    assert_eq!(
        dealt as usize,
        STUDY_RUNS - kept,
        "the relaunch runs only what had not finished"
    );
}
