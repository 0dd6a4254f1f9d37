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
    let x = measured.x;
    l2_distance(measured, simulated, linspace(x[0], x[x.len() - 1], n))
}

// Root-mean-square force difference over one displacement window [x0, x1], at `n` points [N].
fn rms(measured, simulated, window, n) {
    l2_distance(measured, simulated, linspace(window[0], window[1], n)) / sqrt(n.to_float())
}

// rms() for each window of a list such as [[0.0, 0.1 * mm], [0.1 * mm, 0.3 * mm]].
fn rms_windows(measured, simulated, windows, n) {
    windows.map(|w| rms(measured, simulated, w, n))
}

// Relative error of the peak force: (simulated − measured) / measured.
fn peak_force_error(measured, simulated) {
    let m = measured.peak().y;
    (simulated.peak().y - m) / m
}

// Relative error of the displacement at the peak force: (simulated − measured) / measured.
fn peak_displacement_error(measured, simulated) {
    let m = measured.peak().x;
    (simulated.peak().x - m) / m
}

// --- Several curves and terms ---

// Σ weights[k] · values[k]: one number from several measures of disagreement.
fn weighted_sum(values, weights) {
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
    if measured.len() != simulated.len() {
        throw `objective::weighted_l2: ${measured.len()} measured and ${simulated.len()} simulated curves`;
    }
    let terms = [];
    for k in 0..measured.len() { terms.push(l2(measured[k], simulated[k], n)); }
    weighted_sum(terms, weights)
}
