// How well the discrepancy workflow names a hidden effect: data made with each effect of the
// library at three magnitudes (discrepancy::magnitudes(): weak, medium, strong) and several seeds,
// plus null data without an effect, each run through the workflow with the small case's settings
// (discrepancy::small_case()). Not part of the tests: about two minutes per case on two cores.
//
//   dembpm script scripts/discrepancy_benchmark.rhai --out OUT [--set levels=2 --set seeds=1 --set nulls=4]
//
// Writes OUT/cases/K/ (data, truth.json, the workflow's report and checkpoint) and OUT/case_K.json
// per case as it finishes (with `error` where its data or workflow failed: left out of the rates) (a rerun skips finished cases and resumes the one interrupted), then
// OUT/confusion.csv (rows: hidden effect, columns: named), OUT/summary.json and OUT/summary.md:
// top-1 rate (named = hidden), top-2 rate (hidden among the two best held-out scores), false
// discoveries on null data, "none" rate on effect data, and the median reduction of the gap beyond
// the noise where the hidden effect was named.
//
// Knobs: effects (comma separated; all), levels (comma separated from 0 = weak, 1, 2 = strong;
// 0,1,2), seeds (per effect and level; 2), nulls (12), first_seed (1); the small case's settings
// may be changed: replicates, max_displacement [mm], speeds (m/s, comma separated) (the data),
// specimens, particles, iterations, base_evaluations, scan, effect_evaluations, points (the
// workflow), dt_safety (both: 0.1), and each parameter of lf::parameters() but youngs and
// breakage_strain, held fixed in the true models and the fitted ones alike (SI: `--set
// contact_yield_pressure=100e6`). With `--set finished_only=true` it runs no case and summarises
// the ones already finished in OUT (a long draw read before it ends; the summary says how many of
// the draw's cases it covers).

import "discrepancy" as d;

let library = effect_names();
let effects = `${arg("effects", "")}`;
let effects = if effects == "" { library } else { effects.split(",").map(|e| { e.trim(); e }) };
let levels = `${arg("levels", "0,1,2")}`.split(",").map(|v| parse_int(v));
let seeds = arg("seeds", 2);
let nulls = arg("nulls", 12);
let first_seed = arg("first_seed", 1);
let small = d::small_case();
small.data.replicates = arg("replicates", small.data.replicates);
small.data.max_displacement = arg("max_displacement", small.data.max_displacement / mm) * mm;
let speeds = `${arg("speeds", "")}`;
if speeds != "" { small.data.speeds = speeds.split(",").map(|v| parse_float(v)); }
// One time step safety factor for the data and the workflow's simulations alike.
let dt_safety = arg("dt_safety", d::workflow_defaults().dt_safety);
small.data.dt_safety = dt_safety;
small.workflow.dt_safety = dt_safety;
let fixed = d::fixed_from_args();
small.data.fixed = fixed;
small.workflow.fixed = fixed;
for key in ["specimens", "particles", "iterations", "base_evaluations", "scan", "effect_evaluations"] {
    small.workflow[key] = arg(key, small.workflow[key]);
}
small.workflow.points = arg("points", d::workflow_defaults().points);
let magnitudes = d::magnitudes();
let finished_only = arg("finished_only", false);

let cases = [];
for e in effects {
    for level in levels {
        for k in 0..seeds { cases.push(#{ effect: e, level: level, seed: first_seed + k }); }
    }
}
for k in 0..nulls { cases.push(#{ effect: "none", level: -1, seed: first_seed + 100 + k }); }

let results = [];
for n in 0..cases.len() {
    let c = cases[n];
    let file = out(`case_${n}.json`);
    if file_exists(file) {
        results.push(read_json(file));
        continue;
    }
    if finished_only { continue; }
    print(`case ${n + 1}/${cases.len()}: ${c.effect} level ${c.level} seed ${c.seed}`);
    let folder = out(`cases/${n}`);
    let data = small.data;
    data.effect = c.effect;
    data.seed = c.seed;
    if c.effect != "none" {
        data.ranges = #{};
        data.ranges[c.effect] = magnitudes[c.effect][c.level];
    }
    // A case whose data or workflow fails (a simulation that blew up) is recorded with its error
    // and left out of the rates.
    let failed = "";
    let truth = ();
    let r = ();
    try {
        truth = if file_exists(`${folder}/truth.json`) { read_json(`${folder}/truth.json`) }
                else { let t = d::make_data(`${folder}/data`, data); write_json(`${folder}/truth.json`, t); t };
        let w = small.workflow;
        w.checkpoint = `${folder}/checkpoint.json`;
        w.report = folder;
        r = d::run(`${folder}/data`, w);
    } catch (e) {
        failed = `${e}`;
    }
    if failed != "" {
        print(`case ${n + 1}: failed: ${failed}`);
        let row = #{ effect: c.effect, level: c.level, seed: c.seed, error: failed };
        write_json(file, row);
        results.push(row);
        continue;
    }
    let row = #{ effect: c.effect, level: c.level, seed: c.seed, truth: truth.effect_parameters,
                 named: r.named, ambiguous_with: r.ambiguous_with,
                 top2: r.ranking.map(|t| t.effect).extract(0, 2),
                 gap_before: r.gap_before.total, gap_after: r.gap_after.total,
                 beyond_before: r.gap_before.beyond_noise, beyond_after: r.gap_after.beyond_noise,
                 simulations: r.cost.simulations, seconds: r.cost.seconds };
    write_json(file, row);
    results.push(row);
}

// The confusion table and the rates, over the cases that ran.
let failures = results.filter(|r| "error" in r);
let results = results.filter(|r| !("error" in r));
let columns = library + ["none"];
let rows = [];
for hidden in library + ["none"] {
    let row = [hidden];
    for named in columns {
        row.push(results.filter(|r| r.effect == hidden && r.named == named).len());
    }
    rows.push(row);
}
write_csv(out("confusion.csv"), ["hidden"] + columns, rows);
let with_effect = results.filter(|r| r.effect != "none");
let without = results.filter(|r| r.effect == "none");
let rate = |list, test| if list.len() == 0 { 0.0 } else { list.filter(test).len().to_float() / list.len().to_float() };
let reductions = with_effect.filter(|r| r.named == r.effect && r.beyond_before > 0.0)
                            .map(|r| 1.0 - r.beyond_after / r.beyond_before);
reductions.sort();
let k = reductions.len();
let median = if k == 0 { () } else if k % 2 == 1 { reductions[k / 2] }
             else { 0.5 * (reductions[k / 2 - 1] + reductions[k / 2]) };
let summary = #{
    planned: cases.len(), cases: results.len(), failed: failures.map(|r| #{ effect: r.effect, level: r.level, seed: r.seed, error: r.error }),
    effect_cases: with_effect.len(), null_cases: without.len(),
    top1: rate.call(with_effect, |r| r.named == r.effect),
    top2: rate.call(with_effect, |r| r.top2.contains(r.effect)),
    none_on_effect_data: rate.call(with_effect, |r| r.named == "none"),
    false_discoveries: rate.call(without, |r| r.named != "none"),
    median_gap_reduction: median ?? "no case named correctly",
    per_level: levels.map(|l| #{ level: l, top1: rate.call(with_effect.filter(|r| r.level == l), |r| r.named == r.effect) }),
    simulations: results.reduce(|a, r| a + r.simulations, 0),
    seconds: results.reduce(|a, r| a + r.seconds, 0.0)
};
write_json(out("summary.json"), summary);
let md = ["| hidden \\ named | " + columns.reduce(|a, c| a + c + " | ", ""),
          "|---|" + columns.reduce(|a, c| a + "---|", "")];
for row in rows { md.push("| " + row.reduce(|a, v| a + `${v} | `, "")); }
md.push("");
for f in failures { md.push(`- failed: ${f.effect} level ${f.level} seed ${f.seed}: ${f.error}`); }
md.push(`${results.len() + failures.len()} of the draw's ${cases.len()} cases finished.`);
md.push(`top-1 ${summary.top1}, top-2 ${summary.top2}, "none" on effect data ${summary.none_on_effect_data}, false discoveries on null data ${summary.false_discoveries}, median reduction of the gap beyond the noise ${summary.median_gap_reduction}; ${summary.simulations} simulations, ${summary.seconds} s.`);
write_text(out("summary.md"), md.reduce(|a, l| a + l + "\n", ""));
print(md.reduce(|a, l| a + l + "\n", ""));
