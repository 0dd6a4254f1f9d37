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
        sample_spacing: 2.0e-6, dt_safety: 0.1, stop_fraction: 0.08
    }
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
private fn spread(range, u, what) {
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
    let o = data_defaults();
    for key in opts.keys() {
        if !(key in o) {
            throw `discrepancy::make_data: unknown option ``${key}`` (known: ${o.keys()})`;
        }
    }
    o.mixin(opts);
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
    if o.speeds.len() == 0 || o.speeds.some(|v| !(v.to_float() > 0.0)) {
        throw `discrepancy::make_data: ``speeds`` = ${o.speeds}: needs one or more speeds > 0`;
    }
    if !(o.noise.to_float() >= 0.0) {
        throw `discrepancy::make_data: ``noise`` = ${o.noise}: needs a standard deviation >= 0 [N]`;
    }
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
        values[key] = spread(ranges[key], uniform(o.seed, 0, 3, j, 0), `${o.effect}.${key}`);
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

// Writes a folder of "measured" single-particle curves made by a true model that the folder does
// not name: the LF model of scripts/spt.rhai with E and ε_break drawn from `youngs` and
// `breakage_strain` (log-uniform), one hidden effect (`effect`: a name of `effect_names()`, "none",
// or "draw": one of the library or none, equally likely) with magnitudes drawn from `ranges`
// (effect_ranges(); `parameters` sets some exactly), `replicates` curves at each of the `speeds`,
// each a different agglomerate (specimen scatter), plus Gaussian noise of standard deviation
// `noise` [N] on every force sample. Every draw comes from `seed` (counter_uniform, one key per
// quantity). Test settings: `diameter`, `primary_diameter`, `max_displacement`, `sample_spacing`,
// `dt_safety`, `stop_fraction` (SI, as lf::rig()). All runs are one batch. `dir` receives only
// index.csv and the curves spt_1.csv, spt_2.csv, ... (speed by speed, replicates in order); it must
// not be the run's output folder, whose manifest records the script's arguments. Returns the truth
// (keep it elsewhere): `#{ effect, effect_parameters, youngs, breakage_strain, agglomerate_seeds
// (one per file), files, speeds, replicates, noise, seed }`.
fn make_data(dir, opts) {
    let o = checked_options(opts);
    if dir == out_dir() || dir == out_dir() + "/" {
        throw `discrepancy::make_data: ${dir} is the run's output folder, whose manifest names the run's arguments; use a folder inside it`;
    }
    let youngs = spread(o.youngs, uniform(o.seed, 0, 0, 0, 0), "youngs");
    let breakage_strain = spread(o.breakage_strain, uniform(o.seed, 0, 1, 0, 0), "breakage_strain");
    let hidden = effect_parameters(o, youngs, breakage_strain);
    let effects = #{};
    if o.effect != "none" {
        effects[o.effect] = hidden;
    }
    let p = #{ youngs: youngs, breakage_strain: breakage_strain };
    let rig = lf::rig();
    for key in ["diameter", "primary_diameter", "max_displacement", "sample_spacing", "dt_safety", "stop_fraction"] {
        rig[key] = o[key];
    }
    rig.effects = effects;
    let runs = [];
    let files = [];
    let seeds = [];
    for s in 0..o.speeds.len() {
        for k in 0..o.replicates {
            let n = runs.len();
            let seed = 1 + (uniform(o.seed, 1, n, 0, 0) * 2147483646.0).floor().to_int();
            let r = rig;
            r.speed = o.speeds[s].to_float();
            r.seed = seed;
            runs.push(lf::spt_options(p, r));
            files.push(`spt_${n + 1}.csv`);
            seeds.push(seed);
        }
    }
    let results = rigs::spt_batch(runs);
    create_dir(dir);
    let index = [];
    for n in 0..results.len() {
        if "error" in results[n] {
            throw `discrepancy::make_data: run ${n} (${files[n]}) failed: ${results[n].error}`;
        }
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
       agglomerate_seeds: seeds, files: files, speeds: o.speeds, replicates: o.replicates,
       noise: o.noise, seed: o.seed }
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
    let mean_of = |curves| {
        let sum = [];
        sum.pad(n, 0.0);
        for c in curves {
            let y = c.resample(grid).y;
            for i in 0..n { sum[i] += y[i]; }
        }
        sum.map(|v| v / curves.len().to_float())
    };
    let f_meas = mean_of.call(measured);
    let f_sim = mean_of.call(sims);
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
        let ss = 0.0;
        for i in 1..n - 1 { ss += (r[i + 1] - 2.0 * r[i] + r[i - 1]) ** 2; }
        let sigma = sqrt(ss / (n - 2).to_float() / 6.0);
        noise.pad(n, sigma);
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
