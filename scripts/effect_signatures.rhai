// What data of a design could detect, before any is measured: for each effect of the effect
// library, how far it moves the mean single-particle curve in units of the specimen scatter, and
// how many held-out replicates per plate speed the discrepancy workflow would need to name it, at the
// true E and ε_break and after the base model is refitted to the effect's curves (what a base fit
// cannot take over; discrepancy::signatures, docs/discrepancy.md "What data can detect"). The
// design is that of discrepancy::small_case() unless set.
//
//   dembpm script scripts/effect_signatures.rhai --out OUT [--set level=2 --set replicates=8]
//
// Writes OUT/signatures.csv (effect, parameters, q per speed and in all, RMS change [N], replicates
// needed; the same after the refit, with the refitted E and ε_break; q_floor, what chaos alone
// gives, the same for every row) and the data it made under
// OUT/data/<effect>/ (with the refit's log, refit.json, from which a rerun resumes).
//
// Knobs: level (0 weak, 1, 2 strong: discrepancy::magnitudes()), replicates (specimens per
// ensemble: 8), seed (1), youngs [MPa] (600), breakage_strain (0.005), speeds (m/s, comma
// separated), diameter, primary_diameter, max_displacement [mm], z (2.5), refit_evaluations (20; 0:
// no refit); and each parameter of lf::parameters() but youngs and breakage_strain, held fixed in
// every model (SI: `--set contact_yield_pressure=100e6`).

import "discrepancy" as d;

let small = d::small_case().data;
let level = arg("level", 2);
if type_of(level) != "i64" || level < 0 || level > 2 {
    throw `effect_signatures: level = ${level}: 0 (weak), 1 or 2 (strong)`;
}
let magnitudes = #{};
for e in effect_names() { magnitudes[e] = d::magnitudes()[e][level]; }
let youngs = arg("youngs", 600.0) * MPa;
let breakage_strain = arg("breakage_strain", 0.005);
let speeds = `${arg("speeds", "")}`;
let rows = d::signatures(out("data"), #{
    seed: arg("seed", 1), replicates: arg("replicates", 8),
    speeds: if speeds == "" { small.speeds } else { speeds.split(",").map(|v| parse_float(v)) },
    youngs: [youngs, youngs], breakage_strain: [breakage_strain, breakage_strain],
    diameter: arg("diameter", small.diameter / mm) * mm,
    primary_diameter: arg("primary_diameter", small.primary_diameter / mm) * mm,
    max_displacement: arg("max_displacement", small.max_displacement / mm) * mm,
    sample_spacing: small.sample_spacing, magnitudes: magnitudes, z: arg("z", 2.5),
    refit_evaluations: arg("refit_evaluations", 20), fixed: d::fixed_from_args()
});
// CSV cells hold no commas: lists are joined with spaces.
let joined = |parts| parts.reduce(|a, v| if a == "" { `${v}` } else { a + " " + `${v}` }, "");
let table = [];
for r in rows {
    if "error" in r {
        print(`${r.effect}: no signature: ${r.error}`);
        // Nor quotes or line breaks.
        let error = r.error;
        for c in [",", "\"", "\n"] { error.replace(c, ";"); }
        table.push([r.effect, "", "", "", "", "", "", "", "", "", "", "", error]);
        continue;
    }
    let refit = r.refit ?? #{};
    let floor = if "floor_error" in r { "not measured: " + r.floor_error } else { `q ${r.q_floor_total}` };
    let after = if "q_refit" in r {
        `; after the refit (E ${refit.youngs / MPa} MPa, ε_break ${refit.breakage_strain}) q ${r.q_refit_total}, replicates needed ${r.replicates_needed_refit} (chaos alone: ${floor})`
    } else { "" };
    print(`${r.effect} ${r.parameters}: q ${r.q_total} (${r.q}), RMS change ${r.change} N, held-out replicates needed per speed ${r.replicates_needed}${after}`);
    let parameters = [];
    for k in r.parameters.keys() { parameters.push(`${k}=${r.parameters[k]}`); }
    let youngs_mpa = if "youngs" in refit { refit.youngs / MPa } else { "" };
    table.push([r.effect, joined.call(parameters), joined.call(r.q), r.q_total, r.change,
                r.replicates_needed ?? "", joined.call(r.q_refit ?? []), r.q_refit_total ?? "",
                youngs_mpa, refit.breakage_strain ?? "", r.replicates_needed_refit ?? "", r.q_floor_total ?? "", ""]);
}
write_csv(out("signatures.csv"), ["effect", "parameters", "q_per_speed", "q", "change_N", "replicates_needed",
                                  "q_refit_per_speed", "q_refit", "youngs_refit_MPa", "breakage_strain_refit",
                                  "replicates_needed_refit", "q_floor", "error"], table);
