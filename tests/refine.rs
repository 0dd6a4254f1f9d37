//! The local refinement and the complete fit of stdlib/refine.rhai, run through the binary:
//! Nelder–Mead finds Rosenbrock's minimum inside a box and a constrained minimum on its face, an
//! interrupted fit resumes to exactly the uninterrupted result without evaluating a point twice,
//! and the fit recovers Young's modulus and the breakage strain of a simulated single-particle
//! curve from wide bounds within the issue's budget of 150 simulations.

mod cli;

use cli::{scratch, script};
use serde_json::Value;
use std::path::Path;
use std::time::Instant;

fn json(path: &Path) -> Value {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    serde_json::from_str(&text).expect("valid JSON")
}

fn number(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn run_ok(dir: &Path, source: &str, extra: &[&str]) -> cli::Output {
    let run = script(dir, "run.rhai", source, extra);
    assert_eq!(run.code, 0, "{}", run.all());
    run
}

/// Rosenbrock's valley, minimum 0 at (1, 1); `inside` turns false if any evaluated point leaves
/// the box.
const ROSENBROCK: &str = r#"
    import "refine" as refine;
    let box = [[-2.0, 2.0], [-1.0, 3.0]];
    let inside = true;
    let rosenbrock = |points| points.map(|p| {
        for d in 0..2 { if p[d] < box[d][0] || p[d] > box[d][1] { inside = false; } }
        (1.0 - p[0]) ** 2 + 100.0 * (p[1] - p[0] * p[0]) ** 2
    });
"#;

/// From the classic start (−1.2, 1) the minimum is found to 1e-4 in both coordinates within 250
/// evaluations (181 measured), every point inside the box; with the box cut at x = 0.5 the
/// minimum lies on that face, at (0.5, 0.25) with f = 0.25 (the valley floor y = x² is then
/// reached at the largest x allowed). Bad options are refused with the key named.
#[test]
fn nelder_mead_finds_the_rosenbrock_minimum_inside_and_on_the_box() {
    let dir = scratch("refine-rosenbrock");
    let source = format!(
        r#"{ROSENBROCK}
        let free = refine::nelder_mead(rosenbrock, [-1.2, 1.0], #{{ bounds: box, x_tol: 1.0e-6 }});
        let again = refine::nelder_mead(rosenbrock, [-1.2, 1.0], #{{ bounds: box, x_tol: 1.0e-6 }});
        box[0][1] = 0.5;
        let face = refine::nelder_mead(rosenbrock, [-1.2, 1.0], #{{ bounds: box, x_tol: 1.0e-7 }});
        write_json(out("nm.json"), #{{ free: free, same: free == again, face: face, inside: inside }});
    "#
    );
    run_ok(&dir, &source, &[]);
    let r = json(&dir.join("out/nm.json"));
    assert_eq!(r["inside"], true, "every point stayed in the box");
    assert_eq!(r["same"], true, "a second run gives the same result");
    let free = &r["free"];
    assert_eq!(free["stop"], "converged");
    let evaluations = free["evaluations"].as_u64().unwrap();
    println!(
        "Rosenbrock from (-1.2, 1): {evaluations} evaluations, x = {}",
        free["x"]
    );
    assert!(evaluations <= 250, "{free}");
    for d in 0..2 {
        assert!((number(&free["x"][d]) - 1.0).abs() < 1e-4, "{free}");
    }
    assert_eq!(
        free["history"].as_array().unwrap().len() as u64,
        free["iterations"].as_u64().unwrap() + 1
    );
    let face = &r["face"];
    assert!((number(&face["x"][0]) - 0.5).abs() < 1e-6, "{face}");
    assert!((number(&face["x"][1]) - 0.25).abs() < 1e-4, "{face}");
    assert!((number(&face["f"]) - 0.25).abs() < 1e-8, "{face}");

    for (options, message) in [
        ("#{ bounds: box, step: 0.0 }", "`step` must lie in (0, 1]"),
        ("#{ bounds: box, tolerance: 1.0 }", "unknown key `tolerance`"),
        (
            "#{ bounds: [[1.0, 0.0], [0.0, 1.0]] }",
            "bounds[0] must be [low, high]",
        ),
        (
            "#{ bounds: box, max_evaluations: 0 }",
            "`max_evaluations` must be a whole number >= 1",
        ),
    ] {
        let bad = format!("{ROSENBROCK} refine::nelder_mead(rosenbrock, [0.0, 0.0], {options});");
        let run = script(&dir, "bad.rhai", &bad, &[]);
        assert_eq!(run.code, 1, "{}", run.all());
        assert!(run.stderr.contains(message), "{options}: {}", run.stderr);
    }
    let bad = format!("{ROSENBROCK} refine::nelder_mead(|p| [0.0], [0.0, 0.0], #{{ bounds: box }});");
    let run = script(&dir, "bad.rhai", &bad, &[]);
    assert!(
        run.stderr.contains("must return an array of 3 values"),
        "{}",
        run.stderr
    );
}

/// `v` without its wall times (`seconds`), the one part of a result that differs between runs.
fn timeless(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(k, _)| k.as_str() != "seconds")
                .map(|(k, x)| (k.clone(), timeless(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(timeless).collect()),
        other => other.clone(),
    }
}

/// A fit on Rosenbrock with a checkpoint. `crash_after` makes the objective fail once that many
/// calls are done, as an interrupted run would; `calls` counts the calls this run made.
const FIT: &str = r#"
    let calls = 0;
    let points = 0;
    let crash_after = arg("crash_after", -1);
    let objective = |swarm| {
        if calls == crash_after { throw "interrupted"; }
        calls += 1;
        points += swarm.len();
        rosenbrock.call(swarm)
    };
    let fit = refine::fit(objective, #{ bounds: box, particles: 6, iterations: 4, seed: 3,
                                        max_evaluations: 300, x_tol: 1.0e-6, checkpoint: out("fit.json") });
    write_json(out("fit_result.json"), #{ fit: fit, calls: calls, points: points });
"#;

/// The fit finds Rosenbrock's minimum to 1e-4 within its budget. Interrupted during the swarm,
/// during the first refinement and during a restart, then run again, it ends with exactly the
/// uninterrupted result (point, value, stages, history), and the second run evaluates only the
/// points the first did not.
#[test]
fn an_interrupted_fit_resumes_to_the_uninterrupted_result() {
    let source = format!("{ROSENBROCK}\n{FIT}");
    let whole = scratch("refine-fit-whole");
    run_ok(&whole, &source, &[]);
    let expected = json(&whole.join("out/fit_result.json"));
    let fit = &expected["fit"];
    for d in 0..2 {
        assert!((number(&fit["x"][d]) - 1.0).abs() < 1e-4, "{fit}");
    }
    let total_points = fit["evaluations"].as_u64().unwrap();
    assert!(total_points <= 300, "{fit}");
    assert_eq!(expected["points"].as_u64().unwrap(), total_points);
    let stages = fit["stages"].as_array().unwrap();
    assert_eq!(stages[0]["kind"], "swarm");
    assert_eq!(stages[0]["evaluations"], 24);
    assert_eq!(stages[1]["kind"], "nelder_mead");
    assert!(stages.len() >= 3, "a restart follows the first refinement: {fit}");
    let total_calls = expected["calls"].as_u64().unwrap();
    let history = fit["history"].as_array().unwrap();
    assert_eq!(history.len() as u64, total_calls, "one history entry per call");
    // One call into the third stage (the restart).
    let restart_call = 1 + history.iter().position(|h| h["stage"] == 2).unwrap() as u64;
    println!(
        "Rosenbrock fit: {total_points} evaluations in {total_calls} calls, stop {}",
        fit["stop"]
    );
    for crash_after in [2, 10, restart_call] {
        assert!(crash_after < total_calls);
        let dir = scratch(&format!("refine-fit-cut-{crash_after}"));
        let setting = format!("crash_after={crash_after}");
        let cut = script(&dir, "run.rhai", &source, &["--set", &setting]);
        assert_eq!(cut.code, 1, "{}", cut.all());
        assert!(cut.stderr.contains("interrupted"), "{}", cut.stderr);
        let logged = json(&dir.join("out/fit.json"))["calls"].as_array().unwrap().len();
        assert_eq!(
            logged as u64, crash_after,
            "every finished call is in the checkpoint"
        );
        run_ok(&dir, &source, &[]);
        let resumed = json(&dir.join("out/fit_result.json"));
        assert_eq!(
            timeless(&resumed["fit"]),
            timeless(&expected["fit"]),
            "cut after {crash_after} calls"
        );
        assert_eq!(
            resumed["calls"].as_u64().unwrap(),
            total_calls - crash_after,
            "the resumed run repeats no finished call"
        );
    }
}

/// The issue's target at CI size: a noise-free curve of a 1 mm LF agglomerate (42 primaries) at a
/// fast plate (1 m/s; the inertia number, about 2e-3, is above the quasi-static limit, which does
/// not matter for a curve fitted to itself), E and ε_break unknown within the bounds a new user
/// would give (100–3000 MPa, 0.001–0.02), the same agglomerate seed: the fit recovers both within
/// 5 % in at most 150 simulations.
///
/// The objective: the l2 force distance up to the onset of breakage (where E alone shapes the
/// curve) plus the relative error of the displacement at the first bond break (which ε_break sets
/// and E barely moves), weighted 10 N. The plain l2 over the whole curve is no fair test of an
/// optimiser at this size: after the first breaks the 42-primary curve responds erratically to
/// ε_break (measured: a 1 % change moves the distance as much as a 10 % one, 0.2–1 N), so its
/// minimum at the truth is isolated in noise.
#[test]
fn the_fit_recovers_e_and_the_breakage_strain_of_a_simulated_curve() {
    let dir = scratch("refine-lf");
    let source = r#"
        import "lf" as lf;
        import "refine" as refine;
        let reach = 0.1 * mm;
        let rig = #{ diameter: 1.0 * mm, max_displacement: reach, speed: 1.0, sample_spacing: 1.0e-9,
                     stop_fraction: 0.0 };
        let truth = [800.0e6, 0.0025];
        let as_set = |x| #{ youngs: x[0], breakage_strain: x[1] };
        let reference = lf::spt_batch([as_set.call(truth)], rig)[0];
        let onset = reference.first_break_displacement;
        let window = linspace(0.0, onset, 40);
        // A member whose bonds all hold within the reach scores as if the first broke there.
        let distance = |r| l2_distance(reference.curve, r.curve, window)
                           + 10.0 * ((r.first_break_displacement ?? reach) / onset - 1.0).abs();
        let simulations = 0;
        let objective = |swarm| {
            simulations += swarm.len();
            lf::spt_batch(swarm.map(as_set), rig).map(distance)
        };
        let fit = refine::fit(objective, #{ bounds: [[100.0e6, 3000.0e6], [0.001, 0.02]], particles: 8,
                                            iterations: 5, max_evaluations: 150 });
        let at_truth = objective.call([truth])[0];
        write_json(out("fit.json"), #{ fit: fit, simulations: simulations, onset: onset, at_truth: at_truth });
    "#;
    let start = Instant::now();
    run_ok(&dir, source, &["--backend", "cpu"]);
    let r = json(&dir.join("out/fit.json"));
    assert_eq!(number(&r["at_truth"]), 0.0, "the truth reproduces its own curve");
    let fit = &r["fit"];
    let errors = [
        number(&fit["x"][0]) / 800.0e6 - 1.0,
        number(&fit["x"][1]) / 0.0025 - 1.0,
    ];
    let evaluations = fit["evaluations"].as_u64().unwrap();
    println!(
        "LF fit: {evaluations} simulations, objective {} N, E error {:+.3} %, breakage strain error {:+.3} %, stop {}, {:.0} s",
        fit["f"],
        100.0 * errors[0],
        100.0 * errors[1],
        fit["stop"],
        start.elapsed().as_secs_f64()
    );
    for s in fit["stages"].as_array().unwrap() {
        println!(
            "  {}: {} simulations, objective {} -> {}",
            s["kind"], s["evaluations"], s["f_start"], s["f"]
        );
    }
    // The truth's own run above is the one simulation beyond the fit's.
    assert_eq!(r["simulations"].as_u64().unwrap(), evaluations + 1);
    assert!(evaluations <= 150, "{fit}");
    assert!(errors.iter().all(|e| e.abs() < 0.05), "errors {errors:?}: {fit}");
}
