// Multi-particle compression test of a small bed of low-fidelity (LF) agglomerates in a steel
// cylinder: placed at random, settled under gravity, compressed by a punch (rigs.md "MPT"). The
// particle model and its assumptions are those of spt.rhai (paper 001, Table 2, and the project's
// documented choices, docs/parameters.md); the papers' full bed (2306 agglomerates of
// 2.0–2.5 mm) is far beyond two CPU cores, so the defaults here are a bed of ten 1 mm agglomerates.
//
//   dembpm script scripts/mpt.rhai [--set count=20]
//
// Writes into the output folder (rigs::save_mpt): mpt_curve.csv (strain, stress_Pa),
// mpt_forces.csv and mpt_bottom.csv (punch and bottom-plate force), mpt_bonds.csv (broken bonds),
// mpt_curve.png and .svg, VTK frames frame_*.vtu with the series frame.pvd, and manifest.json.
// The compression is checkpointed in mpt.ckpt (every 600 s of wall time, or as
// `--checkpoint-every SECONDS` says): run again with the same settings and output folder, a
// killed run goes on where its last checkpoint stood; `--set fresh=true` starts over.
//
// Knobs (--set key=value; lengths in mm): count, diameter, primary_diameter, cylinder_diameter,
// speed [m/s], max_strain, settle_time [s], frame_every (strain), dt_safety, density_scale,
// seed, fresh. A
// test-sized run:
//   --set count=3 --set diameter=0.8 --set cylinder_diameter=3.0 --set max_strain=0.02
//   --set settle_time=0.001

import "rigs" as rigs;

let count = arg("count", 10);
let diameter = arg("diameter", 1.0) * mm;
let primary_diameter = arg("primary_diameter", 0.25) * mm;
// Assumption: the papers do not give the cylinder; four agglomerate diameters across.
let cylinder_diameter = arg("cylinder_diameter", 4.0) * mm;
// Assumption: a punch slow enough that the small bed does not bounce off it.
let speed = arg("speed", 0.05);
let max_strain = arg("max_strain", 0.1);
// Assumption: settle for the full 10 ms, long enough for the few layers of a small bed to land.
// The rig's energy criterion is switched off (settle_energy 0): the bed starts at rest, so the
// kinetic energy is below any threshold before the agglomerates have even begun to fall.
let settle_time = arg("settle_time", 0.01);
let frame_every = arg("frame_every", 0.02);
let dt_safety = arg("dt_safety", 0.1);
let seed = arg("seed", 1);
// 1: none. Above 1 the masses of the settled bed are scaled (docs/scripting.md, run_mpt): fewer,
// longer steps, quasi-static while the inertia number stays below 1e-3.
let density_scale = arg("density_scale", 1.0);
let checkpoint = out("mpt.ckpt");
if arg("fresh", false) && file_exists(checkpoint) { remove_file(checkpoint); }

// As in spt.rhai: paper 001, Table 2 (E = 502 MPa, breakage strain 0.0033) and the assumptions
// explained there (density 400 kg/m³, ν = 0.2, yield stress 0.95·E·ε_break in tension, ten times
// that in compression, a hundred times in shear, weakening 0.5, restitution 0.5, friction
// 0.9 / 0.8, bond diameter ratio 0.8).
let poraver = material("poraver", #{ density: 400.0, youngs: 502.0 * MPa, poisson: 0.2 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
let yield_stress = 0.95 * 502.0 * MPa * 0.0033;
let bond = bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: yield_stress,
                                          compression_ratio: 10.0, shear_yield_stress: 100.0 * yield_stress,
                                          weakening: 0.5, breakage_strain: 0.0033 });
let s = scene(#{ seed: seed });
s.interaction(poraver, poraver, #{ restitution: 0.5, sliding_friction: 0.9 });
s.interaction(poraver, steel, #{ restitution: 0.5, sliding_friction: 0.8 });

let agg = agglomerate_lf(#{ diameter: diameter, primary_diameter: primary_diameter, material: poraver,
                            bond: bond, bond_diameter_ratio: 0.8, seed: seed });
print(`${count} LF agglomerates of ${agg.particle_count} primaries and ${agg.bond_count} bonds`);
if count == 10 && diameter == 1.0 * mm {
    print("the default reduced bed: about 2-3 minutes on two cores (the papers' bed, --set count=2306 " +
          "--set diameter=2.28 --set cylinder_diameter=30, is a GPU job: docs/benchmarks.md)");
}

let r = rigs::mpt(#{ agglomerate: agg, wall_material: steel, scene: s, count: count,
                     cylinder_diameter: cylinder_diameter, speed: speed, max_strain: max_strain,
                     settle_time: settle_time, settle_energy: 0.0, dt_safety: dt_safety, seed: seed,
                     density_scale: density_scale,
                     vtk: out("frame"), vtk_every: frame_every, checkpoint: checkpoint });
print(`bed height ${r.bed_height / mm} mm; final stress ${r.curve.y[r.curve.len - 1] / kPa} kPa; ` +
      `${r.steps} steps of ${r.dt} s`);
rigs::save_mpt(r, `Multi-particle compression, ${count} LF agglomerates`);
