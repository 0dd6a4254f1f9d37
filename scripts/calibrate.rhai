// Calibration of the low-fidelity (LF) particle against the averaged single-particle curve of the
// 2.0–2.5 mm fraction, as paper 001 calibrates it: the parameters the sensitivity study found
// sensitive (by default Young's modulus of primaries and bonds and the bond breakage strain) are
// fitted by minimising ‖F_measured − F_simulated‖₂ at matched displacements: a particle swarm over
// the bounds, then a Nelder–Mead refinement from its best point, restarted where it stalls
// (refine::fit); every other parameter keeps its assumed value (lf::parameters(),
// docs/parameters.md). `--set model=hf` calibrates the high-fidelity particle of paper 000 instead
// (hf::parameters(); by default the scales of its moduli and of its breakage strains, which keep
// the paper's ratios between Poraver and wax).
//
//   dembpm script scripts/calibrate.rhai [--set data=../shared/data/spt_mean_2.0-2.5mm.csv] [--set model=hf]
//
// Writes into the output folder: fitted.json (the fitted and fixed parameters, the objective, the
// paper's values, where the fit deviates, the evaluations and stages of the fit, simulations per
// second), convergence.csv / .png / .svg (best objective after each objective call, against the
// evaluations), fit.png / .svg (measured, calibrated and paper-parameter curves), fit_curve.csv,
// fit_checkpoint.json, and manifest.json. Rerunning with the same --out resumes from the
// checkpoint without repeating a finished test (`--set fresh=true` starts again).
//
// Cost (2 CPU cores): the default, a swarm of 8 particles × 5 iterations of the 2.28 mm LF test at
// 0.5 m/s and the refinement, is at most 100 tests plus 2 for the fit plot, about 12 CPU-seconds
// each (stiff members more): up to some 11 minutes on two free cores. The papers' swarm size, e.g.
// --set particles=20 --set iterations=40 --set max_evaluations=900 --set speed=0.05
// --set sample_spacing=1 (at the rig's quasi-static speed), is some 900 tests of about two
// CPU-minutes each: a GPU, or 15 hours on two cores.
//
// Knobs (--set key=value):
//   data                 measured curve (displacement_m, force_N), relative to the current folder
//   model                lf (default) or hf
//   parameters           the fitted parameters, comma-separated names of lf::parameters() (or
//                        hf::parameters())
//   <name>_min, <name>_max   bounds of a fitted parameter (SI; defaults below)
//   <name>               the value of an assumed parameter (SI), e.g. --set yield_fraction=0.9
//   particles, iterations, seed, inertia, cognitive, social     the first swarm
//   max_evaluations      the tests the whole fit may run (100); particles × iterations alone: no
//                        refinement
//   x_tol, restarts, target     the refinement (refine::fit: 1e-4 of each range, 4, 0 N)
//   points               displacements at which the curves are compared (81: every 5 µm)
//   diameter, primary_diameter, max_displacement [mm], speed [m/s], sample_spacing [µm],
//   dt_safety, stop_fraction, agglomerate_seed     the test (lf::rig_from_args)
//   fresh                true: ignore an existing checkpoint
// A test-sized run: --set diameter=0.8 --set max_displacement=0.05 --set particles=3
//                   --set iterations=2 --set max_evaluations=10
// The HF test is some 18 times dearer than LF (4.4 times the primaries on a four times smaller
// step).

import "lf" as lf;
import "hf" as hf;
import "refine" as refine;
import "objective" as objective;
import "curves" as curves;

// Assumption: 0.5 m/s keeps the inertia number near 6e-4 on the 2.28 mm particle, below the
// quasi-static limit 1e-3, at a tenth of the cost of the rig's 0.05 m/s; sampling every 2 µm still
// resolves the measured curve (5 µm spacing).
let rig = lf::rig_from_args(#{ speed: 0.5, sample_spacing: 2.0 });
let data = arg("data", "../shared/data/spt_mean_2.0-2.5mm.csv");
if !file_exists(data) {
    throw `calibrate: the measured curve ${data} does not exist (paths are relative to the current folder); give it with --set data=PATH`;
}
let measured = read_curve(data);
let points = arg("points", 81);

// Search ranges: a decade around the papers' values for moduli and strains, the physical range
// for fractions and coefficients.
let default_bounds = #{
    youngs: [100.0e6, 2000.0e6], breakage_strain: [0.001, 0.01], yield_fraction: [0.5, 0.99],
    youngs_scale: [0.1, 3.0], breakage_strain_scale: [0.3, 5.0],
    weakening: [0.1, 0.9], friction_particles: [0.1, 1.0], friction_plate: [0.1, 1.0],
    bond_diameter_ratio: [0.3, 1.0], density: [100.0, 1000.0], restitution: [0.1, 1.0]
};
let model = arg("model", "lf");
if !["lf", "hf"].contains(model) { throw `calibrate: model must be lf or hf, got ${model}`; }
let fixed = if model == "hf" { hf::parameters_from_args() } else { lf::parameters_from_args() };
// The papers' calibrated values of the default fitted parameters: paper 001 Table 2 for LF, paper
// 000 Table 1 (scales 1) for HF.
let paper = if model == "hf" { #{ youngs_scale: 1.0, breakage_strain_scale: 1.0 } }
            else { #{ youngs: 502.0e6, breakage_strain: 0.0033 } };
let paper_table = if model == "hf" { "paper 000 Table 1" } else { "paper 001 Table 2" };
let paper_key = if model == "hf" { "paper_000_table_1" } else { "paper_001_table_2" };
let names = arg("parameters", if model == "hf" { "youngs_scale,breakage_strain_scale" }
                              else { "youngs,breakage_strain" }).split(",");
let bounds = names.map(|n| {
    if !(n in fixed) { throw `calibrate: ${n} is not a parameter of the ${model} model (${fixed.keys()})`; }
    let b = default_bounds[n] ?? [fixed[n] / 10.0, fixed[n] * 10.0];
    [arg(`${n}_min`, b[0]), arg(`${n}_max`, b[1])]
});

fn with_values(fixed, names, x) {
    let p = fixed;
    for k in 0..names.len() { p[names[k]] = x[k]; }
    p
}

// A failed simulation is handed to the fit as such (its result map with `error`); the fit scores it
// ten times the distance of a test that carries no force at all, worse than any real curve, yet
// finite so the fit goes on, and lists it under `failures`.
let flat = curve([measured.x[0], measured.x[measured.len - 1]], [0.0, 0.0]);
let penalty = 10.0 * objective::l2(measured, flat, points);
let score = |r| if "error" in r { penalty } else { objective::l2(measured, r.curve, points) };

fn batch(model, sets, rig) {
    if model == "hf" { hf::spt_batch(sets, rig) } else { lf::spt_batch(sets, rig) }
}

let objective_fn = |swarm| {
    let results = batch(model, swarm.map(|x| with_values(fixed, names, x)), rig);
    results.map(|r| if "error" in r { r } else { score.call(r) })
};

let checkpoint = out("fit_checkpoint.json");
if arg("fresh", false) { remove_file(checkpoint); }
let clock = timestamp();
let best = refine::fit(objective_fn, #{
    bounds: bounds, particles: arg("particles", 8), iterations: arg("iterations", 5),
    seed: arg("seed", 1), inertia: arg("inertia", 0.72), cognitive: arg("cognitive", 1.49),
    social: arg("social", 1.49), max_evaluations: arg("max_evaluations", 100),
    x_tol: arg("x_tol", 1.0e-4), restarts: arg("restarts", 4), target: arg("target", 0.0),
    checkpoint: checkpoint, failed: "penalty", penalty: penalty });
let wall = clock.elapsed;
refine::save_history(best, out("convergence"), `${model} calibration: best objective against the tests run`);

// Simulations per second while the fit ran: all tests over the time spent in the objective (calls
// resumed from a checkpoint count with the time they took then).
let per_second = best.evaluations.to_float() / best.seconds;

// The calibrated and the paper's parameters, one batch: the fit plot and where the fit deviates.
let fitted = with_values(fixed, names, best.x);
let both = batch(model, [fitted, with_values(fixed, paper.keys(), paper.values())], rig);
let r = both[0];
if "error" in r { throw `calibrate: the test at the fitted parameters failed: ${r.error}`; }
r.curve.save_csv(out("fit_curve.csv"));
// The paper's parameters may not survive the whole test (HF squeezes wax primaries out after the
// break): the plot then shows the two curves there are, and the report says why.
let shown = [measured, r.curve];
let labels = ["measured (mean 2.0-2.5 mm)", "calibrated"];
if !("error" in both[1]) {
    shown.push(both[1].curve);
    labels.push(paper_table);
}
curves::force_displacement_plot(out("fit"), shown, labels, `${model} single-particle test: measured vs calibrated`);

let windows = [[0.0, 0.1 * mm], [0.1 * mm, 0.2 * mm], [0.2 * mm, 0.3 * mm], [0.3 * mm, 0.4 * mm]];
let peak = measured.peak();
let assumed = fixed;
for n in names { assumed.remove(n); }
let report = #{
    model: model, fitted: #{}, bounds: #{}, fixed: assumed, paper: paper_table,
    objective: best.f, objective_rerun: score.call(r), objective_paper_parameters: score.call(both[1]),
    objective_definition: `l2 of the force difference at ${points} displacements over the measured curve [N]`,
    rms_by_window_N: objective::rms_windows(measured, r.curve, windows, 21), windows_m: windows,
    breakage_force_N: r.breakage_force, breakage_displacement_m: r.breakage_displacement,
    breakage_force_error: (r.breakage_force - peak.y) / peak.y,
    breakage_displacement_error: (r.breakage_displacement - peak.x) / peak.x,
    inertia_number: r.inertia_number, evaluations: best.evaluations, stop: best.stop,
    stages: best.stages, failures: best.failures, simulations_per_s: per_second, wall_s: wall, rig: rig
};
report[paper_key] = paper;
if "error" in both[1] { report.paper_parameters_error = both[1].error; }
for k in 0..names.len() {
    report.fitted[names[k]] = best.x[k];
    report.bounds[names[k]] = bounds[k];
}
write_json(out("fitted.json"), report);
for key in ["fitted", "objective", "evaluations", "objective_rerun", "objective_paper_parameters", "simulations_per_s",
            "breakage_force_error", "breakage_displacement_error", "rms_by_window_N"] {
    record(key, report[key]);
}
print(`fitted ${report.fitted} (${paper_table}: ${paper})`);
print(`objective ${best.f} N (re-run ${report.objective_rerun} N; paper's values ${report.objective_paper_parameters} N)`);
print(`breakage ${r.breakage_force} N at ${r.breakage_displacement / mm} mm (measured ${peak.y} N at ${peak.x / mm} mm)`);
print(`rms by window [N]: ${report.rms_by_window_N}`);
for s in best.stages {
    print(`${s.kind}: ${s.evaluations} tests, objective ${s.f_start} -> ${s.f} N`);
}
print(`${best.evaluations} simulations (${best.stop}), ${per_second} per second of objective time`);
