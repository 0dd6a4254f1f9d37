//! Data with a hidden effect (stdlib/discrepancy.rhai): the generator writes only what a
//! laboratory would (an index and force–displacement curves), reproducibly from its seed, with the
//! hidden effect really applied; the reader round-trips such a folder and refuses bad input with a
//! message naming the cause.
//!
//! Test size: agglomerates of 0.8 mm (about 20 primaries), 0.08 mm of plate travel, fast plates.

mod cli;

use cli::{scratch, script, Output, EFFECT_NAMES};
use std::collections::BTreeMap;
use std::path::Path;

/// Runs discrepancy::make_data into `dir/folder` with a small test, 2 replicates at 2 speeds, and
/// writes the truth to `dir/folder.truth.json`.
fn make(dir: &Path, folder: &str, effect: &str, seed: u32) -> serde_json::Value {
    make_with(dir, folder, effect, seed, "")
}

/// `make` with `extra` options (Rhai map entries, each followed by a comma).
fn make_with(dir: &Path, folder: &str, effect: &str, seed: u32, extra: &str) -> serde_json::Value {
    let source = format!(
        r#"import "discrepancy" as d;
        let truth = d::make_data("{folder}", #{{ {extra} effect: "{effect}", seed: {seed}, replicates: 2,
            speeds: [0.5, 1.0], diameter: 0.8 * mm, max_displacement: 0.08 * mm, sample_spacing: 2.0 * um }});
        write_json("{folder}.truth.json", truth);"#
    );
    // The folder is written beside the output folder, as a laboratory's data would lie.
    let run = script(dir, &format!("make_{folder}.rhai"), &source, &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
    let text = std::fs::read_to_string(dir.join(format!("{folder}.truth.json"))).unwrap();
    serde_json::from_str(&text).unwrap()
}

/// Every file of a folder: name → content.
fn files(dir: &Path) -> BTreeMap<String, String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            let name = e.file_name().to_string_lossy().into_owned();
            (name, std::fs::read_to_string(e.path()).unwrap())
        })
        .collect()
}

/// The force column of a curve file.
fn forces(text: &str) -> Vec<f64> {
    text.lines()
        .skip(1)
        .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
        .collect()
}

#[test]
fn the_generator_writes_only_the_index_and_the_curves_reproducibly() {
    let dir = scratch("hidden-data");
    let truth = make(&dir, "data", "plasticity", 3);
    let written = files(&dir.join("data"));
    let index = &written["index.csv"];
    let mut lines = index.lines();
    assert_eq!(
        lines.next(),
        Some("file,test,model,diameter_mm,primary_diameter_mm,speed_m_s")
    );
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 4, "2 replicates × 2 speeds:\n{index}");
    let mut names: Vec<&str> = rows.iter().map(|r| r[0]).collect();
    names.push("index.csv");
    names.sort();
    assert_eq!(
        written.keys().map(String::as_str).collect::<Vec<_>>(),
        names,
        "nothing but the index and the curves it names"
    );
    for r in &rows {
        assert_eq!(&r[1..5], &["spt", "lf", "0.8", "0.25"], "{r:?}");
        let curve = &written[r[0]];
        assert!(curve.starts_with("displacement_m,force_N\n"), "{}", r[0]);
        assert!(
            curve.lines().count() > 30,
            "{}: sampled every 2 µm over 0.08 mm",
            r[0]
        );
    }
    assert_eq!(
        rows.iter().map(|r| r[5]).collect::<Vec<_>>(),
        ["0.5", "0.5", "1", "1"]
    );
    // The four curves are four specimens: different agglomerates.
    let seeds = truth["agglomerate_seeds"].as_array().unwrap();
    for (a, sa) in seeds.iter().enumerate() {
        assert!(seeds[a + 1..].iter().all(|sb| sb != sa), "{seeds:?}");
    }
    for (name, text) in &written {
        let lower = text.to_lowercase();
        for word in EFFECT_NAMES.iter().chain(&["effect", "fraction", "truth"]) {
            assert!(!lower.contains(word), "{name} names {word:?}");
        }
    }
    assert_eq!(truth["effect"], "plasticity");
    let fraction = truth["effect_parameters"]["fraction"].as_f64().unwrap();
    assert!((0.1..=0.3).contains(&fraction), "{fraction}");

    make(&dir, "again", "plasticity", 3);
    assert_eq!(
        files(&dir.join("again")),
        written,
        "the same seed gives the same bytes"
    );
    make(&dir, "other", "plasticity", 4);
    let other = files(&dir.join("other"));
    assert_eq!(other["index.csv"], written["index.csv"]);
    for r in &rows {
        assert_ne!(other[r[0]], written[r[0]], "another seed, another {}", r[0]);
    }
}

#[test]
fn the_hidden_effect_is_applied_with_the_same_draws() {
    let dir = scratch("hidden-effect");
    let none = make(&dir, "none", "none", 5);
    let with = make(&dir, "coated", "coating", 5);
    for key in ["youngs", "breakage_strain", "agglomerate_seeds"] {
        assert_eq!(
            none[key], with[key],
            "{key}: the draws do not depend on the effect"
        );
    }
    assert_eq!(none["effect_parameters"], serde_json::json!({}));
    let (a, b) = (files(&dir.join("none")), files(&dir.join("coated")));
    assert_eq!(a["index.csv"], b["index.csv"]);
    // Same noise draws on both: the whole difference is the effect. A stiffer shell raises the
    // force: on average over each curve by more than five times the noise (0.02 N); without the
    // effect applied the difference would be exactly zero.
    for name in a.keys().filter(|n| *n != "index.csv") {
        let (fa, fb) = (forces(&a[name]), forces(&b[name]));
        let n = fa.len().min(fb.len());
        let mean_rise = (0..n).map(|i| fb[i] - fa[i]).sum::<f64>() / n as f64;
        assert!(mean_rise > 0.1, "{name}: mean force rise {mean_rise} N");
    }
}

#[test]
fn fixed_parameters_reach_the_true_and_the_fitted_models_and_no_other_key_is_taken() {
    let dir = scratch("hidden-fixed");
    let hertz = make(&dir, "hertz", "none", 5);
    let fixed = "fixed: #{ contact_yield_pressure: 20.0e6 },";
    let yielding = make_with(&dir, "yielding", "none", 5, fixed);
    assert_eq!(hertz["fixed"], serde_json::json!({}));
    assert_eq!(
        yielding["fixed"],
        serde_json::json!({ "contact_yield_pressure": 20.0e6 })
    );
    // The same draws and noise on both: the whole difference is the contacts, which yield at
    // 20 MPa (a Hertz pressure reached at 0.5 % of a radius) and so carry less than Hertz's at
    // every overlap beyond: a lower force on average over each curve, by more than the noise.
    let (a, b) = (files(&dir.join("hertz")), files(&dir.join("yielding")));
    for name in a.keys().filter(|n| *n != "index.csv") {
        let (fa, fb) = (forces(&a[name]), forces(&b[name]));
        let n = fa.len().min(fb.len());
        let mean_drop = (0..n).map(|i| fa[i] - fb[i]).sum::<f64>() / n as f64;
        assert!(mean_drop > 0.02, "{name}: mean force drop {mean_drop} N");
    }

    // The workflow's simulations hold them too, and a cache of other fixed values is another.
    let source = r#"import "discrepancy" as d;
        import "group_fit" as gf;
        let o = d::workflow_defaults();
        o.specimens = 1;
        let p = gf::problem(d::read_data("hertz"), o);
        let m = [#{ parameters: #{ youngs: 600.0e6, breakage_strain: 0.004 }, effects: #{} }];
        let y = o;
        y.fixed = #{ contact_yield_pressure: 20.0e6 };
        let ch = gf::cache(p, o, "", false);
        let cy = gf::cache(p, y, "", false);
        let h = gf::simulate(ch, p, o, m).sims[0];
        let f = gf::simulate(cy, p, y, m).sims[0];
        let drop = 0.0;
        for g in 0..h.curves.len() {
            for i in 0..h.curves[g].len() { drop += h.curves[g][i] - f.curves[g][i]; }
        }
        print(`drop ${drop} same_cache ${ch.fingerprint == cy.fingerprint}`);"#;
    let run = script(&dir, "simulate.rhai", source, &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
    let line = run.stdout.lines().find(|l| l.starts_with("drop ")).unwrap();
    let drop: f64 = line.split(' ').nth(1).unwrap().parse().unwrap();
    assert!(drop > 0.0, "{line}");
    assert!(line.ends_with("same_cache false"), "{line}");

    for (fixed, named) in [
        ("#{ youngs: 1.0e9 }", "youngs is not a parameter"),
        ("#{ stiffness: 1.0 }", "stiffness is not a parameter"),
        (
            "#{ contact_yield_pressure: \"high\" }",
            "fixed.contact_yield_pressure",
        ),
    ] {
        let source = format!(
            r#"import "discrepancy" as d;
            d::make_data("bad", #{{ effect: "none", replicates: 1, speeds: [1.0], fixed: {fixed} }});"#
        );
        let run = script(&dir, "bad.rhai", &source, &["--allow-write=."]);
        assert_ne!(run.code, 0, "{fixed}");
        let all = run.all();
        assert!(
            all.contains("discrepancy::make_data") && all.contains(named),
            "{fixed}: {all}"
        );
        assert!(!dir.join("bad").exists(), "{fixed}: nothing is written");
    }
}

#[test]
fn a_specimen_whose_simulation_fails_is_redrawn_and_listed_in_the_truth() {
    // Strong plasticity pressed to 0.4 mm (50 % strain) at 0.4 m/s: the twelfth agglomerate of
    // seed 1 blows up at an overlap of 88 % of a radius (a Hertz contact far past its range), the
    // others do not. A generator that stopped there would lose the whole case for one specimen.
    let dir = scratch("hidden-redraw");
    let source = |redraws: u32| {
        format!(
            r#"import "discrepancy" as d;
            let data = d::small_case().data;
            data.effect = "plasticity";
            data.seed = 1;
            data.ranges = #{{ plasticity: d::magnitudes().plasticity[2] }};
            data.replicates = 12;
            data.speeds = [0.4];
            data.max_displacement = 0.4 * mm;
            data.redraws = {redraws};
            write_json("truth.json", d::make_data("data", data));"#
        )
    };
    let none = script(&dir, "none.rhai", &source(0), &["--allow-write=."]);
    assert_ne!(none.code, 0, "{}", none.all());
    let all = none.all();
    assert!(
        all.contains("spt_12.csv") && all.contains("after 0 redraws") && all.contains("`redraws`"),
        "the failure names the file and the key that allows redraws: {all}"
    );
    assert!(!dir.join("data").exists(), "nothing is written: {all}");

    let run = script(&dir, "redraw.rhai", &source(2), &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
    let truth: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("truth.json")).unwrap()).unwrap();
    let redrawn = truth["redrawn"].as_array().unwrap();
    assert_eq!(
        redrawn.len(),
        1,
        "only the failed specimen is redrawn: {redrawn:?}"
    );
    assert_eq!(redrawn[0]["file"], "spt_12.csv");
    assert!(
        redrawn[0]["error"].as_str().unwrap().contains("overlap"),
        "{redrawn:?}"
    );
    let seeds = truth["agglomerate_seeds"].as_array().unwrap();
    assert_eq!(seeds.len(), 12);
    assert_ne!(
        seeds[11], redrawn[0]["seed"],
        "the file holds another agglomerate"
    );
    let written = files(&dir.join("data"));
    assert_eq!(written.len(), 13, "index and twelve curves: {:?}", written.keys());
    let curve = forces(&written["spt_12.csv"]);
    assert!(
        curve.len() > 100 && curve.iter().all(|f| f.is_finite()),
        "{} samples",
        curve.len()
    );
}

/// discrepancy::read_data on `folder`, printing one line per curve and the notes.
fn read(dir: &Path, folder: &str) -> Output {
    let source = format!(
        r#"import "discrepancy" as d;
        let data = d::read_data("{folder}");
        for c in data.curves {{
            let s = 0.0;
            for y in c.curve.y {{ s += y; }}
            print(`${{c.file}} ${{c.test}} ${{c.model}} ${{c.diameter}} ${{c.primary_diameter}} ${{c.speed}} ${{c.curve.len}} ${{s}} ${{c.group}} ${{c.replicates}}`);
        }}
        for n in data.notes {{ print(`note: ${{n}}`); }}"#
    );
    script(dir, "read.rhai", &source, &[])
}

#[test]
fn read_data_round_trips_a_generated_folder() {
    let dir = scratch("hidden-read");
    make(&dir, "data", "viscosity", 2);
    let run = read(&dir, "data");
    assert_eq!(run.code, 0, "{}", run.all());
    let written = files(&dir.join("data"));
    let lines: Vec<&str> = run.stdout.lines().collect();
    assert_eq!(lines.len(), 4, "{}", run.stdout);
    for (k, line) in lines.iter().enumerate() {
        let f: Vec<&str> = line.split(' ').collect();
        let y = forces(&written[f[0]]);
        assert_eq!(f[0], format!("spt_{}.csv", k + 1));
        assert_eq!(&f[1..3], &["spt", "lf"]);
        assert!((f[3].parse::<f64>().unwrap() - 0.8e-3).abs() < 1e-15, "{line}");
        assert!((f[4].parse::<f64>().unwrap() - 0.25e-3).abs() < 1e-15, "{line}");
        assert_eq!(f[5].parse::<f64>().unwrap(), if k < 2 { 0.5 } else { 1.0 });
        assert_eq!(f[6].parse::<usize>().unwrap(), y.len());
        let sum = y.iter().sum::<f64>();
        assert!(
            (f[7].parse::<f64>().unwrap() - sum).abs() <= 1e-12 * sum.abs(),
            "{line}"
        );
        assert_eq!(&f[8..], &[if k < 2 { "0" } else { "1" }, "2"], "{line}");
    }
}

/// A valid folder of two curves at one speed, then `change` applied to its files.
fn folder_with(dir: &Path, change: impl Fn(&mut BTreeMap<String, String>)) {
    let mut f = BTreeMap::new();
    f.insert(
        "index.csv".to_string(),
        "file,test,model,diameter_mm,primary_diameter_mm,speed_m_s\n\
         a.csv,spt,lf,0.8,0.25,0.5\nb.csv,spt,lf,0.8,0.25,0.5\n"
            .to_string(),
    );
    let curve = "displacement_m,force_N\n0,0\n1e-6,0.1\n2e-6,0.3\n3e-6,0.2\n";
    f.insert("a.csv".to_string(), curve.to_string());
    f.insert("b.csv".to_string(), curve.to_string());
    change(&mut f);
    let _ = std::fs::remove_dir_all(dir.join("bad"));
    std::fs::create_dir_all(dir.join("bad")).unwrap();
    for (name, text) in f {
        std::fs::write(dir.join("bad").join(name), text).unwrap();
    }
}

#[test]
fn read_data_names_the_cause_of_each_bad_input() {
    let dir = scratch("hidden-bad");
    folder_with(&dir, |_| {});
    let good = read(&dir, "bad");
    assert_eq!(good.code, 0, "{}", good.all());
    assert!(!good.stdout.contains("note:"), "two replicates: {}", good.stdout);

    type Change = Box<dyn Fn(&mut BTreeMap<String, String>)>;
    let replace = |file: &'static str, from: &'static str, to: &'static str| -> Change {
        Box::new(move |f| {
            let text = f[file].replacen(from, to, 1);
            assert_ne!(text, f[file], "{from} in {file}");
            f.insert(file.to_string(), text);
        })
    };
    let cases: Vec<(&str, Change, &str)> = vec![
        (
            "no index",
            Box::new(|f| {
                f.remove("index.csv");
            }),
            "no index.csv",
        ),
        (
            "missing column",
            replace("index.csv", ",speed_m_s", ",speed"),
            "missing column \"speed_m_s\"",
        ),
        (
            "non-monotonic",
            replace("b.csv", "2e-6,0.3", "0.5e-6,0.3"),
            "b.csv: displacement decreases at data line 3",
        ),
        (
            "NaN force",
            replace("a.csv", "1e-6,0.1", "1e-6,NaN"),
            "a.csv: point 1 = (0.000001, NaN) is not finite",
        ),
        (
            "not a number",
            replace("a.csv", "1e-6,0.1", "1e-6,x"),
            "bad number \"x\" in column 2",
        ),
        (
            "unknown test",
            replace("index.csv", "b.csv,spt", "b.csv,mpt"),
            "row 2, column test: unknown test \"mpt\"",
        ),
        (
            "unknown model",
            replace("index.csv", "spt,lf", "spt,xf"),
            "row 1, column model: unknown model \"xf\"",
        ),
        (
            "zero speed",
            replace("index.csv", "0.25,0.5\nb", "0.25,0\nb"),
            "row 1, column speed_m_s: 0 must be > 0",
        ),
        (
            "negative speed",
            replace("index.csv", "0.25,0.5\nb", "0.25,-0.5\nb"),
            "row 1, column speed_m_s: -0.5 must be > 0",
        ),
        (
            "speed not a number",
            replace("index.csv", "0.25,0.5\nb", "0.25,fast\nb"),
            "row 1, column speed_m_s: \"fast\" is not a finite number",
        ),
        (
            "short row",
            replace("index.csv", "b.csv,spt,lf,0.8,0.25,0.5", "b.csv,spt,lf,0.8,0.5"),
            "index.csv:3: 5 fields for the 6 columns of the header",
        ),
        (
            "missing curve",
            Box::new(|f| {
                f.remove("b.csv");
            }),
            "row 2, column file: no file",
        ),
    ];
    for (what, change, expected) in cases {
        folder_with(&dir, change);
        let run = read(&dir, "bad");
        assert_eq!(run.code, 1, "{what}: {}", run.all());
        assert!(
            run.stderr.contains(expected),
            "{what}: expected {expected:?} in\n{}",
            run.stderr
        );
    }

    folder_with(
        &dir,
        replace(
            "index.csv",
            "b.csv,spt,lf,0.8,0.25,0.5",
            "b.csv,spt,lf,0.8,0.25,1.0",
        ),
    );
    let single = read(&dir, "bad");
    assert_eq!(single.code, 0, "{}", single.all());
    assert_eq!(single.stdout.matches("note:").count(), 2, "{}", single.stdout);
    assert!(
        single.stdout.contains("note: a.csv: the only curve")
            && single
                .stdout
                .contains("the noise will come from the curve itself"),
        "{}",
        single.stdout
    );
}

/// discrepancy::locate on synthetic curves with a known answer: three replicates of a loading
/// curve with a peak and a drop, each with its own seeded noise of 0.05 N. A simulation 10 % low
/// in the pre-peak regime only is found systematic there and nowhere else; the noise-free base
/// curve is systematic nowhere; one replicate alone takes its noise from the curve, within 30 % of
/// the injected 0.05 N.
#[test]
fn locate_finds_a_systematic_residual_only_where_it_was_put() {
    let dir = scratch("locate");
    let source = r#"
        import "discrepancy" as d;
        // F = 10 N (s^1.5) up to s = 1 (x = 0.3 mm), then a drop to 1 N.
        let base = |x, low| {
            let s = x / 0.3e-3;
            if s <= 1.0 {
                let f = 10.0 * s ** 1.5;
                if low && f > 2.5 && f < 9.0 { 0.9 * f } else { f }
            } else if s < 1.05 { 10.0 - 180.0 * (s - 1.0) } else { 1.0 }
        };
        let xs = linspace(0.0, 0.4e-3, 401);
        let replicate = |k| {
            let ys = [];
            for i in 0..xs.len() {
                // Box–Muller from two counter-based draws: σ = 0.05 N.
                let u1 = counter_uniform(7, k, i, 0, 0);
                let u2 = counter_uniform(7, k, i, 0, 1);
                ys.push(base.call(xs[i], false) + 0.05 * sqrt(-2.0 * ln(u1)) * cos(2.0 * PI() * u2));
            }
            curve(xs, ys)
        };
        let measured = [replicate.call(0), replicate.call(1), replicate.call(2)];
        let sim = |low| curve(xs, xs.map(|x| base.call(x, low)));
        let show = |r| r.regimes.map(|g| `${g.name}:${g.systematic}:${g.z}:${g.runs_z}`);
        let low = d::locate(measured, sim.call(true), 200);
        let plain = d::locate(measured, sim.call(false), 200);
        let one = d::locate([measured[0]], sim.call(false), 200);
        print(`low ${show.call(low)}`);
        print(`plain ${show.call(plain)}`);
        print(`one ${one.noise_from} ${one.noise[0]}`);
        let systematic = |r| r.regimes.filter(|g| g.systematic).map(|g| g.name);
        if systematic.call(low) != ["pre_peak"] { throw `low: ${systematic.call(low)}`; }
        if systematic.call(plain) != [] { throw `plain: ${systematic.call(plain)}`; }
        if low.regimes.map(|g| g.name) != ["initial_loading", "pre_peak", "peak", "post_break"] {
            throw `regimes ${low.regimes.map(|g| g.name)}`;
        }
        if one.noise_from != "curve" || (one.noise[0] - 0.05).abs() > 0.3 * 0.05 {
            throw `noise from one curve ${one.noise[0]}`;
        }
        print("located");
    "#;
    let run = script(&dir, "locate.rhai", source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    println!("{}", run.stdout);
    assert!(run.stdout.contains("located"), "{}", run.stdout);
}
