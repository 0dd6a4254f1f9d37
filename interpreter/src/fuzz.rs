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
use rhai::{Engine, EvalAltResult, FnAccess, Map, Scope};
use std::path::{Path, PathBuf};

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
const VALUES: [&str; 32] = [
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
    "|x| x",
    "|x| [x]",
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

/// The argument checks of library functions, `expect(what, …)` and `merge_options(what, …)`:
/// their messages name `what`.
const CHECKS: [&str; 2] = ["expect", "merge_options"];

/// One callable of the surface: a function with its arity, a property, or a public function of
/// a library module (`rigs::spt`) with its arity.
enum Target {
    Call(String, usize),
    Get(String),
    Set(String),
    Library(String, String, usize),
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

/// The public functions of every library module, and the imports that bring them in.
fn library_targets(engine: &Engine, library: &Path) -> (Vec<Target>, String) {
    let mut out = Vec::new();
    let mut imports = String::new();
    for module in stdlib::modules(library) {
        imports.push_str(&format!("import \"{module}\" as {module};\n"));
        let ast = engine
            .compile_file(library.join(format!("{module}.rhai")))
            .unwrap_or_else(|e| panic!("library module {module}: {e}"));
        // Closures compile to public `anon$…` functions that no script can call by name.
        let public = ast
            .iter_functions()
            .filter(|f| f.access == FnAccess::Public && !f.name.contains('$'));
        for f in public {
            out.push(Target::Library(
                module.clone(),
                f.name.to_string(),
                f.params.len(),
            ));
        }
    }
    (out, imports)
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
fn case_script(targets: &[Target], prelude: &str, seed: u64, case: u32) -> (String, Vec<String>) {
    let mut d = Draws { seed, case, next: 0 };
    let mut text = prelude.to_string();
    let mut names = Vec::new();
    for _ in 0..1 + d.below(3) {
        let (name, line) = match &targets[d.below(targets.len())] {
            Target::Call(name, arity) => {
                let args: Vec<String> = (0..*arity).map(|_| d.value(0)).collect();
                // The library's checks speak for the function named by their first argument.
                if CHECKS.contains(&name.as_str()) {
                    names.push(args[0].trim_matches('"').to_string());
                }
                (name.clone(), format!("{name}({});", args.join(", ")))
            }
            Target::Get(p) => (p.clone(), format!("let x = {}.{p};", d.value(2))),
            Target::Set(p) => (
                p.clone(),
                format!("let t = {}; t.{p} = {};", d.value(2), d.value(0)),
            ),
            Target::Library(module, name, arity) => {
                let args: Vec<String> = (0..*arity).map(|_| d.value(0)).collect();
                let name = format!("{module}::{name}");
                let line = format!("{name}({});", args.join(", "));
                (name, line)
            }
        };
        names.push(name);
        text.push_str(&line);
        text.push('\n');
    }
    (text, names)
}

/// The kind of a Rhai error raised inside library code that no check of the library or of a
/// binding raised (`ErrorFunctionNotFound`, …), if `e` is one.
fn raw_library_error(e: &EvalAltResult) -> Option<String> {
    let mut inner = e;
    let mut in_library = false;
    while let EvalAltResult::ErrorInFunctionCall(_, _, next, _) | EvalAltResult::ErrorInModule(_, next, _) =
        inner
    {
        in_library = true;
        inner = next;
    }
    match inner {
        EvalAltResult::ErrorRuntime(..)
        | EvalAltResult::ErrorTooManyOperations(..)
        | EvalAltResult::ErrorTerminated(..) => None,
        _ if !in_library => None,
        other => Some(format!("{other:?}").split('(').next().unwrap_or("").to_string()),
    }
}

/// Runs `cases` cases from `seed` and fails with every failing case, its script and message.
fn fuzz(seed: u64, cases: u32) {
    let (engine, library) = fuzz_engine("calls");
    let mut targets = targets(&engine);
    assert!(targets.len() > 100, "the surface has {} callables", targets.len());
    let (modules, imports) = library_targets(&engine, &library);
    assert!(
        modules.len() > 40,
        "the library has {} public functions",
        modules.len()
    );
    targets.extend(modules);
    let prelude = format!("{imports}{PRELUDE}");
    let mut failures = Vec::new();
    let mut errors = 0;
    for case in 0..cases {
        let (script, names) = case_script(&targets, &prelude, seed, case);
        let outcome = engine.eval_with_scope::<rhai::Dynamic>(&mut Scope::new(), &script);
        if let Err(e) = outcome {
            errors += 1;
            let message = describe(&e, "fuzz.rhai");
            let prelude_lines = prelude.lines().count();
            let at_line =
                (prelude_lines + 1..=prelude_lines + 3).any(|l| message.contains(&format!("line {l}")));
            // A syntax error is the generator's fault: the case never reached the surface.
            if message.contains("internal error") || message.contains("Syntax error") || !at_line {
                failures.push(format!("case {case} (seed {seed}):\n{script}=> {message}"));
            }
            // Inside library code only the library's own checks (and the bindings') may stop a
            // call: a raw Rhai error there (a missing function or property, a bad index) means an
            // argument the library never checked.
            if let Some(raw) = raw_library_error(&e) {
                failures.push(format!(
                    "case {case} (seed {seed}): an unchecked argument ({raw}):\n{script}=> {message}"
                ));
            }
            // The rigs' messages name the test (`spt: …` for run_spt and run_spt_batch); an error
            // inside a library function names it in its call levels (`(in function 'grid')`).
            let first = message.lines().next().unwrap_or("");
            let named = names.iter().any(|n| {
                let bare = n.rsplit("::").next().unwrap_or(n);
                first.contains(n.as_str())
                    || first.contains(n.trim_start_matches("run_"))
                    || message.contains(&format!("(in function '{bare}')"))
            });
            if !named {
                failures.push(format!(
                    "case {case} (seed {seed}): the error does not name the function:\n{script}=> {message}"
                ));
            }
        }
    }
    println!("{cases} cases, {errors} ended with a script error");
    assert_none_failed(&failures);
}

/// The engine of a fuzz run, writing under a temporary folder named by `tag`, and the library.
fn fuzz_engine(tag: &str) -> (Engine, PathBuf) {
    let out = std::env::temp_dir().join(format!("dembpm-fuzz-{tag}-{}", std::process::id()));
    let run = RunContext::new(None, out, Map::new(), BackendKind::Cpu, &[]);
    let library = stdlib::locate().expect("the fuzzer needs the script library (stdlib/)");
    let mut engine = engine::build(run, Some(&library));
    // A script loop the calls build (none should) ends instead of hanging the test.
    engine.set_max_operations(2_000_000);
    (engine, library)
}

fn assert_none_failed(failures: &[String]) {
    assert!(
        failures.is_empty(),
        "{} failing cases:\n{}",
        failures.len(),
        failures.join("\n\n")
    );
}

/// Objects the calls with option maps below use.
const KEYED_PRELUDE: &str = r#"let i = s.add_sphere(#{ position: vec3(0, 0, 0), radius: 0.125 * mm, material: m });
let j = s.add_sphere(#{ position: vec3(0.25 * mm, 0, 0), radius: 0.125 * mm, material: m });
let top = s.add_plate(#{ point: vec3(0, 0, 2.0 * mm), normal: vec3(0, 0, -1), material: w });
"#;

/// Calls that take an option map (`OPTS`), each with a valid map, key by key. The valid call may
/// still fail after its options are read (a runner that throws, a folder that does not exist): a
/// call's own outcome is the baseline a changed key is compared with.
const KEYED: &[(&str, &[(&str, &str)])] = &[
    (
        "material(\"x\", OPTS)",
        &[("density", "1000.0"), ("youngs", "1.0e9"), ("poisson", "0.3")],
    ),
    (
        "bond_model(\"elastic\", OPTS)",
        &[
            ("youngs", "1.0e9"),
            ("poisson", "0.3"),
            ("tensile_strength", "1.0e6"),
            ("shear_strength", "1.0e6"),
            ("damping", "0.1"),
        ],
    ),
    (
        "bond_model(\"microcracking\", OPTS)",
        &[
            ("youngs", "502.0e6"),
            ("poisson", "0.2"),
            ("yield_stress", "1.0e6"),
            ("weakening", "0.5"),
            ("breakage_strain", "0.0033"),
            ("compression_ratio", "2.0"),
            ("shear_yield_stress", "1.0e6"),
            ("plastic_fraction", "0.5"),
        ],
    ),
    (
        "bond_model(\"elastoplastic\", OPTS)",
        &[
            ("youngs", "502.0e6"),
            ("poisson", "0.2"),
            ("yield_stress", "1.0e6"),
            ("compression_ratio", "3.0"),
            ("breakage_strain", "0.01"),
            ("shear_cap", "true"),
        ],
    ),
    (
        "agglomerate_lf(OPTS)",
        &[
            ("diameter", "0.6 * mm"),
            ("primary_diameter", "0.25 * mm"),
            ("material", "m"),
            ("bond", "bm"),
            ("seed", "2"),
            ("size_cv", "0.1"),
            ("bond_diameter_ratio", "0.8"),
            ("fill_protrusion", "0.35"),
            ("overlap_tolerance", "0.01"),
            ("bond_gap_window", "#{ min: -2.5e-6, max: 0.145e-3 }"),
        ],
    ),
    (
        "agglomerate_hf(OPTS)",
        &[
            ("diameter", "0.5 * mm"),
            ("primary_diameter", "0.2 * mm"),
            ("material", "m"),
            ("bond", "bm"),
            ("coating_material", "w"),
            ("coating_bond", "bm"),
            ("coating_primary_diameter", "0.1 * mm"),
            ("coating_thickness", "0.09 * mm"),
            ("seed", "3"),
        ],
    ),
    (
        "scene(OPTS)",
        &[
            ("backend", "\"cpu\""),
            ("seed", "1"),
            ("bonded_contact", "true"),
            ("attractive_normal", "false"),
            ("skin", "1.0e-5"),
            ("effects", "#{ rolling: #{ friction: 0.1 } }"),
        ],
    ),
    (
        "scene(#{ effects: #{ coating: OPTS } })",
        &[("thickness", "0.4"), ("stiffening", "3.0")],
    ),
    (
        "s.add_sphere(OPTS)",
        &[
            ("position", "vec3(0, 0, 1.0 * mm)"),
            ("radius", "0.1 * mm"),
            ("material", "m"),
            ("velocity", "vec3(0, 0, -0.1)"),
            ("angular_velocity", "vec3(0, 1, 0)"),
            ("fixed", "false"),
            ("external_force", "vec3(0, 0, 1.0e-3)"),
        ],
    ),
    (
        "s.add_plate(OPTS)",
        &[
            ("point", "vec3(0, 0, -1.0 * mm)"),
            ("normal", "vec3(0, 0, 1)"),
            ("material", "w"),
            ("radius", "5.0 * mm"),
            ("velocity", "vec3(0, 0, 0.01)"),
        ],
    ),
    (
        "s.add_cylinder(OPTS)",
        &[
            ("base", "vec3(0, 0, -1.0 * mm)"),
            ("axis", "vec3(0, 0, 1)"),
            ("radius", "2.0 * mm"),
            ("height", "4.0 * mm"),
            ("material", "w"),
            ("velocity", "vec3(0, 0, 0)"),
        ],
    ),
    (
        "s.interaction(m, w, OPTS)",
        &[
            ("restitution", "0.5"),
            ("sliding_friction", "0.3"),
            ("rolling_friction", "0.01"),
        ],
    ),
    (
        "s.add_bond(OPTS)",
        &[("a", "i"), ("b", "j"), ("diameter", "0.1 * mm"), ("model", "bm")],
    ),
    (
        "s.add_agglomerate(agg, OPTS)",
        &[("position", "vec3(0, 0, 5.0 * mm)")],
    ),
    (
        "top.servo(OPTS)",
        &[("force", "0.1"), ("gain", "1.0"), ("max_speed", "0.01")],
    ),
    (
        "plot(OPTS)",
        &[
            ("file", "\"p.svg\""),
            ("curves", "[c]"),
            ("labels", "[\"a\"]"),
            ("x_label", "\"x\""),
            ("y_label", "\"y\""),
            ("title", "\"t\""),
            ("x_scale", "1000.0"),
            ("y_scale", "2.0"),
        ],
    ),
    (
        "bar_plot(OPTS)",
        &[
            ("file", "\"b.svg\""),
            ("categories", "[\"a\", \"b\"]"),
            ("values", "[[1.0, 2.0]]"),
            ("labels", "[\"x\"]"),
            ("y_label", "\"y\""),
            ("title", "\"t\""),
            ("y_scale", "2.0"),
        ],
    ),
    (
        // The keys that set the length of the test stay fixed (a speed of 1e-9 m/s would run
        // for hours); the bad-input catalogue and the rig's own tests cover them.
        "run_spt(#{ speed: 0.5, max_displacement: 2.0e-6, dt_safety: 0.2, initial_gap: 0.001 } + OPTS)",
        &[
            ("agglomerate", "agg"),
            ("plate_material", "w"),
            ("contact", "#{ restitution: 0.5, sliding_friction: 0.5 }"),
            ("sample_spacing", "1.0e-6"),
            ("seed", "1"),
            ("backend", "\"cpu\""),
            ("stop_fraction", "0.1"),
            ("break_drop", "0.2"),
        ],
    ),
    (
        "lf::spt_options(OPTS, lf::rig())",
        &[("youngs", "600.0e6"), ("breakage_strain", "0.004")],
    ),
    (
        "lf::spt_options(#{}, OPTS)",
        &[("diameter", "1.0e-3"), ("speed", "0.1"), ("seed", "2")],
    ),
    (
        "hf::spt_options(OPTS, #{ diameter: 0.5e-3 })",
        &[
            ("youngs_scale", "0.5"),
            ("breakage_strain_scale", "2.0"),
            ("coating_poisson", "0.3"),
            ("friction_wax_steel", "0.5"),
            ("bond_diameter_ratio", "0.6"),
        ],
    ),
    (
        "rigs::agglomerate_library(|d, k| agg, OPTS)",
        &[
            ("min_diameter", "0.7e-3"),
            ("max_diameter", "0.9e-3"),
            ("bins", "2"),
            ("per_bin", "1"),
            ("seed", "3"),
        ],
    ),
    (
        "lf::rig_from_args(OPTS)",
        &[("diameter", "1.0"), ("speed", "0.1"), ("agglomerate_seed", "2")],
    ),
    (
        "sweep::run([#{ a: 1.0 }], |b| throw \"baseline\", OPTS)",
        &[
            ("outputs", "[\"x\"]"),
            ("file", "\"s.csv\""),
            ("batch", "1"),
            ("failed", "\"skip\""),
        ],
    ),
    (
        "pso::minimize(|xs| throw \"baseline\", OPTS)",
        &[
            ("bounds", "[[0.0, 1.0]]"),
            ("particles", "4"),
            ("iterations", "2"),
            ("seed", "1"),
            ("inertia", "0.7"),
            ("cognitive", "1.5"),
            ("social", "1.5"),
            ("max_velocity", "0.5"),
            ("checkpoint", "\"\""),
        ],
    ),
    (
        "refine::fit(|xs| throw \"baseline\", OPTS)",
        &[
            ("bounds", "[[0.0, 1.0]]"),
            ("particles", "4"),
            ("iterations", "2"),
            ("seed", "1"),
            ("max_evaluations", "40"),
            ("x_tol", "1.0e-3"),
            ("restarts", "1"),
            ("checkpoint", "\"\""),
        ],
    ),
    (
        "refine::nelder_mead(|xs| throw \"baseline\", [0.5], OPTS)",
        &[
            ("bounds", "[[0.0, 1.0]]"),
            ("step", "0.1"),
            ("x_tol", "1.0e-3"),
            ("f_tol", "0.0"),
            ("target", "0.0"),
            ("max_evaluations", "20"),
        ],
    ),
    (
        "sensitivity::one_at_a_time(#{ a: 1.0 }, [\"a\"], |b| throw \"baseline\", OPTS)",
        &[
            ("factor", "10.0"),
            ("measures", "[\"x\"]"),
            ("batch", "2"),
            ("table", "\"t.csv\""),
        ],
    ),
    (
        "sensitivity::morris(#{ a: [0.1, 1.0] }, |b| throw \"baseline\", OPTS)",
        &[
            ("trajectories", "2"),
            ("levels", "4"),
            ("seed", "1"),
            ("measures", "[\"x\"]"),
            ("log", "[\"a\"]"),
        ],
    ),
    (
        "discrepancy::make_data(out_dir(), OPTS)",
        &[
            ("effect", "\"rolling\""),
            ("seed", "2"),
            ("replicates", "2"),
            ("speeds", "[0.1]"),
            ("noise", "0.01"),
            ("youngs", "[300.0e6, 600.0e6]"),
            ("diameter", "0.8e-3"),
        ],
    ),
    (
        "discrepancy::run(\"no such folder\", OPTS)",
        &[
            ("specimens", "2"),
            ("seed", "1"),
            ("points", "40"),
            ("particles", "4"),
            ("effects", "[\"rolling\"]"),
            ("checkpoint", "\"\""),
            ("fresh", "true"),
        ],
    ),
];

/// The script of a call of KEYED with its map, one key changed (`Some(value)`) or left out
/// (`None`), or with `extra` added.
fn keyed_script(
    call: &str,
    opts: &[(&str, &str)],
    change: Option<(&str, Option<&str>)>,
    extra: Option<&str>,
) -> String {
    let mut entries: Vec<String> = opts
        .iter()
        .filter_map(|(key, value)| match change {
            Some((k, None)) if k == *key => None,
            Some((k, Some(v))) if k == *key => Some(format!("{key}: {v}")),
            _ => Some(format!("{key}: {value}")),
        })
        .collect();
    entries.extend(extra.map(|e| format!("{e}: 1.0")));
    let (before, after) = call.split_once("OPTS").expect("a KEYED call has OPTS");
    format!("{before}#{{ {} }}{after};\n", entries.join(", "))
}

/// Runs `cases` calls of KEYED with one key changed to a pool value, left out, or an unknown key
/// added, and fails with every case whose error does not name that key (an error the unchanged
/// call gives too is its own, not the change's). An unknown key must always be an error.
fn fuzz_keys(seed: u64, cases: u32) {
    let (engine, library) = fuzz_engine("keys");
    let (_, imports) = library_targets(&engine, &library);
    let prelude = format!("{imports}{PRELUDE}{KEYED_PRELUDE}");
    let first_line = |script: &str| -> Option<String> {
        let outcome = engine.eval_with_scope::<rhai::Dynamic>(&mut Scope::new(), script);
        outcome
            .err()
            .map(|e| describe(&e, "fuzz.rhai").lines().next().unwrap_or("").to_string())
    };
    let baselines: Vec<Option<String>> = KEYED
        .iter()
        .map(|(call, opts)| first_line(&format!("{prelude}{}", keyed_script(call, opts, None, None))))
        .collect();
    for ((call, _), baseline) in KEYED.iter().zip(&baselines) {
        assert!(
            baseline
                .as_deref()
                .is_none_or(|b| b.contains("baseline") || b.contains("folder")),
            "the valid call {call} fails: {baseline:?}"
        );
    }
    let mut failures = Vec::new();
    for case in 0..cases {
        let mut d = Draws { seed, case, next: 0 };
        let k = d.below(KEYED.len());
        let (call, opts) = KEYED[k];
        let (key, _) = opts[d.below(opts.len())];
        let (script, named) = match d.below(6) {
            0 => (keyed_script(call, opts, Some((key, None)), None), key),
            1 => (keyed_script(call, opts, None, Some("bogus_key")), "bogus_key"),
            _ => {
                let value = d.value(1);
                (keyed_script(call, opts, Some((key, Some(&value))), None), key)
            }
        };
        let message = first_line(&format!("{prelude}{script}"));
        let unknown = named == "bogus_key";
        let fine = match &message {
            None => !unknown,
            Some(m) => m.contains(named) || (!unknown && Some(m) == baselines[k].as_ref()),
        };
        if !fine {
            failures.push(format!(
                "case {case} (seed {seed}): `{named}` not named:\n{script}=> {message:?}"
            ));
        }
    }
    println!("{cases} keyed cases");
    assert_none_failed(&failures);
}

#[test]
fn fuzz_the_option_keys() {
    fuzz_keys(3, 2000);
}

#[test]
#[ignore = "2·10⁴ cases, some minutes: run with --ignored"]
fn fuzz_the_option_keys_long() {
    fuzz_keys(4, 20_000);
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
