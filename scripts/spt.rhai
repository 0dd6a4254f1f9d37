// Single-particle compression test of one low-fidelity (LF) agglomerate of D = 2.28 mm, the
// particle of paper 001 (Table 2): Poraver primaries of 0.25 mm, E = 502 MPa for particles and
// bonds, bond breakage strain 0.0033, micro-cracking bond model.
//
//   dembpm script scripts/spt.rhai [--set data=../shared/data/spt_mean_2.0-2.5mm.csv]
//
// Writes into the output folder (rigs::save_spt): spt_curve.csv (displacement_m, force_N),
// spt_bonds.csv (displacement_m, intact_bonds), spt_curve.png and .svg (against the measured curve
// when `data` is given), VTK frames frame_*.vtu with the series frame.pvd, and manifest.json with
// the results.
//
// Values the papers do not give are the project's documented choices (docs/parameters.md), each
// marked "assumption" below.
//
// Knobs (--set key=value; lengths in mm): diameter, primary_diameter, speed [m/s],
// max_displacement, frame_every, dt_safety, seed, data. A test-sized run:
//   --set diameter=0.8 --set max_displacement=0.05 --set speed=1.0

import "rigs" as rigs;

let diameter = arg("diameter", 2.28) * mm;
let primary_diameter = arg("primary_diameter", 0.25) * mm;
// Assumption: 0.1 m/s keeps the inertia number near 1e-4, well inside the quasi-static range
// (the rig warns above 1e-3), and halves the run time of the documented 0.05 m/s; the papers'
// machine was far slower, which the model cannot afford and, quasi-static, does not need.
let speed = arg("speed", 0.1);
let max_displacement = arg("max_displacement", 0.4) * mm;
let frame_every = arg("frame_every", 0.05) * mm;
let dt_safety = arg("dt_safety", 0.1);
let seed = arg("seed", 1);
let data = arg("data", "");

// Paper 001, Table 2: E = 502 MPa. Assumptions: density of the porous primaries 400 kg/m³,
// Poisson ratio 0.2.
let poraver = material("poraver", #{ density: 400.0, youngs: 502.0 * MPa, poisson: 0.2 });
// Assumption: structural steel plates (physics.md §7).
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });

// Paper 001, Table 2: E = 502 MPa, breakage strain 0.0033. Assumptions: Poisson ratio 0.2; yield
// stress 95 % of the stress a bond carries at its breakage strain (E·ε_break ≈ 1.66 MPa), so
// micro-cracks show as small drops shortly before the bonds break; ten times that in compression
// and a hundred times in shear (cracking in tension only); weakening factor 0.5.
let yield_stress = 0.95 * 502.0 * MPa * 0.0033;
let bond = bond_model("microcracking", #{ youngs: 502.0 * MPa, poisson: 0.2, yield_stress: yield_stress,
                                          compression_ratio: 10.0, shear_yield_stress: 100.0 * yield_stress,
                                          weakening: 0.5, breakage_strain: 0.0033 });

// Assumptions: restitution 0.5; sliding friction 0.9 between primaries and 0.8 against steel; no
// rolling friction.
let s = scene(#{ seed: seed });
s.interaction(poraver, poraver, #{ restitution: 0.5, sliding_friction: 0.9 });
s.interaction(poraver, steel, #{ restitution: 0.5, sliding_friction: 0.8 });

// Assumption: bond diameter 0.8 primary diameters, which puts the breakage force near the
// papers' 13 N with the papers' E and ε_break.
let agg = agglomerate_lf(#{ diameter: diameter, primary_diameter: primary_diameter, material: poraver,
                            bond: bond, bond_diameter_ratio: 0.8, seed: seed });
print(`LF agglomerate: ${agg.particle_count} primaries, ${agg.bond_count} bonds`);

let r = rigs::spt(#{ agglomerate: agg, plate_material: steel, scene: s, speed: speed,
                     max_displacement: max_displacement, dt_safety: dt_safety, seed: seed,
                     vtk: out("frame"), vtk_every: frame_every });
print(`breakage force ${r.breakage_force} N at ${r.breakage_displacement / mm} mm; ` +
      `${r.bonds_broken} bonds broken, ${r.microcracks} micro-cracks; ${r.steps} steps of ${r.dt} s`);

let l2 = rigs::save_spt(r, data, "Single-particle compression, LF, D = 2.28 mm");
if l2 != () {
    print(`L2 distance to the measured curve: ${l2} N`);
}
