// Finds what the model is missing (docs/discrepancy.md): calibrates the LF model of
// scripts/spt.rhai to a folder of measured single-particle curves, locates where it disagrees,
// fits each effect of the effect library from the base optimum, names the one that improves the
// held-out curves significantly (or none, or two that fit alike and the measurement that would
// separate them), and shows the gap before and after.
//
//   dembpm script scripts/discrepancy.rhai --set data=DIR --out OUT
//
// DIR: index.csv (file,test,model,diameter_mm,primary_diameter_mm,speed_m_s; one row per curve)
// and the curves (displacement_m,force_N); scripts/make_hidden_data.rhai writes such a folder.
// OUT receives discrepancy.json, extended.json (the extended model), report.md, fit_G.csv/.png/.svg
// and residuals_G.png/.svg per group of replicates, checkpoint.json and manifest.json. Rerunning
// with the same --out resumes: every finished simulation is taken from checkpoint.json
// (`--set fresh=true` starts again).
//
// Knobs (--set key=value; defaults: discrepancy::workflow_defaults()): specimens (simulated
// agglomerates per group), seed, points, particles, iterations, base_evaluations, scan,
// effect_evaluations, effects (comma separated names), youngs_min, youngs_max [Pa],
// breakage_strain_min, breakage_strain_max, sample_spacing [µm], dt_safety, stop_fraction, z, bic,
// least_reach, fresh; and each parameter of lf::parameters() but youngs and breakage_strain, held
// fixed in every simulation (SI: `--set contact_yield_pressure=100e6`; the data's own, where they
// were made so).
//
// Cost: (base_evaluations + effects × effect_evaluations + 2 × (1 + 2 × effects)) × groups ×
// specimens simulations (the last on twice as many unseen specimens, for the held-out test), about
// 1200 with the defaults for two groups: some 3 minutes on two cores for 0.8 mm agglomerates and
// 0.15 mm of travel, a few hours at the papers' 2.28 mm.

import "discrepancy" as d;

let data = arg("data", "");
if data == "" {
    throw "discrepancy: give the data folder with --set data=DIR (index.csv and the curves)";
}
let defaults = d::workflow_defaults();
let opts = #{};
for key in ["specimens", "seed", "points", "particles", "iterations", "base_evaluations", "scan",
            "effect_evaluations", "dt_safety", "stop_fraction", "z", "bic", "least_reach", "fresh"] {
    opts[key] = arg(key, defaults[key]);
}
opts.sample_spacing = arg("sample_spacing", defaults.sample_spacing / um) * um;
let effects = `${arg("effects", "")}`;
if effects != "" { opts.effects = effects.split(",").map(|e| { e.trim(); e }); }
opts.bounds = #{
    youngs: [arg("youngs_min", defaults.bounds.youngs[0]), arg("youngs_max", defaults.bounds.youngs[1])],
    breakage_strain: [arg("breakage_strain_min", defaults.bounds.breakage_strain[0]),
                      arg("breakage_strain_max", defaults.bounds.breakage_strain[1])]
};
opts.fixed = d::fixed_from_args();
opts.checkpoint = out("checkpoint.json");
opts.report = out_dir();

let r = d::run(data, opts);
record("named", r.named);
record("ambiguous_with", r.ambiguous_with);
record("gap_before", r.gap_before.total);
record("gap_after", r.gap_after.total);
record("simulations", r.cost.simulations);
print(`named: ${r.named}${if r.ambiguous_with.len() > 0 { ` (fits alike: ${r.ambiguous_with[0]}; separating measurement: ${r.separating_measurement.best})` } else { "" }}`);
print(`gap: ${r.gap_before.total} N before, ${r.gap_after.total} N after; ${r.cost.simulations} simulations`);
print(`report: ${out("report.md")}`);
