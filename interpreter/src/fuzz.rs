//! Fuzzing of the script surface: seeded random calls of every registered function, property
//! getter and setter with values drawn from a pool of awkward ones (NaN, ±inf, 0, negatives, huge
//! numbers, wrong types, empty arrays and maps, unicode text, option maps with known and unknown
//! keys, and real objects: a scene, a material, a bond model, an agglomerate, a curve, a vector).
//! A case passes when it runs or ends with a script error that names the function it called and
//! its script line; it fails on a panic (which bindings turn into an "internal error"), on an
//! error without the function or the line, and on a syntax error (the generator's own fault).
//!
//! `cargo test --release -p dembpm fuzz` runs a few thousand cases; the ignored
//! `fuzz_the_script_surface_long` runs 10⁵ (`cargo test --release -p dembpm fuzz -- --ignored`).
//! A failing case prints its seed and script, so it can be turned into a regression test.

use crate::backend::BackendKind;
use crate::context::RunContext;
use crate::errors::describe;
use crate::{engine, stdlib};
use dembpm_solver::model::counter_rng::uniform;
use rhai::{Engine, Map, Scope};
use std::path::PathBuf;

/// Objects every case can use, made fresh for each.
const PRELUDE: &str = r#"let m = material("m", #{ density: 1000.0, youngs: 1.0e9, poisson: 0.3 });
let w = material("w", #{ density: 7800.0, youngs: 2.0e11, poisson: 0.3 });
let bm = bond_model("elastic", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });
let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm });
let s = scene();
let c = curve([0.0, 1.0e-6, 2.0e-6], [0.0, 1.0, 0.5]);
let v = vec3(1.0, 2.0, 3.0);
"#;

/// The pool values, as Rhai expressions. Integers stay small so that a call that does run (a
/// `step` count, a repeat) ends quickly.
const VALUES: [&str; 30] = [
    "0",
    "1",
    "-1",
    "3",
    "1000",
    "0.0",
    "-1.0",
    "1.0e-9",
    "1.0e308",
    "-1.0e308",
    "(0.0 / 0.0)",
    "(1.0 / 0.0)",
    "(-1.0 / 0.0)",
    "\"\"",
    "\"ü∂\"",
    "\"m\"",
    "\"elastic\"",
    "true",
    "()",
    "[]",
    "[1.0, \"a\"]",
    "[0.0, 1.0]",
    "#{}",
    "m",
    "w",
    "bm",
    "agg",
    "s",
    "c",
    "v",
];

/// Keys that option maps of the bindings read, so that generated maps get past the unknown-key
/// check often enough to reach the values behind it.
const KEYS: [&str; 16] = [
    "density",
    "youngs",
    "poisson",
    "radius",
    "position",
    "material",
    "diameter",
    "speed",
    "restitution",
    "sliding_friction",
    "normal",
    "point",
    "agglomerate",
    "plate_material",
    "max_displacement",
    "seed",
];

/// One callable of the surface: a function with its arity, or a property.
enum Target {
    Call(String, usize),
    Get(String),
    Set(String),
}

/// Every registered function (identifiers only: operators are exercised through the others) and
/// property, from the engine's signatures, e.g. `add_sphere(s: &mut SceneRef, opts: Map) -> …`.
fn targets(engine: &Engine) -> Vec<Target> {
    let mut out = Vec::new();
    for sig in engine.gen_fn_signatures(false) {
        let Some((name, rest)) = sig.split_once('(') else {
            continue;
        };
        let params = rest.split(") ->").next().unwrap_or("").trim_end_matches(')');
        let arity = if params.trim().is_empty() {
            0
        } else {
            params.split(", ").count()
        };
        if let Some(p) = name.strip_prefix("get$") {
            out.push(Target::Get(p.to_string()));
        } else if let Some(p) = name.strip_prefix("set$") {
            out.push(Target::Set(p.to_string()));
        } else if name.chars().all(|c| c.is_alphanumeric() || c == '_') {
            out.push(Target::Call(name.to_string(), arity));
        }
    }
    out
}

/// Draws of case `case` under `seed`: a pure function of the three, so a case replays alone.
struct Draws {
    seed: u64,
    case: u32,
    next: u32,
}

impl Draws {
    fn below(&mut self, n: usize) -> usize {
        self.next += 1;
        ((uniform(self.seed, self.case, self.next) * n as f64) as usize).min(n - 1)
    }

    fn value(&mut self, depth: u32) -> String {
        // One draw in five is an option map, whose values are drawn in turn.
        if depth < 2 && self.below(5) == 0 {
            let mut keys: Vec<&str> = (0..self.below(4))
                .map(|_| match self.below(8) {
                    0 => "\"bogus ключ\"",
                    _ => KEYS[self.below(KEYS.len())],
                })
                .collect();
            keys.sort_unstable();
            keys.dedup();
            let entries: Vec<String> = keys
                .iter()
                .map(|key| format!("{key}: {}", self.value(depth + 1)))
                .collect();
            return format!("#{{ {} }}", entries.join(", "));
        }
        VALUES[self.below(VALUES.len())].to_string()
    }
}

/// The script of one case (the prelude, then one to three calls) and the names it calls.
fn case_script(targets: &[Target], seed: u64, case: u32) -> (String, Vec<String>) {
    let mut d = Draws { seed, case, next: 0 };
    let mut text = PRELUDE.to_string();
    let mut names = Vec::new();
    for _ in 0..1 + d.below(3) {
        let (name, line) = match &targets[d.below(targets.len())] {
            Target::Call(name, arity) => {
                let args: Vec<String> = (0..*arity).map(|_| d.value(0)).collect();
                (name, format!("{name}({});", args.join(", ")))
            }
            Target::Get(p) => (p, format!("let x = {}.{p};", d.value(2))),
            Target::Set(p) => (p, format!("let t = {}; t.{p} = {};", d.value(2), d.value(0))),
        };
        names.push(name.clone());
        text.push_str(&line);
        text.push('\n');
    }
    (text, names)
}

/// Runs `cases` cases from `seed` and fails with every failing case, its script and message.
fn fuzz(seed: u64, cases: u32) {
    let out = std::env::temp_dir().join(format!("dembpm-fuzz-{}", std::process::id()));
    let run = RunContext::new(None, out, Map::new(), BackendKind::Cpu, &[]);
    let library: Option<PathBuf> = stdlib::locate().ok();
    let mut engine = engine::build(run, library.as_deref());
    // A script loop the calls build (none should) ends instead of hanging the test.
    engine.set_max_operations(2_000_000);
    let targets = targets(&engine);
    assert!(targets.len() > 100, "the surface has {} callables", targets.len());
    let mut failures = Vec::new();
    let mut errors = 0;
    for case in 0..cases {
        let (script, names) = case_script(&targets, seed, case);
        let outcome = engine.eval_with_scope::<rhai::Dynamic>(&mut Scope::new(), &script);
        if let Err(e) = outcome {
            errors += 1;
            let message = describe(&e, "fuzz.rhai");
            let prelude_lines = PRELUDE.lines().count();
            let at_line =
                (prelude_lines + 1..=prelude_lines + 3).any(|l| message.contains(&format!("line {l}")));
            // A syntax error is the generator's fault: the case never reached the surface.
            if message.contains("internal error") || message.contains("Syntax error") || !at_line {
                failures.push(format!("case {case} (seed {seed}):\n{script}=> {message}"));
            }
            // The rigs' messages name the test (`spt: …` for run_spt and run_spt_batch).
            let first = message.lines().next().unwrap_or("");
            let named = names
                .iter()
                .any(|n| first.contains(n.as_str()) || first.contains(n.trim_start_matches("run_")));
            if !named {
                failures.push(format!(
                    "case {case} (seed {seed}): the error does not name the function:\n{script}=> {message}"
                ));
            }
        }
    }
    println!("{cases} cases, {errors} ended with a script error");
    assert!(
        failures.is_empty(),
        "{} failing cases:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

#[test]
fn fuzz_the_script_surface() {
    fuzz(1, 3000);
}

#[test]
#[ignore = "10⁵ cases, some minutes: run with --ignored"]
fn fuzz_the_script_surface_long() {
    fuzz(2, 100_000);
}
