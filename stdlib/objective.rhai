// Measures of disagreement between a measured and a simulated curve, for calibration.
//
//   import "objective" as objective;
//   let f = objective::l2(measured, simulated, 100);
//
// All compare the curves at matched abscissae (displacements), as the source papers do; outside
// its own range a curve holds its end value (a simulated test that stopped after the break stays
// at its last, near-zero force).

// ‖f_measured − f_simulated‖₂ at `n` displacements spanning the measured curve [N].
fn l2(measured, simulated, n) {
    expect("objective::l2", "measured", measured, "curve");
    expect("objective::l2", "simulated", simulated, "curve");
    expect("objective::l2", "n", n, "integer");
    let x = measured.x;
    l2_distance(measured, simulated, linspace(x[0], x[x.len() - 1], n))
}

// Root-mean-square force difference over one displacement window [x0, x1], at `n` points [N].
fn rms(measured, simulated, window, n) {
    expect("objective::rms", "measured", measured, "curve");
    expect("objective::rms", "simulated", simulated, "curve");
    expect("objective::rms", "window", window, "range");
    expect("objective::rms", "n", n, "integer");
    l2_distance(measured, simulated, linspace(window[0], window[1], n)) / sqrt(n.to_float())
}

// rms() for each window of a list such as [[0.0, 0.1 * mm], [0.1 * mm, 0.3 * mm]].
fn rms_windows(measured, simulated, windows, n) {
    expect("objective::rms_windows", "measured", measured, "curve");
    expect("objective::rms_windows", "simulated", simulated, "curve");
    expect("objective::rms_windows", "windows", windows, "array of ranges");
    expect("objective::rms_windows", "n", n, "integer");
    windows.map(|w| rms(measured, simulated, w, n))
}

// Relative error of the peak force: (simulated − measured) / measured.
fn peak_force_error(measured, simulated) {
    expect("objective::peak_force_error", "measured", measured, "curve");
    expect("objective::peak_force_error", "simulated", simulated, "curve");
    let m = measured.peak().y;
    (simulated.peak().y - m) / m
}

// Relative error of the displacement at the peak force: (simulated − measured) / measured.
fn peak_displacement_error(measured, simulated) {
    expect("objective::peak_displacement_error", "measured", measured, "curve");
    expect("objective::peak_displacement_error", "simulated", simulated, "curve");
    let m = measured.peak().x;
    (simulated.peak().x - m) / m
}

// --- Several curves and terms ---

// Σ weights[k] · values[k]: one number from several measures of disagreement.
fn weighted_sum(values, weights) {
    expect("objective::weighted_sum", "values", values, "array of numbers");
    expect("objective::weighted_sum", "weights", weights, "array of numbers");
    if values.len() != weights.len() {
        throw `objective::weighted_sum: ${values.len()} values for ${weights.len()} weights`;
    }
    let s = 0.0;
    for k in 0..values.len() { s += weights[k].to_float() * values[k].to_float(); }
    s
}

// Σ weights[k] · l2(measured[k], simulated[k], n): a calibration against several measured curves
// at once (e.g. several diameter fractions, or one curve per test speed).
fn weighted_l2(measured, simulated, weights, n) {
    expect("objective::weighted_l2", "measured", measured, "array of curves");
    expect("objective::weighted_l2", "simulated", simulated, "array of curves");
    expect("objective::weighted_l2", "weights", weights, "array of numbers");
    expect("objective::weighted_l2", "n", n, "integer");
    if measured.len() != simulated.len() {
        throw `objective::weighted_l2: ${measured.len()} measured and ${simulated.len()} simulated curves`;
    }
    let terms = [];
    for k in 0..measured.len() { terms.push(l2(measured[k], simulated[k], n)); }
    weighted_sum(terms, weights)
}

// --- Objectives that can fail ---

private fn is_number(v) { type_of(v) == "f64" || type_of(v) == "i64" }

// The failure policy of a fit from its options: `failed` — "stop" (the default: the fit stops with
// the failure's error; the calls before it stay in the checkpoint, and a rerun evaluates the failed
// call again), "retry" (the failed members are evaluated again, up to `retries` times, 2 by
// default, then as "stop") or "penalty" (a failure scores `penalty`, which must then be given; the
// call counts as done and the failure is recorded with its error).
fn failure_policy(what, opts) {
    expect("objective::failure_policy", "what", what, "string");
    expect("objective::failure_policy", "opts", opts, "map");
    let p = #{ failed: opts.failed ?? "stop", retries: opts.retries ?? 2, penalty: opts.penalty ?? () };
    if !["stop", "retry", "penalty"].contains(p.failed) {
        throw `${what}: ``failed`` must be "stop", "retry" or "penalty", got ${p.failed}`;
    }
    if type_of(p.retries) != "i64" || p.retries < 1 {
        throw `${what}: ``retries`` must be a whole number >= 1, got ${p.retries}`;
    }
    if p.failed == "penalty" && !(is_number(p.penalty) && p.penalty.to_float().is_finite) {
        throw `${what}: failed: "penalty" needs ``penalty``, a finite number, got ${p.penalty}`;
    }
    p
}

// The values of `objective` at `points` (one call for all, so that they run as one batch) under
// `policy` (failure_policy()). Each member's value is a finite number or a failure: a map with
// `error`, as a rig returns for a run that failed. Returns #{ f (numbers, a failure scored
// policy.penalty), failures: [#{ x, error }] }.
fn scores(what, objective, points, policy) {
    expect("objective::scores", "what", what, "string");
    expect(what, "the objective", objective, "function");
    expect("objective::scores", "points", points, "array of arrays");
    expect("objective::scores", "policy", policy, "map with failed, retries, penalty");
    let f = [];
    let errors = [];
    let todo = [];
    for k in 0..points.len() { f.push(()); errors.push(""); todo.push(k); }
    let calls = if policy.failed == "retry" { 1 + policy.retries } else { 1 };
    for attempt in 0..calls {
        if todo.len() == 0 { break; }
        let asked = todo.map(|k| points[k]);
        let values = objective.call(asked);
        if type_of(values) != "array" || values.len() != asked.len() {
            throw `${what}: the objective must return an array of ${asked.len()} values, got ${values}`;
        }
        let left = [];
        for j in 0..todo.len() {
            let k = todo[j];
            let y = values[j];
            if is_number(y) && y.to_float().is_finite {
                f[k] = y.to_float();
            } else if type_of(y) == "map" && "error" in y {
                errors[k] = `${y.error}`;
                left.push(k);
            } else {
                throw `${what}: the objective gave ${y} for ${points[k]}; return a finite number, ` +
                      "or a map with `error` for a failed simulation";
            }
        }
        todo = left;
    }
    if todo.len() > 0 && policy.failed != "penalty" {
        let k = todo[0];
        throw `${what}: the objective failed at ${points[k]}: ${errors[k]}. The calls before it stay in ` +
              `the checkpoint and a rerun evaluates this one again; failed: "penalty" scores failures instead`;
    }
    for k in todo { f[k] = policy.penalty.to_float(); }
    #{ f: f, failures: todo.map(|k| #{ x: points[k], error: errors[k] }) }
}
