// Multi-particle compression test of a bed of coated agglomerates in a steel cylinder: placed at
// random, poured and settled under gravity, compressed by a punch (rigs.md "MPT"). The particle
// model is the calibrated LF model (lf::calibrated(), docs/parameters.md) or, with
// `--set model=hf`, the calibrated HF model (hf::calibrated()).
//
//   dembpm script scripts/mpt.rhai                      the reduced bed (twenty 1 mm agglomerates)
//   dembpm script scripts/mpt.rhai --set count=2306     the papers' bed (a GPU job)
//   dembpm script scripts/mpt.rhai --set count=1300     the papers' reduced comparison bed
//
// The papers' counts (2306, 1300) select the papers' bed: a library of agglomerates of the
// 2.0–2.5 mm fraction (five diameter bins, two seeds each: rigs::agglomerate_library) in a 30 mm
// cylinder (an assumption: the papers do not give it). Any other count makes a bed of copies of
// one agglomerate of `diameter`. Stress is punch force over the cylinder's cross-section and strain
// punch travel over the settled bed height, so beds of 1300 and 2306 are compared as the papers
// compared them, normalised for their different heights (docs/parameters.md, "The multi-particle
// test").
//
// Writes into the output folder (rigs::save_mpt): mpt_curve.csv (strain, stress_Pa),
// mpt_forces.csv and mpt_bottom.csv (punch and bottom-plate force), mpt_bonds.csv (broken bonds),
// mpt_inertia.csv, mpt_curve.png and .svg, VTK frames frame_*.vtu with the series frame.pvd, and
// manifest.json. The settled bed is kept in bed.ckpt: a later run with the same bed settings (any
// speed, strain or density_scale) compresses it again without settling. The compression is
// checkpointed in mpt.ckpt (every 600 s of wall time, or as `--checkpoint-every SECONDS` says):
// run again with the same settings and output folder, a killed run goes on where its last
// checkpoint stood; `--set fresh=true` starts over (and settles again).
//
// Knobs (--set key=value; lengths in mm): model (lf, hf), count, diameter, min_diameter,
// max_diameter, bins, per_bin, primary_diameter, cylinder_diameter, speed [m/s], max_strain,
// settle_time [s], settle_energy [J per agglomerate], settle_density_scale, frame_every (strain), dt_safety,
// density_scale, seed, fresh. A test-sized run:
//   --set count=3 --set diameter=0.8 --set cylinder_diameter=3.0 --set max_strain=0.02
//   --set settle_time=0.001

import "rigs" as rigs;
import "lf" as lf;
import "hf" as hf;

let model = arg("model", "lf");
if !["lf", "hf"].contains(model) { throw `mpt: model must be lf or hf, got ${model}`; }
let count = arg("count", 20);
let papers_bed = count == 2306 || count == 1300;
let diameter = arg("diameter", 1.0) * mm;
let primary_diameter = arg("primary_diameter", 0.25) * mm;
// Assumption: the papers do not give the cylinder; 30 mm for their bed, four agglomerate
// diameters across for the reduced one.
let cylinder_diameter = arg("cylinder_diameter", if papers_bed { 30.0 } else { 4.0 }) * mm;
// The rig's 0.05 m/s for the papers' bed. Assumption: 0.02 m/s for the reduced one, whose bed is
// twenty times lower: at 0.05 m/s its strain rate puts the inertia number above 1e-3.
let speed = arg("speed", if papers_bed { 0.05 } else { 0.02 });
let max_strain = arg("max_strain", if papers_bed { 0.2 } else { 0.1 });
// Settling ends when, past the peak of the pour, the kinetic energy stays below settle_energy per
// agglomerate (assumption: 1e-10 J, a 1 mm agglomerate at about 4 cm/s) for as long as a primary
// takes to fall through its radius, and at the latest after settle_time of simulated time. Assumption: density scaling × 100 while the bed settles, ten
// times fewer steps for the same fall; the weight it multiplies (some 1e-2 N under a column of
// ten 1 mm agglomerates) stays far below the newtons that break bonds.
let settle_time = arg("settle_time", 0.1);
let settle_energy = arg("settle_energy", 1.0e-10);
let settle_density_scale = arg("settle_density_scale", 100.0);
let frame_every = arg("frame_every", 0.02);
let dt_safety = arg("dt_safety", 0.1);
let seed = arg("seed", 1);
// 1: none. Above 1 the masses of the settled bed are scaled (docs/scripting.md, run_mpt): fewer,
// longer steps, quasi-static while the inertia number stays below 1e-3.
let density_scale = arg("density_scale", 1.0);
let checkpoint = out("mpt.ckpt");
let bed = out("bed.ckpt");
if arg("fresh", false) {
    for f in [checkpoint, bed] { if file_exists(f) { remove_file(f); } }
}

let parameters = if model == "hf" { hf::calibrated() } else { lf::calibrated() };
let rig = lf::rig();
rig.primary_diameter = primary_diameter;
// The agglomerate of diameter d and seed k, with the scene and plate material of its test.
let make = |d, k| {
    let r = rig;
    r.diameter = d;
    r.seed = k;
    if model == "hf" { hf::spt_options(parameters, r) } else { lf::spt_options(parameters, r) }
};
let test = make.call(diameter, seed);
let library = if papers_bed {
    let lib = rigs::agglomerate_library(|d, k| make.call(d, k).agglomerate,
        #{ min_diameter: arg("min_diameter", 2.0) * mm, max_diameter: arg("max_diameter", 2.5) * mm,
           bins: arg("bins", 5), per_bin: arg("per_bin", 2), seed: seed });
    let primaries = lib.reduce(|n, a| n + a.particle_count, 0);
    print(`${count} ${model} agglomerates drawn from a library of ${lib.len()} (2.0-2.5 mm, ` +
          `${primaries / lib.len()} primaries each on average): the papers' bed, a GPU job ` +
          `(docs/benchmarks.md gives its cost on this CPU)`);
    lib
} else {
    let a = test.agglomerate;
    print(`${count} ${model} agglomerates of ${a.particle_count} primaries and ${a.bond_count} bonds`);
    if count == 20 && diameter == 1.0 * mm && model == "lf" {
        print("the default reduced bed: about 10 minutes on two cores (the papers' bed: --set count=2306)");
    }
    a
};

let r = rigs::mpt(#{ agglomerate: library, wall_material: test.plate_material, scene: test.scene,
                     count: count, cylinder_diameter: cylinder_diameter, speed: speed,
                     max_strain: max_strain, settle_time: settle_time, settle_energy: settle_energy,
                     settle_density_scale: settle_density_scale,
                     dt_safety: dt_safety, seed: seed, density_scale: density_scale,
                     vtk: out("frame"), vtk_every: frame_every, checkpoint: checkpoint, bed: bed });
print(`bed height ${r.bed_height / mm} mm (settled in ${r.settle_time} s); final stress ` +
      `${r.curve.y[r.curve.len - 1] / kPa} kPa; ${r.steps} steps of ${r.dt} s`);
rigs::save_mpt(r, `Multi-particle compression, ${count} ${model} agglomerates`);
