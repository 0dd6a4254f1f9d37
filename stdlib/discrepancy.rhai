// Finding what the model is missing (the discrepancy workflow): measured data with a hidden effect,
// reading a folder of measured curves, and locating where a simulation disagrees with them.
//
//   import "discrepancy" as d;
//   let truth = d::make_data(dir, #{ effect: "plasticity", seed: 3 });
//   let data = d::read_data(dir);
//
// A data folder holds `index.csv` (`file,test,model,diameter_mm,primary_diameter_mm,speed_m_s`, one
// row per curve) and the curve files (`displacement_m,force_N`), as the workflow's interface asks.

import "lf" as lf;
import "rigs" as rigs;
import "refine" as refine;
import "group_fit" as gf;
import "curves" as curves;

// --- Data with a hidden effect ---

// The magnitudes make_data draws for each effect: parameter → [low, high, scale], scale "log"
// (log-uniform) or "linear" (uniform). Chosen for agglomerates of about 1 mm with 0.25 mm
// primaries, 0.2 mm of plate travel, E = 600 MPa, ε_break = 0.004; measured there as the RMS change
// of the force curve over the curve's peak force (same agglomerate, same E and ε_break, speed
// 0.4 m/s): compliance 19 % at 1e5 N/m, 3 % at 1e6 N/m (the agglomerate's own stiffness is about
// 5e4 N/m; 1e4 N/m leaves an eighth of the force); rolling 0.8 % at 0.05 and at 0.3 (it barely
// shows before a main break); plasticity 3.9 % at 0.1, 1.9 % at 0.2, 1.5 % at 0.3 (above 0.3 it
// hardly caps anything before the micro-crack yield at 0.95); viscosity 1.1 % at 0.1, 1.7 % at 0.8;
// coating 5.8 % at t/R = 0.3, s = 2 and 11.6 % at 0.45, 5 (at t/R = 0.15 no bond of a 1 mm
// agglomerate lies in the shell: no change at all); adhesion 0.7 % at 3 and 27 % at 10 times the
// bond strength; size_spread 18 % already at cv 0.05 (a spread packing is a different specimen);
// wall_friction 1.8 % at 0.05 and 1.4 % at 0.3 (base 0.8). For comparison, another agglomerate
// seed changes the peak force by about 25 %. Larger agglomerates need other ranges: pass
// `ranges`.
//
// `adhesion.force` is in units of the bond strength E·ε_break·π(d_b/2)² (d_b the bond diameter),
// the force one bond carries when it breaks, so that the attraction scales with the drawn E and
// ε_break; the truth reports it in N.
fn effect_ranges() {
    #{
        compliance: #{ stiffness: [1.0e5, 1.0e6, "log"] },
        rolling: #{ friction: [0.05, 0.3, "linear"] },
        plasticity: #{ fraction: [0.1, 0.3, "linear"] },
        viscosity: #{ damping: [0.1, 0.4, "linear"] },
        coating: #{ thickness: [0.3, 0.45, "linear"], stiffening: [2.0, 5.0, "log"] },
        adhesion: #{ force: [3.0, 10.0, "log"] },
        size_spread: #{ cv: [0.1, 0.3, "linear"] },
        wall_friction: #{ friction: [0.05, 0.3, "linear"] }
    }
}

// The defaults of make_data. The true E and ε_break are drawn log-uniform from a plausible part of
// the calibration box (LF: 100–3000 MPa, 0.001–0.02), near paper 001's 502 MPa and 0.0033, so the
// truth is neither at the box's edge nor absurd. Two speeds a factor 4 apart (viscosity's
// signature is the force rising with speed; 0.4 m/s keeps the inertia number of a 1 mm agglomerate
// near 1e-3). Noise 0.02 N: about 0.2 % of the curve's peak.
fn data_defaults() {
    #{
        effect: "draw", parameters: #{}, ranges: effect_ranges(), seed: 1, replicates: 3,
        speeds: [0.1, 0.4], noise: 0.02,
        youngs: [300.0e6, 1000.0e6], breakage_strain: [0.002, 0.006],
        diameter: 1.0e-3, primary_diameter: 0.25e-3, max_displacement: 0.2e-3,
        sample_spacing: 2.0e-6, dt_safety: 0.1, stop_fraction: 0.08, fixed: #{}, redraws: 2
    }
}

// The parameters of lf::parameters() a study may hold fixed: all but E and ε_break, which are
// drawn or fitted.
private fn holdable() {
    let known = lf::parameters();
    for key in ["youngs", "breakage_strain"] { known.remove(key); }
    known
}

// `fixed` checked: the parameters a study holds at other values than the defaults, in the true
// model and the fitted ones alike (e.g. #{ contact_yield_pressure: 100.0e6 }), keys of holdable().
private fn checked_fixed(what, fixed) {
    expect(what, "fixed", fixed, "map");
    let known = holdable();
    for key in fixed.keys() {
        if !(key in known) {
            throw `${what}: ``fixed``: ${key} is not a parameter the study can hold fixed (those of lf::parameters() but youngs and breakage_strain: ${known.keys()})`;
        }
        expect(what, `fixed.${key}`, fixed[key], "number");
    }
    fixed
}

// fixed (above) from the command line: each parameter of lf::parameters() but E and ε_break that
// `--set` gives (SI units, `--set contact_yield_pressure=100e6`).
fn fixed_from_args() {
    let fixed = #{};
    for key in holdable().keys() {
        let v = arg(key, ());
        if v != () { fixed[key] = v; }
    }
    checked_fixed("discrepancy::fixed_from_args", fixed)
}

// The draws of make_data, each under its own key (seed, what, k, j, i) so that the truth of one seed
// is the same whichever effect is hidden: data with and without an effect differ by the effect
// alone. what = 0: the model (k = 0 E, 1 ε_break, 2 the effect drawn, 3 its parameters, j = the
// parameter in alphabetical order); 1: the agglomerate seed of curve k; 2: the noise of curve k at
// sample j (i = 0, 1: the pair of Box–Muller).
private fn uniform(seed, what, k, j, i) {
    counter_uniform(seed, what, k, j, i)
}

// A value in [low, high] from u in (0, 1): uniform, or uniform in log for "log".
private fn drawn_in(range, u, what) {
    // Effect ranges carry more than the two bounds (a scale, a default): only those two count.
    let numeric = |x| ["f64", "i64"].contains(type_of(x));
    if type_of(range) != "array" || range.len() < 2 || !numeric.call(range[0]) || !numeric.call(range[1]) {
        throw `discrepancy::make_data: ``${what}`` must be a range [low, high], got ${range}`;
    }
    let lo = range[0].to_float();
    let hi = range[1].to_float();
    if !(lo > 0.0 && hi >= lo) {
        throw `discrepancy::make_data: range of ${what} ${range}: needs 0 < low <= high`;
    }
    let scale = if range.len() > 2 { range[2] } else { "log" };
    if scale == "log" {
        lo * (hi / lo) ** u
    } else if scale == "linear" {
        lo + (hi - lo) * u
    } else {
        throw `discrepancy::make_data: range of ${what}: scale "${scale}" (known: "log", "linear")`;
    }
}

// A standard normal number from two uniform ones (Box–Muller).
private fn normal(u1, u2) {
    sqrt(-2.0 * u1.ln()) * (2.0 * PI() * u2).cos()
}

private fn checked_options(opts) {
    let o = merge_options("discrepancy::make_data", opts, data_defaults());
    let library = effect_names();
    if o.effect == "draw" {
        // The library and "none", equally likely.
        let names = library + ["none"];
        let u = uniform(o.seed, 0, 2, 0, 0);
        o.effect = names[(u * names.len().to_float()).floor().to_int()];
    }
    if o.effect != "none" && !(o.effect in library) {
        throw `discrepancy::make_data: unknown effect "${o.effect}" (known: ${library}, "none", "draw")`;
    }
    if o.effect != "none" && !(o.effect in o.ranges) {
        throw `discrepancy::make_data: no range for effect "${o.effect}" in ``ranges```;
    }
    if type_of(o.replicates) != "i64" || o.replicates < 1 {
        throw `discrepancy::make_data: ``replicates`` = ${o.replicates}: needs a whole number >= 1`;
    }
    for key in ["speeds", "youngs", "breakage_strain"] {
        expect("discrepancy::make_data", key, o[key], "array of numbers");
    }
    if o.speeds.len() == 0 || o.speeds.some(|v| !(v.to_float() > 0.0)) {
        throw `discrepancy::make_data: ``speeds`` = ${o.speeds}: needs one or more speeds > 0`;
    }
    if type_of(o.redraws) != "i64" || o.redraws < 0 {
        throw `discrepancy::make_data: ``redraws`` = ${o.redraws}: needs a whole number >= 0`;
    }
    if !(o.noise.to_float() >= 0.0) {
        throw `discrepancy::make_data: ``noise`` = ${o.noise}: needs a standard deviation >= 0 [N]`;
    }
    checked_fixed("discrepancy::make_data", o.fixed);
    o
}

// The hidden effect's parameters: drawn from its ranges, then those of `given` (in the units of
// `dembpm info --effects`, adhesion's force in N).
private fn effect_parameters(o, youngs, breakage_strain) {
    if o.effect == "none" {
        return #{};
    }
    let ranges = o.ranges[o.effect];
    let keys = ranges.keys();
    keys.sort();
    let values = #{};
    for j in 0..keys.len() {
        let key = keys[j];
        values[key] = drawn_in(ranges[key], uniform(o.seed, 0, 3, j, 0), `${o.effect}.${key}`);
    }
    if o.effect == "adhesion" {
        let p = lf::parameters();
        let bond_radius = 0.5 * p.bond_diameter_ratio * o.primary_diameter;
        values.force *= youngs * breakage_strain * PI() * bond_radius * bond_radius;
    }
    values.mixin(o.parameters);
    values
}

private fn in_mm(length) {
    // Rounded to a picometre so that 0.8e-3 m reads 0.8 in the index, not 0.7999999999999999.
    (length / mm * 1.0e9).round() / 1.0e9
}

// The single-particle runs of make_data's design `o` (its checked options) at the base parameters
// `p` (and the design's `fixed` ones) with `effects`: one per plate speed and replicate, speed by
// speed, each replicate on its own agglomerate seed (the same for any `p` and `effects`). Returns
// #{ runs, seeds, rigs (each run's lf::rig() settings), parameters (those of every run) }.
private fn design_runs(o, p, effects) {
    let rig = lf::rig();
    for key in ["diameter", "primary_diameter", "max_displacement", "sample_spacing", "dt_safety", "stop_fraction"] {
        rig[key] = o[key];
    }
    rig.effects = effects;
    let runs = [];
    let seeds = [];
    let rigs = [];
    for s in 0..o.speeds.len() {
        for k in 0..o.replicates {
            let seed = specimen_seed(o, runs.len(), 0);
            let r = rig;
            r.speed = o.speeds[s].to_float();
            r.seed = seed;
            runs.push(lf::spt_options(o.fixed + p, r));
            seeds.push(seed);
            rigs.push(r);
        }
    }
    #{ runs: runs, seeds: seeds, rigs: rigs, parameters: o.fixed + p }
}

// The agglomerate seed of run `n` of a design `o`, at its `attempt`-th draw (0 the first; a redraw
// replaces a specimen whose simulation failed).
private fn specimen_seed(o, n, attempt) {
    1 + (uniform(o.seed, 1, n, attempt, 0) * 2147483646.0).floor().to_int()
}

// Writes a folder of "measured" single-particle curves made by a true model that the folder does
// not name: the LF model of scripts/spt.rhai with E and ε_break drawn from `youngs` and
// `breakage_strain` (log-uniform), one hidden effect (`effect`: a name of `effect_names()`, "none",
// or "draw": one of the library or none, equally likely) with magnitudes drawn from `ranges`
// (effect_ranges(); `parameters` sets some exactly), `replicates` curves at each of the `speeds`,
// each a different agglomerate (specimen scatter), plus Gaussian noise of standard deviation
// `noise` [N] on every force sample. Every draw comes from `seed` (counter_uniform, one key per
// quantity). Test settings: `diameter`, `primary_diameter`, `max_displacement`, `sample_spacing`,
// `dt_safety`, `stop_fraction` (SI, as lf::rig()); `fixed`: the other model parameters held at
// other values than lf::parameters() (checked_fixed). All runs are one batch. A specimen whose
// simulation fails (a blow-up at large overlap is not a measurement) is replaced by another
// agglomerate, up to `redraws` times, and the truth lists each replaced one; past that the call
// fails, naming the file and the error. `dir` receives only index.csv and the curves spt_1.csv,
// spt_2.csv, ... (speed by speed, replicates in order); it must not be the run's output folder,
// whose manifest records the script's arguments. Returns the truth
// (keep it elsewhere): `#{ effect, effect_parameters, youngs, breakage_strain, agglomerate_seeds
// (one per file, after any redraw), redrawn ([#{ file, seed, error }] per failed draw), files,
// speeds, replicates, noise, seed, fixed }`.
fn make_data(dir, opts) {
    expect("discrepancy::make_data", "dir", dir, "string");
    let o = checked_options(opts);
    if dir == out_dir() || dir == out_dir() + "/" {
        throw `discrepancy::make_data: ${dir} is the run's output folder, whose manifest names the run's arguments; use a folder inside it`;
    }
    let youngs = drawn_in(o.youngs, uniform(o.seed, 0, 0, 0, 0), "youngs");
    let breakage_strain = drawn_in(o.breakage_strain, uniform(o.seed, 0, 1, 0, 0), "breakage_strain");
    let hidden = effect_parameters(o, youngs, breakage_strain);
    let effects = #{};
    if o.effect != "none" {
        effects[o.effect] = hidden;
    }
    let design = design_runs(o, #{ youngs: youngs, breakage_strain: breakage_strain }, effects);
    let runs = design.runs;
    let seeds = design.seeds;
    let files = [];
    for n in 0..runs.len() { files.push(`spt_${n + 1}.csv`); }
    let results = rigs::spt_batch(runs);
    let redrawn = [];
    for attempt in 1..=o.redraws + 1 {
        let failed = [];
        for n in 0..results.len() { if "error" in results[n] { failed.push(n); } }
        if failed.len() == 0 { break; }
        if attempt > o.redraws {
            let n = failed[0];
            throw `discrepancy::make_data: run ${n} (${files[n]}) failed after ${o.redraws} redraws (set ``redraws`` for more): ${results[n].error}`;
        }
        let again = [];
        for n in failed {
            redrawn.push(#{ file: files[n], seed: seeds[n], error: results[n].error });
            seeds[n] = specimen_seed(o, n, attempt);
            let r = design.rigs[n];
            r.seed = seeds[n];
            again.push(lf::spt_options(design.parameters, r));
        }
        let fresh = rigs::spt_batch(again);
        for k in 0..failed.len() { results[failed[k]] = fresh[k]; }
    }
    create_dir(dir);
    let index = [];
    for n in 0..results.len() {
        let c = results[n].curve;
        let xs = c.x;
        let ys = c.y;
        for i in 0..ys.len() {
            let z = normal(uniform(o.seed, 2, n, i, 0), uniform(o.seed, 2, n, i, 1));
            ys[i] += o.noise.to_float() * z;
        }
        curve(xs, ys).save_csv(`${dir}/${files[n]}`, ["displacement_m", "force_N"]);
        index.push([files[n], "spt", "lf", in_mm(o.diameter), in_mm(o.primary_diameter), runs[n].speed]);
    }
    write_csv(`${dir}/index.csv`, index_columns(), index);
    #{ effect: o.effect, effect_parameters: hidden, youngs: youngs, breakage_strain: breakage_strain,
       agglomerate_seeds: seeds, redrawn: redrawn, files: files, speeds: o.speeds, replicates: o.replicates,
       noise: o.noise, seed: o.seed, fixed: o.fixed }
}

// --- Reading measured data ---

// The columns of index.csv, in order.
fn index_columns() {
    ["file", "test", "model", "diameter_mm", "primary_diameter_mm", "speed_m_s"]
}

private fn number_in(where, column, text) {
    let v = 0.0;
    let ok = true;
    try { v = parse_float(text); } catch { ok = false; }
    if !ok || !v.is_finite() {
        throw `discrepancy::read_data: ${where}, column ${column}: "${text}" is not a finite number`;
    }
    v
}

// The measured curves of a data folder: index.csv and the curve files it names, checked. Errors
// name the file, the row (row 1 is the first after the header), the column and the value: a folder
// without index.csv, an empty index, a missing column, a file named twice or missing, a test other
// than spt, a model other than lf or hf, a diameter, primary diameter or speed that is not a
// positive number, a primary diameter not below the diameter; a curve with fewer than 3 points, a
// value that is not a finite number (read_curve) or a displacement that decreases. Returns
// `#{ curves, notes }`: per row of the index, in order, `#{ file, path, test, model, diameter,
// primary_diameter, speed (SI), curve, group, replicates }`, where curves of the same test, model,
// sizes and speed form a group of replicates (`group` numbers them from 0 in order of first
// appearance); `notes` says where a group has one curve only: its noise must then come from the
// curve itself.
fn read_data(dir) {
    expect("discrepancy::read_data", "dir", dir, "string");
    let index = `${dir}/index.csv`;
    if !file_exists(index) {
        throw `discrepancy::read_data: ${dir}: no index.csv (one row per curve: ${index_columns()})`;
    }
    let table = read_csv(index);
    let at = #{};
    for name in index_columns() {
        let k = table.columns.index_of(name);
        if k < 0 {
            throw `discrepancy::read_data: ${index}: missing column "${name}" (found ${table.columns}; needed ${index_columns()})`;
        }
        at[name] = k;
    }
    if table.rows.len() == 0 {
        throw `discrepancy::read_data: ${index}: no rows (one per curve)`;
    }
    let curves = [];
    let keys = [];
    let counts = [];
    for r in 0..table.rows.len() {
        let row = table.rows[r];
        let where = `${index} row ${r + 1}`;
        let file = row[at.file];
        if file == "" {
            throw `discrepancy::read_data: ${where}, column file: empty`;
        }
        if curves.some(|c| c.file == file) {
            throw `discrepancy::read_data: ${where}, column file: "${file}" is named twice`;
        }
        let test = row[at.test];
        if test != "spt" {
            throw `discrepancy::read_data: ${where}, column test: unknown test "${test}" (known: spt)`;
        }
        let model = row[at.model];
        if model != "lf" && model != "hf" {
            throw `discrepancy::read_data: ${where}, column model: unknown model "${model}" (known: lf, hf)`;
        }
        let v = #{};
        for column in ["diameter_mm", "primary_diameter_mm", "speed_m_s"] {
            v[column] = number_in(where, column, row[at[column]]);
            if v[column] <= 0.0 {
                throw `discrepancy::read_data: ${where}, column ${column}: ${row[at[column]]} must be > 0`;
            }
        }
        if v.primary_diameter_mm >= v.diameter_mm {
            throw `discrepancy::read_data: ${where}: primary_diameter_mm ${v.primary_diameter_mm} must be below diameter_mm ${v.diameter_mm}`;
        }
        let path = `${dir}/${file}`;
        if !file_exists(path) {
            throw `discrepancy::read_data: ${where}, column file: no file ${path}`;
        }
        let c = read_curve(path);
        if c.len < 3 {
            throw `discrepancy::read_data: ${path}: ${c.len} points; a curve needs at least 3`;
        }
        let x = c.x;
        for i in 1..x.len() {
            if x[i] < x[i - 1] {
                throw `discrepancy::read_data: ${path}: displacement decreases at data line ${i + 1}: ${x[i]} after ${x[i - 1]} (a curve must not go back)`;
            }
        }
        let key = `${test} ${model} ${v.diameter_mm} ${v.primary_diameter_mm} ${v.speed_m_s}`;
        let group = keys.index_of(key);
        if group < 0 {
            group = keys.len();
            keys.push(key);
            counts.push(0);
        }
        counts[group] += 1;
        curves.push(#{ file: file, path: path, test: test, model: model, diameter: v.diameter_mm * mm,
                       primary_diameter: v.primary_diameter_mm * mm, speed: v.speed_m_s, curve: c,
                       group: group });
    }
    let notes = [];
    for g in 0..keys.len() {
        if counts[g] == 1 {
            let file = curves.filter(|c| c.group == g)[0].file;
            notes.push(`${file}: the only curve of its test, model, sizes and speed (${keys[g]}): no replicate scatter, so the noise will come from the curve itself`);
        }
    }
    for k in 0..curves.len() {
        curves[k].replicates = counts[curves[k].group];
    }
    #{ curves: curves, notes: notes }
}

// --- Where the model and the measurement disagree ---

// The residual of a group of replicate measurements against the simulation, where it is
// systematic, and by how much (discrepancy.md, step 2). `measured`: the replicate curves of one
// test; `simulated`: one simulated curve, or one per replicate; `n`: grid points. On a common grid
// over [0, the shortest measured range]:
// - residual r(x) = mean measured force − mean simulated force;
// - noise σ(x): with several replicates their scatter, σ = sd / √m (the standard error of the
//   mean); with one curve the high-frequency part of the residual, σ = sd(second differences) / √6
//   (for white noise the second difference has variance 6σ²), the same at every point —
//   approximate: interpolating a densely sampled curve onto the grid smooths its noise (0.040 N
//   measured for 0.05 N on 401 samples and 200 grid points, tests/discrepancy_data.rs);
// - regimes, from the mean measured curve with peak F_p at x_p: initial loading (F < 0.25 F_p
//   before x_p), pre-peak (0.25–0.9 F_p before x_p), peak (from 0.9 F_p before x_p until the force
//   first falls below 0.85 F_p, or the end), post-break (after that drop; absent without a drop);
// - per regime: `rms` [N], `mean` [N], `z` = mean / rms(σ) — the mean residual against the
//   noise, σ taken fully correlated along x, which specimen scatter is, so z is conservative —,
//   `runs` and `runs_z`, the number of runs of one sign and its Wald–Wolfowitz z-score (negative:
//   fewer sign changes than noise gives), and `systematic` = |z| > 2 and runs_z < −2.
// Returns `#{ grid, residual, noise, noise_from, regimes: [#{ name, from, to, points, rms, mean,
// z, runs, runs_z, systematic }], total_rms }`.
fn locate(measured, simulated, n) {
    expect("discrepancy::locate", "measured", measured, "array of curves");
    expect("discrepancy::locate", "simulated", simulated, "curve or array of curves");
    expect("discrepancy::locate", "n", n, "integer");
    if measured.len() == 0 {
        throw "discrepancy::locate: no measured curve";
    }
    if n < 8 {
        throw `discrepancy::locate: ${n} grid points; at least 8`;
    }
    let sims = if type_of(simulated) == "array" { simulated } else { [simulated] };
    let x_end = measured[0].x[measured[0].len - 1];
    for c in measured { x_end = min(x_end, c.x[c.len - 1]); }
    let grid = linspace(0.0, x_end, n);
    let m = measured.len();
    let f_meas = mean_on(grid, measured);
    let f_sim = mean_on(grid, sims);
    let r = [];
    for i in 0..n { r.push(f_meas[i] - f_sim[i]); }
    let noise = [];
    let noise_from = "";
    if m >= 2 {
        noise_from = "replicates";
        let ys = measured.map(|c| c.resample(grid).y);
        for i in 0..n {
            let ss = 0.0;
            for y in ys { ss += (y[i] - f_meas[i]) ** 2; }
            noise.push(sqrt(ss / (m - 1).to_float()) / sqrt(m.to_float()));
        }
    } else {
        noise_from = "curve";
        noise.pad(n, gf::curve_noise(r));
    }
    #{ grid: grid, residual: r, noise: noise, noise_from: noise_from,
       regimes: regimes_of(grid, f_meas, r, noise), total_rms: rms_of(r, 0, n) }
}

private fn rms_of(v, from, to) {
    let ss = 0.0;
    for i in from..to { ss += v[i] * v[i]; }
    sqrt(ss / (to - from).to_float())
}

// Index ranges of the four regimes on the mean measured force `f` (see locate).
private fn regimes_of(grid, f, r, noise) {
    let n = f.len();
    let k_peak = 0;
    for i in 0..n { if f[i] > f[k_peak] { k_peak = i; } }
    let f_peak = f[k_peak];
    let first_above = |level| {
        let k = 0;
        while k < k_peak && f[k] < level * f_peak { k += 1; }
        k
    };
    let a = first_above.call(0.25);
    let b = first_above.call(0.9);
    let c = k_peak;
    while c < n && f[c] >= 0.85 * f_peak { c += 1; }
    let spans = [["initial_loading", 0, a], ["pre_peak", a, b], ["peak", b, c], ["post_break", c, n]];
    let out = [];
    for s in spans {
        let from = s[1];
        let to = s[2];
        if to - from < 2 { continue; }
        let mean = 0.0;
        for i in from..to { mean += r[i]; }
        mean /= (to - from).to_float();
        let sigma = rms_of(noise, from, to);
        let z = if sigma > 0.0 { mean / sigma } else { 0.0 };
        let stats = sign_runs(r, from, to);
        out.push(#{ name: s[0], from: grid[from], to: grid[to - 1], points: to - from,
                    rms: rms_of(r, from, to), mean: mean, z: z, runs: stats.runs,
                    runs_z: stats.z, systematic: z.abs() > 2.0 && stats.z < -2.0 });
    }
    out
}

// Runs of one sign in r[from..to] (zeros skipped) and the Wald–Wolfowitz z-score of their number
// against signs in random order: μ = 2 n₊ n₋ / N + 1, σ² = (μ − 1)(μ − 2) / (N − 1).
private fn sign_runs(r, from, to) {
    let signs = [];
    for i in from..to { if r[i] != 0.0 { signs.push(r[i] > 0.0); } }
    let total = signs.len();
    if total < 2 { return #{ runs: total, z: 0.0 }; }
    let runs = 1;
    for i in 1..total { if signs[i] != signs[i - 1] { runs += 1; } }
    let plus = signs.filter(|s| s).len().to_float();
    let minus = total.to_float() - plus;
    if plus == 0.0 || minus == 0.0 {
        // One sign throughout: as few runs as there can be; the z-score of N points of one sign
        // against a fair coin, −√N, says how unlikely that is for noise.
        return #{ runs: runs, z: -sqrt(total.to_float()) };
    }
    let mu = 2.0 * plus * minus / total.to_float() + 1.0;
    let variance = (mu - 1.0) * (mu - 2.0) / (total - 1).to_float();
    #{ runs: runs, z: if variance > 0.0 { (runs.to_float() - mu) / sqrt(variance) } else { 0.0 } }
}

// --- Cases for tests and benchmarks ---

// Three magnitudes of each effect (weak, medium, strong) as make_data ranges of one value each,
// adhesion's force in units of the bond strength (as effect_ranges()).
fn magnitudes() {
    let one = |v| [v, v, "linear"];
    #{
        compliance: [#{ stiffness: one.call(1.0e6) }, #{ stiffness: one.call(3.0e5) }, #{ stiffness: one.call(1.0e5) }],
        rolling: [#{ friction: one.call(0.1) }, #{ friction: one.call(0.3) }, #{ friction: one.call(1.0) }],
        plasticity: [#{ fraction: one.call(0.3) }, #{ fraction: one.call(0.1) }, #{ fraction: one.call(0.03) }],
        viscosity: [#{ damping: one.call(0.1) }, #{ damping: one.call(0.3) }, #{ damping: one.call(1.0) }],
        coating: [#{ thickness: one.call(0.3), stiffening: one.call(2.0) },
                  #{ thickness: one.call(0.4), stiffening: one.call(3.0) },
                  #{ thickness: one.call(0.45), stiffening: one.call(5.0) }],
        adhesion: [#{ force: one.call(1.0) }, #{ force: one.call(3.0) }, #{ force: one.call(10.0) }],
        size_spread: [#{ cv: one.call(0.05) }, #{ cv: one.call(0.1) }, #{ cv: one.call(0.2) }],
        wall_friction: [#{ friction: one.call(0.4) }, #{ friction: one.call(0.2) }, #{ friction: one.call(0.01) }]
    }
}

// A small case, cheap enough for tests on two cores: `data`, options of make_data (0.8 mm
// agglomerates of 0.2 mm primaries, 0.2 mm of travel, fast plates, four replicates per speed), and
// `workflow`, options of run() (three specimens per group, short fits). About 800 simulations of
// some 0.3 CPU-seconds each, two minutes on two cores.
fn small_case() {
    #{
        data: #{ diameter: 0.8e-3, primary_diameter: 0.2e-3, max_displacement: 0.2e-3,
                 speeds: [0.8, 3.2], replicates: 4, sample_spacing: 2.0e-6 },
        workflow: #{ specimens: 3, particles: 6, iterations: 3, base_evaluations: 24, scan: 2,
                     effect_evaluations: 14 }
    }
}

// How far each effect moves the mean curve, in units of the specimen scatter: what data of a design
// could show before any is measured (docs/discrepancy.md, "What data can detect"). For each effect
// of `effects` (all), data without noise are made into `${dir}/<effect>` (make_data) from the same
// `seed` as data without it: the same specimens, E and ε_break; the effect at `magnitudes[effect]`
// (make_data ranges; the strong ones of magnitudes() where missing). Per group (plate speed),
// Δ = the mean with the effect − the mean without, against the scatter Σ of the specimens without
// it (group_fit): q = ΔᵀΣ⁻¹Δ for one specimen. The workflow compares a mean of m held-out
// replicates with a mean of simulated specimens; with as many of each, its z is about
// √(q·m / (2L)) / 2, L the scatter's correlation length, so m = ⌈8·L·z² / q⌉ held-out replicates
// per speed would reach `z`.
//
// At the true E and ε_break that count is a lower bound: the workflow's base fit moves them to take
// over what of Δ it can. So the base model (no effect, the same specimens) is refitted to the
// effect's means by Nelder–Mead over ln E and ε_break within the workflow's bounds, from the truth,
// in `refit_evaluations` (20; 0: none) evaluations, logged to `${dir}/<effect>/refit.json` so that
// a rerun resumes: `q_refit` is what is left, the signature a base fit cannot remove, and
// `replicates_needed_refit` the count from it. The objective of that fit is rough: an agglomerate
// under compression is chaotic, and `q_floor` is what chaos alone gives, the base at E·(1 + 10⁻⁴)
// against the base on the same specimens; a q_refit near it is no signature at all. The refitted
// base shares the effect data's specimens, which real data never do, so even that count is
// optimistic by the luck of a fitted specimen set (docs/discrepancy.md, Limits).
//
// `opts`: those of make_data (its `effect` and `noise` aside; `replicates` specimens per ensemble)
// and `effects`, `magnitudes`, `z` (2.5), `refit_evaluations`. Returns per effect, the largest
// q_refit (or q without a refit) first: #{ effect, parameters, q (per speed), q_total, change (RMS
// of Δ over all points [N]), length (the scatter's correlation length in grid points),
// replicates_needed, and with a refit q_refit (per speed), q_refit_total, refit #{ youngs,
// breakage_strain, evaluations }, replicates_needed_refit, q_floor (per speed), q_floor_total (or
// floor_error where a specimen of the nudged base fails) }; an effect whose data fail has `error`
// instead.
fn signatures(dir, opts) {
    expect("discrepancy::signatures", "dir", dir, "string");
    expect("discrepancy::signatures", "opts", opts, "map");
    let o = opts;
    let effects = o.effects ?? effect_names();
    let given = o.magnitudes ?? #{};
    let z = o.z ?? 2.5;
    let refits = o.refit_evaluations ?? 20;
    if type_of(refits) != "i64" || refits < 0 {
        throw `discrepancy::signatures: ``refit_evaluations`` = ${refits}: needs a whole number >= 0 (0: no refit)`;
    }
    for key in ["effects", "magnitudes", "z", "refit_evaluations"] { o.remove(key); }
    o.noise = 0.0;
    let strong = magnitudes();
    let data_with = |effect| {
        let settings = o;
        settings.effect = effect;
        if effect != "none" {
            settings.ranges = #{};
            settings.ranges[effect] = given[effect] ?? strong[effect][2];
        }
        let truth = make_data(`${dir}/${effect}`, settings);
        #{ data: read_data(`${dir}/${effect}`), truth: truth }
    };
    let without = data_with.call("none");
    let problem = gf::problem(without.data, #{ points: 60 });
    let length = gf::scatter_length(problem).max(1);
    let needed = |q| if q > 0.0 { (8.0 * length.to_float() * z * z / q).ceiling().to_int().max(1) } else { () };
    let design = o;
    design.effect = "none";
    design = checked_options(design);
    // What chaos alone gives after a fit: the base at E·(1 + 10⁻⁴) on the same specimens against the
    // base (docs/discrepancy.md, Limits: a change this small moves a specimen's curve as much as a
    // large one).
    // A specimen of the nudged base that fails leaves the floor unmeasured, with the failure said.
    let floor = ();
    let floor_error = ();
    if refits > 0 {
        let x = [without.truth.youngs.ln() + 1.0e-4, without.truth.breakage_strain];
        let nudged = base_means(problem, design, [x])[0];
        if type_of(nudged) == "map" { floor_error = nudged.error; }
        else { floor = q_per_group(problem, nudged, problem.groups.map(|g| g.mean)); }
    }
    let out = [];
    for effect in effects {
        let made = ();
        try { made = data_with.call(effect); } catch (e) { out.push(#{ effect: effect, error: `${e}` }); continue; }
        let means = [];
        for g in 0..problem.groups.len() {
            let mine = made.data.curves.filter(|c| c.group == g);
            means.push(mean_on(problem.groups[g].grid, mine.map(|c| c.curve)));
        }
        let q = q_per_group(problem, means, problem.groups.map(|g| g.mean));
        let total = q.reduce(|t, v| t + v, 0.0);
        let ss = 0.0;
        let n = 0;
        for g in 0..means.len() {
            for i in 0..means[g].len() { ss += (means[g][i] - problem.groups[g].mean[i]) ** 2; n += 1; }
        }
        let row = #{ effect: effect, parameters: made.truth.effect_parameters, q: q, q_total: total,
                     change: sqrt(ss / n.to_float()), length: length,
                     replicates_needed: needed.call(total) };
        if refits > 0 {
            let x0 = [made.truth.youngs.ln(), made.truth.breakage_strain];
            let r = refit_base(problem, design, means, x0, q, refits, `${dir}/${effect}/refit.json`);
            row.q_refit = r.q;
            row.q_refit_total = r.q.reduce(|t, v| t + v, 0.0);
            row.refit = #{ youngs: r.x[0].exp(), breakage_strain: r.x[1], evaluations: r.evaluations };
            row.replicates_needed_refit = needed.call(row.q_refit_total);
            row.q_floor = floor;
            row.q_floor_total = if floor == () { () } else { floor.reduce(|t, v| t + v, 0.0) };
            if floor_error != () { row.floor_error = floor_error; }
        }
        out.push(row);
    }
    let key = |r| r.q_refit_total ?? r.q_total ?? -1.0;
    out.sort(|a, b| { let qa = key.call(a); let qb = key.call(b);
                      if qa > qb { -1 } else if qa < qb { 1 } else { 0 } });
    out
}

// The mean of `curves` on `grid`.
private fn mean_on(grid, curves) {
    let sum = [];
    sum.pad(grid.len(), 0.0);
    for c in curves {
        let y = c.resample(grid).y;
        for i in 0..y.len() { sum[i] += y[i] / curves.len().to_float(); }
    }
    sum
}

// Per group, q = ΔᵀΣ⁻¹Δ of Δ = means[g] − base[g] in the scatter of one specimen of the group.
private fn q_per_group(problem, means, base) {
    let q = [];
    for g in 0..problem.groups.len() {
        let d = [];
        for i in 0..means[g].len() { d.push(means[g][i] - base[g][i]); }
        q.push(gf::whitened_square(problem.groups[g], d, 1.0));
    }
    q
}

// The base model (no effect) on the specimens of `design` at each x = [ln E, ε_break] of `xs`: per
// point its mean curve per group, or the first failure (a map with `error`); all points as one
// batch. The groups come in the order of the design's speeds (make_data writes them so; read_data
// keeps it).
private fn base_means(problem, design, xs) {
    let count = design.speeds.len() * design.replicates;
    let runs = [];
    for x in xs {
        runs += design_runs(design, #{ youngs: x[0].exp(), breakage_strain: x[1] }, #{}).runs;
    }
    let results = if runs.len() > 0 { rigs::spt_batch(runs) } else { [] };
    let out = [];
    for j in 0..xs.len() {
        let part = results.extract(j * count, count);
        let failed = part.filter(|r| "error" in r);
        if failed.len() > 0 {
            out.push(#{ error: failed[0].error });
            continue;
        }
        let at = [];
        for s in 0..design.speeds.len() {
            let mine = part.extract(s * design.replicates, design.replicates);
            at.push(mean_on(problem.groups[s].grid, mine.map(|r| r.curve)));
        }
        out.push(at);
    }
    out
}

// The base model refitted to the group `means`: Nelder–Mead over x = [ln E, ε_break] within the
// workflow's bounds from x0, where q per group is `q0`, in `budget` evaluations, logged to
// `checkpoint`. Returns #{ x, q (per group at x), evaluations }.
private fn refit_base(problem, design, means, x0, q0, budget, checkpoint) {
    let b = workflow_defaults().bounds;
    let total = |q| q.reduce(|t, v| t + v, 0.0);
    let key = |x| `${x}`;
    let seen = #{};
    seen[key.call(x0)] = q0;
    let q_at = |xs| {
        let todo = xs.filter(|x| !(key.call(x) in seen));
        let at = base_means(problem, design, todo);
        for j in 0..todo.len() {
            seen[key.call(todo[j])] = if type_of(at[j]) == "map" { at[j] } else { q_per_group(problem, means, at[j]) };
        }
        xs.map(|x| seen[key.call(x)])
    };
    let objective = |xs| q_at.call(xs).map(|q| if type_of(q) == "map" { q } else { total.call(q) });
    let nm = refine::nelder_mead(objective, x0,
                                 #{ bounds: [[b.youngs[0].ln(), b.youngs[1].ln()], b.breakage_strain],
                                    f0: total.call(q0), max_evaluations: budget, checkpoint: checkpoint,
                                    failed: "penalty", penalty: 1.0e12 });
    #{ x: nm.x, q: q_at.call([nm.x])[0], evaluations: nm.evaluations }
}

// --- The workflow: calibrate, locate, try each effect, decide, show ---

// The defaults of run(). `specimens`: simulated agglomerates per group (their mean stands for the
// measured mean); `points`: grid points per group; `bounds`: the base model's free parameters
// (discrepancy.md: LF Young's modulus 100–3000 MPa, breakage strain 0.001–0.02); the base fit, a
// swarm of `particles` × `iterations` then Nelder–Mead, within `base_evaluations`; each effect's
// fit, `scan` values of its parameters at three moduli about the base optimum then Nelder–Mead
// over all its coordinates, within `effect_evaluations`; `effects` tried and their fit `ranges`
// (group_fit::fit_ranges()); the simulations' `sample_spacing`, `dt_safety`, `stop_fraction`;
// `z`: the significance a held-out improvement needs (2.5: a one-sided 5 % shared among the eight
// effects tried, Bonferroni); `bic`: the BIC drop that names an effect
// when nothing is held out (6: "strong" on Kass and Raftery's 1995 scale); `least_reach`: the
// fraction of the travel an unseen simulation that failed part-way must have reached for the
// held-out comparisons to run over the travel all reached (0.5: below half the curve the effects
// barely differ, docs/discrepancy.md); `checkpoint`: the cache
// file of simulations ("" for none); `fresh`: ignore it; `report`: a folder for discrepancy.json,
// report.md and the plots ("" for none); `fixed`: the model parameters held at other values than
// lf::parameters() in every simulation (checked_fixed; the data's own, where they were made so),
// reported with the fitted ones.
fn workflow_defaults() {
    #{
        specimens: 3, seed: 1, points: 60,
        bounds: #{ youngs: [100.0e6, 3000.0e6], breakage_strain: [0.001, 0.02] },
        particles: 6, iterations: 4, base_evaluations: 40, scan: 3, effect_evaluations: 24,
        effects: effect_names(), ranges: gf::fit_ranges(),
        sample_spacing: 2.0e-6, dt_safety: 0.1, stop_fraction: 0.08,
        z: 2.5, bic: 6.0, least_reach: 0.5, checkpoint: "", fresh: false, report: "", fixed: #{}
    }
}

private fn workflow_options(opts) {
    let o = merge_options("discrepancy::run", opts, workflow_defaults());
    let library = effect_names();
    for e in o.effects {
        if !(e in library) {
            throw `discrepancy::run: ``effects``: unknown effect "${e}" (known: ${library})`;
        }
    }
    for key in ["specimens", "points", "particles", "iterations", "base_evaluations", "scan",
                "effect_evaluations"] {
        if type_of(o[key]) != "i64" || o[key] < 1 {
            throw `discrepancy::run: ``${key}`` = ${o[key]}: needs a whole number >= 1`;
        }
    }
    if o.points < 8 {
        throw `discrepancy::run: ``points`` = ${o.points}: at least 8`;
    }
    if type_of(o.least_reach) != "f64" || !(o.least_reach > 0.0 && o.least_reach <= 1.0) {
        throw `discrepancy::run: ``least_reach`` = ${o.least_reach}: needs a fraction of the travel in (0, 1]`;
    }
    if o.effect_evaluations <= 3 * o.scan + 1 {
        throw `discrepancy::run: ``effect_evaluations`` = ${o.effect_evaluations} must exceed 3 × ``scan`` + 1 = ${3 * o.scan + 1} (the scan's tests)`;
    }
    checked_fixed("discrepancy::run", o.fixed);
    o
}

// The simulations of `models` through the cache `this` (group_fit::simulate), which keeps them.
private fn simulated(problem, o, models) {
    let r = gf::simulate(this, problem, o, models);
    this.models = r.cache.models;
    this.simulations = r.cache.simulations;
    this.seconds = r.cache.seconds;
    r.sims
}

// The objective of a fit in coordinates `spec`: each point's misfit to the fitted curves in units of
// their scatter (group_fit::score), the simulations through the cache `this`.
private fn misfits(problem, o, spec, points) {
    let sims = this.simulated(problem, o, points.map(|x| gf::model_at(spec, x)));
    sims.map(|s| gf::score(problem, s, "fit", o.specimens))
}

// Per group: the residual of the measured mean against a simulation, its noise (the standard error
// of the mean of the replicates; a lone curve's own noise) and the regimes of locate().
private fn located(problem, sim) {
    let out = [];
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        let r = [];
        for i in 0..group.grid.len() { r.push(group.mean[i] - sim.curves[g][i]); }
        let root_m = sqrt(group.m.to_float());
        let noise = group.sd.map(|s| s / root_m);
        out.push(#{ group: g, speed: group.rig.speed, files: group.files,
                    regimes: regimes_of(group.grid, group.mean, r, noise), residual: r,
                    total_rms: rms_of(r, 0, r.len()) });
    }
    out
}

// A gap: the RMS force difference over all curves and per regime (pooled over the groups), and
// `beyond_noise` = √max(total² − noise², 0), the part that the scatter of the measured mean
// (sd² / m) and of the simulated mean (sd² / specimens, the measured specimens' scatter standing in
// for the simulated ones') cannot explain: a perfect model still leaves `noise`.
private fn gap_of(problem, sim, specimens) {
    let groups = located(problem, sim);
    let per = #{};
    for g in groups {
        for reg in g.regimes {
            if !(reg.name in per) { per[reg.name] = #{ ss: 0.0, points: 0 }; }
            per[reg.name].ss += reg.rms * reg.rms * reg.points.to_float();
            per[reg.name].points += reg.points;
        }
    }
    let regimes = #{};
    for name in per.keys() { regimes[name] = sqrt(per[name].ss / per[name].points.to_float()); }
    let noise = 0.0;
    let n = 0;
    for g in problem.groups {
        for v in g.sd { noise += v * v * (1.0 / g.m.to_float() + 1.0 / specimens.to_float()); n += 1; }
    }
    let noise = sqrt(noise / n.to_float());
    let total = gf::misfit(problem, sim, "all");
    #{ total: total, noise: noise, beyond_noise: sqrt((total * total - noise * noise).max(0.0)),
       regimes: regimes }
}

// The held-out comparison of two simulations a and b: the drop of the held-out misfit from a to b
// and its z-score against the scatter. Per group, with Σ the covariance of the held-out mean minus a
// simulated mean (the scatter of both: group_fit::whitened_square with the share 1/m_held +
// 1/specimens, so that a model that moves its own specimens, as size_spread does, or bends the curve
// towards their error does not count as better) and the held-out mean h = μ + ε:
// Q(h − a) − Q(h − b) = Q(b − a) + 2(b − a)ᵀΣ⁻¹ε when b is the truth, and the noise term has the
// variance 4·Q(b − a) for independent points, about L times that for points correlated over L
// (`length`: the scatter's correlation length, which Σ does not carry). So
// z = drop / (2√(L·Q(b − a))): the whitened distance between the two models over the noise,
// positive where b is nearer the held-out curves.
private fn held_out_z(problem, a, b, length, specimens) {
    if a.error != "" || b.error != "" { return #{ drop: 0.0, z: 0.0 }; }
    let drop = 0.0;
    let apart = 0.0;
    let n = 0;
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        if group.held_mean == () { continue; }
        let share = 1.0 / group.held.len().to_float() + 1.0 / specimens.to_float();
        let ra = [];
        let rb = [];
        let d = [];
        // Over the travel both reached (simulations cut by group_fit::upto).
        let points = a.curves[g].len().min(b.curves[g].len());
        for i in 0..points {
            ra.push(group.held_mean[i] - a.curves[g][i]);
            rb.push(group.held_mean[i] - b.curves[g][i]);
            d.push(b.curves[g][i] - a.curves[g][i]);
        }
        drop += gf::whitened_square(group, ra, share) - gf::whitened_square(group, rb, share);
        apart += gf::whitened_square(group, d, share);
        n += points;
    }
    if n == 0 || apart <= 0.0 { return #{ drop: 0.0, z: 0.0 }; }
    #{ drop: drop / n.to_float(), z: drop / (2.0 * sqrt(length.to_float() * apart)) }
}

// The held-out replicates per group that would lift an improvement of held-out significance `z`,
// measured with `held` replicates per group (a mean count where groups differ) against `specimens`
// unseen simulated specimens, to `target`. Every term of held_out_z's drop and of its spread
// scales as 1/share, share = 1/held + 1/specimens (the variance of a held-out mean against a
// simulated one, in units of one specimen's scatter), so z scales as 1/sqrt(share): replicates
// shrink only the first term, and no number of them takes z past z·sqrt(share·specimens), where
// the simulated mean's own scatter is all that is left. Returns #{ replicates_needed (() where no
// number suffices or z shows no improvement), z_unlimited (that limit), balanced_needed (the n
// held-out replicates per group that, against as many unseen specimens, reach `target`: share
// 2/n; () where z shows no improvement) }.
fn replicates_for(z, held, specimens, target) {
    expect("discrepancy::replicates_for", "z", z, "number");
    for pair in [["held", held], ["specimens", specimens], ["target", target]] {
        expect("discrepancy::replicates_for", pair[0], pair[1], "number");
        if !(pair[1].to_float() > 0.0) {
            throw `discrepancy::replicates_for: ``${pair[0]}`` is ${pair[1]}; it must be positive`;
        }
    }
    let floor = 1.0 / specimens.to_float();
    let share = 1.0 / held.to_float() + floor;
    let z = z.to_float();
    let limit = z * sqrt(share / floor);
    if z <= 0.0 { return #{ replicates_needed: (), z_unlimited: limit, balanced_needed: () }; }
    // The share at which z reaches the target.
    let wanted = share * (z / target.to_float()) ** 2;
    let balanced = (2.0 / wanted).ceiling().to_int();
    let needed = if z >= target.to_float() { held.to_float().ceiling().to_int() }
                 else if limit < target.to_float() { () }
                 else { (1.0 / (wanted - floor)).ceiling().to_int() };
    #{ replicates_needed: needed, z_unlimited: limit, balanced_needed: balanced }
}

// Why an effect's held-out test cannot be made, or () where it can: the first of `parts` ([what,
// simulation] pairs: the effect's fit, the base, the base at the fit's E and ε_break, each on the
// unseen specimens) that failed before the travel they are compared over (a failed simulation
// leaves z at 0, so the effect cannot qualify, and the report says why rather than show a bare 0).
fn held_out_failure(parts) {
    expect("discrepancy::held_out_failure", "parts", parts, "array of arrays");
    for part in parts {
        if type_of(part) != "array" || part.len() != 2 || type_of(part[0]) != "string" || type_of(part[1]) != "map" {
            throw `discrepancy::held_out_failure: ``parts``: ${part} is not a [what, simulation] pair`;
        }
        let error = part[1].error ?? "";
        if error != "" { return `${part[0]} on the unseen specimens: ${error}`; }
    }
    ()
}

// Bayesian information criterion of a fit with k parameters on n_eff independent points.
private fn bic(fit_rms, k, n_eff) {
    n_eff * (fit_rms * fit_rms).max(1.0e-300).ln() + k.to_float() * n_eff.ln()
}

// One effect fitted from the base optimum. The effect's parameters are scanned at their weakest
// (with the base's parameters: nearly the base model) and at `scan` values along the diagonal of
// their box, each with Young's modulus at the base value and at 1.5 times above and below it (an effect that stiffens or softens the agglomerate is otherwise masked by the
// base fit's modulus, which absorbed it), then Nelder–Mead runs over all coordinates from the best
// scanned point. `misfit_of` and `simulate_at` are the workflow's closures over its cache.
private fn fit_effect(misfit_of, simulate_at, problem, o, effect, base) {
    let spec = gf::coordinates(o.bounds, effect, o.ranges,
                               gf::bond_strength(base.model, problem.groups[0].rig.primary_diameter));
    let extra = spec.len() - 2;
    let weakest = base.x;
    for j in 2..spec.len() { weakest.push(spec[j].weakest); }
    let points = [weakest];
    for k in 0..o.scan {
        let t = (k + 1).to_float() / (o.scan + 1).to_float();
        for factor in [1.0, 1.5, 1.0 / 1.5] {
            let x = base.x;
            x[0] = (x[0] + factor.ln()).max(spec[0].low).min(spec[0].high);
            for j in 2..spec.len() { x.push(spec[j].low + t * (spec[j].high - spec[j].low)); }
            points.push(x);
        }
    }
    let done = 0;
    let total = o.effect_evaluations;
    let label = `3/5 ${effect}`;
    let objective = |xs| {
        let f = misfit_of.call(spec, xs);
        done += xs.len();
        progress(label, done.min(total - 1), total);
        f
    };
    let scanned = objective.call(points);
    let best = 0;
    for k in 0..scanned.len() { if scanned[k] < scanned[best] { best = k; } }
    let step = [0.1, 0.1];
    for j in 0..extra { step.push(0.2); }
    let nm = refine::nelder_mead(objective, points[best],
                                 #{ bounds: gf::box_of(spec), step: step, f0: scanned[best],
                                    max_evaluations: o.effect_evaluations - points.len() });
    progress(label, total, total);
    let model = gf::model_at(spec, nm.x);
    #{ effect: effect, spec: spec, x: nm.x, model: model, k: spec.len(),
       evaluations: points.len() + nm.evaluations, sim: simulate_at.call(problem, [model])[0] }
}

// The conditions a separating measurement may change, each a copy of the problem's groups at other
// settings: the plate speed four times above the fastest and below the slowest measured, and 1.5
// times the plate travel.
private fn conditions(problem) {
    let speeds = problem.groups.map(|g| g.rig.speed);
    let fast = speeds.reduce(|a, v| a.max(v), 0.0);
    let slow = speeds.reduce(|a, v| a.min(v), 1.0e300);
    let first = problem.groups[0];
    let at = |what, speed, travel| {
        let g = first;
        g.rig.speed = speed;
        g.rig.max_displacement = travel;
        g.grid = linspace(0.0, travel, first.grid.len());
        #{ what: what, speed: speed, travel: travel, problem: #{ groups: [g], tag: what } }
    };
    let travel = first.rig.max_displacement;
    [at.call(`plate speed ${4.0 * fast} m/s`, 4.0 * fast, travel),
     at.call(`plate speed ${slow / 4.0} m/s`, slow / 4.0, travel),
     at.call(`plate travel ${1.5 * travel / mm} mm`, first.rig.speed, 1.5 * travel)]
}

// The measurement that tells two fitted effects a and b apart best: each condition simulated with
// both, their difference against the scatter of the mean of as many replicates as the first group
// has (named only where it reaches twice that scatter); the measured conditions for comparison.
// Where a simulation failed part-way (a longer travel runs into the blow-ups of large overlaps),
// the two are compared over the travel both reached, if that is at least the fraction `least` of
// it, and the option says how far that was.
private fn separating(simulate_at, problem, a, b, least) {
    let first = problem.groups[0];
    let sigma = rms_of(first.sd, 0, first.sd.len()) / sqrt(first.m.to_float());
    let difference = |p, sa, sb| {
        let ss = 0.0;
        let n = 0;
        for g in 0..p.groups.len() {
            for i in 0..sa.curves[g].len().min(sb.curves[g].len()) { ss += (sa.curves[g][i] - sb.curves[g][i]) ** 2; n += 1; }
        }
        sqrt(ss / n.to_float())
    };
    let now = difference.call(problem, a.sim, b.sim);
    let options = [];
    for c in conditions(problem) {
        let both = simulate_at.call(c.problem, [a.model, b.model]);
        let reach = gf::common_reach(c.problem, both, least);
        let sims = both.map(|s| gf::upto(s, reach));
        if sims[0].error != "" || sims[1].error != "" { continue; }
        let d = difference.call(c.problem, sims[0], sims[1]);
        let option = #{ measurement: c.what, difference: d, ratio: if sigma > 0.0 { d / sigma } else { 0.0 } };
        if sims.some(|s| (s.cut_by ?? "") != "") { option.reached = c.problem.groups[0].grid[reach[0] - 1]; }
        options.push(option);
    }
    options.sort(|x, y| if x.ratio > y.ratio { -1 } else if x.ratio < y.ratio { 1 } else { 0 });
    // A measurement separates them only where the fits differ by twice the scatter of the mean.
    let separates = options.len() > 0 && options[0].ratio >= 2.0;
    #{ best: if separates { options[0].measurement }
             else { "none of those tried (plate speed ×4 and ÷4, travel ×1.5): more replicates" },
       measured_difference: now, noise: sigma, options: options }
}

// Runs the discrepancy workflow on the data folder `dir` (discrepancy.md): calibrates the base
// model, locates the disagreement, fits each effect of `effects` from the base optimum, names the
// one whose held-out improvement is significant and largest (or "none", or two that fit alike
// with the measurement that would separate them), and shows the gap before and after. Options:
// workflow_defaults(). Returns the map written to discrepancy.json.
fn run(dir, opts) {
    expect("discrepancy::run", "dir", dir, "string");
    let o = workflow_options(opts);
    if o.report != "" { create_dir(o.report); }
    let data = read_data(dir);
    let problem = gf::problem(data, o);
    let cache = gf::cache(problem, o, o.checkpoint, o.fresh);

    // 1. The base model.
    let spec0 = gf::coordinates(o.bounds, "", o.ranges, 0.0);
    let done = 0;
    let total = o.base_evaluations;
    // The cache is shared by these closures: whatever fit calls them, it keeps every simulation.
    let misfit_of = |spec, xs| cache.misfits(problem, o, spec, xs);
    let simulate_at = |p, models| cache.simulated(p, o, models);
    let base_objective = |xs| {
        let f = misfit_of.call(spec0, xs);
        done += xs.len();
        progress("1/5 base fit", done.min(total - 1), total);
        f
    };
    let fit0 = refine::fit(base_objective, #{ bounds: gf::box_of(spec0), particles: o.particles,
                                               iterations: o.iterations, seed: o.seed,
                                               max_evaluations: o.base_evaluations, restarts: 2 });
    progress("1/5 base fit", total, total);
    let base = #{ effect: "", spec: spec0, x: fit0.x, model: gf::model_at(spec0, fit0.x), k: 2,
                  evaluations: fit0.evaluations };

    // 3. Each effect, from the base optimum.
    let fits = [];
    for effect in o.effects { fits.push(fit_effect(misfit_of, simulate_at, problem, o, effect, base)); }
    // An effect's fit also moves E and ε_break: where that alone fits better than the base
    // optimum, the base was not at its optimum, and comparing against it would credit the effect
    // with the base's own improvement. The base is re-evaluated at every effect fit's E and
    // ε_break (one batch), and the best of them becomes the base.
    let starts = fits.map(|f| [f.x[0], f.x[1]]);
    let again = misfit_of.call(spec0, starts);
    let best_f = fit0.f;
    for k in 0..starts.len() {
        if again[k] < best_f {
            best_f = again[k];
            base.x = starts[k];
        }
    }
    base.model = gf::model_at(spec0, base.x);
    base.evaluations += starts.len();
    base.sim = simulate_at.call(problem, [base.model])[0];
    // The held-out comparison runs on unseen specimens, twice as many as were fitted (the seeds
    // after the fitted ones), one batch for the base, every fit, and the base at every fit's E and
    // ε_break. A fit chose its
    // parameters on the fitted specimens, and the chaos of a compression makes every parameter set
    // a new draw of their error (E changed by 0.01 % changes a curve as much as by 1 %), so a fit is
    // also a search for a lucky set of specimens; scored on specimens it never saw, none is credited
    // with that luck; and twice as many make an unlucky set rarer, since every effect is compared
    // with the same base simulation (a tenth more simulations). And an effect must beat the base model at its own E and ε_break too, on those
    // specimens: a fit that only found a better E and ε_break than the base fit did (a few dozen
    // evaluations of a noisy objective need not reach the optimum) has an effect that did nothing.
    // With nothing held out the decision rests on the BIC of the fitted specimens alone, and the
    // fitted simulations stand in below.
    let held = problem.split != "none";
    let held_reach = problem.groups.map(|g| g.grid.len());
    let own_bases = starts.map(|x| gf::model_at(spec0, x));
    let on_unseen = [base.sim] + fits.map(|f| f.sim) + fits.map(|f| base.sim);
    let unseen = o;
    if held {
        unseen.seed = o.seed + o.specimens;
        unseen.specimens = 2 * o.specimens;
        let unseen_problem = problem;
        // Tagged with the seeds: the cache keys its entries by tag and model alone.
        unseen_problem.tag = `unseen specimens ${unseen.seed}+${unseen.specimens} `;
        on_unseen = cache.simulated(unseen_problem, unseen,
                                    [base.model] + fits.map(|f| f.model) + own_bases);
        // A specimen that blew up late (a Hertz contact at 60-70 % overlap releasing its energy,
        // docs/discrepancy.md) would leave its model untested: all are compared over the travel
        // every one of them reached, unless one failed before `least_reach` of it.
        held_reach = gf::common_reach(problem, on_unseen, o.least_reach);
        on_unseen = on_unseen.map(|s| gf::upto(s, held_reach));
    }
    let cut_notes = [];
    let labels = ["the base"] + fits.map(|f| `${f.effect}'s fit`)
                 + fits.map(|f| `the base at ${f.effect}'s E and ε_break`);
    for k in 0..on_unseen.len() {
        let why = on_unseen[k].cut_by ?? "";
        if why != "" { cut_notes.push(`${labels[k]} failed late on the unseen specimens: ${why}`); }
    }
    let held_travel = [];
    for g in 0..problem.groups.len() {
        let grid = problem.groups[g].grid;
        held_travel.push(if held_reach[g] > 0 { grid[held_reach[g] - 1] } else { 0.0 });
    }
    if cut_notes.len() > 0 {
        let parts = "";
        for g in 0..held_travel.len() {
            let grid = problem.groups[g].grid;
            if parts != "" { parts += ", "; }
            parts += `${in_mm(held_travel[g])} of ${in_mm(grid[grid.len() - 1])} mm`;
        }
        cut_notes.insert(0, `held-out comparisons over the travel every unseen simulation reached (per group: ${parts}):`);
    }
    base.held_sim = on_unseen[0];
    for k in 0..fits.len() {
        fits[k].held_sim = on_unseen[1 + k];
        fits[k].own_base_sim = on_unseen[1 + fits.len() + k];
    }

    // 2. Where it disagrees (against the final base).
    let where = located(problem, base.sim);
    // Points per independent one: from the replicates' scatter, or with none, from the residual.
    let length = gf::scatter_length(problem);
    if length == 0 { length = gf::correlation_length(gf::residuals(problem, base.sim, "fit")); }
    let n_fit = 0;
    for g in problem.groups { if g.fit_mean != () { n_fit += g.grid.len(); } }
    let n_eff = (n_fit.to_float() / length.to_float()).max(2.0);
    let score = |f| {
        let fit = gf::score(problem, f.sim, "fit", o.specimens);
        #{ fit: gf::misfit(problem, f.sim, "fit"), fit_score: fit,
           held_out: if held { gf::misfit(problem, f.held_sim, "held") } else { () },
           held_out_score: if held { gf::score(problem, f.held_sim, "held", unseen.specimens) } else { () },
           bic: bic(fit, f.k, n_eff) }
    };
    let base_score = score.call(base);

    // 3, scored: held out and by the information criterion.
    let tried = [];
    for f in fits {
        let s = score.call(f);
        let against_base = held_out_z(problem, base.held_sim, f.held_sim, length, unseen.specimens);
        let against_own = held_out_z(problem, f.own_base_sim, f.held_sim, length, unseen.specimens);
        let z = if against_own.z < against_base.z { against_own } else { against_base };
        let qualifies = if held { z.z >= o.z && s.bic < base_score.bic }
                        else { base_score.bic - s.bic >= o.bic };
        let failure = if held { held_out_failure([["the effect's fit", f.held_sim], ["the base", base.held_sim],
                                                   ["the base at the fit's E and ε_break", f.own_base_sim]]) }
                      else { () };
        tried.push(#{ effect: f.effect, fit: f, score: s, z: z.z, drop: z.drop, qualifies: qualifies,
                      z_parts: [against_base.z, against_own.z], failure: failure });
        let failed = if failure == () { "" } else { `; held-out test not possible: ${failure}` };
        print(`discrepancy: ${f.effect}: fit ${s.fit} N, held out ${s.held_out} N (score ${s.held_out_score}, z ${z.z}), BIC ${s.bic - base_score.bic} against the base${failed}`);
    }
    // Best first: by held-out score, or by BIC where nothing is held out.
    let key = |t| if held { t.score.held_out_score } else { t.score.bic };
    tried.sort(|a, b| { let ka = key.call(a); let kb = key.call(b);
                        if ka < kb { -1 } else if ka > kb { 1 } else { 0 } });

    // 4. Decide.
    progress("4/5 decide", 0, 1);
    let candidates = tried.filter(|t| t.qualifies);
    let named = "none";
    let ambiguous_with = [];
    let separating_measurement = ();
    let extended = base;
    if candidates.len() > 0 {
        let best = candidates[0];
        named = best.effect;
        extended = best.fit;
        if candidates.len() > 1 {
            let second = candidates[1];
            let alike = if held { held_out_z(problem, second.fit.held_sim, best.fit.held_sim, length, unseen.specimens).z < o.z }
                        else { second.score.bic - best.score.bic < 2.0 };
            if alike {
                ambiguous_with = [second.effect];
                separating_measurement = separating(simulate_at, problem, best.fit, second.fit, o.least_reach);
            }
        }
    }
    progress("4/5 decide", 1, 1);
    let undetected = ();
    if named == "none" && tried.len() > 0 && held {
        // The effect that came closest to significance (the largest z, not the lowest held-out
        // score: an effect can score well and still not beat the base), and how many held-out
        // replicates per group would make its improvement significant (replicates_for).
        let near = tried[0];
        for t in tried { if t.z > near.z { near = t; } }
        let inverse = 0.0;
        let groups = 0;
        for g in problem.groups {
            if g.held_mean != () { inverse += 1.0 / g.held.len().to_float(); groups += 1; }
        }
        let more = replicates_for(near.z, groups.to_float() / inverse, unseen.specimens, o.z);
        undetected = #{ closest: near.effect, z: near.z, replicates_needed: more.replicates_needed,
                        z_unlimited: more.z_unlimited, balanced_needed: more.balanced_needed,
                        delta_bic: near.score.bic - base_score.bic };
    }

    // 5. Show.
    let describe = |f| #{ parameters: o.fixed + f.model.parameters, effects: f.model.effects,
                          evaluations: f.evaluations };
    let ranking = tried.map(|t| #{ effect: t.effect, held_out: t.score.held_out,
                                   held_out_score: t.score.held_out_score, held_out_z: t.z,
                                   held_out_z_against: #{ base: t.z_parts[0], own_base: t.z_parts[1] },
                                   held_out_failure: t.failure,
                                   fit: t.score.fit, fit_score: t.score.fit_score, bic: t.score.bic,
                                   delta_bic: t.score.bic - base_score.bic, qualifies: t.qualifies,
                                   parameters: t.fit.model.effects[t.effect],
                                   base_parameters: o.fixed + t.fit.model.parameters,
                                   evaluations: t.fit.evaluations });
    let b = describe.call(base);
    b.objective = base_score.fit_score;
    b.fit = base_score.fit;
    b.held_out = base_score.held_out;
    b.held_out_score = base_score.held_out_score;
    b.bic = base_score.bic;
    let e = describe.call(extended);
    e.effect = named;
    let extended_score = score.call(extended);
    e.objective = extended_score.fit_score;
    e.fit = extended_score.fit;
    e.held_out = extended_score.held_out;
    e.held_out_score = extended_score.held_out_score;
    let result = #{
        named: named, ranking: ranking, ambiguous_with: ambiguous_with,
        separating_measurement: separating_measurement, base: b, extended: e,
        gap_before: gap_of(problem, base.sim, o.specimens), gap_after: gap_of(problem, extended.sim, o.specimens),
        regimes: where.map(|g| #{ group: g.group, speed: g.speed, files: g.files,
                                  regimes: g.regimes.filter(|r| r.systematic).map(|r| r.name),
                                  detail: g.regimes }),
        not_detectable: undetected,
        noise: #{ split: problem.split, correlation_length: length, independent_points: n_eff,
                  held_out_travel: if held { held_travel } else { () },
                  from: if problem.groups.some(|g| g.m >= 2) { "replicates" } else { "curve" } },
        notes: data.notes + cut_notes + tried.filter(|t| t.failure != ()).map(|t| `${t.effect}: held-out test not possible: ${t.failure}`),
        data: dir,
        cost: #{ simulations: cache.simulations, seconds: cache.seconds, specimens: o.specimens },
        settings: #{ specimens: o.specimens, seed: o.seed, points: o.points, bounds: o.bounds,
                     base_evaluations: o.base_evaluations, effect_evaluations: o.effect_evaluations,
                     effects: o.effects, z: o.z, bic: o.bic }
    };
    let result = present(result);
    if o.report != "" {
        write_report(o.report, problem, result, base, extended);
    }
    result
}

// A value with every () left out (in maps the key, in arrays the element): "absent" in JSON.
private fn present(v) {
    let t = type_of(v);
    if t == "map" {
        let m = #{};
        for key in v.keys() { if v[key] != () { m[key] = present(v[key]); } }
        m
    } else if t == "array" {
        v.filter(|x| x != ()).map(|x| present(x))
    } else {
        v
    }
}

// --- The report ---

private fn number(v) {
    if v == () { "–" } else if type_of(v) == "f64" { v.to_string().sub_string(0, 6) } else { `${v}` }
}

private fn regime_table(before, after) {
    let lines = ["| regime | RMS before [N] | RMS after [N] |", "|---|---|---|"];
    for name in ["initial_loading", "pre_peak", "peak", "post_break"] {
        if name in before.regimes {
            lines.push(`| ${name} | ${number(before.regimes[name])} | ${number(after.regimes[name] ?? ())} |`);
        }
    }
    lines.push(`| all | ${number(before.total)} | ${number(after.total)} |`);
    lines.push(`| all, beyond the noise (${number(before.noise)} N) | ${number(before.beyond_noise)} | ${number(after.beyond_noise)} |`);
    lines
}

// Writes into `folder`: discrepancy.json (the result), extended.json (the extended model, for
// lf::spt_options(m.parameters, rig with effects: m.effects)), report.md, and per group g
// fit_g.csv / .png / .svg (measured mean, base and extended fits) and residuals_g.png / .svg
// (measured mean − fit, before and after).
private fn write_report(folder, problem, r, base, extended) {
    progress("5/5 report", 0, 1);
    create_dir(folder);
    write_json(`${folder}/discrepancy.json`, r);
    write_json(`${folder}/extended.json`, #{ model: "lf", parameters: r.extended.parameters,
                                             effects: r.extended.effects, effect: r.named });
    let text = ["# What the model is missing", ""];
    text.push(`Data: ${r.data} (${problem.groups.len()} groups, held out: ${r.noise.split}; noise from ${r.noise.from}).`);
    for n in r.notes { text.push(`- ${n}`); }
    text.push("");
    if r.named == "none" {
        text.push("**No effect of the library explains the gap significantly.**");
        if "not_detectable" in r {
            let u = r.not_detectable;
            let more = if u.z >= r.settings.z {
                `that is significant (z >= ${r.settings.z}), but its fit does not pay for its parameters (ΔBIC ${number(u.delta_bic)} against the base), so more held-out replicates would not name it.`
            } else if "replicates_needed" in u {
                `about ${u.replicates_needed} held-out replicates per group would make that significant (z >= ${r.settings.z}).`
            } else if u.z <= 0.0 {
                "it does not improve on the base there, so more replicates would not help."
            } else {
                `no number of held-out replicates would make that significant (z >= ${r.settings.z}): with any number of them z stays below ${number(u.z_unlimited)}, the limit set by the scatter of the ${r.settings.specimens * 2} unseen simulated specimens. About ${u.balanced_needed} held-out replicates per group against as many unseen specimens (the option specimens = ${(u.balanced_needed + 1) / 2}) would.`
            };
            text.push(`The closest, ${u.closest}, reaches z = ${number(u.z)} on the held-out curves; ${more}`);
        }
    } else {
        text.push(`**Named: ${r.named}** with ${r.extended.effects[r.named]}.`);
    }
    if r.ambiguous_with.len() > 0 {
        let s = r.separating_measurement;
        text.push("");
        text.push(`${r.named} and ${r.ambiguous_with[0]} fit these data alike. The measurement that would tell them apart: **${s.best}** (the two fits differ there by ${number(if s.options.len() > 0 { s.options[0].difference } else { () })} N RMS, ${number(if s.options.len() > 0 { s.options[0].ratio } else { () })} times the scatter of the mean; at the measured conditions by ${number(s.measured_difference)} N).`);
    }
    text.push("");
    text.push(`Base fit: E = ${number(r.base.parameters.youngs / MPa)} MPa, ε_break = ${number(r.base.parameters.breakage_strain)}; extended: E = ${number(r.extended.parameters.youngs / MPa)} MPa, ε_break = ${number(r.extended.parameters.breakage_strain)}.`);
    text.push("");
    text.push("## Gap (RMS of measured mean − fit, all curves)");
    text += regime_table(r.gap_before, r.gap_after);
    text.push("");
    text.push("## Where the base model disagrees");
    for g in r.regimes {
        text.push(`- speed ${g.speed} m/s: systematic in ${if g.regimes.len() > 0 { g.regimes } else { "no regime" }}`);
    }
    text.push("");
    text.push("## Effects tried (best first)");
    text.push("Scores are misfits in units of the scatter (1: as far as the scatter of the means alone).");
    text.push("");
    text.push("| effect | held out [N] | held-out score | z | fit [N] | fit score | ΔBIC | qualifies | parameters |");
    text.push("|---|---|---|---|---|---|---|---|---|");
    text.push(`| (base) | ${number(r.base.held_out ?? ())} | ${number(r.base.held_out_score ?? ())} | | ${number(r.base.fit)} | ${number(r.base.objective)} | 0 | | |`);
    for t in r.ranking {
        text.push(`| ${t.effect} | ${number(t.held_out ?? ())} | ${number(t.held_out_score ?? ())} | ${number(t.held_out_z)} | ${number(t.fit)} | ${number(t.fit_score)} | ${number(t.delta_bic)} | ${t.qualifies} | ${t.parameters} |`);
    }
    text.push("");
    text.push(`Cost: ${r.cost.simulations} simulations (${r.cost.specimens} specimens per group and model), ${number(r.cost.seconds)} s.`);
    write_text(`${folder}/report.md`, text.reduce(|a, l| a + l + "\n", ""));
    for g in 0..problem.groups.len() {
        let group = problem.groups[g];
        let measured = curve(group.grid, group.mean);
        let before = curve(group.grid, base.sim.curves[g]);
        let after = curve(group.grid, extended.sim.curves[g]);
        let rows = [];
        for i in 0..group.grid.len() {
            rows.push([group.grid[i], group.mean[i], base.sim.curves[g][i], extended.sim.curves[g][i]]);
        }
        write_csv(`${folder}/fit_${g}.csv`, ["displacement_m", "measured_N", "base_N", "extended_N"], rows);
        let title = `${group.rig.speed} m/s, ${group.m} curves`;
        curves::force_displacement_plot(`${folder}/fit_${g}`, [measured, before, after],
                                        ["measured (mean)", "base fit", `extended (${r.named})`], title);
        let rb = [];
        let ra = [];
        for i in 0..group.grid.len() {
            rb.push(group.mean[i] - base.sim.curves[g][i]);
            ra.push(group.mean[i] - extended.sim.curves[g][i]);
        }
        for ext in ["png", "svg"] {
            plot(#{ file: `${folder}/residuals_${g}.${ext}`,
                    curves: [curve(group.grid, rb), curve(group.grid, ra)],
                    labels: ["before", `after (${r.named})`], title: `residual, ${title}`,
                    x_label: "displacement [mm]", y_label: "measured − simulated [N]", x_scale: 1000.0 });
        }
    }
    progress("5/5 report", 1, 1);
}
