//! The calibration library (stdlib/pso.rhai, sweep.rhai, sensitivity.rhai, lf.rhai) and the
//! scripts built on it (scripts/calibrate.rhai, scripts/sensitivity.rhai), run through the
//! binary at test size: recovery of known parameters, exact resumption of an interrupted swarm
//! and of an interrupted sweep, and a ranking that puts a parameter without effect last.

mod cli;

use cli::{dembpm, kill_when, repo, scratch, script};
use serde_json::Value;
use std::path::Path;
use std::time::Duration;

/// A test-sized LF single-particle test: a 1 mm agglomerate (42 primaries), 15 % compression, a
/// fast plate, no stop on the force drop, and a sample at every step. Sampling every step makes a
/// run's curve independent of its batch companions (a batch samples at its finest interval), so a
/// parameter set gives the same curve alone and inside a swarm.
const SMALL_RIG: &str = r#"
    import "lf" as lf;
    let rig = #{ diameter: 1.0 * mm, max_displacement: 0.15 * mm, speed: 1.0, sample_spacing: 1.0e-9,
                 stop_fraction: 0.0 };
"#;

fn run_ok(dir: &Path, name: &str, body: &str, extra: &[&str]) -> cli::Output {
    let run = script(dir, name, &format!("{SMALL_RIG}\n{body}"), extra);
    assert_eq!(run.code, 0, "{}", run.all());
    run
}

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("valid JSON")
}

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The data rows of a CSV file (header dropped).
fn data_rows(path: &Path) -> Vec<String> {
    std::fs::read_to_string(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()))
        .lines()
        .skip(1)
        .map(str::to_string)
        .collect()
}

fn assert_files(dir: &Path, names: &[&str]) {
    for name in names {
        let len = std::fs::metadata(dir.join(name)).map_or(0, |m| m.len());
        assert!(len > 0, "{name} missing or empty in {}", dir.display());
    }
}

/// The swarm finds the parameters of a curve the simulator made itself. The tolerance comes from
/// the objective's own resolution, measured in the same run: the swarm must end below the
/// distance that a 10 % error in either parameter alone produces (on this test E moves the curve
/// about three times more than the breakage strain, which acts only through the bonds that
/// break), and then E lies within 5 % and the breakage strain within 10 % of the truth.
#[test]
fn the_swarm_recovers_the_parameters_of_a_simulated_curve() {
    let dir = scratch("calibration-recover");
    let body = r#"
        import "pso" as pso;
        import "objective" as objective;
        let truth = [502.0e6, 0.0033];
        let as_set = |x| #{ youngs: x[0], breakage_strain: x[1] };
        let reference = lf::spt_batch([as_set.call(truth)], rig)[0].curve;
        let distances = |swarm| lf::spt_batch(swarm.map(as_set), rig).map(|r| objective::l2(reference, r.curve, 60));
        let offsets = distances.call([[truth[0] * 1.1, truth[1]], [truth[0] * 0.9, truth[1]],
                                      [truth[0], truth[1] * 1.1], [truth[0], truth[1] * 0.9]]);
        let best = pso::minimize(distances, #{ bounds: [[250.0e6, 1000.0e6], [0.002, 0.006]],
                                               particles: 8, iterations: 8, seed: 1 });
        write_json(out("best.json"), #{ x: best.x, f: best.f, offsets: offsets,
                                        at_truth: distances.call([truth])[0] });
    "#;
    run_ok(&dir, "recover.rhai", body, &["--backend", "cpu"]);
    let best = json(&dir.join("out/best.json"));
    assert_eq!(
        number(&best["at_truth"]),
        0.0,
        "the truth reproduces its own curve exactly"
    );
    let resolution = best["offsets"]
        .as_array()
        .unwrap()
        .iter()
        .map(number)
        .fold(f64::INFINITY, f64::min);
    let f = number(&best["f"]);
    assert!(
        f < resolution,
        "objective {f} not below the 10 % offsets {}",
        best["offsets"]
    );
    let (e, strain) = (number(&best["x"][0]), number(&best["x"][1]));
    assert!((e / 502.0e6 - 1.0).abs() < 0.05, "E = {e}");
    assert!((strain / 0.0033 - 1.0).abs() < 0.10, "breakage strain = {strain}");
}

/// The same script API on a function with a known minimum: Rosenbrock's valley, minimum 0 at
/// (1, 1). Below f = 1e-3 the point is in the valley near the minimum: f ≥ (1 − x)² and
/// f ≥ 100 (y − x²)² bound its distance.
#[test]
fn the_swarm_finds_the_rosenbrock_minimum_within_its_bounds() {
    let dir = scratch("calibration-rosenbrock");
    let source = r#"
        import "pso" as pso;
        let rosenbrock = |p| (1.0 - p[0]) ** 2 + 100.0 * (p[1] - p[0] * p[0]) ** 2;
        let inside = true;
        let bounds = [[-2.0, 2.0], [-1.0, 3.0]];
        let best = pso::minimize(|swarm| {
            for p in swarm {
                for d in 0..2 { if p[d] < bounds[d][0] || p[d] > bounds[d][1] { inside = false; } }
            }
            swarm.map(rosenbrock)
        }, #{ bounds: bounds, particles: 20, iterations: 80, seed: 5 });
        write_json(out("best.json"), #{ x: best.x, f: best.f, history: best.history, inside: inside,
                                        evaluations: best.evaluations });
    "#;
    let run = script(&dir, "rosenbrock.rhai", source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    let best = json(&dir.join("out/best.json"));
    assert_eq!(best["inside"], true, "every member stayed inside the bounds");
    assert_eq!(best["evaluations"], 1600);
    let f = number(&best["f"]);
    assert!(f < 1e-3, "{best}");
    let (x, y) = (number(&best["x"][0]), number(&best["x"][1]));
    assert!(
        (1.0 - x).abs() <= f.sqrt() && (y - x * x).abs() <= (f / 100.0).sqrt(),
        "{best}"
    );
    let history: Vec<f64> = best["history"].as_array().unwrap().iter().map(number).collect();
    assert_eq!(history.len(), 80);
    assert!(
        history.windows(2).all(|w| w[1] <= w[0]),
        "the best never gets worse: {history:?}"
    );
}

const ROSENBROCK_RUN: &str = r#"
    import "pso" as pso;
    let rosenbrock = |p| (1.0 - p[0]) ** 2 + 100.0 * (p[1] - p[0] * p[0]) ** 2;
    let best = pso::minimize(|swarm| swarm.map(rosenbrock),
        #{ bounds: [[-2.0, 2.0], [-1.0, 3.0], [-1.0, 1.0]], particles: 12, iterations: arg("iterations", 25),
           seed: 9, checkpoint: out("pso.json") });
    write_json(out("best.json"), #{ x: best.x, f: best.f, history: best.history, evaluations: best.evaluations });
"#;

/// A swarm stopped after some iterations and continued from its checkpoint ends exactly where an
/// uninterrupted swarm ends: same position, value and history, bit for bit.
#[test]
fn an_interrupted_swarm_resumes_to_the_uninterrupted_result() {
    let whole = scratch("calibration-pso-whole");
    let parts = scratch("calibration-pso-parts");
    let run = |dir: &Path, iterations: &str| {
        let r = script(dir, "swarm.rhai", ROSENBROCK_RUN, &["--set", iterations]);
        assert_eq!(r.code, 0, "{}", r.all());
    };
    run(&whole, "iterations=25");
    run(&parts, "iterations=7");
    assert_eq!(json(&parts.join("out/pso.json"))["done"], 7);
    run(&parts, "iterations=25");
    let (a, b) = (
        json(&whole.join("out/best.json")),
        json(&parts.join("out/best.json")),
    );
    assert_eq!(a, b, "resumed run differs from the uninterrupted one");
    assert_eq!(b["evaluations"], 300, "resuming evaluates no iteration twice");
    // A checkpoint of other settings is refused rather than silently continued.
    let other = ROSENBROCK_RUN.replace("seed: 9", "seed: 10");
    let refused = script(&parts, "other.rhai", &other, &[]);
    assert_eq!(refused.code, 1);
    assert!(refused.stderr.contains("other settings"), "{}", refused.stderr);
}

/// What must not change when a fit is resumed: the fitted values, the objective, the evaluations,
/// the stages and the convergence rows without their time column (call, stage, kind, evaluations,
/// best_f).
fn fit_outcome(dir: &Path) -> (Value, Vec<String>) {
    let fitted = json(&dir.join("out/fitted.json"));
    let kept = ["fitted", "objective", "evaluations", "stages"].map(|k| fitted[k].clone());
    let rows = data_rows(&dir.join("out/convergence.csv"))
        .iter()
        .map(|l| l.rsplit_once(',').unwrap().0.to_string())
        .collect();
    (Value::from(kept.to_vec()), rows)
}

/// The small calibration's command line, with `iterations` of the swarm, on the CPU backend (which
/// is deterministic by design: equal inputs give equal bits).
fn calibration_args(data: &str, iterations: &'static str) -> Vec<String> {
    let path = repo().join("scripts/calibrate.rhai");
    let mut args: Vec<String> = ["script", &path.to_string_lossy(), "--out", "out"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    args.extend(small_calibration(data).iter().map(|s| s.to_string()));
    args.extend(["--set", iterations, "--backend", "cpu"].map(String::from));
    args
}

fn calibrate(dir: &Path, data: &str, iterations: &'static str) {
    let args = calibration_args(data, iterations);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let run = dembpm(&args, dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
}

/// The calibration script resumes too: a fit with a swarm of two iterations, then one of four from
/// the checkpoint, equals four at once in the fitted values, the objective, the evaluations and the
/// convergence history (the logged refinement after the shorter swarm is dropped, the swarm's
/// first two iterations are not run again).
#[test]
fn the_calibration_script_resumes_from_its_checkpoint() {
    let data = measured_curve(&scratch("calibration-data"));
    let data = format!("data={}", data.display());
    let (whole, parts) = (scratch("calibration-cal-whole"), scratch("calibration-cal-parts"));
    calibrate(&whole, &data, "iterations=4");
    calibrate(&parts, &data, "iterations=2");
    calibrate(&parts, &data, "iterations=4");
    let (outcome, rows) = fit_outcome(&whole);
    assert_eq!((outcome, rows.clone()), fit_outcome(&parts));
    let kinds: Vec<&str> = rows.iter().map(|r| r.split(',').nth(2).unwrap()).collect();
    assert_eq!(kinds[..4], ["swarm"; 4], "{rows:?}");
    assert!(
        kinds.len() > 4 && kinds[4..].iter().all(|k| *k == "nelder_mead"),
        "the swarm is followed by the refinement: {rows:?}"
    );
}

/// A calibration killed with SIGKILL once its checkpoint holds two objective calls, then run
/// again, ends with the outcome of an uninterrupted one, evaluating no test twice.
#[test]
fn a_killed_calibration_resumes_to_the_uninterrupted_result() {
    let data = measured_curve(&scratch("calibration-kill-data"));
    let data = format!("data={}", data.display());
    let (whole, cut) = (scratch("calibration-kill-whole"), scratch("calibration-kill-cut"));
    calibrate(&whole, &data, "iterations=4");
    let checkpoint = cut.join("out/fit_checkpoint.json");
    let calls = || {
        std::fs::read_to_string(&checkpoint)
            .ok()
            .and_then(|t| serde_json::from_str::<Value>(&t).ok())
            .map_or(0, |v| v["calls"].as_array().map_or(0, |c| c.len()))
    };
    let args = calibration_args(&data, "iterations=4");
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    kill_when(&args, &cut, Duration::from_secs(120), || calls() >= 2);
    assert!(
        !cut.join("out/fitted.json").exists(),
        "killed before the fit ended"
    );
    // Each recorded call keeps the time it took; a call run again would take another.
    let timed = || -> Vec<Value> {
        let calls = json(&checkpoint)["calls"].as_array().unwrap().clone();
        calls.iter().map(|c| c["seconds"].clone()).collect()
    };
    let before = timed();
    calibrate(&cut, &data, "iterations=4");
    assert_eq!(fit_outcome(&cut), fit_outcome(&whole));
    assert_eq!(
        timed()[..before.len()],
        before[..],
        "the finished calls are not run again"
    );
}

/// The sweep's command line; the CPU backend is deterministic by design, so an uninterrupted and a
/// resumed sweep can be compared bit for bit.
const SWEEP_ARGS: [&str; 6] = ["script", "interrupted.rhai", "--out", "out", "--backend", "cpu"];

/// Eight single-particle tests in batches of two, killed once some rows are on disk, then run
/// again: every index appears exactly once and the file equals that of an uninterrupted sweep.
#[test]
fn an_interrupted_sweep_resumes_without_losing_or_repeating_rows() {
    let source = r#"
        import "lf" as lf;
        import "sweep" as sweep;
        let rig = #{ diameter: 1.0 * mm, max_displacement: 0.1 * mm, speed: 0.5 };
        let sets = sweep::grid(#{ youngs: [300.0e6, 400.0e6, 500.0e6, 600.0e6], breakage_strain: [0.003, 0.004] });
        let rows = sweep::run(sets, |batch| lf::spt_batch(batch, rig),
            #{ outputs: ["breakage_force", "breakage_displacement", "bonds_broken"], file: out("sweep.csv"),
               batch: 2 });
        print(`${rows.len()} rows`);
    "#;
    let whole = scratch("calibration-sweep-whole");
    let cut = scratch("calibration-sweep-cut");
    for dir in [&whole, &cut] {
        std::fs::write(dir.join("interrupted.rhai"), source).unwrap();
    }
    let done = dembpm(&SWEEP_ARGS, &whole, "");
    assert_eq!(done.code, 0, "{}", done.all());
    let expected = std::fs::read_to_string(whole.join("out/sweep.csv")).unwrap();
    assert_eq!(data_rows(&whole.join("out/sweep.csv")).len(), 8);

    let kept = kill_once_rows_exist(&cut, 2);
    assert!(
        (2..8).contains(&kept),
        "the sweep was interrupted with {kept} rows written"
    );
    let resumed = dembpm(&SWEEP_ARGS, &cut, "");
    assert_eq!(resumed.code, 0, "{}", resumed.all());
    assert!(resumed.stdout.contains("8 rows"), "{}", resumed.stdout);
    let rows = data_rows(&cut.join("out/sweep.csv"));
    let mut indices: Vec<&str> = rows.iter().map(|r| r.split(',').next().unwrap()).collect();
    indices.sort_by_key(|i| i.parse::<u32>().unwrap());
    assert_eq!(indices, ["0", "1", "2", "3", "4", "5", "6", "7"], "{rows:?}");
    assert_eq!(
        std::fs::read_to_string(cut.join("out/sweep.csv")).unwrap(),
        expected
    );
}

/// A sweep whose third set fails at run time (its rig has no contact between its materials): the
/// failure is recorded with its error, never written as a row; the next call retries only it, or
/// skips it with `failed: "skip"`; once it succeeds its row is written and the record removed.
#[test]
fn a_failed_sweep_run_is_recorded_and_retried_not_counted_as_done() {
    let body = r#"
        import "sweep" as sweep;
        let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm });
        let fix = arg("fix", false);
        let runner = |batch| {
            print(`ran ${batch.map(|p| p.speed)}`);
            run_spt_batch(batch.map(|p| {
                let o = #{ agglomerate: agg, plate_material: steel, speed: p.speed, max_displacement: 0.01 * mm };
                if p.contact > 0.5 || fix { o.contact = #{ restitution: 0.5, sliding_friction: 0.5 }; }
                o
            }))
        };
        let sets = [#{ speed: 1.0, contact: 1.0 }, #{ speed: 1.5, contact: 1.0 }, #{ speed: 2.0, contact: 0.0 }];
        let rows = sweep::run(sets, runner, #{ outputs: ["breakage_force"], file: out("sweep.csv"),
                                               failed: arg("failed", "retry") });
        print(`${rows.len()} sets; failed: ${rows.filter(|r| "error" in r).map(|r| r.index)}`);
        print(`force of set 2 is NaN: ${rows[2].breakage_force.is_nan}`);
    "#;
    let source = format!("{}{body}", cli::PORAVER_STEEL_BOND);
    let dir = scratch("calibration-sweep-failed");
    std::fs::write(dir.join("failing.rhai"), source).unwrap();
    let args = |extra: &[&'static str]| {
        let mut a = vec!["script", "failing.rhai", "--out", "out", "--backend", "cpu"];
        a.extend_from_slice(extra);
        a
    };
    let record = dir.join("out/sweep_failed.json");

    let first = dembpm(&args(&[]), &dir, "");
    assert_eq!(first.code, 0, "{}", first.all());
    assert!(first.stdout.contains("ran [1.0, 1.5, 2.0]"), "{}", first.stdout);
    assert!(first.stdout.contains("3 sets; failed: [2]"), "{}", first.stdout);
    assert!(
        first.stdout.contains("force of set 2 is NaN: true"),
        "{}",
        first.stdout
    );
    let rows = data_rows(&dir.join("out/sweep.csv"));
    assert_eq!(rows.len(), 2, "a failed run is not a row: {rows:?}");
    let failed = json(&record);
    assert!(
        failed["2"]
            .as_str()
            .is_some_and(|e| e.contains("no interaction defined")),
        "{failed}"
    );

    let retried = dembpm(&args(&[]), &dir, "");
    assert_eq!(retried.code, 0, "{}", retried.all());
    assert!(
        retried.stdout.contains("ran [2.0]"),
        "only the failed set runs again: {}",
        retried.stdout
    );
    assert!(retried.stdout.contains("failed: [2]"), "{}", retried.stdout);

    let skipped = dembpm(&args(&["--set", "failed=skip"]), &dir, "");
    assert_eq!(skipped.code, 0, "{}", skipped.all());
    assert!(
        !skipped.stdout.contains("ran "),
        "nothing runs: {}",
        skipped.stdout
    );
    assert!(
        skipped.stdout.contains("3 sets; failed: [2]"),
        "{}",
        skipped.stdout
    );

    let fixed = dembpm(&args(&["--set", "fix=true"]), &dir, "");
    assert_eq!(fixed.code, 0, "{}", fixed.all());
    assert!(fixed.stdout.contains("ran [2.0]"), "{}", fixed.stdout);
    assert!(fixed.stdout.contains("3 sets; failed: []"), "{}", fixed.stdout);
    assert_eq!(data_rows(&dir.join("out/sweep.csv")).len(), 3);
    assert!(!record.exists(), "no failure is left to record");
}

/// Starts `interrupted.rhai` in `dir`, kills it as soon as its CSV holds `rows` data rows, and returns
/// how many rows the file kept.
fn kill_once_rows_exist(dir: &Path, rows: usize) -> usize {
    let csv = dir.join("out/sweep.csv");
    let count = || std::fs::read_to_string(&csv).map_or(0, |t| t.lines().count().saturating_sub(1));
    kill_when(&SWEEP_ARGS, dir, Duration::from_secs(120), || count() >= rows);
    count()
}

/// A parameter the runner ignores changes nothing, so both studies rank it last with a score of
/// exactly 0, behind Young's modulus and the breakage strain.
#[test]
fn sensitivity_ranks_a_parameter_without_effect_last() {
    let dir = scratch("calibration-sensitivity");
    // (A script named like a library module would import itself.)
    let body = r#"
        import "sensitivity" as sensitivity;
        let base = lf::parameters();
        base.dummy = 1.0;
        let runner = |batch| lf::spt_batch(batch.map(|p| { p.remove("dummy"); p }), rig);
        let oat = sensitivity::one_at_a_time(base, ["dummy", "youngs", "breakage_strain"], runner,
            #{ table: out("oat.csv"), plot: out("oat"), file: out("oat_runs.csv") });
        let ranges = #{ dummy: [0.5, 2.0], youngs: [300.0e6, 800.0e6], breakage_strain: [0.002, 0.005] };
        let morris = sensitivity::morris(ranges, runner,
            #{ trajectories: 2, seed: 3, base: base, log: ["youngs"], table: out("morris.csv"), plot: out("morris") });
        write_json(out("ranking.json"), #{ oat: oat.ranking.map(|e| [e.parameter, e.score]),
                                           morris: morris.ranking.map(|e| [e.parameter, e.score]),
                                           runs: [oat.runs.len(), morris.runs.len()] });
    "#;
    run_ok(&dir, "ranking.rhai", body, &[]);
    let out = dir.join("out");
    let ranking = json(&out.join("ranking.json"));
    assert_eq!(
        ranking["runs"],
        serde_json::json!([7, 8]),
        "1 + 2·3 and 2·(3 + 1) runs"
    );
    for study in ["oat", "morris"] {
        let list = ranking[study].as_array().unwrap();
        assert_eq!(list.len(), 3);
        assert_eq!(list[2][0], "dummy", "{study}: {list:?}");
        assert_eq!(number(&list[2][1]), 0.0, "{study}: {list:?}");
        assert!(number(&list[1][1]) > 0.0, "{study}: {list:?}");
    }
    assert_eq!(ranking["oat"][0][0], "youngs");
    let table = data_rows(&out.join("oat.csv"));
    assert!(table[2].starts_with("3,dummy,0,0,"), "{table:?}");
    assert_files(
        &out,
        &[
            "oat.png",
            "oat.svg",
            "morris.csv",
            "morris.png",
            "morris.svg",
            "oat_runs.csv",
        ],
    );
}

/// A small particle's curve: 3 N at 0.04 mm, then 0.2 N.
fn measured_curve(dir: &Path) -> std::path::PathBuf {
    cli::measured_curve(dir, 3.0, 0.04e-3, 0.2, 13)
}

fn small_calibration(data: &str) -> Vec<&str> {
    vec![
        "--set",
        data,
        "--set",
        "diameter=0.8",
        "--set",
        "max_displacement=0.06",
        "--set",
        "speed=0.5",
        "--set",
        "particles=3",
        "--set",
        "max_evaluations=16",
    ]
}

fn run_script(name: &str, dir: &Path, settings: &[&str]) -> cli::Output {
    let path = repo().join("scripts").join(name);
    let path = path.to_string_lossy();
    let mut args = vec!["script", path.as_ref(), "--out", "out"];
    args.extend_from_slice(settings);
    let run = dembpm(&args, dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    run
}

#[test]
fn the_calibration_script_writes_its_results() {
    let dir = scratch("calibration-script");
    let data = format!("data={}", measured_curve(&dir).display());
    let mut args = small_calibration(&data);
    args.extend([
        "--set",
        "iterations=2",
        "--set",
        "youngs_min=200e6",
        "--set",
        "youngs_max=900e6",
    ]);
    let run = run_script("calibrate.rhai", &dir, &args);
    assert!(run.stdout.contains("simulations"), "{}", run.stdout);
    let out = dir.join("out");
    assert_files(
        &out,
        &[
            "fitted.json",
            "convergence.csv",
            "convergence.png",
            "convergence.svg",
            "fit.png",
            "fit.svg",
            "fit_curve.csv",
            "fit_checkpoint.json",
        ],
    );
    let fitted = json(&out.join("fitted.json"));
    let e = number(&fitted["fitted"]["youngs"]);
    assert!((200.0e6..=900.0e6).contains(&e), "E = {e} outside the bounds set");
    let strain = number(&fitted["fitted"]["breakage_strain"]);
    assert!((0.001..=0.01).contains(&strain), "{strain}");
    assert!(number(&fitted["objective"]) > 0.0);
    // The swarm's 3 × 2 tests, then the refinement up to the budget of 16.
    let evaluations = fitted["evaluations"].as_u64().unwrap();
    assert!((7..=16).contains(&evaluations), "{evaluations} evaluations");
    assert_eq!(fitted["stages"][0]["evaluations"], 6);
    assert_eq!(fitted["stages"][1]["kind"], "nelder_mead");
    assert!(number(&fitted["simulations_per_s"]) > 0.0);
    assert_eq!(fitted["paper_001_table_2"]["youngs"], 502.0e6);
    assert!(
        fitted["fixed"].get("youngs").is_none(),
        "a fitted parameter is not listed as fixed"
    );
    assert_eq!(fitted["rms_by_window_N"].as_array().unwrap().len(), 4);
    let calls = data_rows(&out.join("convergence.csv"));
    assert!(
        calls.len() > 2 && calls[calls.len() - 1].split(',').nth(3) == Some(&*evaluations.to_string()),
        "one row per objective call, the last at {evaluations} evaluations: {calls:?}"
    );
    let manifest = cli::manifest(&out);
    assert!(manifest["extra"]["objective"].as_f64().is_some());
}

#[test]
fn the_calibration_script_names_a_missing_data_file() {
    let dir = scratch("calibration-missing");
    let path = repo().join("scripts/calibrate.rhai");
    let run = dembpm(
        &[
            "script",
            &path.to_string_lossy(),
            "--out",
            "out",
            "--set",
            "data=nowhere/measured.csv",
        ],
        &dir,
        "",
    );
    assert_eq!(run.code, 1, "{}", run.all());
    assert!(
        run.stderr.contains("nowhere/measured.csv") && run.stderr.contains("--set data="),
        "{}",
        run.stderr
    );
}

#[test]
fn the_sensitivity_script_writes_its_ranking() {
    let dir = scratch("calibration-sensitivity-script");
    let settings = [
        "--set",
        "diameter=0.8",
        "--set",
        "max_displacement=0.05",
        "--set",
        "speed=0.5",
        "--set",
        "parameters=youngs,breakage_strain,restitution",
        "--set",
        "morris=1",
    ];
    let run = run_script("sensitivity.rhai", &dir, &settings);
    assert!(run.stdout.contains("1. youngs"), "{}", run.stdout);
    let out = dir.join("out");
    assert_files(
        &out,
        &[
            "sensitivity.csv",
            "sensitivity.png",
            "sensitivity.svg",
            "oat_runs.csv",
            "morris.csv",
            "morris.png",
            "morris_runs.csv",
        ],
    );
    assert_eq!(data_rows(&out.join("oat_runs.csv")).len(), 7);
    assert_eq!(data_rows(&out.join("sensitivity.csv")).len(), 3);
    let manifest = cli::manifest(&out);
    assert_eq!(manifest["extra"]["ranking"][0]["parameter"], "youngs");
}

/// A fit whose objective fails after its first 20 evaluations while `broken` is set (a machine
/// lost in the middle of a run), or at a point's first evaluation while `transient` is: `failed`
/// chooses what a failure does. Prints what the fit ended with and how many points this run evaluated.
const FAILING_FIT: &str = r#"
    import "refine" as refine;
    let broken = arg("broken", true);
    let transient = arg("transient", false);
    let evaluated = 0;
    let seen = [];
    let objective = |points| points.map(|p| {
        evaluated += 1;
        let first = !seen.contains(p);
        seen.push(p);
        if (broken && evaluated > 20) || (transient && first) { #{ error: `blown up at ${p[0]}` } }
        else { (p[0] - 0.3) ** 2 + (p[1] - 0.6) ** 2 }
    });
    let opts = #{ bounds: [[0.0, 1.0], [0.0, 1.0]], max_evaluations: 60, checkpoint: out("fit.json"),
                  failed: arg("failed", "stop"), penalty: 10.0 };
    let fit = refine::fit(objective, opts);
    print(`result ${fit.x} ${fit.f} ${fit.evaluations}`);
    print(`evaluated ${evaluated}; failures ${fit.failures.len()}: ${fit.failures.map(|f| f.error)}`);
"#;

fn line_with<'a>(stdout: &'a str, start: &str) -> &'a str {
    stdout
        .lines()
        .find(|l| l.starts_with(start))
        .unwrap_or_else(|| panic!("no `{start}` line in:\n{stdout}"))
}

/// A failed evaluation of a fit is never counted as done. `failed: "stop"` (the default) ends the
/// fit with the point and its error, and the checkpoint keeps only the calls before it: fixed,
/// the rerun takes those from the log and ends where a run that never failed ends. `"retry"`
/// evaluates a failed point again (a transient failure then leaves no trace); `"penalty"` scores
/// it, records it with its error in the checkpoint and the result, and a rerun evaluates nothing.
#[test]
fn failed_fit_evaluations_stop_retry_or_score_a_penalty_and_never_count_as_done() {
    let clean = scratch("calibration-failing-clean");
    let run = script(&clean, "fit.rhai", FAILING_FIT, &["--set", "broken=false"]);
    assert_eq!(run.code, 0, "{}", run.all());
    let expected = line_with(&run.stdout, "result").to_string();

    let dir = scratch("calibration-failing-stop");
    let stopped = script(&dir, "fit.rhai", FAILING_FIT, &[]);
    assert_eq!(stopped.code, 1, "{}", stopped.all());
    assert!(
        stopped.stderr.contains("refine::fit: the objective failed at [")
            && stopped.stderr.contains(": blown up at "),
        "{}",
        stopped.stderr
    );
    let log = json(&dir.join("out/fit.json"));
    let calls = log["calls"].as_array().unwrap();
    assert!(
        !calls.is_empty(),
        "the calls before the failure are in the checkpoint"
    );
    assert!(calls.iter().all(|c| c.get("failures").is_none()), "{log}");
    let logged: usize = calls.iter().map(|c| c["f"].as_array().unwrap().len()).sum();
    let fixed = script(&dir, "fit.rhai", FAILING_FIT, &["--set", "broken=false"]);
    assert_eq!(fixed.code, 0, "{}", fixed.all());
    assert_eq!(line_with(&fixed.stdout, "result"), expected);
    let total: usize = expected.rsplit(' ').next().unwrap().parse().unwrap();
    assert!(
        fixed
            .stdout
            .contains(&format!("evaluated {}; failures 0", total - logged)),
        "the rerun evaluates exactly the calls the log lacks ({total} - {logged}):\n{}",
        fixed.stdout
    );

    let retried = scratch("calibration-failing-retry");
    let run = script(
        &retried,
        "fit.rhai",
        FAILING_FIT,
        &[
            "--set",
            "broken=false",
            "--set",
            "transient=true",
            "--set",
            "failed=retry",
        ],
    );
    assert_eq!(run.code, 0, "{}", run.all());
    assert_eq!(line_with(&run.stdout, "result"), expected);
    assert!(
        line_with(&run.stdout, "evaluated").ends_with("failures 0: []"),
        "{}",
        run.stdout
    );

    let scored = scratch("calibration-failing-penalty");
    let run = script(&scored, "fit.rhai", FAILING_FIT, &["--set", "failed=penalty"]);
    assert_eq!(run.code, 0, "{}", run.all());
    let summary = line_with(&run.stdout, "evaluated").to_string();
    let failures: usize = summary
        .split("failures ")
        .nth(1)
        .unwrap()
        .split(':')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(failures > 0 && summary.contains("blown up at "), "{summary}");
    let log = json(&scored.join("out/fit.json"));
    let recorded: usize = log["calls"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|c| c.get("failures"))
        .map(|f| f.as_array().unwrap().len())
        .sum();
    assert_eq!(
        recorded, failures,
        "every scored failure is in the checkpoint: {log}"
    );
    let again = script(&scored, "fit.rhai", FAILING_FIT, &["--set", "failed=penalty"]);
    assert_eq!(again.code, 0, "{}", again.all());
    assert_eq!(
        line_with(&again.stdout, "result"),
        line_with(&run.stdout, "result")
    );
    assert!(
        again
            .stdout
            .contains(&format!("evaluated 0; failures {failures}")),
        "{}",
        again.stdout
    );
}
