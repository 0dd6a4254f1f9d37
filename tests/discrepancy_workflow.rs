//! The discrepancy workflow (scripts/discrepancy.rhai, stdlib/discrepancy.rhai): what it writes,
//! that a killed run resumes to the same result without repeating a simulation, and the bad input
//! it refuses.
//!
//! Test size: 0.8 mm agglomerates of 0.25 mm primaries, 0.1 mm of travel, two effects and short
//! fits (a few dozen simulations of a tenth of a second): the workflow's mechanics, not its power
//! (tests/discrepancy_naming.rs).

mod cli;

use cli::{binary, dembpm, manifest, repo, scratch, script};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// Hidden-effect data in `dir/data`: coating, two replicates at two speeds.
fn make_data(dir: &Path) {
    let source = r#"import "discrepancy" as d;
        d::make_data("data", #{ effect: "coating", seed: 2, replicates: 2, speeds: [1.0, 2.0],
            diameter: 0.8 * mm, max_displacement: 0.1 * mm, sample_spacing: 2.0 * um });"#;
    // The data folder is written beside the output folder, as a laboratory's data would lie.
    let run = script(dir, "make.rhai", source, &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
}

/// The workflow's command line at test size, output into `dir/out_name`.
fn workflow_args<'a>(script_path: &'a str, out_name: &'a str) -> Vec<&'a str> {
    vec![
        "script",
        script_path,
        "--backend",
        "cpu",
        "--out",
        out_name,
        "--set",
        "data=data",
        "--set",
        "effects=compliance,coating",
        "--set",
        "specimens=1",
        "--set",
        "particles=4",
        "--set",
        "iterations=2",
        "--set",
        "base_evaluations=10",
        "--set",
        "scan=1",
        "--set",
        "effect_evaluations=6",
        "--set",
        "points=30",
    ]
}

fn script_path() -> String {
    repo().join("scripts/discrepancy.rhai").display().to_string()
}

fn json(path: &Path) -> serde_json::Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).unwrap()
}

/// discrepancy.json without its timing (wall seconds differ from run to run).
fn without_cost(mut v: serde_json::Value) -> serde_json::Value {
    v.as_object_mut().unwrap().remove("cost");
    v
}

#[test]
fn the_workflow_writes_its_report_and_a_killed_run_resumes_to_the_same_result() {
    let dir = scratch("discrepancy-workflow");
    make_data(&dir);
    let path = script_path();

    let whole = dembpm(&workflow_args(&path, "whole"), &dir, "");
    assert_eq!(whole.code, 0, "{}", whole.all());
    let result = json(&dir.join("whole/discrepancy.json"));
    for key in [
        "named",
        "ranking",
        "ambiguous_with",
        "base",
        "extended",
        "gap_before",
        "gap_after",
        "regimes",
        "noise",
        "cost",
    ] {
        assert!(
            result.get(key).is_some(),
            "discrepancy.json lacks {key}: {result}"
        );
    }
    let ranking = result["ranking"].as_array().unwrap();
    assert_eq!(ranking.len(), 2, "one entry per effect tried");
    for entry in ranking {
        for key in [
            "effect",
            "held_out",
            "held_out_z",
            "bic",
            "delta_bic",
            "parameters",
        ] {
            assert!(entry.get(key).is_some(), "ranking entry lacks {key}: {entry}");
        }
    }
    let named = result["named"].as_str().unwrap();
    assert!(["none", "compliance", "coating"].contains(&named), "{named}");
    for gap in ["gap_before", "gap_after"] {
        let total = result[gap]["total"].as_f64().unwrap();
        assert!(total > 0.0 && total.is_finite(), "{gap}: {total}");
        assert!(
            result[gap]["regimes"]["initial_loading"].as_f64().is_some(),
            "{}",
            result[gap]
        );
    }
    // The base model's parameters lie inside the search box of discrepancy.md.
    let youngs = result["base"]["parameters"]["youngs"].as_f64().unwrap();
    assert!((100.0e6..=3000.0e6).contains(&youngs), "{youngs}");
    let extended = json(&dir.join("whole/extended.json"));
    assert_eq!(extended["effect"], result["named"]);
    for file in [
        "report.md",
        "fit_0.csv",
        "fit_0.png",
        "fit_1.svg",
        "residuals_0.png",
    ] {
        assert!(dir.join("whole").join(file).is_file(), "{file} is missing");
    }
    let report = std::fs::read_to_string(dir.join("whole/report.md")).unwrap();
    assert!(report.contains("## Gap"), "{report}");
    let simulations = result["cost"]["simulations"].as_u64().unwrap();
    assert!(simulations > 20, "{simulations}");

    // Rerun into the same folder: everything from the checkpoint, nothing simulated again.
    let again = dembpm(&workflow_args(&path, "whole"), &dir, "");
    assert_eq!(again.code, 0, "{}", again.all());
    let rerun = json(&dir.join("whole/discrepancy.json"));
    assert_eq!(
        rerun["cost"]["simulations"], 0,
        "a finished run repeats no simulation"
    );
    assert_eq!(without_cost(rerun), without_cost(result.clone()));

    // Killed once its checkpoint holds a few models, then resumed: the same result, and together
    // the two runs simulate no more than the uninterrupted one.
    let mut child = Command::new(binary())
        .args(workflow_args(&path, "cut"))
        .current_dir(&dir)
        .env_remove("DEMBPM_STDLIB")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .expect("the binary starts");
    let checkpoint = dir.join("cut/checkpoint.json");
    let start = Instant::now();
    let models = || {
        std::fs::read_to_string(&checkpoint)
            .ok()
            .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
            .map_or(0, |v| v["models"].as_object().map_or(0, |m| m.len()))
    };
    while models() < 8 {
        assert!(
            child.try_wait().unwrap().is_none(),
            "the workflow ended before it could be killed"
        );
        assert!(
            start.elapsed() < Duration::from_secs(300),
            "no checkpoint appeared"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    child.kill().expect("the workflow is killed");
    child.wait().unwrap();
    let kept = models();
    let resumed = dembpm(&workflow_args(&path, "cut"), &dir, "");
    assert_eq!(resumed.code, 0, "{}", resumed.all());
    let after = json(&dir.join("cut/discrepancy.json"));
    assert_eq!(without_cost(after.clone()), without_cost(result.clone()));
    let per_model = simulations
        / json(&dir.join("whole/checkpoint.json"))["models"]
            .as_object()
            .unwrap()
            .len() as u64;
    assert_eq!(
        after["cost"]["simulations"].as_u64().unwrap() + kept as u64 * per_model,
        simulations,
        "the resumed run simulates exactly what the killed one had not finished"
    );
    assert_eq!(manifest(&dir.join("cut"))["extra"]["named"], result["named"]);
}

#[test]
fn bad_input_to_the_workflow_is_refused_with_the_cause() {
    let dir = scratch("discrepancy-bad-input");
    make_data(&dir);
    let path = script_path();
    let run = |extra: &[&str]| {
        let mut args = vec!["script", path.as_str(), "--backend", "cpu", "--out", "out"];
        args.extend_from_slice(extra);
        dembpm(&args, &dir, "")
    };
    let missing = run(&[]);
    assert_ne!(missing.code, 0);
    assert!(missing.all().contains("--set data=DIR"), "{}", missing.all());

    let unknown = run(&["--set", "data=data", "--set", "effects=coating,stickiness"]);
    assert_ne!(unknown.code, 0);
    assert!(
        unknown.all().contains("unknown effect \"stickiness\""),
        "{}",
        unknown.all()
    );

    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let no_index = run(&["--set", "data=empty"]);
    assert_ne!(no_index.code, 0);
    assert!(no_index.all().contains("no index.csv"), "{}", no_index.all());

    // An HF curve: the workflow has no HF base model yet and says so.
    let hf = dir.join("hf");
    std::fs::create_dir_all(&hf).unwrap();
    let index = std::fs::read_to_string(dir.join("data/index.csv")).unwrap();
    for entry in std::fs::read_dir(dir.join("data")).unwrap() {
        let entry = entry.unwrap();
        std::fs::copy(entry.path(), hf.join(entry.file_name())).unwrap();
    }
    std::fs::write(hf.join("index.csv"), index.replace(",lf,", ",hf,")).unwrap();
    let hf_run = run(&["--set", "data=hf"]);
    assert_ne!(hf_run.code, 0);
    assert!(hf_run.all().contains("LF model only"), "{}", hf_run.all());

    let budget = run(&[
        "--set",
        "data=data",
        "--set",
        "scan=3",
        "--set",
        "effect_evaluations=9",
    ]);
    assert_ne!(budget.code, 0);
    assert!(budget.all().contains("effect_evaluations"), "{}", budget.all());
}

#[test]
fn the_benchmark_writes_its_confusion_table_and_resumes_finished_cases() {
    let dir = scratch("discrepancy-benchmark");
    let path = repo()
        .join("scripts/discrepancy_benchmark.rhai")
        .display()
        .to_string();
    let args = [
        "script",
        path.as_str(),
        "--backend",
        "cpu",
        "--out",
        "out",
        "--set",
        "effects=compliance",
        "--set",
        "levels=2",
        "--set",
        "seeds=1",
        "--set",
        "nulls=1",
        "--set",
        "replicates=2",
        "--set",
        "max_displacement=0.08",
        "--set",
        "specimens=1",
        "--set",
        "particles=2",
        "--set",
        "iterations=2",
        "--set",
        "base_evaluations=6",
        "--set",
        "scan=1",
        "--set",
        "effect_evaluations=5",
        "--set",
        "points=20",
    ];
    let run = dembpm(&args, &dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    let summary = json(&dir.join("out/summary.json"));
    assert_eq!(summary["cases"], 2, "{summary}");
    assert_eq!(summary["null_cases"], 1, "{summary}");
    for key in ["top1", "top2", "false_discoveries", "none_on_effect_data"] {
        let rate = summary[key].as_f64().unwrap();
        assert!((0.0..=1.0).contains(&rate), "{key}: {rate}");
    }
    let confusion = std::fs::read_to_string(dir.join("out/confusion.csv")).unwrap();
    let lines: Vec<&str> = confusion.lines().collect();
    assert_eq!(lines.len(), 1 + 9, "a row per effect and none:\n{confusion}");
    let counted: u32 = lines[1..]
        .iter()
        .flat_map(|l| l.split(',').skip(1))
        .map(|v| v.parse::<f64>().unwrap() as u32)
        .sum();
    assert_eq!(counted, 2, "every case counted once:\n{confusion}");
    // A rerun takes the finished cases from their files.
    let again = dembpm(&args, &dir, "");
    assert_eq!(again.code, 0, "{}", again.all());
    assert!(!again.stdout.contains("case 1/2"), "{}", again.stdout);
    assert_eq!(json(&dir.join("out/summary.json")), summary);
    // Read before it ends: the summary of the finished cases alone, running none.
    std::fs::remove_file(dir.join("out/case_1.json")).unwrap();
    let partial = [&args[..], &["--set", "finished_only=true"]].concat();
    let read = dembpm(&partial, &dir, "");
    assert_eq!(read.code, 0, "{}", read.all());
    assert!(!read.stdout.contains("case 2/2"), "{}", read.stdout);
    assert!(
        read.stdout.contains("1 of the draw's 2 cases finished"),
        "{}",
        read.stdout
    );
    let partial = json(&dir.join("out/summary.json"));
    assert_eq!(partial["cases"], 1, "{partial}");
    assert_eq!(partial["planned"], 2, "{partial}");
    assert_eq!(partial["null_cases"], 0, "{partial}");
}

/// Two effects that fit alike: the same effect listed twice fits identically, and with every effect
/// let through (`bic` = −1e9 on a single curve) the workflow reports the pair as ambiguous and
/// simulates the candidate measurements; none separates identical fits.
#[test]
fn effects_that_fit_alike_are_reported_as_ambiguous_with_the_measurements_tried() {
    let dir = scratch("discrepancy-ambiguous");
    let source = r#"import "discrepancy" as d;
        d::make_data("data", #{ effect: "none", seed: 2, replicates: 1, speeds: [1.0],
                                diameter: 0.8 * mm, max_displacement: 0.05 * mm });
        let r = d::run("data", #{ effects: ["rolling", "rolling"], specimens: 1, particles: 2,
                                  iterations: 2, base_evaluations: 5, scan: 1,
                                  effect_evaluations: 5, points: 20, bic: -1.0e9, report: out_dir() });"#;
    let run = script(
        &dir,
        "ambiguous.rhai",
        source,
        &["--backend", "cpu", "--allow-write=."],
    );
    assert_eq!(run.code, 0, "{}", run.all());
    let r = json(&dir.join("out/discrepancy.json"));
    assert_eq!(r["named"], "rolling");
    assert_eq!(r["ambiguous_with"], serde_json::json!(["rolling"]));
    let s = &r["separating_measurement"];
    let options = s["options"].as_array().unwrap();
    assert_eq!(options.len(), 3, "two speeds and a longer travel: {s}");
    assert!(options.iter().all(|o| o["difference"] == 0.0), "{s}");
    assert!(
        s["best"].as_str().unwrap().starts_with("none of those tried"),
        "{s}"
    );
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    assert!(report.contains("fit these data alike"), "{report}");
}
