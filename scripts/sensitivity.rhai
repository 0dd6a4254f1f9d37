// Sensitivity of the low-fidelity (LF) particle's single-particle test to its free parameters,
// as the source papers screen theirs before calibrating: each parameter alone ×10 and ÷10 around
// the assumed values (lf::parameters(), docs/parameters.md), ranked by the largest relative change
// of the breakage force or the breakage displacement; optionally Morris elementary effects over a
// box around the same values.
//
//   dembpm script scripts/sensitivity.rhai [--set morris=4]
//
// Writes into the output folder: sensitivity.csv (the ranking: rank, parameter, score, the varied
// values, the relative changes of each measure up and down), sensitivity.png / .svg (bar plot),
// oat_runs.csv (every run; a rerun with the same --out resumes from it), with `morris` > 0 also
// morris.csv, morris.png / .svg and morris_runs.csv, and manifest.json (the ranking).
//
// Cost (2 CPU cores): the default, 9 parameters, is 19 tests of the 2.28 mm particle at 0.5 m/s
// in one batch, 12 CPU-seconds each on average (×10 on Young's modulus or ÷10 on the density
// shortens the time step and costs about three times more): 3 minutes were measured. Morris adds
// morris × (parameters + 1) tests.
//
// Knobs (--set key=value):
//   parameters      comma-separated names of lf::parameters() to vary
//   factor          the variation (10)
//   <name>          the value of a parameter (SI), e.g. --set youngs=600e6
//   morris          Morris trajectories (0: none); morris_levels (4), morris_factor (the box is
//                   [value / f, value × f] on a log scale, 2), seed
//   diameter, primary_diameter, max_displacement [mm], speed [m/s], sample_spacing [µm],
//   dt_safety, stop_fraction, agglomerate_seed     the test (lf::rig_from_args)
//   batch           tests per batch (0: all at once)
// A test-sized run: --set diameter=0.8 --set max_displacement=0.05 --set parameters=youngs,density

import "lf" as lf;
import "sensitivity" as sensitivity;

// Assumption: 0.5 m/s, as in calibrate.rhai (inertia number near 6e-4 on the 2.28 mm particle).
let rig = lf::rig_from_args(#{ speed: 0.5, sample_spacing: 2.0 });
let base = lf::parameters_from_args();
let names = arg("parameters",
    "youngs,breakage_strain,yield_fraction,weakening,friction_particles,friction_plate,bond_diameter_ratio,density,restitution").split(",");
let factor = arg("factor", 10.0);

// Values the model accepts: the weakening factor and the restitution cannot exceed 1 (nor the
// restitution fall below 0.1, the range the damping map covers), and a bond cannot be thicker than
// the smaller primary it joins.
let valid = #{ weakening: [0.0, 1.0], restitution: [0.1, 1.0], bond_diameter_ratio: [0.0, 1.0] };
let runner = |batch| lf::spt_batch(batch, rig);

let clock = timestamp();
// All tests in one batch by default: every core busy until the slowest test ends.
let batch = arg("batch", 0);
let batch = if batch > 0 { batch } else { () };
let oat = sensitivity::one_at_a_time(base, names, runner, #{
    factor: factor, bounds: valid, file: out("oat_runs.csv"), table: out("sensitivity.csv"),
    plot: out("sensitivity"), batch: batch });
let oat_wall = clock.elapsed;
record("ranking", oat.ranking.map(|e| #{ parameter: e.parameter, score: e.score, effects: e.effects }));
record("oat_runs", oat.runs.len());
let shown = if factor == factor.floor() { factor.to_int() } else { factor };
print(`one-at-a-time x${shown} and /${shown}: ${oat.runs.len()} tests in ${oat_wall} s ` +
      `(${oat.runs.len().to_float() / oat_wall} per second)`);
for e in oat.ranking {
    print(`${e.rank}. ${e.parameter}: largest relative change ${e.score} ${e.effects}`);
}

let trajectories = arg("morris", 0);
if trajectories > 0 {
    let f = arg("morris_factor", 2.0);
    let ranges = #{};
    for n in names {
        let lo = base[n] / f;
        let hi = base[n] * f;
        if n in valid { lo = lo.max(valid[n][0]); hi = hi.min(valid[n][1]); }
        ranges[n] = [lo, hi];
    }
    let m = sensitivity::morris(ranges, runner, #{
        trajectories: trajectories, levels: arg("morris_levels", 4), seed: arg("seed", 1),
        log: names, base: base, file: out("morris_runs.csv"), table: out("morris.csv"),
        plot: out("morris"), batch: batch });
    record("morris_ranking", m.ranking.map(|e| #{ parameter: e.parameter, score: e.score,
                                                   mu_star: e.mu_star, sigma: e.sigma }));
    for e in m.ranking {
        print(`Morris ${e.rank}. ${e.parameter}: mu*/mean ${e.score}, mu* ${e.mu_star}, sigma ${e.sigma}`);
    }
}
