// The low-fidelity (LF) agglomerate of paper 001 as a flat map of free parameters, and the
// single-particle tests it makes: what a sensitivity study varies and a calibration fits.
//
//   import "lf" as lf;
//   let p = lf::parameters();            // paper 001 Table 2 and docs/parameters.md
//   p.youngs = 600.0 * MPa;
//   let results = lf::spt_batch([p], lf::rig());
//
// Units are SI. Young's modulus and the Poisson ratio are shared by the primaries and their bonds,
// as in the papers ("Poraver bonds and particles").

import "rigs" as rigs;

// Paper 001, Table 2: youngs, breakage_strain. Everything else is this project's choice
// (docs/parameters.md, solver/src/rig/paper.rs), repeated here so that a study can vary it.
fn parameters() {
    #{
        youngs: 502.0e6,
        breakage_strain: 0.0033,
        poisson: 0.2,
        density: 400.0,
        // micro-crack yield stress Y = yield_fraction · E · ε_break
        yield_fraction: 0.95,
        // compressive yield = compression_ratio · Y; shear yield = shear_yield_fraction · Y
        compression_ratio: 10.0,
        shear_yield_fraction: 100.0,
        weakening: 0.5,
        friction_particles: 0.9,
        friction_plate: 0.8,
        restitution: 0.5,
        bond_diameter_ratio: 0.8,
        // the contact pressure at which primaries yield, against each other and the plates
        // (Thornton's limit, the interaction's yield_pressure); 0: plain Hertz at any overlap
        contact_yield_pressure: 0.0
    }
}

// parameters() with the values scripts/calibrate.rhai fitted to the averaged curve of the
// 2.0–2.5 mm fraction (docs/parameters.md, "Calibrated"; docs/figures/calibrate_lf_fitted.json):
// what the multi-particle scripts use.
fn calibrated() {
    let p = parameters();
    p.youngs = 364.24e6;
    p.breakage_strain = 0.0043485;
    p
}

// The test itself: agglomerate size and seed, plate speed, sampling and stop, and the effects of
// the effect library switched on (`effects: #{ rolling: #{ friction: 0.05 } }`, see
// `dembpm info --effects`). The defaults are the papers' particle (D = 2.28 mm, primaries
// 0.25 mm) at the rig's quasi-static speed, without effects. `stop_fraction` 0 never stops the
// test on the force drop (run_spt's `()`).
fn rig() {
    #{ diameter: 2.28e-3, primary_diameter: 0.25e-3, seed: 1, speed: 0.05, max_displacement: 0.4e-3,
       sample_spacing: 1.0e-6, dt_safety: 0.1, stop_fraction: 0.08, effects: #{} }
}


// What `make` returns; its error names the settings of spt_options it was made from, since the
// bindings name their own keys (sliding_friction for friction_plate, yield_stress for the product
// yield_fraction · youngs · breakage_strain).
private fn made_from(keys, make) {
    try {
        make.call()
    } catch (e) {
        throw `lf::spt_options: from ${keys}: ${e}`;
    }
}

private fn bond(p) {
    let y = p.yield_fraction * p.youngs * p.breakage_strain;
    bond_model("microcracking", #{ youngs: p.youngs, poisson: p.poisson, yield_stress: y,
                                   compression_ratio: p.compression_ratio,
                                   shear_yield_stress: p.shear_yield_fraction * y,
                                   weakening: p.weakening, breakage_strain: p.breakage_strain })
}

// The option map of rigs::spt for parameters `p` (missing keys take parameters()) and test `r`
// (missing keys take rig()). Unknown keys are an error: a misspelt parameter would otherwise be
// varied without effect.
fn spt_options(p, r) {
    let p = merge_options("lf::spt_options: parameters", p, parameters());
    let r = merge_options("lf::spt_options: rig", r, rig());
    let poraver = made_from(["density", "youngs", "poisson"],
                            || material("poraver", #{ density: p.density, youngs: p.youngs, poisson: p.poisson }));
    // Structural steel plates (docs/parameters.md).
    let steel = material("steel", #{ density: 7850.0, youngs: 210.0e9, poisson: 0.3 });
    let s = scene(#{ seed: r.seed });
    made_from(["restitution", "friction_particles", "contact_yield_pressure"], || s.interaction(poraver, poraver,
              #{ restitution: p.restitution, sliding_friction: p.friction_particles,
                 yield_pressure: p.contact_yield_pressure }));
    made_from(["restitution", "friction_plate", "contact_yield_pressure"], || s.interaction(poraver, steel,
              #{ restitution: p.restitution, sliding_friction: p.friction_plate,
                 yield_pressure: p.contact_yield_pressure }));
    let bm = made_from(["youngs", "poisson", "breakage_strain", "yield_fraction", "compression_ratio",
                        "shear_yield_fraction", "weakening"], || bond(p));
    let agg = made_from(["diameter", "primary_diameter", "bond_diameter_ratio", "seed"],
                        || agglomerate_lf(#{ diameter: r.diameter, primary_diameter: r.primary_diameter,
                                             material: poraver, bond: bm,
                                             bond_diameter_ratio: p.bond_diameter_ratio, seed: r.seed }));
    #{ agglomerate: agg, plate_material: steel, scene: s, seed: r.seed, speed: r.speed,
       max_displacement: r.max_displacement, sample_spacing: r.sample_spacing,
       dt_safety: r.dt_safety, stop_fraction: if r.stop_fraction > 0.0 { r.stop_fraction } else { () },
       effects: r.effects }
}

// One single-particle test per parameter map, as one batch (all CPU cores or one GPU
// submission). Returns the result maps of rigs::spt_batch, in order.
fn spt_batch(sets, r) {
    expect("lf::spt_batch", "sets", sets, "array of maps");
    expect("lf::spt_batch", "r", r, "map");
    rigs::spt_batch(sets.map(|p| spt_options(p, r)))
}

// parameters() with every value that the command line sets (`--set youngs=600e6`, SI units): the
// assumed parameters of a study stay visible and changeable in one place.
fn parameters_from_args() {
    let p = parameters();
    for key in p.keys() {
        p[key] = arg(key, p[key]);
    }
    p
}

// rig() from the command line, in the units a user types: diameter, primary_diameter and
// max_displacement in mm, sample_spacing in µm, speed in m/s, dt_safety, stop_fraction (0: never
// stop on the force drop) and agglomerate_seed. `defaults` (same units) replaces rig()'s values
// where a study has its own, e.g. #{ speed: 0.25 }.
fn rig_from_args(defaults) {
    let d = rig();
    expect("lf::rig_from_args", "defaults", defaults, "map");
    let known = ["diameter", "primary_diameter", "max_displacement", "sample_spacing", "speed",
                 "dt_safety", "stop_fraction", "agglomerate_seed"];
    for key in defaults.keys() {
        if !known.contains(key) {
            throw `lf::rig_from_args: unknown key ``${key}`` (known keys: ${known})`;
        }
        let kind = if key == "agglomerate_seed" { "integer or ()" } else { "number or ()" };
        expect("lf::rig_from_args", key, defaults[key], kind);
    }
    let mm = 1.0e-3;
    let stop = given(defaults, "stop_fraction", d.stop_fraction);
    #{
        diameter: given(defaults, "diameter", d.diameter / mm) * mm,
        primary_diameter: given(defaults, "primary_diameter", d.primary_diameter / mm) * mm,
        max_displacement: given(defaults, "max_displacement", d.max_displacement / mm) * mm,
        sample_spacing: given(defaults, "sample_spacing", d.sample_spacing / 1.0e-6) * 1.0e-6,
        speed: given(defaults, "speed", d.speed),
        dt_safety: given(defaults, "dt_safety", d.dt_safety),
        stop_fraction: stop,
        seed: given(defaults, "agglomerate_seed", d.seed)
    }
}

private fn given(defaults, key, value) {
    arg(key, defaults[key] ?? value)
}
