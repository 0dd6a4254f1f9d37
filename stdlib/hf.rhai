// The high-fidelity (HF) agglomerate of paper 000 as a flat map of free parameters, and the
// single-particle tests it makes: the HF counterpart of lf.rhai, for calibration.
//
//   import "hf" as hf;
//   import "lf" as lf;
//   let p = hf::parameters();            // paper 000 Table 1 and docs/parameters.md
//   p.youngs_scale = 0.5;
//   let results = hf::spt_batch([p], lf::rig());
//
// The test (size, speed, sampling, effects) is lf::rig()'s; the coating's primary diameter is a
// parameter here. Units are SI. The two scales multiply the paper's moduli and breakage strains of
// both materials at once, so that a two-parameter fit keeps the paper's ratios between Poraver
// and wax.

import "rigs" as rigs;
import "lf" as lf;

// Paper 000, Table 1: the moduli, breakage strains and wax frictions. Everything else is this
// project's choice (docs/parameters.md, scripts/spt_hf.rhai).
fn parameters() {
    #{
        youngs_scale: 1.0,
        breakage_strain_scale: 1.0,
        core_youngs: 861.0e6,
        coating_youngs: 2441.0e6,
        core_breakage_strain: 0.0050,
        coating_breakage_strain: 0.0026,
        core_poisson: 0.2,
        coating_poisson: 0.35,
        core_density: 400.0,
        coating_density: 980.0,
        coating_primary_diameter: 0.1e-3,
        // micro-crack yield stress Y = yield_fraction · E · ε_break, per material
        yield_fraction: 0.95,
        compression_ratio: 10.0,
        shear_yield_fraction: 100.0,
        weakening: 0.5,
        friction_wax_wax: 0.5273,
        friction_wax_steel: 0.8306,
        friction_wax_poraver: 0.9,
        friction_particles: 0.9,
        friction_plate: 0.8,
        restitution: 0.5,
        bond_diameter_ratio: 0.8
    }
}

// parameters() with the scales scripts/calibrate.rhai --set model=hf fitted to the averaged curve
// of the 2.0–2.5 mm fraction (docs/parameters.md, "Calibrated"; docs/figures/calibrate_hf_fitted.json):
// what the multi-particle script uses with --set model=hf.
fn calibrated() {
    let p = parameters();
    p.youngs_scale = 0.39498;
    p.breakage_strain_scale = 0.81232;
    p
}

private fn bond(p, youngs, poisson, strain) {
    let y = p.yield_fraction * youngs * strain;
    bond_model("microcracking", #{ youngs: youngs, poisson: poisson, yield_stress: y,
                                   compression_ratio: p.compression_ratio,
                                   shear_yield_stress: p.shear_yield_fraction * y,
                                   weakening: p.weakening, breakage_strain: strain })
}

// What `make` returns; its error names the parameters it was made from (the bindings name their
// own keys: `youngs` for youngs_scale · core_youngs).
private fn made_from(keys, make) {
    try {
        make.call()
    } catch (e) {
        throw `hf::spt_options: from ${keys}: ${e}`;
    }
}

// The option map of rigs::spt for parameters `p` (missing keys take parameters()) and test `r`
// (missing keys take lf::rig()). Unknown keys are an error.
fn spt_options(p, r) {
    let p = merge_options("hf::spt_options: parameters", p, parameters());
    let r = merge_options("hf::spt_options: rig", r, lf::rig());
    let e_core = p.youngs_scale * p.core_youngs;
    let e_wax = p.youngs_scale * p.coating_youngs;
    let poraver = made_from(["youngs_scale", "core_youngs", "core_density", "core_poisson"],
        || material("poraver", #{ density: p.core_density, youngs: e_core, poisson: p.core_poisson }));
    let wax = made_from(["youngs_scale", "coating_youngs", "coating_density", "coating_poisson"],
        || material("wax", #{ density: p.coating_density, youngs: e_wax, poisson: p.coating_poisson }));
    let steel = material("steel", #{ density: 7850.0, youngs: 210.0e9, poisson: 0.3 });
    let s = scene(#{ seed: r.seed });
    for pair in [[wax, wax, "friction_wax_wax"], [wax, steel, "friction_wax_steel"],
                 [wax, poraver, "friction_wax_poraver"], [poraver, poraver, "friction_particles"],
                 [poraver, steel, "friction_plate"]] {
        made_from(["restitution", pair[2]], || s.interaction(pair[0], pair[1],
                  #{ restitution: p.restitution, sliding_friction: p[pair[2]] }));
    }
    let common = ["youngs_scale", "breakage_strain_scale", "yield_fraction", "compression_ratio",
                  "shear_yield_fraction", "weakening"];
    let core_bond = made_from(common + ["core_youngs", "core_poisson", "core_breakage_strain"],
        || bond(p, e_core, p.core_poisson, p.breakage_strain_scale * p.core_breakage_strain));
    let coating_bond = made_from(common + ["coating_youngs", "coating_poisson", "coating_breakage_strain"],
        || bond(p, e_wax, p.coating_poisson, p.breakage_strain_scale * p.coating_breakage_strain));
    let agg = made_from(["diameter", "primary_diameter", "coating_primary_diameter", "bond_diameter_ratio", "seed"],
        || agglomerate_hf(#{ diameter: r.diameter, primary_diameter: r.primary_diameter,
                             coating_primary_diameter: p.coating_primary_diameter,
                             material: poraver, bond: core_bond, coating_material: wax,
                             coating_bond: coating_bond, bond_diameter_ratio: p.bond_diameter_ratio,
                             seed: r.seed }));
    #{ agglomerate: agg, plate_material: steel, scene: s, seed: r.seed, speed: r.speed,
       max_displacement: r.max_displacement, sample_spacing: r.sample_spacing,
       dt_safety: r.dt_safety, stop_fraction: if r.stop_fraction > 0.0 { r.stop_fraction } else { () },
       effects: r.effects }
}

// One single-particle test per parameter map, as one batch (all CPU cores or one GPU
// submission). Returns the result maps of rigs::spt_batch, in order.
fn spt_batch(sets, r) {
    expect("hf::spt_batch", "sets", sets, "array of maps");
    expect("hf::spt_batch", "r", r, "map");
    rigs::spt_batch(sets.map(|p| spt_options(p, r)))
}

// parameters() with every value that the command line sets (`--set youngs_scale=0.5`, SI units).
fn parameters_from_args() {
    let p = parameters();
    for key in p.keys() {
        p[key] = arg(key, p[key]);
    }
    p
}
