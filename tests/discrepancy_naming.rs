//! The discrepancy workflow's decision on data without a hidden effect (docs/discrepancy.md): the
//! small case of discrepancy::small_case() (0.8 mm agglomerates of 0.2 mm primaries, four
//! replicates at each of two speeds, three simulated specimens per group), every draw of the data
//! (E, ε_break, agglomerate seeds, noise) from a seed that the workflow never sees, and all eight
//! effects tried. About 800 simulations: two minutes on two cores.
//!
//! The cases with an effect hidden are the benchmark's (scripts/discrepancy_benchmark.rhai): at
//! this size the workflow does not yet name them (docs/discrepancy.md), so they are not asserted.

mod cli;

use cli::{scratch, script};

#[test]
fn null_data_names_no_effect() {
    let dir = scratch("naming-null");
    let source = r#"import "discrepancy" as d;
        let small = d::small_case();
        let data = small.data;
        data.effect = "none";
        data.seed = 31;
        write_json("truth.json", d::make_data("data", data));
        let w = small.workflow;
        w.report = out_dir();
        d::run("data", w);"#;
    // The data folder and the truth are written beside the output folder.
    let run = script(
        &dir,
        "case.rhai",
        source,
        &["--backend", "cpu", "--allow-write=."],
    );
    assert_eq!(run.code, 0, "{}", run.all());
    let read = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(dir.join(name)).unwrap()).unwrap()
    };
    assert_eq!(read("truth.json")["effect"], "none");
    let r = read("out/discrepancy.json");
    assert_eq!(r["named"], "none", "{}", r["ranking"]);
    assert_eq!(r["ranking"].as_array().unwrap().len(), 8, "every effect tried");
    let closest = &r["not_detectable"];
    assert!(
        closest["closest"].is_string(),
        "the report names the closest effect: {r}"
    );
    // The report says why the closest effect was not named: short of the z asked, or past it but
    // charged too much for its parameters, which more replicates would not change.
    let report = std::fs::read_to_string(dir.join("out/report.md")).unwrap();
    let z = closest["z"].as_f64().unwrap();
    let significant = z >= r["settings"]["z"].as_f64().unwrap();
    assert!(
        !significant || closest["delta_bic"].as_f64().unwrap() >= 0.0,
        "{closest}"
    );
    assert_eq!(
        report.contains("does not pay for its parameters"),
        significant,
        "z {z}: {report}"
    );
}
