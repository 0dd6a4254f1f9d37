//! A catalogue of bad inputs: each must stop with a clear message naming what was wrong (the key,
//! the value) and where (`line N`), and a non-zero exit code — never a panic, never a silently
//! wrong run.

mod cli;

use cli::{dembpm, scratch, script};

/// Materials most cases start from (lines 1–2 of every script).
const PRELUDE: &str = "let glass = material(\"glass\", #{ density: 2500.0, youngs: 50.0 * GPa, poisson: 0.2 });\n\
                       let steel = material(\"steel\", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });\n";

/// Runs PRELUDE + `body` and checks exit code 1, the message parts and `line N`.
fn fails(name: &str, body: &str, extra: &[&str], expected: &[&str], line: usize) {
    let dir = scratch(&format!("err-{name}"));
    let run = script(&dir, "bad.rhai", &format!("{PRELUDE}{body}"), extra);
    let message = run.stderr.clone();
    assert_eq!(run.code, 1, "exit code for {name}:\n{}", run.all());
    for part in expected {
        assert!(message.contains(part), "{name}: `{part}` missing in:\n{message}");
    }
    assert!(
        message.contains(&format!("line {line}")),
        "{name}: `line {line}` missing in:\n{message}"
    );
    assert!(
        !message.contains("panicked"),
        "{name}: a panic reached the user:\n{message}"
    );
}

macro_rules! catalogue {
    ($($name:ident: $body:expr, $extra:expr => [$($part:expr),+] at $line:expr;)+) => {
        $(#[test] fn $name() { fails(stringify!($name), $body, &$extra, &[$($part),+], $line); })+
    };
}

catalogue! {
    wrong_type_in_material:
        "material(\"wax\", #{ density: \"heavy\", youngs: 1.0e9, poisson: 0.3 });", []
        => ["`density` must be a number", "string \"heavy\""] at 3;
    missing_key_in_material:
        "material(\"wax\", #{ density: 980.0, poisson: 0.3 });", []
        => ["missing key `youngs`"] at 3;
    unknown_option_key:
        "material(\"wax\", #{ densty: 980.0, youngs: 1.0e9, poisson: 0.3 });", []
        => ["unknown key `densty`", "density, youngs, poisson"] at 3;
    nan_value:
        "let x = 0.0 / 0.0;\nmaterial(\"wax\", #{ density: x, youngs: 1.0e9, poisson: 0.3 });", []
        => ["`density` = NaN"] at 4;
    poisson_ratio_out_of_range:
        "material(\"rubber\", #{ density: 1100.0, youngs: 1.0e7, poisson: 0.7 });", []
        => ["`poisson`", "0.7"] at 3;
    negative_radius:
        "let s = scene();\ns.add_sphere(#{ position: vec3(0, 0, 0), radius: -1.0 * mm, material: glass });", []
        => ["`radius`", "-0.001"] at 4;
    negative_density:
        "material(\"wax\", #{ density: -980.0, youngs: 1.0e9, poisson: 0.3 });", []
        => ["`density`", "-980"] at 3;
    unknown_bond_model:
        "bond_model(\"brittle\", #{ youngs: 1.0e9, poisson: 0.3 });", []
        => ["unknown model `brittle`", "microcracking"] at 3;
    key_of_another_bond_model:
        "bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6,\n  shear_strength: 1.0e6, weakening: 0.5 });", []
        => ["unknown key `weakening`"] at 3;
    unknown_effect:
        "let s = scene(#{ effects: #{ magic: #{ strength: 1.0 } } });", []
        => ["unknown effect `magic`", "compliance", "wall_friction"] at 3;
    unknown_effect_key:
        "let s = scene(#{ effects: #{ adhesion: #{ strength: 1.0 } } });", []
        => ["unknown key `strength`", "force"] at 3;
    effect_value_out_of_range:
        "let s = scene(#{ effects: #{ plasticity: #{ fraction: 1.5 } } });", []
        => ["`fraction`", "1.5", "(0, 0.95)"] at 3;
    effect_parameters_not_a_map:
        "let s = scene(#{ effects: #{ rolling: 0.1 } });", []
        => ["effect `rolling` must be a map", "friction"] at 3;
    missing_effect_parameter:
        "let s = scene(#{ effects: #{ coating: #{ thickness: 0.2 } } });", []
        => ["missing key `stiffening`"] at 3;
    compliance_in_the_mpt:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: glass, bond: bm });\n\
         run_mpt(#{ agglomerate: agg, wall_material: steel, count: 2, cylinder_diameter: 5.0 * mm,\n\
           contact: #{ restitution: 0.5, sliding_friction: 0.5 }, effects: #{ compliance: #{ stiffness: 1.0e5 } } });", []
        => ["compliance", "SPT plate only"] at 5;
    weakening_out_of_range:
        "bond_model(\"microcracking\", #{ youngs: 1.0e9, poisson: 0.3, yield_stress: 1.0e6,\n  weakening: 1.5, breakage_strain: 0.003 });", []
        => ["`weakening`", "1.5"] at 3;
    missing_interaction:
        "let s = scene();\ns.add_sphere(#{ position: vec3(0, 0, 0), radius: 1.0 * mm, material: glass });\ns.add_sphere(#{ position: vec3(3.0 * mm, 0, 0), radius: 1.0 * mm, material: glass });\ns.dt = 1.0e-7;\ns.step(10);", []
        => ["no interaction defined between materials `glass` and `glass`"] at 7;
    restitution_out_of_range:
        "let s = scene();\ns.interaction(glass, glass, #{ restitution: 1.5, sliding_friction: 0.3 });", []
        => ["`restitution`", "1.5"] at 4;
    negative_yield_pressure:
        "let s = scene();\ns.interaction(glass, glass, #{ restitution: 0.5, sliding_friction: 0.3,\n  yield_pressure: -2.0e6 });", []
        => ["`yield_pressure`", "-2000000"] at 4;
    unset_time_step:
        "let s = scene();\nprint(s.dt);", []
        => ["`dt`", "set a time step"] at 4;
    negative_time_step:
        "let s = scene();\ns.dt = -1.0e-6;", []
        => ["`dt`", "-0.000001"] at 4;
    negative_step_count:
        "let s = scene();\ns.step(-5);", []
        => ["step count", "-5"] at 4;
    missing_curve_file:
        "let c = read_curve(\"no_such_curve.csv\");", []
        => ["no_such_curve.csv"] at 3;
    missing_agglomerate_file:
        "let a = load_agglomerate(\"missing.agg\");", []
        => ["missing.agg"] at 3;
    syntax_error:
        "let s = scene(;\n", []
        => ["Syntax error"] at 3;
    unknown_backend:
        "let s = scene(#{ backend: \"quantum\" });", []
        => ["`backend`", "quantum"] at 3;
    bond_to_itself:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let s = scene();\nlet i = s.add_sphere(#{ position: vec3(0, 0, 0), radius: 1.0 * mm, material: glass });\n\
         s.add_bond(#{ a: i, b: i, diameter: 0.1 * mm, model: bm });", []
        => ["`b`", "two different particles"] at 6;
    particle_index_out_of_range:
        "let s = scene();\nlet p = s.particle(5);", []
        => ["no particle 5"] at 4;
    vec3_of_a_string:
        "let v = vec3(1.0, \"two\", 3.0);", []
        => ["vec3: `y` must be a number"] at 3;
    curve_lengths_differ:
        "let c = curve([0.0, 1.0, 2.0], [0.0, 1.0]);", []
        => ["3 values", "2"] at 3;
    wrong_type_in_array:
        "let c = curve([0.0, \"one\"], [0.0, 1.0]);", []
        => ["element 1", "string \"one\""] at 3;
    missing_bond_for_an_agglomerate:
        "agglomerate_lf(#{ diameter: 0.8 * mm, material: glass });", []
        => ["missing key `bond`"] at 3;
    primaries_larger_than_the_agglomerate:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         agglomerate_lf(#{ diameter: 0.8 * mm, primary_diameter: 1.0 * mm, material: glass, bond: bm });", []
        => ["`primary_diameter`"] at 4;
    unknown_key_in_a_library_rig:
        "import \"rigs\" as rigs;\nrigs::spt(#{ sped: 1.0 });", []
        => ["unknown key `sped`", "rigs.rhai"] at 4;
    negative_plate_speed:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: glass, bond: bm });\n\
         run_spt(#{ agglomerate: agg, plate_material: steel, speed: -0.1 });", []
        => ["`speed`", "-0.1"] at 5;
    stop_fraction_out_of_range:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: glass, bond: bm });\n\
         run_spt(#{ agglomerate: agg, plate_material: steel, stop_fraction: 2.0 });", []
        => ["`stop_fraction`", "2"] at 5;
    same_name_for_two_materials:
        "let other = material(\"glass\", #{ density: 2400.0, youngs: 60.0 * GPa, poisson: 0.2 });\n\
         let s = scene();\ns.interaction(glass, glass, #{ restitution: 0.5, sliding_friction: 0.3 });\n\
         s.interaction(other, glass, #{ restitution: 0.5, sliding_friction: 0.3 });", []
        => ["material `glass` is already in this scene"] at 6;
    servo_on_a_cylinder:
        "let s = scene();\nlet c = s.add_cylinder(#{ base: vec3(0, 0, 0), axis: vec3(0, 0, 1), radius: 0.01,\n  height: 0.02, material: steel });\n\
         c.servo(#{ force: 1.0, gain: 1.0, max_speed: 0.1 });", []
        => ["only a plate"] at 6;
    zero_plate_normal:
        "let s = scene();\ns.add_plate(#{ point: vec3(0, 0, 0), normal: vec3(0, 0, 0), material: steel });", []
        => ["`normal`", "non-zero"] at 4;
    plot_to_an_unknown_format:
        "plot(#{ file: \"fd.gif\", curves: [curve([0.0, 1.0], [0.0, 1.0])] });", []
        => ["plot: `file`", "fd.gif", ".png or .svg"] at 3;
    set_value_of_the_wrong_type:
        "let count = arg(\"count\", 50);", ["--set", "count=abc"]
        => ["--set count", "string \"abc\""] at 3;
    typo_in_a_variable:
        "let s = scene();\nlet t = s.steps + stel.density;", []
        => ["stel"] at 4;
    simulation_blow_up:
        // Two spheres placed half inside each other with a time step far above the critical one.
        "let s = scene();\ns.interaction(glass, glass, #{ restitution: 0.5, sliding_friction: 0.3 });\n\
         s.add_sphere(#{ position: vec3(0, 0, 0), radius: 1.0 * mm, material: glass });\n\
         s.add_sphere(#{ position: vec3(1.0 * mm, 0, 0), radius: 1.0 * mm, material: glass });\n\
         s.dt = 100.0 * s.critical_dt();\ns.step(1000);", []
        => ["simulation stopped", "likely cause"] at 8;
    // Found by the fuzzer (interpreter/src/fuzz.rs): these file errors did not name the function.
    fuzz_read_curve_of_a_missing_file:
        "read_curve(\"no_such_curve.csv\");", []
        => ["read_curve:", "no_such_curve.csv"] at 3;
    fuzz_load_agglomerate_of_a_missing_file:
        "load_agglomerate(\"no_such.agg\");", []
        => ["load_agglomerate:", "no_such.agg"] at 3;
    fuzz_save_csv_onto_a_folder:
        "create_dir(out(\"taken\"));\ncurve([0.0, 1.0], [0.0, 1.0]).save_csv(out(\"taken\"));", []
        => ["save_csv:", "taken"] at 4;
    fuzz_csv_appender_onto_another_header:
        "write_csv(out(\"t.csv\"), [\"a\"], [[1.0]]);\ncsv_appender(out(\"t.csv\"), [\"b\"]);", []
        => ["csv_appender:", "t.csv"] at 4;
    fuzz_agglomerate_save_onto_a_folder:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.8 * mm, material: glass, bond: bm });\n\
         create_dir(out(\"taken\"));\nagg.save(out(\"taken\"));", []
        => ["save:", "taken"] at 6;
    // Found by the library and option-key fuzzers: errors that did not name the function's
    // argument or the option key behind them.
    fuzz_library_argument_of_the_wrong_kind:
        "import \"curves\" as curves;\ncurves::x_range(3);", []
        => ["curves::x_range: `c` must be a curve, got i64 3"] at 4;
    fuzz_sweep_file_that_is_not_text:
        "import \"sweep\" as sweep;\nsweep::run([#{ a: 1.0 }], |b| b, #{ outputs: [\"x\"], file: 3 });", []
        => ["sweep::run: `file` must be a string"] at 4;
    fuzz_refine_checkpoint_that_is_not_text:
        "import \"refine\" as refine;\nrefine::fit(|xs| xs.map(|x| 0.0), #{ bounds: [[0.0, 1.0]], checkpoint: #{} });", []
        => ["refine::fit: `checkpoint` must be a string"] at 4;
    fuzz_lf_parameter_behind_a_derived_bond_value:
        "import \"lf\" as lf;\nlf::spt_options(#{ breakage_strain: 0.0 }, lf::rig());", []
        => ["lf::spt_options", "breakage_strain", "yield_stress"] at 4;
    fuzz_spt_speed_beyond_any_time_step:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.6 * mm, material: glass, bond: bm });\n\
         run_spt(#{ agglomerate: agg, plate_material: steel, speed: 1.0e308,\n\
                    contact: #{ restitution: 0.5, sliding_friction: 0.5 } });", []
        => ["`speed`", "time step"] at 5;
    fuzz_spt_without_contact_names_the_option:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.6 * mm, material: glass, bond: bm });\n\
         run_spt(#{ agglomerate: agg, plate_material: steel, max_displacement: 1.0e-6 });", []
        => ["no interaction defined", "`contact`"] at 5;
    fuzz_hf_coating_thicker_than_the_particle:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         agglomerate_hf(#{ diameter: 0.5 * mm, material: glass, bond: bm, coating_material: steel,\n\
                          coating_bond: bm, coating_thickness: 3.0 });", []
        => ["`coating_thickness`", "`diameter`"] at 4;
    fuzz_spt_sample_spacing_beyond_the_travel:
        "let bm = bond_model(\"elastic\", #{ youngs: 1.0e9, poisson: 0.3, tensile_strength: 1.0e6, shear_strength: 1.0e6 });\n\
         let agg = agglomerate_lf(#{ diameter: 0.6 * mm, material: glass, bond: bm });\n\
         run_spt(#{ agglomerate: agg, plate_material: steel, max_displacement: 0.1 * mm, sample_spacing: 1.0,\n\
                    contact: #{ restitution: 0.5, sliding_friction: 0.5 } });", []
        => ["`sample_spacing`", "max_displacement"] at 5;
    fuzz_library_option_set_to_unit_keeps_its_default:
        // `noise: ()` once replaced the default and failed in arithmetic; now the call reaches its
        // own check of the folder.
        "import \"discrepancy\" as d;\nd::make_data(out_dir(), #{ noise: () });", []
        => ["discrepancy::make_data:", "output folder"] at 4;
    fuzz_make_data_speed_that_is_not_a_number:
        "import \"discrepancy\" as d;\nd::make_data(out(\"data\"), #{ speeds: [1.0, \"a\"] });", []
        => ["discrepancy::make_data: `speeds` must be an array of numbers", "element 1"] at 4;
    fuzz_bar_plot_labels_for_no_values:
        "bar_plot(#{ file: out(\"b.svg\"), categories: [\"a\"], values: [], labels: [\"x\"] });", []
        => ["bar_plot: `labels` has 1 entries", "`values`"] at 3;
    fuzz_sweep_file_of_another_study:
        "import \"sweep\" as sweep;\nlet run = |b| b.map(|s| #{ x: 1.0, y: 2.0 });\n\
         sweep::run([#{ a: 1.0 }], run, #{ outputs: [\"x\"], file: out(\"s.csv\") });\n\
         sweep::run([#{ a: 1.0 }], run, #{ outputs: [\"y\"], file: out(\"s.csv\") });", []
        => ["sweep::run: `file`", "`outputs`", "header"] at 6;
    fuzz_plot_file_without_a_plot_extension:
        "plot(#{ file: out(\"chart\"), curves: [curve([0.0, 1.0], [0.0, 1.0])] });", []
        => ["plot: `file`", ".png or .svg"] at 3;
    fuzz_bar_plot_without_categories:
        "bar_plot(#{ file: out(\"b.svg\"), categories: [], values: [[1.0]], labels: [\"x\"] });", []
        => ["bar_plot: `categories` is empty", "at least one category"] at 3;
    fuzz_make_data_range_that_is_not_one:
        "import \"discrepancy\" as d;\nd::make_data(out(\"data\"), #{ youngs: [] });", []
        => ["discrepancy::make_data: `youngs` must be a range [low, high], got []"] at 4;
    fuzz_agglomerate_library_maker_of_the_wrong_arity:
        "import \"rigs\" as rigs;\nrigs::agglomerate_library(|x| x, #{});", []
        => ["rigs::agglomerate_library: make(", "takes a diameter and a seed"] at 4;
}

/// Command-line mistakes exit with 2 and say what is wrong.
#[test]
fn bad_command_lines_exit_with_2() {
    let dir = scratch("err-cli");
    std::fs::write(dir.join("ok.rhai"), "print(1);").unwrap();
    let cases: [(&[&str], &str); 5] = [
        (&["script", "ok.rhai", "--set", "count"], "KEY=VALUE"),
        (
            &["script", "ok.rhai", "--set", "2x=1"],
            "`2x` is not a valid argument name",
        ),
        (&["script", "ok.rhai", "--set", "x=nan"], "not a finite number"),
        (&["script", "ok.rhai", "--backend", "quantum"], "quantum"),
        (&["script", "missing.rhai"], "missing.rhai"),
    ];
    for (args, part) in cases {
        let run = dembpm(args, &dir, "");
        assert_eq!(run.code, 2, "{args:?}:\n{}", run.all());
        assert!(
            run.stderr.contains(part),
            "{args:?}: `{part}` missing in:\n{}",
            run.stderr
        );
    }
}
