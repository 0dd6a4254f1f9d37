//! The scripts of scripts/ run at test size and write their outputs; the command line, the
//! output folder, the manifest and the library resolution behave as documented.

mod cli;

use cli::{dembpm, manifest, repo, scratch, script, EFFECT_NAMES};
use std::path::Path;

/// Test-size settings of every script in scripts/: a new script must be added here.
fn small_settings(name: &str) -> Option<&'static [&'static str]> {
    match name {
        "spt.rhai" => Some(&[
            "diameter=0.8",
            "max_displacement=0.05",
            "speed=1.0",
            "frame_every=0.02",
        ]),
        "spt_hf.rhai" => Some(&[
            "diameter=0.9",
            "max_displacement=0.02",
            "speed=1.0",
            "frame_every=0.01",
        ]),
        "mpt.rhai" => Some(&[
            "count=3",
            "diameter=0.8",
            "cylinder_diameter=3.0",
            "max_strain=0.02",
            "settle_time=0.001",
            "frame_every=0.01",
        ]),
        // Run at this size by tests/calibration.rs.
        "calibrate.rhai" => Some(&[
            "diameter=0.8",
            "max_displacement=0.06",
            "particles=3",
            "iterations=2",
            "max_evaluations=10",
        ]),
        "make_hidden_data.rhai" => Some(&[
            "diameter=0.8",
            "max_displacement=0.05",
            "replicates=1",
            "speeds=0.5,1.0",
            "effect=plasticity",
            "seed=3",
        ]),
        // Run at this size by tests/discrepancy_workflow.rs.
        "discrepancy.rhai" => Some(&[
            "effects=compliance,coating",
            "specimens=1",
            "base_evaluations=10",
            "effect_evaluations=6",
        ]),
        // Run at this size by tests/discrepancy_workflow.rs.
        "discrepancy_benchmark.rhai" => Some(&[
            "effects=compliance",
            "levels=2",
            "seeds=1",
            "nulls=1",
            "replicates=2",
            "max_displacement=0.08",
            "specimens=1",
            "base_evaluations=6",
            "scan=1",
            "effect_evaluations=5",
        ]),
        "effect_signatures.rhai" => Some(&[
            "diameter=0.8",
            "max_displacement=0.03",
            "replicates=2",
            "speeds=1.0",
            "refit_evaluations=4",
        ]),
        "contact_yield.rhai" => Some(&[
            "replicates=2",
            "max_displacement=0.03",
            "speeds=1.0",
            "youngs=600",
            "yield_pressures=60",
        ]),
        "sensitivity.rhai" => Some(&[
            "diameter=0.8",
            "max_displacement=0.05",
            "parameters=youngs,density",
        ]),
        _ => None,
    }
}

/// The papers' 2.0–2.5 mm curve in shape: 13 N at 0.3 mm, then 0.8 N.
fn measured_curve(dir: &Path) -> std::path::PathBuf {
    cli::measured_curve(dir, 13.0, 0.3e-3, 0.8, 71)
}

fn run_small(name: &str, dir: &Path) -> cli::Output {
    let settings =
        small_settings(name).unwrap_or_else(|| panic!("add test-size settings for scripts/{name}"));
    let data = format!("data={}", measured_curve(dir).display());
    let path = repo().join("scripts").join(name);
    let path = path.to_string_lossy();
    let mut args = vec!["script", path.as_ref(), "--out", "out", "--set", data.as_str()];
    for s in settings {
        args.extend(["--set", s]);
    }
    dembpm(&args, dir, "")
}

/// What an SPT script must leave behind: the curve with units in its header, both plots, VTK
/// frames indexed by a series, and a manifest naming all of them.
fn check_spt_outputs(out: &Path) {
    let csv = std::fs::read_to_string(out.join("spt_curve.csv")).expect("spt_curve.csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("displacement_m,force_N"));
    assert!(lines.count() >= 3, "the curve has samples:\n{csv}");
    let bonds = std::fs::read_to_string(out.join("spt_bonds.csv")).expect("spt_bonds.csv");
    assert!(bonds.starts_with("displacement_m,intact_bonds\n"));
    for plot in ["spt_curve.png", "spt_curve.svg"] {
        assert!(
            std::fs::metadata(out.join(plot)).expect(plot).len() > 1000,
            "{plot} has content"
        );
    }
    let pvd = std::fs::read_to_string(out.join("frame.pvd")).expect("frame.pvd");
    assert!(
        pvd.matches("<DataSet").count() >= 6,
        "at least two frames of three parts:\n{pvd}"
    );
    assert!(out.join("frame_particles_000000.vtu").is_file());
    let m = manifest(out);
    // `auto`: the CPU here, a hardware GPU where there is one.
    assert!(m["backend"] == "cpu" || m["backend"] == "gpu", "{}", m["backend"]);
    let outputs: Vec<&str> = m["outputs"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|v| v.as_str())
        .collect();
    for name in [
        "spt_curve.csv",
        "spt_bonds.csv",
        "spt_curve.png",
        "spt_curve.svg",
        "frame.pvd",
    ] {
        assert!(outputs.iter().any(|o| o.ends_with(name)), "{name} in {outputs:?}");
    }
    assert!(m["extra"]["breakage_force"].as_f64().unwrap() > 0.0);
    assert!(m["extra"]["l2_distance"].as_f64().unwrap() > 0.0);
    assert!(m["seed"].is_u64());
    assert!(m["wall_s"].as_f64().unwrap() > 0.0);
}

#[test]
fn spt_script_runs_small_and_writes_its_outputs() {
    let dir = scratch("spt");
    let run = run_small("spt.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("LF agglomerate"), "{}", run.stdout);
    check_spt_outputs(&dir.join("out"));
    assert_eq!(manifest(&dir.join("out"))["parameters"]["diameter"], 0.8);
}

#[test]
fn spt_hf_script_runs_small_and_writes_its_outputs() {
    let dir = scratch("spt_hf");
    let run = run_small("spt_hf.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("HF agglomerate"), "{}", run.stdout);
    check_spt_outputs(&dir.join("out"));
}

#[test]
fn mpt_script_runs_small_and_writes_its_outputs() {
    let dir = scratch("mpt");
    let run = run_small("mpt.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    let out = dir.join("out");
    let csv = std::fs::read_to_string(out.join("mpt_curve.csv")).expect("mpt_curve.csv");
    assert!(
        csv.starts_with("strain,stress_Pa\n") && csv.lines().count() > 5,
        "{csv}"
    );
    for (file, header) in [
        ("mpt_forces.csv", "strain,force_N"),
        ("mpt_bottom.csv", "strain,force_N"),
        ("mpt_bonds.csv", "strain,broken_bonds"),
        ("mpt_wall.csv", "strain,force_N"),
        ("mpt_energy.csv", "strain,energy_J"),
        ("mpt_microcracks.csv", "strain,energy_J"),
    ] {
        let text = std::fs::read_to_string(out.join(file)).expect(file);
        assert!(text.starts_with(header), "{file}: {text}");
    }
    for plot in ["mpt_curve.png", "mpt_curve.svg"] {
        assert!(std::fs::metadata(out.join(plot)).expect(plot).len() > 1000);
    }
    assert!(
        std::fs::read_to_string(out.join("frame.pvd"))
            .unwrap()
            .matches("<DataSet")
            .count()
            >= 6
    );
    let m = manifest(&out);
    assert!(m["extra"]["bed_height"].as_f64().unwrap() > 0.0);
    assert_eq!(m["extra"]["particles"], 60, "three agglomerates of 20 primaries");
}

#[test]
fn make_hidden_data_script_keeps_the_truth_outside_the_data() {
    let dir = scratch("make_hidden_data");
    let run = run_small("make_hidden_data.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    let out = dir.join("out");
    let mut data: Vec<String> = std::fs::read_dir(out.join("data"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    data.sort();
    assert_eq!(
        data,
        ["index.csv", "spt_1.csv", "spt_2.csv"],
        "one replicate at two speeds"
    );
    let index = std::fs::read_to_string(out.join("data/index.csv")).unwrap();
    assert!(
        index.ends_with("spt_1.csv,spt,lf,0.8,0.25,0.5\nspt_2.csv,spt,lf,0.8,0.25,1\n"),
        "{index}"
    );
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("truth.json")).unwrap()).unwrap();
    assert_eq!(truth["effect"], "plasticity");
    assert_eq!(truth["agglomerate_seeds"].as_array().unwrap().len(), 2);
}

#[test]
fn effect_signatures_script_writes_a_row_per_effect() {
    let dir = scratch("effect-signatures");
    let run = run_small("effect_signatures.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    let text = std::fs::read_to_string(dir.join("out/signatures.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next().unwrap(),
        "effect,parameters,q_per_speed,q,change_N,replicates_needed,q_refit_per_speed,q_refit,\
         youngs_refit_MPa,breakage_strain_refit,replicates_needed_refit,q_floor,error"
    );
    let mut effects: Vec<&str> = lines.map(|l| l.split(',').next().unwrap()).collect();
    effects.sort();
    let mut library = EFFECT_NAMES.to_vec();
    library.sort();
    assert_eq!(effects, library, "{text}");
}

#[test]
fn contact_yield_script_compares_each_contact_model_with_hertz() {
    let dir = scratch("contact-yield");
    let run = run_small("contact_yield.rhai", &dir);
    assert_eq!(run.code, 0, "{}", run.all());
    let rows = |file: &str| -> Vec<Vec<String>> {
        let text = std::fs::read_to_string(dir.join("out").join(file)).unwrap();
        text.lines()
            .skip(1)
            .map(|l| l.split(',').map(String::from).collect())
            .collect()
    };
    let number = |cell: &str| cell.parse::<f64>().unwrap();
    let models = rows("contact_yield.csv");
    let names: Vec<&str> = models.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(names, ["hertz", "hertz_chaos", "yield_60MPa"]);
    // Hertz against itself changes nothing; a yielding contact softens the curve by far more
    // than a nudge of E does (0.03 mm of elastic loading, no chaos yet).
    assert!(models[0][4..].iter().all(|c| number(c) == 0.0), "{models:?}");
    let (chaos, yielding) = (number(&models[1][7]), number(&models[2][7]));
    assert!(yielding > 100.0 * chaos && chaos > 0.0, "{models:?}");
    let groups = rows("groups.csv");
    assert_eq!(groups.len(), 3, "{groups:?}");
    assert!(number(&groups[2][8]) < number(&groups[0][8]), "{groups:?}");
}

#[test]
fn every_script_has_test_size_settings() {
    for entry in std::fs::read_dir(repo().join("scripts")).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.ends_with(".rhai") {
            assert!(
                small_settings(&name).is_some(),
                "add test-size settings for scripts/{name}"
            );
        }
    }
}

#[test]
fn set_values_arrive_typed_in_args_and_arg() {
    let dir = scratch("args");
    let source = r#"
        print(`${type_of(args.n)} ${type_of(args.x)} ${type_of(args.flag)} ${type_of(args.name)}`);
        print(args.missing ?? "fallback");
        print(arg("n", 1) + arg("x", 1.0) + arg("other", 100));
    "#;
    let run = script(
        &dir,
        "args.rhai",
        source,
        &[
            "--set",
            "n=3",
            "--set",
            "x=0.5",
            "--set",
            "flag=true",
            "--set",
            "name=abc",
        ],
    );
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("i64 f64 bool string"), "{}", run.stdout);
    assert!(run.stdout.contains("fallback"));
    assert!(run.stdout.contains("103.5"), "{}", run.stdout);
    assert_eq!(manifest(&dir.join("out"))["parameters"]["n"], 3);
}

#[test]
fn default_output_folder_is_out_slash_script_name() {
    let dir = scratch("default_out");
    std::fs::write(
        dir.join("hello.rhai"),
        "curve([0.0, 1.0], [0.0, 1.0]).save_csv(out(\"c.csv\"));",
    )
    .unwrap();
    let run = dembpm(&["script", "hello.rhai"], &dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(dir.join("out/hello/c.csv").is_file());
    let m = manifest(&dir.join("out/hello"));
    assert_eq!(m["script"], "hello.rhai");
    assert_eq!(m["version"], env!("CARGO_PKG_VERSION"));
}

#[test]
fn a_failed_run_still_writes_its_manifest_with_the_error() {
    let dir = scratch("failed");
    let run = script(&dir, "fail.rhai", "let a = 1;\nscene(#{ seed: -1 });\n", &[]);
    assert_eq!(run.code, 1);
    let m = manifest(&dir.join("out"));
    let error = m["extra"]["error"].as_str().unwrap();
    assert!(error.contains("`seed`") && error.contains("line 2"), "{error}");
}

#[test]
fn repeated_save_vtk_extends_one_series() {
    let dir = scratch("vtk");
    let source = r#"
        let glass = material("glass", #{ density: 2500.0, youngs: 50.0 * GPa, poisson: 0.2 });
        let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
        let s = scene();
        s.interaction(glass, glass, #{ restitution: 0.9, sliding_friction: 0.3 });
        s.interaction(glass, steel, #{ restitution: 0.9, sliding_friction: 0.3 });
        s.add_plate(#{ point: vec3(0, 0, 0), normal: vec3(0, 0, 1), material: steel });
        s.add_sphere(#{ position: vec3(0.0, 0.0, 1.0 * mm), radius: 0.5 * mm, material: glass });
        s.dt = 0.1 * s.critical_dt();
        for k in 0..3 { s.step(5); s.save_vtk(out("f")); }
    "#;
    let run = script(&dir, "vtk.rhai", source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    let pvd = std::fs::read_to_string(dir.join("out/f.pvd")).unwrap();
    assert_eq!(pvd.matches("part=\"0\"").count(), 3, "{pvd}");
    assert_eq!(
        pvd.matches("part=\"2\"").count(),
        3,
        "walls in every frame:\n{pvd}"
    );
    assert!(dir.join("out/f_particles_000002.vtu").is_file());
}

/// A batch advances its runs together but must give each the result it would have alone.
#[test]
fn a_batch_gives_the_results_of_single_runs() {
    let dir = scratch("batch");
    let source = r#"
        import "rigs" as rigs;
        let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
        let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
        // Same speed and time step, so that both sample at the same steps alone and in the batch.
        let runs = [0.2, 0.4].map(|y| #{
            agglomerate: agglomerate_lf(#{ diameter: 0.8 * mm, material: m,
                bond: bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: y * MPa,
                                                     weakening: 0.5, breakage_strain: 0.0033 }) }),
            plate_material: steel, speed: 1.0, max_displacement: 0.03 * mm });
        let batch = rigs::spt_batch(runs);
        for k in 0..2 {
            let single = rigs::spt(runs[k]);
            if single.curve.y != batch[k].curve.y || single.microcracks != batch[k].microcracks {
                throw `run ${k} differs`;
            }
            if single.microcracks == 0 { throw "the test should exercise micro-cracks"; }
        }
        print("same");
    "#;
    // The CPU backend is deterministic by design; other backends need only agree within tolerance.
    let run = script(&dir, "batch.rhai", source, &["--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("same"));
}

/// Effects reach a rig through its `effects` option (on top of the base scene's), change the run,
/// and are recorded in the manifest; `dembpm info --effects` lists the whole library.
#[test]
fn rig_effects_change_the_run_and_are_recorded() {
    let dir = scratch("effects");
    let source = r#"
        import "rigs" as rigs;
        let m = material("poraver", #{ density: 625.0, youngs: 502.0 * MPa, poisson: 0.2 });
        let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
        let agg_bond = bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: 1.0 * MPa,
                                                      weakening: 0.5, breakage_strain: 0.0033 });
        let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: agg_bond });
        agg.save(out("agg.json"));
        let s = scene(#{ effects: #{ rolling: #{ friction: 0.1 } } });
        let opts = #{ agglomerate: agg, plate_material: steel, scene: s, speed: 1.0, max_displacement: 0.03 * mm,
                      contact: #{ restitution: 0.5, sliding_friction: 0.5 } };
        let plain = rigs::spt(opts);
        opts.effects = #{ coating: #{ thickness: 0.3, stiffening: 3.0 } };
        let coated = rigs::spt(opts);
        if coated.curve.y == plain.curve.y { throw "the coating changed nothing"; }
        if plain.plate_mass != () { throw "a plate mass without compliance"; }
        opts.effects = #{ size_spread: #{ cv: 0.2 }, compliance: #{ stiffness: 2.0e4 } };
        let spread = rigs::spt(opts);
        if spread.plate_mass == () || spread.plate_mass <= 0.0 { throw "no plate mass with compliance"; }
        if spread.curve.y == plain.curve.y { throw "size spread and compliance changed nothing"; }
        opts.agglomerate = load_agglomerate(out("agg.json"), #{ material: m, bond: agg_bond });
        try { rigs::spt(opts); throw "a loaded agglomerate cannot be spread"; }
        catch (e) { if !`${e}`.contains("loaded from a file") { throw e; } }
        print(`${effect_names().len()} effects`);
    "#;
    let run = script(&dir, "effects.rhai", source, &["--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("8 effects"), "{}", run.stdout);
    let m = manifest(&dir.join("out"));
    let sets = m["extra"]["effects"].as_array().expect("effects in the manifest");
    assert_eq!(sets.len(), 3, "{sets:?}");
    assert_eq!(sets[0]["rolling"]["friction"], 0.1);
    assert_eq!(sets[1]["coating"]["stiffening"], 3.0);
    assert_eq!(sets[1]["rolling"]["friction"], 0.1, "the scene's effects stay on");
    let info = dembpm(&["info", "--effects"], &dir, "");
    assert_eq!(info.code, 0, "{}", info.all());
    for name in EFFECT_NAMES {
        assert!(
            info.stdout.contains(&format!("  {name}: ")),
            "{name} missing:\n{}",
            info.stdout
        );
    }
    assert!(info.stdout.contains("stiffness [N/m] in > 0"), "{}", info.stdout);
}

#[test]
fn a_failed_batch_member_yields_a_map_with_error() {
    let dir = scratch("batch_error");
    let body = r#"
        let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: m, bond: bm });
        let good = #{ agglomerate: agg, plate_material: steel, speed: 1.0, max_displacement: 0.01 * mm,
                      contact: #{ restitution: 0.5, sliding_friction: 0.5 } };
        // No contact between the rig's materials: the solver refuses to run this one.
        let bad = #{ agglomerate: agg, plate_material: steel, speed: 1.0, max_displacement: 0.01 * mm };
        let r = run_spt_batch([good, bad]);
        print(`${"error" in r[0]} ${r[1].error}`);
    "#;
    let source = format!("{}{body}", cli::PORAVER_STEEL_BOND);
    let run = script(&dir, "batch_error.rhai", &source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(
        run.stdout.contains("false no interaction defined"),
        "{}",
        run.stdout
    );
}

#[test]
fn dembpm_stdlib_overrides_the_library_folder() {
    let dir = scratch("stdlib_env");
    let lib = dir.join("lib");
    std::fs::create_dir_all(&lib).unwrap();
    std::fs::write(
        lib.join("rigs.rhai"),
        "fn hello() { \"from the custom library\" }",
    )
    .unwrap();
    std::fs::write(
        dir.join("s.rhai"),
        "import \"rigs\" as rigs;\nprint(rigs::hello());",
    )
    .unwrap();
    let out = std::process::Command::new(cli::binary())
        .args(["script", "s.rhai"])
        .current_dir(&dir)
        .env("DEMBPM_STDLIB", &lib)
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&out.stdout).contains("from the custom library"));
}

#[test]
fn a_script_imports_modules_beside_itself() {
    let dir = scratch("local_module");
    std::fs::write(dir.join("helpers.rhai"), "fn twice(x) { 2 * x }").unwrap();
    let run = script(
        &dir,
        "main.rhai",
        "import \"helpers\" as h;\nprint(h::twice(21));",
        &[],
    );
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("42"));
}

#[test]
fn every_subcommand_has_help() {
    let dir = scratch("help");
    for args in [
        vec!["--help"],
        vec!["script", "--help"],
        vec!["repl", "--help"],
        vec!["--version"],
    ] {
        let run = dembpm(&args, &dir, "");
        assert_eq!(run.code, 0, "{args:?}: {}", run.all());
        assert!(!run.stdout.is_empty());
    }
    assert!(dembpm(&["script", "--help"], &dir, "").stdout.contains("--set"));
}

fn forces(out: &Path) -> Vec<f64> {
    let csv = std::fs::read_to_string(out.join("spt_curve.csv")).expect("spt_curve.csv");
    csv.lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

/// The same small test on the GPU backend (a software adapter counts) gives the CPU's curve within
/// the backend-agreement tolerance before any bond breaks (validation.md: 1e-3). Without an
/// adapter the test says so and passes, unless DEMBPM_REQUIRE_GPU=1 asks for real GPU tests.
#[test]
fn spt_script_on_the_gpu_backend_matches_the_cpu() {
    let dir = scratch("spt_gpu");
    let path = repo().join("scripts/spt.rhai");
    let path = path.to_string_lossy();
    let settings = [
        "diameter=0.8",
        "max_displacement=0.02",
        "speed=1.0",
        "frame_every=0.01",
    ];
    let run_on = |backend: &str| {
        let mut args = vec!["script", path.as_ref(), "--backend", backend, "--out", backend];
        for s in &settings {
            args.extend(["--set", s]);
        }
        dembpm(&args, &dir, "")
    };
    let gpu = run_on("gpu");
    let required = std::env::var("DEMBPM_REQUIRE_GPU").is_ok_and(|v| v == "1");
    if gpu.code != 0 && gpu.stderr.contains("no GPU adapter") && !required {
        println!("skipped, no GPU adapter: {}", gpu.stderr);
        return;
    }
    assert_eq!(gpu.code, 0, "{}", gpu.all());
    let cpu = run_on("cpu");
    assert_eq!(cpu.code, 0, "{}", cpu.all());
    let m = manifest(&dir.join("gpu"));
    assert_eq!(m["backend"], "gpu");
    assert!(m["adapter"].is_string(), "{m}");
    assert_eq!(
        m["extra"]["bonds_broken"], 0,
        "the comparison holds before the first break"
    );
    let (f_gpu, f_cpu) = (forces(&dir.join("gpu")), forces(&dir.join("cpu")));
    assert_eq!(f_gpu.len(), f_cpu.len());
    let peak = f_cpu.iter().cloned().fold(0.0, f64::max);
    let worst = f_gpu
        .iter()
        .zip(&f_cpu)
        .map(|(g, c)| (g - c).abs())
        .fold(0.0, f64::max);
    assert!(
        worst <= 1e-3 * peak,
        "largest force difference {worst} N of peak {peak} N"
    );
}
