// Single-particle compression test of one high-fidelity (HF) agglomerate of D = 2.28 mm, the
// particle of paper 000 (Table 1): a core of 0.25 mm Poraver primaries in a shell of 0.1 mm wax
// primaries, micro-cracking bonds.
//
//   dembpm script scripts/spt_hf.rhai [--set data=../shared/data/spt_mean_2.0-2.5mm.csv]
//
// Values the papers do not give are the project's documented choices (docs/parameters.md), each
// marked "assumption" below.
//
// Writes the same files as spt.rhai (rigs::save_spt, VTK frames frame_*.vtu / frame.pvd). The
// full particle has about 2100 primaries on a four times smaller time step than LF: expect a
// quarter of an hour or more on two cores. Knobs (--set key=value; lengths in mm): diameter,
// primary_diameter, coating_primary_diameter, speed [m/s], max_displacement, frame_every,
// dt_safety, seed, data.
// A test-sized run:
//   --set diameter=0.9 --set max_displacement=0.02 --set speed=1.0

import "rigs" as rigs;

let diameter = arg("diameter", 2.28) * mm;
let primary_diameter = arg("primary_diameter", 0.25) * mm;
let coating_primary_diameter = arg("coating_primary_diameter", 0.1) * mm;
// Assumption: as in spt.rhai, a plate speed that keeps the inertia number far below 1e-3.
let speed = arg("speed", 0.1);
let max_displacement = arg("max_displacement", 0.4) * mm;
let frame_every = arg("frame_every", 0.05) * mm;
let dt_safety = arg("dt_safety", 0.1);
let seed = arg("seed", 1);
let data = arg("data", "");

// Paper 000, Table 1: E = 861 MPa (Poraver) and 2441 MPa (wax), particles and bonds alike.
// Assumptions: densities 400 kg/m³ (porous Poraver) and 980 kg/m³ (wax), Poisson ratios 0.2 and
// 0.35.
let poraver = material("poraver", #{ density: 400.0, youngs: 861.0 * MPa, poisson: 0.2 });
let wax = material("wax", #{ density: 980.0, youngs: 2441.0 * MPa, poisson: 0.35 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });

// Paper 000, Table 1: breakage strain 0.0050 (Poraver–Poraver) and 0.0026 (wax–wax and
// wax–Poraver). Assumptions: yield stress 95 % of the stress a bond carries at its breakage
// strain (E·ε_break), ten times that in compression and a hundred times in shear; weakening
// factor 0.5.
let core_yield = 0.95 * 861.0 * MPa * 0.0050;
let core_bond = bond_model("microcracking", #{ youngs: 861.0 * MPa, poisson: 0.2, yield_stress: core_yield,
                                               compression_ratio: 10.0, shear_yield_stress: 100.0 * core_yield,
                                               weakening: 0.5, breakage_strain: 0.0050 });
let coating_yield = 0.95 * 2441.0 * MPa * 0.0026;
let coating_bond = bond_model("microcracking", #{ youngs: 2441.0 * MPa, poisson: 0.35,
                                                  yield_stress: coating_yield, compression_ratio: 10.0,
                                                  shear_yield_stress: 100.0 * coating_yield,
                                                  weakening: 0.5, breakage_strain: 0.0026 });

// Paper 000, Table 1: sliding friction wax–wax 0.5273, wax–steel 0.8306, wax–Poraver 0.9000.
// Assumptions: restitution 0.5 for every pair; sliding friction Poraver–Poraver 0.9 and
// Poraver–steel 0.8 (as for LF; the coating keeps the core away from the plates anyway).
let s = scene(#{ seed: seed });
s.interaction(wax, wax, #{ restitution: 0.5, sliding_friction: 0.5273 });
s.interaction(wax, steel, #{ restitution: 0.5, sliding_friction: 0.8306 });
s.interaction(wax, poraver, #{ restitution: 0.5, sliding_friction: 0.9000 });
s.interaction(poraver, poraver, #{ restitution: 0.5, sliding_friction: 0.9 });
s.interaction(poraver, steel, #{ restitution: 0.5, sliding_friction: 0.8 });

// Assumption: bond diameter 0.8 times the smaller primary diameter of the pair.
let agg = agglomerate_hf(#{ diameter: diameter, primary_diameter: primary_diameter,
                            coating_primary_diameter: coating_primary_diameter,
                            material: poraver, bond: core_bond, coating_material: wax,
                            coating_bond: coating_bond, bond_diameter_ratio: 0.8, seed: seed });
print(`HF agglomerate: ${agg.particle_count} primaries, ${agg.bond_count} bonds`);

let r = rigs::spt(#{ agglomerate: agg, plate_material: steel, scene: s, speed: speed,
                     max_displacement: max_displacement, dt_safety: dt_safety, seed: seed,
                     vtk: out("frame"), vtk_every: frame_every });
print(`breakage force ${r.breakage_force} N at ${r.breakage_displacement / mm} mm; ` +
      `${r.bonds_broken} bonds broken, ${r.microcracks} micro-cracks; ${r.steps} steps of ${r.dt} s`);

let l2 = rigs::save_spt(r, data, "Single-particle compression, HF, D = 2.28 mm");
if l2 != () {
    print(`L2 distance to the measured curve: ${l2} N`);
}
