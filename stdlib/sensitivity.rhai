// Which parameters matter: one-at-a-time variation by a factor, as in the source papers (×10 and
// ÷10, the effect on breakage force and breakage displacement), and Morris elementary effects
// (a global screening over a box of parameters).
//
//   import "sensitivity" as sensitivity;
//   let s = sensitivity::one_at_a_time(base, ["youngs", "breakage_strain"],
//                                      |batch| lf::spt_batch(batch, rig),
//                                      #{ table: out("oat.csv"), plot: out("oat") });
//   s.ranking[0].parameter;     // the most sensitive one
//
// Both run their simulations through sweep::run, so a study cut short resumes from its `file`.

import "sweep" as sweep;

// `known` maps each option to the kind of value it takes (see expect()).
private fn check_keys(opts, known, what) {
    expect(what, "opts", opts, "map");
    for key in opts.keys() {
        if !(key in known) {
            throw `${what}: unknown key ``${key}`` (known keys: ${known.keys()})`;
        }
        if opts[key] != () { expect(what, key, opts[key], known[key]); }
    }
}

// The options both studies share, with their kinds.
private fn shared_options() {
    #{ measures: "array of strings", file: "string", batch: "integer", table: "string", plot: "string" }
}

private fn measures_of(opts) {
    opts.measures ?? ["breakage_force", "breakage_displacement"]
}

private fn clamp_to(value, name, bounds) {
    if name in bounds {
        return value.max(bounds[name][0]).min(bounds[name][1]);
    }
    value
}

// Relative change of a measure, (m − m₀)/|m₀|; the absolute change where m₀ is 0.
private fn relative(m, m0) {
    if m0 == 0.0 { m - m0 } else { (m - m0) / m0.abs() }
}

// Adds `values` (relative effects) to an entry: its score is the largest magnitude, and a NaN (a
// run that failed) is counted instead, since it has no size.
private fn add_effects(e, values) {
    e.failed += values.filter(|x| x.is_nan).len();
    e.score = e.score.max(largest(values));
    e
}

// The largest magnitude of the numbers that are not NaN; 0 if there is none.
private fn largest(values) {
    let m = 0.0;
    for x in values {
        if !x.is_nan { m = m.max(x.abs()); }
    }
    m
}

// Sorts entries by score, largest first, after those with failed runs (a variation that breaks
// the model matters more than any finite change); equal scores keep their order, so a tie never
// reorders parameters by chance.
private fn ranked(entries) {
    entries.sort(|a, b| if a.failed != b.failed { b.failed - a.failed }
                        else if a.score > b.score { -1 } else if a.score < b.score { 1 } else { 0 });
    for k in 0..entries.len() { entries[k].rank = k + 1; }
    entries
}

// The sets of a one-at-a-time study: the base first, then per parameter ×factor and ÷factor.
private fn oat_sets(base, names, factor, bounds) {
    let changes = [#{}];
    for n in names {
        if !(n in base) { throw `sensitivity::one_at_a_time: ``${n}`` is not a parameter of the base set`; }
        for f in [factor, 1.0 / factor] {
            let c = #{};
            c[n] = clamp_to(base[n] * f, n, bounds);
            changes.push(c);
        }
    }
    sweep::list(base, changes)
}

private fn oat_entry(name, k, rows, measures) {
    let e = #{ parameter: name, score: 0.0, failed: 0, effects: #{} };
    let up = rows[1 + 2 * k];
    let down = rows[2 + 2 * k];
    e.value_up = up[name];
    e.value_down = down[name];
    for m in measures {
        let pair = [relative(up[m], rows[0][m]), relative(down[m], rows[0][m])];
        e.effects[m] = pair;
        e = add_effects(e, pair);
    }
    e
}

private fn oat_table(path, ranking, measures) {
    let columns = ["rank", "parameter", "score", "failed", "value_up", "value_down"];
    for m in measures { columns += [`${m}_up`, `${m}_down`]; }
    let rows = ranking.map(|e| {
        let row = [e.rank, e.parameter, e.score, e.failed, e.value_up, e.value_down];
        for m in measures { row += e.effects[m]; }
        row
    });
    write_csv(path, columns, rows);
}

// One bar group per parameter, most sensitive first; one bar per measure: its largest relative
// change in either direction.
private fn oat_plot(stem, ranking, measures, factor) {
    // "x10", not "x10.0".
    if factor == factor.floor() { factor = factor.to_int(); }
    let values = measures.map(|m| ranking.map(|e| largest(e.effects[m])));
    for ext in ["png", "svg"] {
        bar_plot(#{ file: `${stem}.${ext}`, categories: ranking.map(|e| e.parameter), values: values,
                    labels: measures, y_label: `largest relative change at x${factor} or /${factor} [-]`,
                    title: `One-at-a-time sensitivity (x${factor}, /${factor})` });
    }
}

// Varies each parameter of `names` alone by ×factor and ÷factor around `base` (a map of all
// parameters) and ranks them by the largest relative change of any measure in either direction.
// Options: factor (10), measures (["breakage_force", "breakage_displacement"]), bounds (a map
// name → [low, high] that varied values are clamped to, e.g. a friction coefficient), file (CSV of
// the runs, resumable), batch (runs per runner call; default all at once), table (CSV of the
// ranking), plot (path stem of a bar plot, .png and .svg). Returns #{ ranking, runs }: ranking
// holds #{ rank, parameter, score, failed, value_up, value_down, effects: #{ measure: [up, down] } }.
fn one_at_a_time(base, names, runner, opts) {
    expect("sensitivity::one_at_a_time", "base", base, "map");
    expect("sensitivity::one_at_a_time", "names", names, "array of strings");
    expect("sensitivity::one_at_a_time", "runner", runner, "function");
    let known = shared_options();
    known.mixin(#{ factor: "number", bounds: "map" });
    check_keys(opts, known, "sensitivity::one_at_a_time");
    let factor = (opts.factor ?? 10.0).to_float();
    let measures = measures_of(opts);
    let sets = oat_sets(base, names, factor, opts.bounds ?? #{});
    let rows = sweep::run(sets, runner, #{ outputs: measures, file: opts.file ?? "",
                                           batch: opts.batch ?? sets.len() });
    if rows.len() != sets.len() { throw "sensitivity::one_at_a_time: the sweep did not finish"; }
    let entries = [];
    for k in 0..names.len() { entries.push(oat_entry(names[k], k, rows, measures)); }
    let ranking = ranked(entries);
    if "table" in opts { oat_table(opts.table, ranking, measures); }
    if "plot" in opts { oat_plot(opts.plot, ranking, measures, factor); }
    #{ ranking: ranking, runs: rows }
}

// --- Morris elementary effects ---
//
// Each parameter's range is mapped to [0, 1] (linearly, or by its logarithm for names in `log`)
// and cut into `levels` grid levels (even). A trajectory starts at a random grid point and moves
// one parameter at a time, in random order, by Δ = levels / (2 (levels − 1)); the elementary
// effect of that parameter is the change of a measure over that step divided by ±Δ. Over the
// trajectories, μ* (mean |effect|) says how much a parameter matters and σ (their standard
// deviation) how much that depends on the others (nonlinearity, interaction): Morris (1991),
// with μ* after Campolongo, Cariboni and Saltelli (2007).

private fn delta(levels) { levels.to_float() / (2.0 * (levels - 1).to_float()) }

// The draws of trajectory r: (seed, r, dimension, purpose), purposes 0 level, 1 direction,
// 2 order.
private fn draw(seed, r, d, purpose) { counter_uniform(seed, r, d, purpose, 0) }

// A random order of 0..k: each index gets a random key, the order sorts by key.
private fn order(seed, r, k) {
    let keyed = [];
    for d in 0..k { keyed.push([draw(seed, r, d, 2), d]); }
    keyed.sort(|a, b| if a[0] < b[0] { -1 } else if a[0] > b[0] { 1 } else { 0 });
    keyed.map(|p| p[1])
}

// The start of trajectory r in unit coordinates and the direction of each step: a parameter that
// moves up starts in the lower half of the levels, one that moves down in the upper half, so that
// the step lands on a level inside [0, 1].
private fn start(seed, r, k, levels) {
    let half = levels / 2;
    let x = [];
    let dir = [];
    for d in 0..k {
        let up = draw(seed, r, d, 1) < 0.5;
        let level = (draw(seed, r, d, 0) * half.to_float()).floor().to_int().min(half - 1);
        if !up { level += half; }
        x.push(level.to_float() / (levels - 1).to_float());
        dir.push(if up { 1.0 } else { -1.0 });
    }
    #{ x: x, dir: dir }
}

private fn scaled(u, b, is_log) {
    if is_log { (b[0].ln() + u * (b[1].ln() - b[0].ln())).exp() } else { b[0] + u * (b[1] - b[0]) }
}

private fn to_set(x, names, bounds, logs, base) {
    let s = base;
    for d in 0..names.len() {
        s[names[d]] = scaled(x[d], bounds[names[d]], logs.contains(names[d]));
    }
    s
}

// The points of all trajectories, in order, and for each step which parameter moved and its
// signed step in unit coordinates.
private fn trajectories(o, names, bounds, base) {
    let k = names.len();
    let sets = [];
    let steps = [];
    for r in 0..o.trajectories {
        let st = start(o.seed, r, k, o.levels);
        let x = st.x;
        sets.push(to_set(x, names, bounds, o.log, base));
        for d in order(o.seed, r, k) {
            x[d] += st.dir[d] * delta(o.levels);
            sets.push(to_set(x, names, bounds, o.log, base));
            steps.push(#{ parameter: d, step: st.dir[d] * delta(o.levels) });
        }
    }
    #{ sets: sets, steps: steps }
}

private fn mean(v) {
    let s = 0.0;
    for x in v { s += x; }
    s / v.len().to_float()
}

// Sample standard deviation; 0 for a single value.
private fn deviation(v) {
    if v.len() < 2 { return 0.0; }
    let m = mean(v);
    let s = 0.0;
    for x in v { s += (x - m) * (x - m); }
    (s / (v.len() - 1).to_float()).sqrt()
}

private fn effects(rows, steps, k, measure) {
    let per = [];
    for d in 0..k { per.push([]); }
    let j = 0;
    let r = 0;
    while j < steps.len() {
        // Trajectory r occupies rows r(k+1) .. r(k+1)+k; its steps are j .. j+k−1.
        for i in 0..k {
            let before = rows[r * (k + 1) + i][measure];
            let after = rows[r * (k + 1) + i + 1][measure];
            per[steps[j + i].parameter].push((after - before) / steps[j + i].step);
        }
        j += k;
        r += 1;
    }
    per
}

private fn morris_settings(opts) {
    let known = shared_options();
    known.mixin(#{ trajectories: "integer", levels: "integer", seed: "integer", log: "array of strings",
                   base: "map" });
    check_keys(opts, known, "sensitivity::morris");
    let o = #{ trajectories: opts.trajectories ?? 10, levels: opts.levels ?? 4, seed: opts.seed ?? 1,
               log: opts.log ?? [], base: opts.base ?? #{}, measures: measures_of(opts) };
    if type_of(o.levels) != "i64" || o.levels < 2 || o.levels % 2 != 0 {
        throw `sensitivity::morris: ``levels`` must be an even whole number >= 2, got ${o.levels}`;
    }
    if type_of(o.trajectories) != "i64" || o.trajectories < 1 {
        throw `sensitivity::morris: ``trajectories`` must be a whole number >= 1, got ${o.trajectories}`;
    }
    o
}

private fn morris_table(path, ranking, measures) {
    let columns = ["rank", "parameter", "score", "failed"];
    for m in measures { columns += [`${m}_mu_star`, `${m}_mu`, `${m}_sigma`]; }
    let rows = ranking.map(|e| {
        let row = [e.rank, e.parameter, e.score, e.failed];
        for m in measures { row += [e.mu_star[m], e.mu[m], e.sigma[m]]; }
        row
    });
    write_csv(path, columns, rows);
}

private fn morris_plot(stem, ranking, measures) {
    let values = measures.map(|m| ranking.map(|e| e.relative_mu_star[m]));
    for ext in ["png", "svg"] {
        bar_plot(#{ file: `${stem}.${ext}`, categories: ranking.map(|e| e.parameter), values: values,
                    labels: measures, y_label: "mu* / mean |measure| [-]",
                    title: "Morris elementary effects" });
    }
}

// Morris screening of the parameters in `bounds` (a map name → [low, high]); the other
// parameters come from `base`. Options: trajectories (10), levels (4, even), seed (1), log (names
// sampled on a log scale), base (fixed parameters), measures, file, batch (default all at once),
// table, plot as for one_at_a_time. Costs trajectories × (parameters + 1) runs. Returns
// #{ ranking, runs }: ranking holds #{ rank, parameter, score, failed, mu_star, mu, sigma,
// relative_mu_star } (maps by measure; score = the largest relative μ*, μ* over the mean |measure|
// of all runs).
fn morris(bounds, runner, opts) {
    expect("sensitivity::morris", "bounds", bounds, "map");
    expect("sensitivity::morris", "runner", runner, "function");
    let o = morris_settings(opts);
    let names = bounds.keys();
    for n in names {
        let b = bounds[n];
        if type_of(b) != "array" || b.len() != 2 || !(b[0] < b[1]) || (o.log.contains(n) && !(b[0] > 0.0)) {
            throw `sensitivity::morris: bounds of ``${n}`` must be [low, high] with low < high (low > 0 on a log scale), got ${b}`;
        }
    }
    let t = trajectories(o, names, bounds, o.base);
    let rows = sweep::run(t.sets, runner, #{ outputs: o.measures, file: opts.file ?? "",
                                             batch: opts.batch ?? t.sets.len() });
    if rows.len() != t.sets.len() { throw "sensitivity::morris: the sweep did not finish"; }
    let entries = names.map(|n| #{ parameter: n, score: 0.0, failed: 0, mu_star: #{}, mu: #{}, sigma: #{},
                                   relative_mu_star: #{} });
    for m in o.measures {
        let scale = mean(rows.map(|row| row[m].abs()));
        let per = effects(rows, t.steps, names.len(), m);
        for d in 0..names.len() {
            let e = entries[d];
            e.mu_star[m] = mean(per[d].map(|x| x.abs()));
            e.mu[m] = mean(per[d]);
            e.sigma[m] = deviation(per[d]);
            e.relative_mu_star[m] = if scale > 0.0 { e.mu_star[m] / scale } else { e.mu_star[m] };
            e = add_effects(e, [e.relative_mu_star[m]]);
            entries[d] = e;
        }
    }
    let ranking = ranked(entries);
    if "table" in opts { morris_table(opts.table, ranking, o.measures); }
    if "plot" in opts { morris_plot(opts.plot, ranking, o.measures); }
    #{ ranking: ranking, runs: rows }
}
