// "Measured" single-particle curves made by a true model that the data do not name: the LF model
// of scripts/spt.rhai with drawn E and ε_break, one hidden effect of the effect library (or none),
// different agglomerates per curve and measurement noise (discrepancy::make_data). The material
// the discrepancy workflow is tested on.
//
//   dembpm script scripts/make_hidden_data.rhai --set effect=plasticity --set seed=3 --out DIR
//
// Writes DIR/data/ (index.csv and the curves spt_1.csv, ...: all the workflow may see) and
// DIR/truth.json (the effect, its parameters, E, ε_break, the agglomerate seeds and the specimens
// redrawn because their simulation failed) beside it, outside the data folder.
//
// Knobs (--set key=value): effect (a name of `dembpm info --effects`, none, or draw: one of the
// library or none, drawn from the seed), seed, replicates, speeds (m/s, comma separated, e.g.
// 0.1,0.4), noise [N], redraws (per failed specimen); lengths in mm: diameter, primary_diameter,
// max_displacement; sample_spacing [µm]; and each parameter of lf::parameters() but youngs and breakage_strain, which the true model
// then holds (SI: `--set contact_yield_pressure=100e6`). Defaults: discrepancy::data_defaults().
// A test-sized run:
//   --set diameter=0.8 --set max_displacement=0.05 --set replicates=1 --set speeds=0.5,1.0

import "discrepancy" as d;

let defaults = d::data_defaults();
let speeds = `${arg("speeds", "")}`;
let opts = #{
    effect: arg("effect", defaults.effect),
    seed: arg("seed", defaults.seed),
    replicates: arg("replicates", defaults.replicates),
    noise: arg("noise", defaults.noise),
    redraws: arg("redraws", defaults.redraws),
    speeds: if speeds == "" { defaults.speeds } else { speeds.split(",").map(|v| parse_float(v)) },
    diameter: arg("diameter", defaults.diameter / mm) * mm,
    primary_diameter: arg("primary_diameter", defaults.primary_diameter / mm) * mm,
    max_displacement: arg("max_displacement", defaults.max_displacement / mm) * mm,
    sample_spacing: arg("sample_spacing", defaults.sample_spacing / um) * um,
    fixed: d::fixed_from_args()
};
let truth = d::make_data(out("data"), opts);
write_json(out("truth.json"), truth);
print(`${truth.files.len()} curves in ${out("data")}; the truth is in ${out("truth.json")}`);
for r in truth.redrawn { print(`${r.file}: agglomerate ${r.seed} redrawn: ${r.error}`); }
