// The LF model of scripts/spt.rhai simulated against groups of replicate measurements, as the
// discrepancy workflow fits it: the groups and their split into fitted and held-out curves, model
// parameters as optimiser coordinates, ensembles of simulated specimens, and a cache of every
// evaluation that is also the workflow's checkpoint.
//
//   import "group_fit" as gf;
//   let problem = gf::problem(d::read_data(dir), settings);
//   let cache = gf::cache(problem, settings, out("checkpoint.json"));
//   let r = gf::simulate(cache, problem, settings, [#{ parameters: #{ youngs: 6.0e8 }, effects: #{} }]);
//   cache = r.cache;
//   gf::misfit(problem, r.sims[0], "fit");
//
// Specimen scatter: the measured specimens' agglomerate seeds are unknown, so one simulated
// specimen is no better a stand-in than any other. Each group is simulated as an ensemble of
// `specimens` agglomerates (seeds seed, seed + 1, ...: the same for every model, so that two
// models differ by their parameters, not by their specimens) and compared by its mean.

import "lf" as lf;

// The ranges in which the workflow fits each effect's parameters: [low, high, scale, weakest];
// "log" parameters are fitted in ln x. They span each effect from barely there to strong, within
// the limits the effect library accepts (viscosity's damping at most 1); `weakest` is the value
// nearest the effect's absence (compliance ∞, rolling 0, plasticity 0.95, viscosity 0, coating
// stiffening 1, adhesion 0, size_spread 0, wall_friction the LF plate friction), where an
// effect's fit starts its scan, so that it can do no worse than the base model it extends. adhesion.force is in
// units of the bond strength E·ε_break·π(d_b/2)² of the base fit.
fn fit_ranges() {
    #{
        compliance: #{ stiffness: [1.0e4, 1.0e7, "log", 1.0e7] },
        rolling: #{ friction: [0.01, 1.0, "log", 0.01] },
        plasticity: #{ fraction: [0.01, 0.9, "log", 0.9] },
        viscosity: #{ damping: [0.02, 1.0, "log", 0.02] },
        coating: #{ thickness: [0.05, 0.49, "linear", 0.05], stiffening: [1.0, 10.0, "log", 1.0] },
        adhesion: #{ force: [0.3, 30.0, "log", 0.3] },
        size_spread: #{ cv: [0.02, 0.3, "linear", 0.02] },
        wall_friction: #{ friction: [0.0, 1.5, "linear", lf::parameters().friction_plate] }
    }
}

// The misfit given to a model whose simulation failed [N]: far above any real one, so that an
// optimiser moves away from it.
private fn failed_misfit() { 1.0e6 }

// --- Groups ---

private fn mean_of(ys, rows) {
    let n = ys[0].len();
    let sum = [];
    sum.pad(n, 0.0);
    for k in rows {
        for i in 0..n { sum[i] += ys[k][i]; }
    }
    sum.map(|v| v / rows.len().to_float())
}

// The noise of a lone curve (or residual) on a grid, from its high-frequency part:
// sd(second differences) / √6, since for white noise a second difference has variance 6σ².
fn curve_noise(y) {
    expect("group_fit::curve_noise", "y", y, "array of numbers");
    if y.len() < 3 { throw `group_fit::curve_noise: ``y`` has ${y.len()} values; at least 3`; }
    let ss = 0.0;
    for i in 1..y.len() - 1 { ss += (y[i + 1] - 2.0 * y[i] + y[i - 1]) ** 2; }
    sqrt(ss / (y.len() - 2).to_float() / 6.0)
}

// The groups of a data set (discrepancy::read_data) on a grid of `o.points` displacements over each
// group's longest curve (a measured test that ended early holds its last force), and which curves
// are fitted and which held out: with replicates, every second replicate of each group is held out
// (the first, third, ... fitted); with one curve per group and several groups, the last group is
// held out; with a single curve nothing is (`split` says which). Per group: `rig` (diameter,
// primary_diameter, speed, max_displacement), `grid`, `ys` (each curve on the grid), `fit`,
// `held` (indices into ys), `fit_mean`, `held_mean` (or ()), `mean`, `sd` (the replicates' standard
// deviation at each point; a lone curve's own noise), `m`, `files`.
fn problem(data, o) {
    expect("group_fit::problem", "data", data, "map with curves");
    expect("group_fit::problem", "data.curves", data.curves, "array of maps with group, model, file, curve, diameter, primary_diameter, speed");
    expect("group_fit::problem", "o", o, "map with points");
    let count = 0;
    for c in data.curves { count = count.max(c.group + 1); }
    let groups = [];
    for g in 0..count {
        let curves = data.curves.filter(|c| c.group == g);
        let first = curves[0];
        if first.model != "lf" {
            throw `discrepancy: ${first.file}: model "${first.model}": the workflow fits the LF model only (scripts/spt.rhai); an HF base model is not yet provided`;
        }
        let x_end = 0.0;
        for c in curves { x_end = x_end.max(c.curve.x[c.curve.len - 1]); }
        let grid = linspace(0.0, x_end, o.points);
        let ys = curves.map(|c| c.curve.resample(grid).y);
        let m = ys.len();
        let all = [];
        for k in 0..m { all.push(k); }
        let mean = mean_of(ys, all);
        let sd = [];
        if m >= 2 {
            for i in 0..o.points {
                let ss = 0.0;
                for y in ys { ss += (y[i] - mean[i]) ** 2; }
                sd.push(sqrt(ss / (m - 1).to_float()));
            }
        } else {
            sd.pad(o.points, curve_noise(ys[0]));
        }
        groups.push(#{ rig: #{ diameter: first.diameter, primary_diameter: first.primary_diameter,
                               speed: first.speed, max_displacement: x_end },
                       grid: grid, ys: ys, mean: mean, sd: sd, m: m, files: curves.map(|c| c.file),
                       scatter: specimen_scatter(ys, mean, sd), fit: all, held: [] });
    }
    let split = "none";
    if groups.some(|g| g.m >= 2) {
        split = "replicates";
        for g in 0..groups.len() {
            let m = groups[g].m;
            if m >= 2 {
                groups[g].fit = groups[g].fit.filter(|k| k % 2 == 0);
                let held = [];
                for k in 0..m { if k % 2 == 1 { held.push(k); } }
                groups[g].held = held;
            }
        }
    } else if groups.len() >= 2 {
        split = "groups";
        let last = groups.len() - 1;
        groups[last].held = groups[last].fit;
        groups[last].fit = [];
    }
    for g in 0..groups.len() {
        let group = groups[g];
        groups[g].fit_mean = if group.fit.len() > 0 { mean_of(group.ys, group.fit) } else { () };
        groups[g].held_mean = if group.held.len() > 0 { mean_of(group.ys, group.held) } else { () };
    }
    #{ groups: groups, split: split }
}

// --- Specimen scatter ---

// How one measured specimen scatters about its group's mean curve μ, as the replicates show it. A
// specimen is stiffer or softer throughout (its packing's luck: a scale factor a of ±5–30 % in the
// small case, much the largest part of the scatter), and beyond that its shape differs point by
// point. With y_k ≈ a_k·μ + e_k, one specimen's curve has the covariance Σ = diag(v) + s²·μμᵀ:
// `scale` s², the variance of a_k; `shape` v, the variance of e_k at each point, averaged over five
// neighbouring points and floored at 1 % of its mean (every specimen reads zero at first contact,
// where v alone would weigh without bound); `length`, the correlation length of e_k / √v along the
// curve in grid points (group_fit::correlation_length), since neighbouring points are not
// independent and Σ does not say so. A lone curve: s² = 0, v its own noise (`sd`), `length` 0
// (unknown).
//
// Why diagonal: a first-order autoregressive correlation of e_k (C_ij = ρ^|i−j|, an exact
// tridiagonal inverse) was tried and dropped. Its inverse weighs the rough part of a difference by
// (1 + ρ²)/(1 − ρ²), about 10 at the ρ ≈ 0.9 the small case shows, and the rough part is what the
// specimen scatter lacks and the simulations have: chaos between two runs and measurement noise.
// rolling's 0.09 N change of the mean curve (discrepancy::signatures) came out 2.6 times as
// significant as in the diagonal form. The diagonal form with `length` is conservative instead:
// it counts the scale direction's noise L times.
private fn specimen_scatter(ys, mean, sd) {
    let n = mean.len();
    let m = ys.len();
    // A noise-free curve (or identical replicates) has no scatter at all: floored, so that a
    // misfit is vast rather than NaN.
    let lone = #{ scale: 0.0, shape: sd.map(|v| (v * v).max(1.0e-30)), length: 0 };
    if m < 2 { return lone; }
    // (Not `mm`: a closure would see the unit, not the local.)
    let norm = 0.0;
    for v in mean { norm += v * v; }
    let scales = ys.map(|y| {
        let p = 0.0;
        for i in 0..n { p += y[i] * mean[i]; }
        if norm > 0.0 { p / norm } else { 1.0 }
    });
    let scale = 0.0;
    for a in scales { scale += (a - 1.0) ** 2 / (m - 1).to_float(); }
    // Each specimen's scale is fitted: one degree of freedom fewer.
    let dof = (m - 2).max(1).to_float();
    let e = [];
    for k in 0..m {
        let part = [];
        for i in 0..n { part.push(ys[k][i] - scales[k] * mean[i]); }
        e.push(part);
    }
    let raw = [];
    for i in 0..n {
        let ss = 0.0;
        for k in 0..m { ss += e[k][i] * e[k][i]; }
        raw.push(ss / dof);
    }
    let average = raw.reduce(|t, v| t + v, 0.0) / n.to_float();
    if average == 0.0 { return lone; }
    let shape = [];
    for i in 0..n {
        let from = (i - 2).max(0);
        let to = (i + 3).min(n);
        let s = 0.0;
        for j in from..to { s += raw[j]; }
        shape.push((s / (to - from).to_float()).max(0.01 * average));
    }
    let whitened = e.map(|part| {
        let w = [];
        for i in 0..n { w.push(part[i] / sqrt(shape[i])); }
        w
    });
    #{ scale: scale, shape: shape, length: correlation_length(whitened) }
}

// rᵀ Σ⁻¹ r / share for a residual `r` on a group's grid (or on its first r.len() points: the travel
// a simulation reached), Σ the covariance of one specimen (see specimen_scatter) over those points
// and `share` the variance of the compared quantity in units of one specimen's (1/m for a mean of
// m; the sum of both shares for a difference of two means). The inverse of diag(v) + s²·μμᵀ by the
// Sherman–Morrison formula.
fn whitened_square(group, r, share) {
    expect("group_fit::whitened_square", "group", group, "map with mean, scatter");
    expect("group_fit::whitened_square", "group.mean", group.mean, "array of numbers");
    expect("group_fit::whitened_square", "group.scatter", group.scatter, "map with scale, shape");
    expect("group_fit::whitened_square", "group.scatter.shape", group.scatter.shape, "array of numbers");
    expect("group_fit::whitened_square", "r", r, "array of numbers");
    expect("group_fit::whitened_square", "share", share, "number");
    let sc = group.scatter;
    if r.len() > group.mean.len() || sc.shape.len() != group.mean.len() {
        throw `group_fit::whitened_square: ``r`` has ${r.len()} values, ``group.mean`` ${group.mean.len()} and ``group.scatter.shape`` ${sc.shape.len()}: one per grid point each (r at most)`;
    }
    if !(share > 0.0) { throw `group_fit::whitened_square: ``share`` = ${share}: needs a variance share > 0`; }
    let q = 0.0;
    let p = 0.0;
    let u = 0.0;
    for i in 0..r.len() {
        let v = sc.shape[i];
        q += r[i] * r[i] / v;
        p += r[i] * group.mean[i] / v;
        u += group.mean[i] * group.mean[i] / v;
    }
    (q - sc.scale * p * p / (1.0 + sc.scale * u)) / share
}

// The correlation length of the specimen scatter over a problem's groups with replicates (their
// mean, rounded, at least 1); 0 where no group has replicates.
fn scatter_length(problem) {
    expect("group_fit::scatter_length", "problem", problem, "map with groups");
    expect("group_fit::scatter_length", "problem.groups", problem.groups, "array of maps with scatter");
    let lengths = problem.groups.filter(|g| g.scatter.length > 0).map(|g| g.scatter.length);
    if lengths.len() == 0 { return 0; }
    (lengths.reduce(|t, v| t + v, 0).to_float() / lengths.len().to_float()).round().to_int().max(1)
}

// --- Models as optimiser coordinates ---

// The coordinates of a fit: the base model's free parameters (`bounds`: youngs and
// breakage_strain [low, high], fitted in ln x), then the parameters of `effect` ("" for none) in
// its fit range (`ranges`, fit_ranges()) in alphabetical order. `bond_strength` [N] scales
// adhesion's force range. Returns [#{ name, effect, key, low, high, weakest (an effect's
// parameters only), log }], values in coordinates.
fn coordinates(bounds, effect, ranges, bond_strength) {
    expect("group_fit::coordinates", "bounds", bounds, "map with youngs, breakage_strain");
    expect("group_fit::coordinates", "bounds.youngs", bounds.youngs, "range");
    expect("group_fit::coordinates", "bounds.breakage_strain", bounds.breakage_strain, "range");
    expect("group_fit::coordinates", "effect", effect, "string");
    expect("group_fit::coordinates", "ranges", ranges, "map");
    expect("group_fit::coordinates", "bond_strength", bond_strength, "number");
    let spec = [];
    for key in ["youngs", "breakage_strain"] {
        let b = bounds[key];
        spec.push(#{ name: key, effect: "", key: key, low: b[0].ln(), high: b[1].ln(), log: true });
    }
    if effect != "" {
        if !(effect in ranges) {
            throw `discrepancy: no fit range for effect "${effect}" (effects with ranges: ${ranges.keys()})`;
        }
        let r = ranges[effect];
        let keys = r.keys();
        keys.sort();
        for key in keys {
            let b = r[key];
            let scale = if effect == "adhesion" && key == "force" { bond_strength } else { 1.0 };
            let log = b[2] == "log";
            let at = |v| if log { (v * scale).ln() } else { v * scale };
            spec.push(#{ name: `${effect}.${key}`, effect: effect, key: key, low: at.call(b[0]),
                         high: at.call(b[1]), weakest: at.call(b[3]), log: log });
        }
    }
    spec
}

// The optimiser's box of a coordinate list.
fn box_of(spec) {
    expect("group_fit::box_of", "spec", spec, "array of maps with low, high");
    spec.map(|c| [c.low, c.high])
}

// The model at coordinates x: #{ parameters: #{ youngs, breakage_strain }, effects: #{ name: #{..} } }.
fn model_at(spec, x) {
    expect("group_fit::model_at", "spec", spec, "array of maps with effect, key, log");
    expect("group_fit::model_at", "x", x, "array of numbers");
    if x.len() != spec.len() {
        throw `group_fit::model_at: ``x`` has ${x.len()} values for ${spec.len()} coordinates`;
    }
    let m = #{ parameters: #{}, effects: #{} };
    for k in 0..spec.len() {
        let c = spec[k];
        let v = if c.log { x[k].exp() } else { x[k] };
        if c.effect == "" {
            m.parameters[c.key] = v;
        } else {
            if !(c.effect in m.effects) { m.effects[c.effect] = #{}; }
            m.effects[c.effect][c.key] = v;
        }
    }
    m
}

// The bond strength E·ε_break·π(d_b/2)² of a model [N]: the force one bond carries as it breaks.
fn bond_strength(m, primary_diameter) {
    expect("group_fit::bond_strength", "m", m, "map with parameters");
    expect("group_fit::bond_strength", "m.parameters", m.parameters, "map with youngs, breakage_strain");
    expect("group_fit::bond_strength", "primary_diameter", primary_diameter, "number");
    let radius = 0.5 * lf::parameters().bond_diameter_ratio * primary_diameter;
    m.parameters.youngs * m.parameters.breakage_strain * PI() * radius * radius
}

// --- Simulations, cached ---

// A fingerprint of what the cached simulations depend on: the settings that shape a simulation and
// every measured curve (a changed data folder or setting must not reuse old simulations).
private fn fingerprint(problem, o) {
    let sums = problem.groups.map(|g| [g.rig, g.files, g.ys.map(|y| y.reduce(|a, v| a + v, 0.0))]);
    #{ specimens: o.specimens, seed: o.seed, points: o.points, sample_spacing: o.sample_spacing,
       dt_safety: o.dt_safety, stop_fraction: o.stop_fraction, fixed: o.fixed, groups: sums }.to_json()
}

// The cache of simulations, read from `path` if it holds one of the same problem and settings
// ("" for a cache in memory only); `fresh` ignores an existing file.
fn cache(problem, o, path, fresh) {
    expect("group_fit::cache", "problem", problem, "map with groups");
    expect("group_fit::cache", "o", o, "map with specimens, seed, points, sample_spacing, dt_safety, stop_fraction, fixed");
    expect("group_fit::cache", "path", path, "string");
    expect("group_fit::cache", "fresh", fresh, "bool");
    let c = #{ path: path, fingerprint: fingerprint(problem, o), models: #{}, simulations: 0,
               seconds: 0.0 };
    if path != "" && file_exists(path) && !fresh {
        let saved = read_json(path);
        if type_of(saved) != "map" || saved.version != 1 || saved.fingerprint != c.fingerprint {
            throw `discrepancy: the checkpoint ${path} belongs to other data or settings; remove it or run with --set fresh=true`;
        }
        c.models = saved.models;
    } else if path != "" {
        // Written at once, so that a folder that cannot take it fails before any simulation.
        write_json(path, #{ version: 1, fingerprint: c.fingerprint, models: c.models });
    }
    c
}

// The options of one simulated specimen of group g.
private fn specimen(model, g, k, o) {
    let r = lf::rig();
    for key in g.rig.keys() { r[key] = g.rig[key]; }
    r.sample_spacing = o.sample_spacing;
    r.dt_safety = o.dt_safety;
    r.stop_fraction = o.stop_fraction;
    r.seed = o.seed + k;
    r.effects = model.effects;
    lf::spt_options(o.fixed + model.parameters, r)
}

// The simulated mean curves of `models` on each group's grid: per model #{ curves (one force array
// per group), error ("" or the first failure's message), reach (per group, the leading grid points
// every specimen reached: all of them unless one failed) }. A specimen that failed part-way still
// gives its curve up to the failure, so the mean holds for the first `reach` points (`upto` cuts a
// simulation there). Models already in the cache are not run again, except failed ones cached
// without a reach (by a version that kept no curve of a failure); the others run as one batch (all
// groups, all specimens), then the cache is saved. A problem with a `tag` (tests at other
// conditions than those measured) keeps its own entries. Returns #{ cache (updated), sims }.
fn simulate(cache, problem, o, models) {
    expect("group_fit::simulate", "cache", cache, "map with path, fingerprint, models, simulations, seconds");
    expect("group_fit::simulate", "problem", problem, "map with groups");
    expect("group_fit::simulate", "o", o, "map with specimens, seed, sample_spacing, dt_safety, stop_fraction, fixed");
    expect("group_fit::simulate", "models", models, "array of maps with parameters, effects");
    let todo = [];
    let runs = [];
    let tag = problem.tag ?? "";
    for m in models {
        let key = tag + m.to_json();
        let kept = key in cache.models && (cache.models[key].error == "" || "reach" in cache.models[key]);
        if kept || todo.contains(key) { continue; }
        todo.push(key);
        for g in problem.groups {
            for k in 0..o.specimens { runs.push(specimen(m, g, k, o)); }
        }
    }
    if runs.len() > 0 {
        let started = timestamp();
        let results = run_spt_batch(runs);
        cache.seconds += started.elapsed;
        cache.simulations += runs.len();
        let at = 0;
        for key in todo {
            let curves = [];
            let error = "";
            let reach = [];
            for g in problem.groups {
                let n = g.grid.len();
                let sum = [];
                sum.pad(n, 0.0);
                let least = n;
                for k in 0..o.specimens {
                    let r = results[at];
                    at += 1;
                    if "error" in r {
                        if error == "" { error = r.error; }
                        if r.curve == () || r.curve.len < 2 {
                            least = 0;
                            continue;
                        }
                        let last = r.curve.x[r.curve.len - 1];
                        least = least.min(g.grid.filter(|x| x <= last).len());
                    }
                    let y = r.curve.resample(g.grid).y;
                    for i in 0..n { sum[i] += y[i] / o.specimens.to_float(); }
                }
                curves.push(sum);
                reach.push(least);
            }
            cache.models[key] = #{ curves: curves, error: error, reach: reach };
        }
        if cache.path != "" {
            write_json(cache.path, #{ version: 1, fingerprint: cache.fingerprint, models: cache.models });
        }
    }
    let sims = [];
    for m in models {
        let sim = cache.models[tag + m.to_json()];
        // A simulation cached without a reach ran to its end.
        if !("reach" in sim) { sim.reach = problem.groups.map(|g| g.grid.len()); }
        sims.push(sim);
    }
    #{ cache: cache, sims: sims }
}

// The leading grid points per group that all of `sims` reached, leaving out those that reached
// less than the fraction `least` of a group's grid (they stay failed): the travel over which they
// can be compared.
fn common_reach(problem, sims, least) {
    expect("group_fit::common_reach", "problem", problem, "map with groups");
    expect("group_fit::common_reach", "sims", sims, "array of maps with reach");
    expect("group_fit::common_reach", "least", least, "number");
    let reach = problem.groups.map(|g| g.grid.len());
    for s in sims {
        let enough = true;
        for g in 0..reach.len() {
            if s.reach[g].to_float() < least * problem.groups[g].grid.len().to_float() { enough = false; }
        }
        if enough {
            for g in 0..reach.len() { reach[g] = reach[g].min(s.reach[g]); }
        }
    }
    reach
}

// A simulation cut to the first reach[g] points of each group: one that reached them becomes a
// successful one over that travel (its failure kept as `cut_by`); one that did not is returned
// as it is, failed.
fn upto(sim, reach) {
    expect("group_fit::upto", "sim", sim, "map with curves, error, reach");
    expect("group_fit::upto", "reach", reach, "array of integers");
    if reach.len() != sim.curves.len() {
        throw `group_fit::upto: ``reach`` has ${reach.len()} values for ${sim.curves.len()} groups`;
    }
    for g in 0..reach.len() { if sim.reach[g] < reach[g] { return sim; } }
    let cut = sim;
    for g in 0..reach.len() { cut.curves[g] = sim.curves[g].extract(0, reach[g]); }
    cut.reach = reach;
    cut.cut_by = sim.error;
    cut.error = "";
    cut
}

// --- Misfits ---

// The measured mean of a group's curves in `set` ("fit", "held" or "all"; () where it has none).
private fn set_mean(group, set) {
    if set == "fit" { group.fit_mean } else if set == "held" { group.held_mean } else { group.mean }
}

// The RMS force difference [N] between the measured mean of `set` ("fit", "held" or "all") and a
// simulation over every group that has curves in that set (over the points the simulation holds: a
// cut one, `upto`, over its reach); failed_misfit() for a failed simulation,
// () where the set is empty.
fn misfit(problem, sim, set) {
    expect("group_fit::misfit", "problem", problem, "map with groups");
    expect("group_fit::misfit", "sim", sim, "map with curves, error");
    expect("group_fit::misfit", "set", set, "string");
    if sim.error != "" { return failed_misfit(); }
    let ss = 0.0;
    let count = 0;
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        let y = set_mean(group, set);
        if y == () { continue; }
        for i in 0..sim.curves[g].len() {
            ss += (y[i] - sim.curves[g][i]) ** 2;
            count += 1;
        }
    }
    if count == 0 { () } else { sqrt(ss / count.to_float()) }
}

// A simulation's misfit to the measured mean of `set` ("fit", "held" or "all") in units of their
// scatter: √(Σ rᵀΣ⁻¹r / n) over every group with curves in that set (and the points the simulation
// holds, as in misfit), Σ the scatter of the measured
// mean and of the simulated mean of `specimens` (see whitened_square): a residual along the
// specimens' scale, which E takes over anyway, weighs as little as its scatter says, and the start
// of the curve, where the specimens agree, as much. failed_misfit() for a failed simulation, ()
// where the set is empty.
fn score(problem, sim, set, specimens) {
    expect("group_fit::score", "problem", problem, "map with groups");
    expect("group_fit::score", "sim", sim, "map with curves, error");
    expect("group_fit::score", "set", set, "string");
    expect("group_fit::score", "specimens", specimens, "integer");
    if sim.error != "" { return failed_misfit(); }
    let q = 0.0;
    let count = 0;
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        let y = set_mean(group, set);
        if y == () { continue; }
        let m = if set == "fit" { group.fit.len() } else if set == "held" { group.held.len() } else { group.m };
        let r = [];
        for i in 0..sim.curves[g].len() { r.push(y[i] - sim.curves[g][i]); }
        q += whitened_square(group, r, 1.0 / m.to_float() + 1.0 / specimens.to_float());
        count += r.len();
    }
    if count == 0 { () } else { sqrt(q.max(0.0) / count.to_float()) }
}

// The points and residuals of `set` against a simulation, group after group.
fn residuals(problem, sim, set) {
    expect("group_fit::residuals", "problem", problem, "map with groups");
    expect("group_fit::residuals", "sim", sim, "map with curves");
    expect("group_fit::residuals", "set", set, "string");
    let r = [];
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        let y = set_mean(group, set);
        if y == () { continue; }
        let part = [];
        for i in 0..sim.curves[g].len() { part.push(y[i] - sim.curves[g][i]); }
        r.push(part);
    }
    r
}

// The residual's correlation length in grid points: the first lag at which its autocorrelation
// (pooled over the groups) falls below 1/e, at least 1. Specimen scatter is smooth along a curve, so
// neighbouring residuals are not independent; points / length is the number of independent ones.
fn correlation_length(parts) {
    expect("group_fit::correlation_length", "parts", parts, "array of arrays");
    if parts.len() == 0 { throw "group_fit::correlation_length: `parts` is empty"; }
    let n = parts[0].len();
    let c0 = 0.0;
    for p in parts { for v in p { c0 += v * v; } }
    if c0 == 0.0 { return 1; }
    for lag in 1..n {
        let c = 0.0;
        for p in parts { for i in lag..p.len() { c += p[i] * p[i - lag]; } }
        if c / c0 < (-1.0).exp() { return lag; }
    }
    n
}
