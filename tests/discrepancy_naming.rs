//! The discrepancy workflow's power on data with a hidden effect (docs/discrepancy.md): the small
//! case of discrepancy::small_case() (0.8 mm agglomerates of 0.2 mm primaries, four replicates per
//! speed, three simulated specimens per group), the hidden effect's magnitude and every draw of
//! the data (E, ε_break, agglomerate seeds, noise) taken from a seed that the workflow never sees.
//!
//! Each case costs a few hundred simulations: about two minutes on two cores.

mod cli;

use cli::{scratch, script};
use std::path::Path;

struct Case<'a> {
    /// Hidden effect ("none" for none).
    effect: &'a str,
    /// The seed of the data, not passed to the workflow.
    seed: u32,
    /// Plate speeds of the data [m/s].
    speeds: &'a str,
    /// Effects the workflow tries.
    tried: &'a str,
}

/// Makes the data and runs the workflow; returns (truth, result).
fn run(dir: &Path, case: &Case) -> (serde_json::Value, serde_json::Value) {
    let Case { effect, seed, speeds, tried } = case;
    // The magnitude is drawn between the library's medium and strong values.
    let source = format!(
        r#"import "discrepancy" as d;
        let small = d::small_case();
        let data = small.data;
        data.effect = "{effect}";
        data.seed = {seed};
        data.speeds = {speeds};
        if data.effect != "none" {{
            let m = d::magnitudes()[data.effect];
            let r = #{{}};
            for key in m[1].keys() {{
                let a = m[1][key][0];
                let b = m[2][key][0];
                r[key] = [a.min(b), a.max(b), "log"];
            }}
            data.ranges = #{{}};
            data.ranges[data.effect] = r;
        }}
        let truth = d::make_data("data", data);
        write_json("truth.json", truth);
        let w = small.workflow;
        w.effects = {tried};
        w.report = out_dir();
        let r = d::run("data", w);
        print(`named ${{r.named}}`);"#
    );
    let run = script(dir, "case.rhai", &source, &["--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.all());
    let read = |p: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(p).unwrap()).unwrap()
    };
    (read(&dir.join("truth.json")), read(&dir.join("out/discrepancy.json")))
}

const ALL: &str = "effect_names()";

#[test]
fn null_data_names_no_effect() {
    let dir = scratch("naming-null");
    let (truth, r) = run(&dir, &Case { effect: "none", seed: 31, speeds: "[0.8, 3.2]", tried: ALL });
    assert_eq!(truth["effect"], "none");
    assert_eq!(r["named"], "none", "{}", r["ranking"]);
    assert!(
        r["not_detectable"]["closest"].is_string(),
        "the report names the closest effect: {r}"
    );
}
