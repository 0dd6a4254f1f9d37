// Test rigs. Each wraps a rig of the solver (one native call per test or per batch) and adds the
// defaults a calibration study usually leaves alone.
//
//   import "rigs" as rigs;
//   let r = rigs::spt(#{ agglomerate: agg, plate_material: steel });
//
// The options are those of run_spt (docs/scripting.md, "rigs"). What this file adds:
// - `contact`: when neither `contact` nor a base `scene` with interactions is given, every pair of
//   the rig's materials gets default_contact() below;
// - warnings of the solver (inertia number too high, no bond broke) are printed.

import "curves" as curves;
import "objective" as objective;

// Contact properties for material pairs the caller did not specify. Assumptions: the papers give no
// restitution for Poraver or steel, nor friction for Poraver; 0.5 and 0.5 are common DEM choices
// for brittle granules. Pass `contact` (or a `scene` with interactions) to change them.
fn default_contact() {
    #{ restitution: 0.5, sliding_friction: 0.5, rolling_friction: 0.0 }
}

private fn with_defaults(opts) {
    let o = opts;
    if !("contact" in o) && !("scene" in o) {
        o.contact = default_contact();
    }
    o
}

private fn report(r, label) {
    if "warnings" in r {
        for w in r.warnings {
            print(`${label}: warning: ${w}`);
        }
    }
    r
}

// Single-particle compression: one agglomerate between a fixed lower plate and an upper plate
// moving down at `speed`. Returns a map (curve, breakage_force, breakage_displacement, ...).
fn spt(opts) {
    expect("rigs::spt", "opts", opts, "map");
    report(run_spt(with_defaults(opts)), "rigs::spt")
}

// Many single-particle tests as one batch: all CPU cores (or one GPU submission) at once. Returns
// one map per run, in order; a run that failed has only `error`.
fn spt_batch(list) {
    expect("rigs::spt_batch", "list", list, "array of maps");
    let results = run_spt_batch(list.map(with_defaults));
    for k in 0..results.len() {
        report(results[k], `rigs::spt_batch run ${k}`);
    }
    results
}

// Multi-particle compression: `count` agglomerates (copies of one, or drawn from a library:
// agglomerate_library) placed at random in a cylinder, settled under gravity, compressed by a
// punch. Returns a map (curve: stress–strain, punch_force, bottom_force, broken_bonds,
// inertia_number, bed_height, settle_time, ...); warnings (a bed that did not settle, an inertia
// number too high) are printed.
fn mpt(opts) {
    expect("rigs::mpt", "opts", opts, "map");
    report(run_mpt(with_defaults(opts)), "rigs::mpt")
}

// A library of agglomerates for a multi-particle bed (rigs::mpt's `agglomerate` takes the array):
// the diameter range [min_diameter, max_diameter] of a sieve fraction cut into `bins` equal bins,
// `per_bin` agglomerates of each bin's centre diameter, each with its own seed (seed, seed + 1,
// …). `make` is a function (diameter, seed) -> agglomerate. Assumption: the papers give the fraction
// (2.0–2.5 mm), not its size distribution; equal numbers per bin stand for a flat one.
fn agglomerate_library(make, opts) {
    expect("rigs::agglomerate_library", "make", make, "function");
    let o = merge_options("rigs::agglomerate_library", opts,
                          #{ min_diameter: 2.0e-3, max_diameter: 2.5e-3, bins: 5, per_bin: 2, seed: 1 });
    expect("rigs::agglomerate_library", "min_diameter", o.min_diameter, "number");
    expect("rigs::agglomerate_library", "max_diameter", o.max_diameter, "number");
    expect("rigs::agglomerate_library", "bins", o.bins, "integer");
    expect("rigs::agglomerate_library", "per_bin", o.per_bin, "integer");
    expect("rigs::agglomerate_library", "seed", o.seed, "integer");
    if !(o.min_diameter > 0.0) || o.max_diameter < o.min_diameter {
        throw `rigs::agglomerate_library: the diameters must satisfy 0 < min_diameter <= max_diameter, got ${o.min_diameter} and ${o.max_diameter}`;
    }
    if o.bins < 1 { throw `rigs::agglomerate_library: bins must be at least 1, got ${o.bins}`; }
    if o.per_bin < 1 { throw `rigs::agglomerate_library: per_bin must be at least 1, got ${o.per_bin}`; }
    let width = (o.max_diameter - o.min_diameter) / o.bins.to_float();
    let library = [];
    for b in 0..o.bins {
        let diameter = o.min_diameter + (b.to_float() + 0.5) * width;
        for k in 0..o.per_bin {
            let seed = o.seed + b * o.per_bin + k;
            let a = ();
            try {
                a = make.call(diameter, seed);
            } catch (e) {
                let why = if type_of(e) == "map" && "message" in e { e.message } else { e };
                throw `rigs::agglomerate_library: make(${diameter}, ${seed}) failed (make takes a diameter and a seed): ${why}`;
            }
            expect("rigs::agglomerate_library", "make(diameter, seed)", a, "agglomerate");
            library.push(a);
        }
    }
    library
}

// Writes what a single-particle test `r` produced into the output folder: spt_curve.csv
// (displacement_m, force_N), spt_bonds.csv (displacement_m, intact_bonds), spt_curve.png and .svg
// (against the measured curve in the file `data`, unless `data` is ""), and the main results into
// the manifest. Returns the L2 distance to the measured curve at 100 displacements, or ().
fn save_spt(r, data, title) {
    expect("rigs::save_spt", "r", r, "map with curve, intact_bonds");
    expect("rigs::save_spt", "r.curve", r.curve, "curve");
    expect("rigs::save_spt", "r.intact_bonds", r.intact_bonds, "curve");
    expect("rigs::save_spt", "data", data, "string");
    expect("rigs::save_spt", "title", title, "string");
    r.curve.save_csv(out("spt_curve.csv"));
    r.intact_bonds.save_csv(out("spt_bonds.csv"));
    for key in ["breakage_force", "breakage_displacement", "first_break_displacement", "energy",
                "bonds_broken", "microcracks", "inertia_number", "steps", "dt", "stopped_by"] {
        record(key, r[key]);
    }
    let shown = [r.curve];
    let labels = ["simulated"];
    let l2 = ();
    if data != "" {
        let measured = read_curve(data);
        shown = [measured, r.curve];
        labels = ["measured", "simulated"];
        l2 = objective::l2(measured, r.curve, 100);
        record("l2_distance", l2);
        record("peak_force_error", objective::peak_force_error(measured, r.curve));
    }
    curves::force_displacement_plot(out("spt_curve"), shown, labels, title);
    l2
}

// Writes what a multi-particle test `r` produced into the output folder: mpt_curve.csv
// (strain, stress_Pa), mpt_forces.csv (strain, force_N of the punch), mpt_bottom.csv (of the
// bottom plate) and mpt_wall.csv (the axial force the cylinder wall carries: wall friction),
// mpt_bonds.csv (strain, broken_bonds), mpt_energy.csv (strain, energy_J: the punch's work) and
// mpt_microcracks.csv (strain, energy_J dissipated by micro-cracks),
// mpt_inertia.csv (strain, inertia_number, where the punch carries load), mpt_curve.png and .svg
// (stress in MPa), and the main results into the manifest.
fn save_mpt(r, title) {
    expect("rigs::save_mpt", "r", r, "map with curve, punch_force, bottom_force, wall_force, broken_bonds, punch_work, microcrack_energy");
    expect("rigs::save_mpt", "r.curve", r.curve, "curve");
    expect("rigs::save_mpt", "r.punch_force", r.punch_force, "curve");
    expect("rigs::save_mpt", "r.bottom_force", r.bottom_force, "curve");
    expect("rigs::save_mpt", "r.broken_bonds", r.broken_bonds, "curve");
    for key in ["wall_force", "punch_work", "microcrack_energy"] {
        expect("rigs::save_mpt", `r.${key}`, r[key], "curve");
    }
    expect("rigs::save_mpt", "title", title, "string");
    r.curve.save_csv(out("mpt_curve.csv"));
    r.punch_force.save_csv(out("mpt_forces.csv"));
    r.bottom_force.save_csv(out("mpt_bottom.csv"));
    r.broken_bonds.save_csv(out("mpt_bonds.csv"));
    r.wall_force.save_csv(out("mpt_wall.csv"));
    r.punch_work.save_csv(out("mpt_energy.csv"));
    r.microcrack_energy.save_csv(out("mpt_microcracks.csv"));
    // The inertia number exists where the punch carries load: none at all before first contact.
    if type_of(r.inertia_number) == "curve" { r.inertia_number.save_csv(out("mpt_inertia.csv")); }
    if type_of(r.max_inertia_number) == "f64" && !r.max_inertia_number.is_nan {
        record("max_inertia_number", r.max_inertia_number);
    }
    for key in ["bed_height", "particles", "bonds", "steps", "dt"] {
        record(key, r[key]);
    }
    record("final_stress", r.curve.y[r.curve.len - 1]);
    for ext in ["png", "svg"] {
        plot(#{ file: out(`mpt_curve.${ext}`), curves: [r.curve], labels: ["simulated"], title: title,
                x_label: "strain [-]", y_label: "stress [MPa]", y_scale: 1.0e-6 });
    }
}
