// Local refinement by Nelder–Mead in a box, and a complete fit: a particle swarm, then Nelder–Mead
// from its best point, restarted where it stalls. Deterministic and resumable.
//
//   import "refine" as refine;
//   let fit = refine::fit(|points| points.map(|p| cost(p)),
//                         #{ bounds: [[100.0e6, 3000.0e6], [0.001, 0.02]], max_evaluations: 150,
//                            checkpoint: out("fit.json") });
//   fit.x; fit.f; fit.evaluations; fit.stages;
//
// Like pso::minimize, the objective receives an array of parameter arrays and returns one value
// per member, so that the points a step needs at once (a swarm, an initial simplex, a shrink) run
// as one batch of simulations.
//
// Nelder–Mead works in coordinates scaled to the box, u = (x − low) / (high − low) ∈ [0, 1]^n, so
// that the tolerances and the simplex size mean the same in every dimension; a trial point that
// leaves the box is clamped onto its face.
//
// Resuming: both functions are deterministic given the objective's values, so the checkpoint is
// the log of the objective calls made (points, values, wall time), written after every call. A
// later call with the same settings runs the algorithm again and takes the values from the log
// until it is exhausted, then calls the objective: an interrupted run resumed ends with exactly
// the result of an uninterrupted one and evaluates no point twice. The budgets (`max_evaluations`,
// and `iterations` of fit's first swarm) may change between calls: where the new run's path leaves
// the logged one, the rest of the log is dropped.

import "pso" as pso;
import "objective" as objective;

// Nelder and Mead's (1965) coefficients as Lagarias et al. (1998) state them: reflection,
// expansion, contraction, shrink.
private fn reflection() { 1.0 }
private fn expansion() { 2.0 }
private fn contraction() { 0.5 }
private fn shrinkage() { 0.5 }

private fn checked_keys(opts, known, what) {
    if type_of(opts) != "map" {
        throw `${what}: the options must be a map, got ${opts}`;
    }
    for key in opts.keys() {
        if !known.contains(key) {
            throw `${what}: unknown key ``${key}`` (known keys: ${known})`;
        }
    }
}

private fn checked_bounds(opts, what) {
    if !("bounds" in opts) || type_of(opts.bounds) != "array" || opts.bounds.len() == 0 {
        throw `${what}: ``bounds`` must be a non-empty array of [low, high] pairs`;
    }
    let bounds = [];
    for k in 0..opts.bounds.len() {
        let b = opts.bounds[k];
        if type_of(b) != "array" || b.len() != 2 || !is_number(b[0]) || !is_number(b[1])
           || !(b[0].to_float() < b[1].to_float()) {
            throw `${what}: bounds[${k}] must be [low, high] with low < high, got ${b}`;
        }
        bounds.push([b[0].to_float(), b[1].to_float()]);
    }
    bounds
}

private fn is_number(v) {
    let t = type_of(v);
    (t == "f64" || t == "i64") && v.to_float().is_finite
}

private fn number_in(opts, key, fallback, low, high, what) {
    let v = opts[key] ?? fallback;
    if !is_number(v) || !(v.to_float() >= low && v.to_float() <= high) {
        throw `${what}: ``${key}`` must be a number in [${low}, ${high}], got ${v}`;
    }
    v.to_float()
}

private fn count_in(opts, key, fallback, low, what) {
    let v = opts[key] ?? fallback;
    if type_of(v) != "i64" || v < low {
        throw `${what}: ``${key}`` must be a whole number >= ${low}, got ${v}`;
    }
    v
}

private fn filled(value, n) {
    let a = [];
    a.pad(n, value);
    a
}

// The initial simplex's edge along each dimension, in scaled coordinates: a number for all or one
// per dimension.
private fn checked_step(step, n, what) {
    let steps = if type_of(step) == "array" { step } else { filled(step, n) };
    if steps.len() != n {
        throw `${what}: ``step`` must be a number or ${n} numbers, got ${step}`;
    }
    for s in steps {
        if !is_number(s) || !(s.to_float() > 0.0 && s.to_float() <= 1.0) {
            throw `${what}: ``step`` must lie in (0, 1] (a fraction of each range), got ${step}`;
        }
    }
    steps.map(|s| s.to_float())
}

// --- The log of objective calls (the checkpoint) ---

private fn open_log(path, settings, what, policy) {
    expect(what, "checkpoint", path, "string");
    let log = #{ path: path, settings: settings, what: what, calls: [], next: 0, evaluations: 0,
                 seconds: 0.0, policy: policy };
    if path != "" && file_exists(path) {
        let saved = read_json(path);
        if type_of(saved) != "map" || saved.version != 1 || saved.kind != what {
            throw `${what}: ${path} is not a checkpoint of ${what} of this version; remove it`;
        }
        if saved.settings.to_json() != settings.to_json() {
            throw `${what}: the checkpoint ${path} was written with other settings ` +
                  `(${saved.settings.to_json()}); remove it or choose another file`;
        }
        log.calls = saved.calls;
    }
    log
}

// The objective's values at `points`: from the log while it lasts, else from the objective, the
// call then appended to the log and the log written.
private fn evaluate(objective, points) {
    this.evaluations += points.len();
    if this.next < this.calls.len() {
        let logged = this.calls[this.next];
        if logged.x == points {
            this.next += 1;
            this.seconds += logged.seconds;
            return logged.f;
        }
        // A changed budget took another path from here: the rest of the log is not needed.
        this.calls.truncate(this.next);
    }
    let clock = timestamp();
    // A call with a failure that the policy does not score stops the fit here, before it is
    // logged: a rerun evaluates it again.
    let scored = objective::scores(this.what, objective, points, this.policy);
    let seconds = clock.elapsed;
    let f = scored.f;
    let entry = #{ x: points, f: f, seconds: seconds };
    if scored.failures.len() > 0 { entry.failures = scored.failures; }
    this.calls.push(entry);
    this.next += 1;
    this.seconds += seconds;
    if this.path != "" {
        write_json(this.path, #{ version: 1, kind: this.what, settings: this.settings,
                                 calls: this.calls });
    }
    f
}

// The failures the log's calls so far scored with the penalty: [#{ x, error }].
private fn failures_of(log) {
    let all = [];
    for k in 0..log.next { all += log.calls[k].failures ?? []; }
    all
}

// --- Nelder–Mead in scaled coordinates ---

private fn to_box(u, bounds) {
    let x = [];
    for d in 0..u.len() { x.push(bounds[d][0] + u[d] * (bounds[d][1] - bounds[d][0])); }
    x
}

private fn to_unit(x, bounds) {
    let u = [];
    for d in 0..x.len() {
        u.push(((x[d].to_float() - bounds[d][0]) / (bounds[d][1] - bounds[d][0])).max(0.0).min(1.0));
    }
    u
}

// a + t·(b − a), clamped into the unit box.
private fn along(a, b, t) {
    let p = [];
    for d in 0..a.len() { p.push((a[d] + t * (b[d] - a[d])).max(0.0).min(1.0)); }
    p
}

// The vertices ordered by value; equal values keep their order (insertion sort, stable), so the
// outcome depends on nothing but the values.
private fn ordered(simplex) {
    let s = simplex;
    for i in 1..s.len() {
        let v = s[i];
        let j = i;
        while j > 0 && s[j - 1].f > v.f {
            s[j] = s[j - 1];
            j -= 1;
        }
        s[j] = v;
    }
    s
}

private fn centroid(simplex) {
    let n = simplex.len() - 1;
    let c = filled(0.0, n);
    for i in 0..n {
        for d in 0..n { c[d] += simplex[i].u[d] / n.to_float(); }
    }
    c
}

// The simplex size: the largest distance (max norm, scaled coordinates) of a vertex from the best.
private fn size(simplex) {
    let s = 0.0;
    for v in simplex {
        for d in 0..v.u.len() { s = s.max((v.u[d] - simplex[0].u[d]).abs()); }
    }
    s
}

// The starting simplex: u0 and one vertex per dimension, `step` along it (backwards where forwards
// leaves the box).
private fn initial_vertices(u0, step) {
    let vertices = [];
    for d in 0..u0.len() {
        let u = u0;
        u[d] = if u0[d] + step[d] <= 1.0 { u0[d] + step[d] }
               else if u0[d] - step[d] >= 0.0 { u0[d] - step[d] }
               else if u0[d] >= 0.5 { 0.0 } else { 1.0 };
        vertices.push(u);
    }
    vertices
}

// Runs Nelder–Mead, its objective calls through `log`, from u0 (value f0, or () if not yet known)
// until the simplex is smaller than x_tol or its values lie within f_tol, the best value reaches
// `target`, or the next step would exceed `budget` evaluations. Returns #{ u, f, evaluations,
// iterations, stop, history, size, log }.
private fn nelder_mead_on(log, objective, o, u0, f0, budget) {
    let n = u0.len();
    let start = log.evaluations;
    let history = [];
    let others = initial_vertices(u0, o.step);
    let first = if f0 == () { [u0] + others } else { others };
    if first.len() > budget {
        return #{ u: u0, f: f0, evaluations: 0, iterations: 0, stop: "budget", history: [],
                  size: 0.0, log: log };
    }
    let values = log.evaluate(objective, first.map(|u| to_box(u, o.bounds)));
    let simplex = [];
    if f0 != () { simplex.push(#{ u: u0, f: f0 }); }
    for k in 0..first.len() { simplex.push(#{ u: first[k], f: values[k] }); }
    simplex = ordered(simplex);
    history.push(simplex[0].f);
    let iterations = 0;
    let stop = "";
    loop {
        let left = budget - (log.evaluations - start);
        if simplex[0].f <= o.target { stop = "target"; break; }
        if size(simplex) <= o.x_tol || simplex[n].f - simplex[0].f <= o.f_tol {
            stop = "converged";
            break;
        }
        if left < 1 { stop = "budget"; break; }
        iterations += 1;
        let c = centroid(simplex);
        let worst = simplex[n];
        let ur = along(c, worst.u, -reflection());
        let fr = log.evaluate(objective, [to_box(ur, o.bounds)])[0];
        left -= 1;
        let replacement = ();
        if fr < simplex[0].f {
            replacement = #{ u: ur, f: fr };
            if left >= 1 {
                let ue = along(c, worst.u, -reflection() * expansion());
                let fe = log.evaluate(objective, [to_box(ue, o.bounds)])[0];
                left -= 1;
                if fe < fr { replacement = #{ u: ue, f: fe }; }
            }
        } else if fr < simplex[n - 1].f {
            replacement = #{ u: ur, f: fr };
        } else if left >= 1 {
            // Between the second-worst and the worst value: contract towards the reflected point;
            // worse than the worst: contract inside, towards the worst vertex.
            let outside = fr < worst.f;
            let t = if outside { -reflection() * contraction() } else { contraction() };
            let uc = along(c, worst.u, t);
            let fc = log.evaluate(objective, [to_box(uc, o.bounds)])[0];
            left -= 1;
            if (outside && fc <= fr) || (!outside && fc < worst.f) {
                replacement = #{ u: uc, f: fc };
            }
        }
        if replacement != () {
            simplex[n] = replacement;
        } else if left >= n {
            // Shrink every vertex towards the best, as one batch.
            let moved = [];
            for i in 1..n + 1 { moved.push(along(simplex[0].u, simplex[i].u, shrinkage())); }
            let fs = log.evaluate(objective, moved.map(|u| to_box(u, o.bounds)));
            for i in 1..n + 1 { simplex[i] = #{ u: moved[i - 1], f: fs[i - 1] }; }
        } else {
            stop = "budget";
            break;
        }
        simplex = ordered(simplex);
        history.push(simplex[0].f);
    }
    #{ u: simplex[0].u, f: simplex[0].f, evaluations: log.evaluations - start,
       iterations: iterations, stop: stop, history: history, size: size(simplex), log: log }
}

private fn nelder_mead_settings(opts, n, what) {
    #{
        step: checked_step(opts.step ?? 0.1, n, what),
        x_tol: number_in(opts, "x_tol", 1.0e-4, 0.0, 1.0, what),
        f_tol: number_in(opts, "f_tol", 0.0, 0.0, 1.0e300, what),
        target: number_in(opts, "target", -1.0e300, -1.0e300, 1.0e300, what)
    }
}

// Minimises `objective` from x0 within the box `bounds` by Nelder–Mead. Options: bounds
// (required), step (0.1: the initial simplex's edge, a fraction of each range, or one per
// dimension), x_tol (1e-4: stop once every vertex lies within this fraction of each range of the
// best), f_tol (0: or once the vertices' values lie within this), target (stop once f <= target),
// max_evaluations (200 per dimension), f0 (the value at x0 if known: saves an evaluation),
// checkpoint (a JSON file; "" for none), failed, retries, penalty (objective::failure_policy).
// Returns #{ x, f, evaluations, iterations, stop ("converged", "target" or "budget"), history
// (best f after each objective call), size (the final simplex size, scaled), failures }.
fn nelder_mead(objective, x0, opts) {
    expect("refine::nelder_mead", "objective", objective, "function");
    let what = "refine::nelder_mead";
    checked_keys(opts, ["bounds", "step", "x_tol", "f_tol", "target", "max_evaluations", "f0",
                        "checkpoint", "failed", "retries", "penalty"], what);
    let bounds = checked_bounds(opts, what);
    let n = bounds.len();
    if type_of(x0) != "array" || x0.len() != n || !x0.all(is_number) {
        throw `${what}: x0 must be an array of ${n} numbers (one per bound), got ${x0}`;
    }
    let o = nelder_mead_settings(opts, n, what);
    o.bounds = bounds;
    let budget = count_in(opts, "max_evaluations", 200 * n, 1, what);
    let f0 = opts.f0 ?? ();
    if f0 != () && !is_number(f0) {
        throw `${what}: ``f0`` must be a finite number, got ${f0}`;
    }
    let settings = #{ bounds: bounds, x0: x0.map(|v| v.to_float()), step: o.step, x_tol: o.x_tol,
                      f_tol: o.f_tol, target: o.target };
    if f0 != () {
        f0 = f0.to_float();
        settings.f0 = f0;
    }
    let log = open_log(opts.checkpoint ?? "", settings, what, objective::failure_policy(what, opts));
    let r = nelder_mead_on(log, objective, o, to_unit(x0, bounds), f0, budget);
    #{ x: to_box(r.u, bounds), f: r.f, evaluations: r.evaluations, iterations: r.iterations,
       stop: r.stop, history: r.history, size: r.size, failures: failures_of(r.log) }
}

// --- Swarm, then Nelder–Mead, restarted ---

// The points the log's calls from..to evaluated, in scaled coordinates, best first (stable).
private fn evaluated(log, from, to, bounds) {
    let points = [];
    for k in from..to {
        let c = log.calls[k];
        for i in 0..c.x.len() { points.push(#{ u: to_unit(c.x[i], bounds), f: c.f[i] }); }
    }
    ordered(points)
}

// The initial simplex for a refinement from `best` after a swarm: along each dimension, the
// largest distance of the swarm's n + 1 best other points from it, between 10·x_tol (a simplex
// that could not move) and a quarter of the range (one that would not be local).
private fn spread(points, best, x_tol) {
    let n = best.u.len();
    let step = filled(10.0 * x_tol, n);
    let taken = 0;
    for p in points {
        if taken > n { break; }
        if p.u == best.u { continue; }
        taken += 1;
        for d in 0..n { step[d] = step[d].max((p.u[d] - best.u[d]).abs()); }
    }
    step.map(|s| s.min(0.25))
}

private fn fit_settings(opts, what) {
    checked_keys(opts, ["bounds", "particles", "iterations", "seed", "inertia", "cognitive", "social",
                        "max_velocity", "max_evaluations", "x_tol", "f_tol", "target", "restarts",
                        "checkpoint", "failed", "retries", "penalty"], what);
    let bounds = checked_bounds(opts, what);
    let n = bounds.len();
    let o = #{
        bounds: bounds,
        particles: count_in(opts, "particles", 4 * n, 1, what),
        iterations: count_in(opts, "iterations", 5, 1, what),
        seed: count_in(opts, "seed", 1, 0, what),
        swarm: #{},
        max_evaluations: count_in(opts, "max_evaluations", 75 * n, 1, what),
        x_tol: number_in(opts, "x_tol", 1.0e-4, 1.0e-12, 0.1, what),
        f_tol: number_in(opts, "f_tol", 0.0, 0.0, 1.0e300, what),
        target: number_in(opts, "target", 0.0, -1.0e300, 1.0e300, what),
        restarts: count_in(opts, "restarts", 4, 0, what)
    };
    // The swarm's coefficients go to pso::minimize as given (it checks them).
    for key in ["inertia", "cognitive", "social", "max_velocity"] {
        if key in opts { o.swarm[key] = opts[key]; }
    }
    if o.particles * o.iterations > o.max_evaluations {
        throw `${what}: the swarm (${o.particles} particles × ${o.iterations} iterations) needs ` +
              `more than max_evaluations = ${o.max_evaluations}`;
    }
    o
}

// One swarm over `box` (scaled [low, high] per dimension), its calls through the log; the stage
// record and its evaluated points.
private fn swarm_stage(wrapped, o, box, iterations, seed) {
    let swarm = o.swarm;
    swarm.bounds = [];
    for d in 0..box.len() {
        let b = o.bounds[d];
        swarm.bounds.push([b[0] + box[d][0] * (b[1] - b[0]), b[0] + box[d][1] * (b[1] - b[0])]);
    }
    swarm.particles = o.particles;
    swarm.iterations = iterations;
    swarm.seed = seed;
    pso::minimize(wrapped, swarm)
}

// Minimises `objective` over the box `bounds`: a particle swarm, then Nelder–Mead from its best
// point with a simplex as large as the spread of the swarm's best points; a refinement that ends
// above `target` is restarted from its best point with a fresh simplex (a collapsed simplex is
// Nelder–Mead's usual way of stalling), and one that improved nothing is followed by a smaller
// swarm in a box of twice the simplex around the best point, then a refinement from there.
// Options: bounds (required), particles (4 per dimension), iterations (5), seed (1), inertia,
// cognitive, social, max_velocity (the swarm, as pso::minimize), max_evaluations (75 per
// dimension: the whole fit never exceeds it), x_tol (1e-4 of each range), f_tol (0), target (0:
// a refinement ending at or below it ends the fit), restarts (4: refinements and swarms after the
// first refinement), checkpoint (a JSON file written after every objective call; "" for none),
// failed, retries, penalty (what a failed evaluation does: objective::failure_policy).
// Returns #{ x, f, evaluations, stop ("target", "budget", "stalled": a search around the best point
// and the refinement after it improved nothing, or "restarts"), history (per objective
// call: #{ stage, kind, evaluations (so far), f (best so far), seconds }), stages (per stage: #{ kind ("swarm"
// or "nelder_mead"), evaluations, f_start, f, x, and for a refinement step, stop, iterations) },
// seconds (wall time of the objective calls), failures ([#{ x, error }] scored with the penalty) }.
fn fit(objective, opts) {
    expect("refine::fit", "objective", objective, "function");
    let what = "refine::fit";
    let o = fit_settings(opts, what);
    let n = o.bounds.len();
    let settings = o;
    settings.remove("iterations");
    settings.remove("max_evaluations");
    let log = open_log(opts.checkpoint ?? "", settings, what, objective::failure_policy(what, opts));
    let wrapped = |points| log.evaluate(objective, points);
    let stages = [];
    let whole = [];
    for d in 0..n { whole.push([0.0, 1.0]); }

    let s = swarm_stage(wrapped, o, whole, o.iterations, o.seed);
    let points = evaluated(log, 0, log.next, o.bounds);
    let best = #{ u: to_unit(s.x, o.bounds), f: s.f };
    stages.push(#{ kind: "swarm", calls: [0, log.next], evaluations: s.evaluations, f_start: s.history[0],
                   f: s.f, x: s.x });
    let step = spread(points, best, o.x_tol);
    let refinements = 0;
    let searched_in_vain = false;
    let stop = "";
    loop {
        let left = o.max_evaluations - log.evaluations;
        let from = log.next;
        let nm = #{ bounds: o.bounds, step: step, x_tol: o.x_tol, f_tol: o.f_tol, target: o.target };
        let r = nelder_mead_on(log, objective, nm, best.u, best.f, left);
        log = r.log;
        stages.push(#{ kind: "nelder_mead", calls: [from, log.next], evaluations: r.evaluations,
                       f_start: best.f, f: r.f, x: to_box(r.u, o.bounds), step: step, stop: r.stop,
                       iterations: r.iterations });
        let improved = r.f < best.f;
        if improved { best = #{ u: r.u, f: r.f }; }
        if best.f <= o.target { stop = "target"; break; }
        if r.stop == "budget" { stop = "budget"; break; }
        if !improved && searched_in_vain { stop = "stalled"; break; }
        if refinements == o.restarts { stop = "restarts"; break; }
        refinements += 1;
        searched_in_vain = false;
        if improved { continue; }
        // Nothing better near the best point at this scale: search a box around it afresh.
        let box = [];
        for d in 0..n {
            box.push([(best.u[d] - 2.0 * step[d]).max(0.0), (best.u[d] + 2.0 * step[d]).min(1.0)]);
        }
        let iterations = (o.iterations + 1) / 2;
        if o.particles * iterations + n > o.max_evaluations - log.evaluations {
            stop = "budget";
            break;
        }
        let from = log.next;
        let local = swarm_stage(wrapped, o, box, iterations, o.seed + stages.len());
        stages.push(#{ kind: "swarm", calls: [from, log.next], evaluations: local.evaluations,
                       f_start: best.f, f: local.f, x: local.x, box: box });
        searched_in_vain = local.f >= best.f;
        if !searched_in_vain { best = #{ u: to_unit(local.x, o.bounds), f: local.f }; }
        step = spread(evaluated(log, from, log.next, o.bounds), best, o.x_tol);
    }
    let history = [];
    let lowest = 1.0e300;
    let count = 0;
    for k in 0..stages.len() {
        for c in stages[k].calls[0]..stages[k].calls[1] {
            for y in log.calls[c].f { lowest = lowest.min(y); }
            count += log.calls[c].f.len();
            history.push(#{ stage: k, kind: stages[k].kind, evaluations: count, f: lowest,
                            seconds: log.calls[c].seconds });
        }
        stages[k].remove("calls");
    }
    #{ x: to_box(best.u, o.bounds), f: best.f, evaluations: log.evaluations, stop: stop,
       history: history, stages: stages, seconds: log.seconds, failures: failures_of(log) }
}

// Writes the convergence of a result of fit() as `stem`.csv (call, stage, kind, evaluations,
// best_f, objective_s) and `stem`.png / .svg (best f against the evaluations so far).
fn save_history(result, stem, title) {
    expect("refine::save_history", "result", result, "map with history");
    expect("refine::save_history", "result.history", result.history,
           "array of maps with stage, kind, evaluations, f, seconds");
    expect("refine::save_history", "stem", stem, "string");
    expect("refine::save_history", "title", title, "string");
    if result.history.len() == 0 {
        throw "refine::save_history: `result.history` is empty; it must be a result of refine::fit";
    }
    let rows = [];
    let evaluations = [];
    let best = [];
    for k in 0..result.history.len() {
        let h = result.history[k];
        rows.push([k, h.stage, h.kind, h.evaluations, h.f, h.seconds]);
        evaluations.push(h.evaluations.to_float());
        best.push(h.f);
    }
    write_csv(`${stem}.csv`, ["call", "stage", "kind", "evaluations", "best_f", "objective_s"], rows);
    // A single call is still a visible point: the curve needs two.
    let c = if rows.len() > 1 { curve(evaluations, best) }
            else { curve([0.0, evaluations[0]], [best[0], best[0]]) };
    for ext in ["png", "svg"] {
        plot(#{ file: `${stem}.${ext}`, curves: [c], labels: ["best objective"], title: title,
                x_label: "evaluations", y_label: "best objective" });
    }
}
