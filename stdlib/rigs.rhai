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
    report(run_spt(with_defaults(opts)), "rigs::spt")
}

// Many single-particle tests as one batch: all CPU cores (or one GPU submission) at once. Returns
// one map per run, in order; a run that failed has only `error`.
fn spt_batch(list) {
    let results = run_spt_batch(list.map(with_defaults));
    for k in 0..results.len() {
        report(results[k], `rigs::spt_batch run ${k}`);
    }
    results
}
