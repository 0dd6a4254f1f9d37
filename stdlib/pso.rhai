// Particle swarm minimisation, seeded and resumable.
//
//   import "pso" as pso;
//   let best = pso::minimize(|swarm| swarm.map(|p| cost(p)),
//                            #{ bounds: [[100.0e6, 2000.0e6], [0.001, 0.01]], particles: 16,
//                               iterations: 30, seed: 1, checkpoint: out("pso.json") });
//   best.x; best.f; best.history;
//
// The objective receives the whole swarm (an array of parameter arrays) and returns one value per
// member, so that one iteration can run as one batch of simulations.
//
// Each particle i remembers its best position p_i, the swarm its best g. Per iteration and
// dimension d:  v ← w·v + c1·r1·(p_i − x) + c2·r2·(g − x),  x ← x + v,  with r1, r2 uniform in
// (0, 1). `iterations` counts evaluations of the swarm, the first one at the initial positions.
//
// Resuming: every random number is counter_uniform(seed, iteration, particle, dimension,
// purpose), so the state after an iteration (positions, velocities, bests, history) is all a
// resumed run needs. It is written to `checkpoint` (JSON, replaced atomically) after every
// iteration; a later call with the same settings continues from it and ends with exactly the
// result an uninterrupted run gives. `iterations` may grow between calls.

import "objective" as objective;

// Purposes of the draws (the last counter word), so that no two uses share a number.
private fn initial_position() { 0 }
private fn initial_velocity() { 1 }
private fn cognitive_draw() { 2 }
private fn social_draw() { 3 }

// The default coefficients are the constriction-equivalent values of Clerc and Kennedy (2002),
// w = 0.7298, c1 = c2 = 1.4962, rounded: a swarm that converges without a velocity schedule.
// `max_velocity` caps |v| at that fraction of each dimension's range, so an early overshoot cannot
// fling a particle far outside the box, and a reflection at a bound always lands inside it.
private fn settings(opts) {
    let known = ["bounds", "particles", "iterations", "seed", "inertia", "cognitive", "social",
                 "max_velocity", "checkpoint", "failed", "retries", "penalty"];
    for key in opts.keys() {
        if !known.contains(key) {
            throw `pso::minimize: unknown key ``${key}`` (known keys: ${known})`;
        }
    }
    for key in ["inertia", "cognitive", "social", "max_velocity"] {
        if opts[key] != () { expect("pso::minimize", key, opts[key], "number"); }
    }
    if opts.checkpoint != () { expect("pso::minimize", "checkpoint", opts.checkpoint, "string"); }
    if !("bounds" in opts) || type_of(opts.bounds) != "array" || opts.bounds.len() == 0 {
        throw "pso::minimize: `bounds` must be a non-empty array of [low, high] pairs";
    }
    let bounds = [];
    for k in 0..opts.bounds.len() {
        let b = opts.bounds[k];
        if type_of(b) != "array" || b.len() != 2 || !(b[0].to_float() < b[1].to_float()) {
            throw `pso::minimize: bounds[${k}] must be [low, high] with low < high, got ${b}`;
        }
        bounds.push([b[0].to_float(), b[1].to_float()]);
    }
    let o = #{
        bounds: bounds,
        particles: opts.particles ?? 16,
        iterations: opts.iterations ?? 30,
        seed: opts.seed ?? 1,
        inertia: (opts.inertia ?? 0.72).to_float(),
        cognitive: (opts.cognitive ?? 1.49).to_float(),
        social: (opts.social ?? 1.49).to_float(),
        max_velocity: (opts.max_velocity ?? 0.5).to_float(),
        checkpoint: opts.checkpoint ?? "",
        // Not part of the fingerprint: a run stopped by a failure may go on with another policy.
        policy: objective::failure_policy("pso::minimize", opts)
    };
    for key in ["particles", "iterations", "seed"] {
        if type_of(o[key]) != "i64" || o[key] < 0 {
            throw `pso::minimize: ``${key}`` must be a whole number >= 0, got ${o[key]}`;
        }
    }
    if o.particles < 1 || o.iterations < 1 {
        throw "pso::minimize: `particles` and `iterations` must be at least 1";
    }
    if !(o.max_velocity > 0.0 && o.max_velocity <= 1.0) {
        throw `pso::minimize: ``max_velocity`` must lie in (0, 1], got ${o.max_velocity}`;
    }
    o
}

// What a checkpoint must agree on to be continued: everything that shapes the trajectory.
private fn fingerprint(o) {
    #{ bounds: o.bounds, particles: o.particles, seed: o.seed, inertia: o.inertia,
       cognitive: o.cognitive, social: o.social, max_velocity: o.max_velocity }
}

private fn same_settings(a, b) {
    a.to_json() == b.to_json()
}

private fn fresh_state(o) {
    #{ version: 1, settings: fingerprint(o), done: 0, x: [], v: [], best_x: [], best_f: [],
       g: [], gf: 0.0, history: [], seconds: [], evaluations: 0, failures: [] }
}

private fn load_or_start(o) {
    if o.checkpoint == "" || !file_exists(o.checkpoint) {
        return fresh_state(o);
    }
    let s = read_json(o.checkpoint);
    if type_of(s) != "map" || s.version != 1 {
        throw `pso::minimize: ${o.checkpoint} is not a checkpoint of this version; remove it`;
    }
    s.failures = s.failures ?? [];
    if !same_settings(s.settings, fingerprint(o)) {
        throw `pso::minimize: the checkpoint ${o.checkpoint} was written with other settings ` +
              `(${s.settings.to_json()}); remove it or choose another file`;
    }
    s
}

private fn span(b) { b[1] - b[0] }

private fn initial_swarm(o, s) {
    for i in 0..o.particles {
        let x = [];
        let v = [];
        for d in 0..o.bounds.len() {
            let b = o.bounds[d];
            x.push(b[0] + counter_uniform(o.seed, 0, i, d, initial_position()) * span(b));
            // Small random velocities: the first moves explore without leaving the box.
            let u = counter_uniform(o.seed, 0, i, d, initial_velocity());
            v.push((u - 0.5) * o.max_velocity * span(b));
        }
        s.x.push(x);
        s.v.push(v);
    }
    s
}

// A coordinate that left [lo, hi] is mirrored back and its velocity reversed, as if it bounced off
// the bound; the clamp only guards against rounding.
private fn reflect(x, v, b) {
    if x > b[1] {
        x = 2.0 * b[1] - x;
        v = -v;
    } else if x < b[0] {
        x = 2.0 * b[0] - x;
        v = -v;
    }
    [x.max(b[0]).min(b[1]), v]
}

private fn move_swarm(o, s) {
    let t = s.done;
    for i in 0..o.particles {
        for d in 0..o.bounds.len() {
            let b = o.bounds[d];
            let x = s.x[i][d];
            let r1 = counter_uniform(o.seed, t, i, d, cognitive_draw());
            let r2 = counter_uniform(o.seed, t, i, d, social_draw());
            let vmax = o.max_velocity * span(b);
            let v = o.inertia * s.v[i][d] + o.cognitive * r1 * (s.best_x[i][d] - x)
                    + o.social * r2 * (s.g[d] - x);
            v = v.max(-vmax).min(vmax);
            let moved = reflect(x + v, v, b);
            s.x[i][d] = moved[0];
            s.v[i][d] = moved[1];
        }
    }
    s
}


// Personal and swarm bests after an evaluation; ties keep the earlier best, so the outcome does
// not depend on anything but the values.
private fn update_bests(s, f) {
    for i in 0..f.len() {
        if s.done == 0 {
            s.best_x.push(s.x[i]);
            s.best_f.push(f[i]);
        } else if f[i] < s.best_f[i] {
            s.best_x[i] = s.x[i];
            s.best_f[i] = f[i];
        }
    }
    let k = 0;
    for i in 1..s.best_f.len() {
        if s.best_f[i] < s.best_f[k] { k = i; }
    }
    s.g = s.best_x[k];
    s.gf = s.best_f[k];
    s
}

private fn iterate(objective, o, s) {
    s = if s.done == 0 { initial_swarm(o, s) } else { move_swarm(o, s) };
    let clock = timestamp();
    let scored = objective::scores("pso::minimize", objective, s.x, o.policy);
    let f = scored.f;
    s.failures += scored.failures;
    s.seconds.push(clock.elapsed);
    s = update_bests(s, f);
    s.history.push(s.gf);
    s.evaluations += f.len();
    s.done += 1;
    if o.checkpoint != "" {
        write_json(o.checkpoint, s);
    }
    s
}

// Minimises `objective` over the box `bounds`. Options: bounds (required), particles (16),
// iterations (30), seed (1), inertia (0.72), cognitive (1.49), social (1.49), max_velocity (0.5
// of the range), checkpoint (a JSON file; "" for none), failed, retries, penalty (what a failed
// evaluation does: objective::failure_policy). The objective returns, per member, a finite number
// or a failure (a map with `error`). Returns #{ x, f, history (best f after each iteration),
// seconds (wall time of each objective call), evaluations, iterations, failures ([#{ x, error }]
// scored with the penalty) }.
fn minimize(objective, opts) {
    expect("pso::minimize", "objective", objective, "function");
    expect("pso::minimize", "opts", opts, "map");
    let o = settings(opts);
    let s = load_or_start(o);
    while s.done < o.iterations {
        s = iterate(objective, o, s);
    }
    #{ x: s.g, f: s.gf, history: s.history, seconds: s.seconds, evaluations: s.evaluations,
       iterations: s.done, failures: s.failures }
}

// Writes the convergence of a result of minimize() as `stem`.csv (iteration, best_f,
// objective_s, evaluations_per_s) and `stem`.png / .svg (best f against the iteration).
fn save_history(result, stem, title) {
    expect("pso::save_history", "result", result, "map with history, seconds, evaluations");
    expect("pso::save_history", "result.history", result.history, "array of numbers");
    expect("pso::save_history", "result.seconds", result.seconds, "array of numbers");
    expect("pso::save_history", "result.evaluations", result.evaluations, "integer");
    expect("pso::save_history", "stem", stem, "string");
    expect("pso::save_history", "title", title, "string");
    if result.history.len() == 0 || result.seconds.len() != result.history.len() {
        throw `pso::save_history: ``result`` has ${result.history.len()} history values and ${result.seconds.len()} seconds; it must be a result of pso::minimize`;
    }
    let n = result.history.len();
    let per_iteration = result.evaluations / n;
    let rows = [];
    for t in 0..n {
        let sec = result.seconds[t];
        rows.push([t, result.history[t], sec, if sec > 0.0 { per_iteration.to_float() / sec } else { 0.0 }]);
    }
    write_csv(`${stem}.csv`, ["iteration", "best_f", "objective_s", "evaluations_per_s"], rows);
    let it = [];
    for t in 0..n { it.push(t.to_float()); }
    // A single iteration is still a visible point: the curve needs two.
    let c = if n > 1 { curve(it, result.history) } else { curve([0.0, 1.0], [result.history[0], result.history[0]]) };
    for ext in ["png", "svg"] {
        plot(#{ file: `${stem}.${ext}`, curves: [c], labels: ["best objective"], title: title,
                x_label: "iteration", y_label: "best objective" });
    }
}
