// Whether a contact yield pressure ends the late blow-ups of deep single-particle tests, and what
// it does to the curve (docs/discrepancy.md, "What the blow-ups are"): the LF test of the
// discrepancy workflow's 0.4 mm design run with plain Hertz contacts, with Hertz at E·(1 + 10⁻⁴)
// (what chaos alone changes), and at each yield pressure (lf::parameters' contact_yield_pressure,
// Thornton's elastic–perfectly-plastic contact), on the same agglomerates.
//
//   dembpm script scripts/contact_yield.rhai --out OUT [--set yield_pressures=150,60,20]
//
// Writes OUT/contact_yield.csv, one row per contact model: runs and failures, and the RMS change
// of the group means (one group per E and speed, specimens whose run failed under either model
// left out) against plain Hertz up to a quarter, half, three quarters and all of the travel; and
// OUT/groups.csv, one row per model and group: failures and the mean force at those travels. A
// test stopped by the force drop keeps its last force.
//
// Knobs: replicates (agglomerate seeds 1..replicates per group: 10), yield_pressures [MPa] (comma
// separated: 150,60,20), youngs [MPa] (400,600), speeds [m/s] (0.4,1.6), breakage_strain (0.005),
// diameter (0.8), primary_diameter (0.2), max_displacement (0.4) [mm], sample_spacing [µm] (2),
// dt_safety (0.1).

import "lf" as lf;
import "rigs" as rigs;

let numbers = |name, fallback| `${arg(name, fallback)}`.split(",").map(|v| parse_float(v));
let replicates = arg("replicates", 10);
if type_of(replicates) != "i64" || replicates < 1 {
    throw `contact_yield: replicates = ${replicates}: a positive integer`;
}
let rig = lf::rig_from_args(#{ diameter: 0.8, primary_diameter: 0.2, max_displacement: 0.4,
                               sample_spacing: 2.0, dt_safety: 0.1 });
let youngs = numbers.call("youngs", "400,600");
let speeds = numbers.call("speeds", "0.4,1.6");
let models = [#{ name: "hertz", yield_pressure: 0.0, stiffer: 1.0 },
              #{ name: "hertz_chaos", yield_pressure: 0.0, stiffer: 1.0001 }];
for p_y in numbers.call("yield_pressures", "150,60,20") {
    let label = if p_y == p_y.floor() { `${p_y.to_int()}` } else { `${p_y}` };
    models.push(#{ name: `yield_${label}MPa`, yield_pressure: p_y * MPa, stiffer: 1.0 });
}

// Every model's runs as one batch, group by group (E, then speed), seeds in order.
let runs = [];
for m in models {
    for e in youngs {
        for v in speeds {
            for seed in 1..=replicates {
                let p = lf::parameters();
                p.youngs = e * MPa * m.stiffer;
                p.breakage_strain = arg("breakage_strain", 0.005);
                p.contact_yield_pressure = m.yield_pressure;
                let r = rig;
                r.speed = v;
                r.seed = seed;
                runs.push(lf::spt_options(p, r));
            }
        }
    }
}
let results = rigs::spt_batch(runs);

let steps = 200;
let grid = [];
for i in 0..=steps { grid.push(rig.max_displacement * i.to_float() / steps.to_float()); }
let quarters = [steps / 4, steps / 2, 3 * steps / 4, steps];
let groups = youngs.len() * speeds.len();
let per_model = groups * replicates;
// Force on the grid per run, () where the run failed.
let forces = results.map(|r| if "error" in r { () } else { r.curve.resample(grid).y });

let table = [];
let group_table = [];
for k in 0..models.len() {
    let failed = 0;
    for n in 0..per_model {
        if forces[k * per_model + n] == () {
            failed += 1;
            print(`${models[k].name}, run ${n}: ${results[k * per_model + n].error}`);
        }
    }
    let change = [];
    for q in quarters {
        let sum = 0.0;
        let count = 0;
        for g in 0..groups {
            for i in 0..=q {
                let mean = 0.0;
                let kept = 0;
                for s in 0..replicates {
                    let a = forces[k * per_model + g * replicates + s];
                    let b = forces[g * replicates + s];
                    if a != () && b != () {
                        mean += a[i] - b[i];
                        kept += 1;
                    }
                }
                if kept > 0 {
                    sum += (mean / kept.to_float()) ** 2;
                    count += 1;
                }
            }
        }
        change.push(if count > 0 { (sum / count.to_float()).sqrt() } else { "" });
    }
    print(`${models[k].name}: ${failed} of ${per_model} failed; RMS change of the group means up to 1/4, 1/2, 3/4, all of the travel: ${change} N`);
    table.push([models[k].name, models[k].yield_pressure / MPa, per_model, failed] + change);
    for g in 0..groups {
        let kept = forces.extract(k * per_model + g * replicates, replicates).filter(|f| f != ());
        let mean = [];
        for q in quarters {
            let sum = kept.reduce(|a, f| a + f[q], 0.0);
            mean.push(if kept.len() > 0 { sum / kept.len().to_float() } else { "" });
        }
        let e = youngs[g / speeds.len()];
        let v = speeds[g % speeds.len()];
        group_table.push([models[k].name, e, v, replicates, replicates - kept.len()] + mean);
    }
}
write_csv(out("contact_yield.csv"), ["model", "yield_pressure_MPa", "runs", "failed", "change_quarter_N",
                                     "change_half_N", "change_three_quarters_N", "change_all_N"], table);
write_csv(out("groups.csv"), ["model", "youngs_MPa", "speed_m_s", "runs", "failed", "force_quarter_N",
                              "force_half_N", "force_three_quarters_N", "force_all_N"], group_table);
