// Parameter sweeps: lists and grids of parameter sets, run as batches, written row by row to a
// CSV file and resumed after an interruption without redoing finished rows.
//
//   import "sweep" as sweep;
//   let sets = sweep::grid(#{ youngs: [300.0e6, 500.0e6], breakage_strain: [0.003, 0.004] });
//   let rows = sweep::run(sets, |batch| lf::spt_batch(batch, rig),
//                         #{ file: out("sweep.csv"), outputs: ["breakage_force"], batch: 4 });
//
// A parameter set is a map of numbers. The runner receives a batch (an array of sets) and returns
// one result map per set, so a batch maps onto one rigs::spt_batch call.

private fn check_numbers(set, what) {
    for key in set.keys() {
        let t = type_of(set[key]);
        if t != "f64" && t != "i64" {
            throw `sweep::${what}: ``${key}`` must be a number, got ${set[key]}`;
        }
    }
}

// Every combination of the values in `axes` (a map of name → array of values): an array of
// parameter maps. Names vary in the map's order (alphabetical), the last one fastest.
fn grid(axes) {
    expect("sweep::grid", "axes", axes, "map");
    let sets = [#{}];
    for name in axes.keys() {
        let values = axes[name];
        if type_of(values) != "array" || values.len() == 0 {
            throw `sweep::grid: ``${name}`` must be a non-empty array of values, got ${values}`;
        }
        let next = [];
        for s in sets {
            for v in values {
                let t = s;
                t[name] = v;
                next.push(t);
            }
        }
        sets = next;
    }
    sets.map(|s| { check_numbers(s, "grid"); s })
}

// `base` with each map of `changes` applied in turn: an array of parameter maps, e.g. one
// parameter changed at a time.
fn list(base, changes) {
    expect("sweep::list", "base", base, "map");
    expect("sweep::list", "changes", changes, "array of maps");
    changes.map(|c| {
        let s = base;
        s.mixin(c);
        check_numbers(s, "list");
        s
    })
}

// The CSV columns: the run's position in the list, its parameters, its outputs.
private fn columns(names, outputs) {
    let c = ["index"];
    c += names;
    c += outputs;
    c
}

private fn row_of(k, set, names, outputs, result) {
    let row = [k];
    for n in names { row.push(set[n]); }
    for o in outputs {
        let v = if type_of(result) == "map" && o in result { result[o] } else { () };
        let t = type_of(v);
        row.push(if t == "f64" || t == "i64" { v } else { () });
    }
    row
}

private fn as_map(row, names, outputs) {
    let m = #{ index: row[0].to_int() };
    for j in 0..names.len() { m[names[j]] = row[1 + j]; }
    for j in 0..outputs.len() { m[outputs[j]] = row[1 + names.len() + j]; }
    m
}

// The rows already in the file, by index; a row that does not belong to this list (another
// parameter value at its index) means the file holds another study.
private fn finished(rows, sets, names, file) {
    let done = #{};
    for row in rows {
        let k = row[0].to_int();
        if k < 0 || k >= sets.len() || `${k}` in done {
            throw `sweep::run: ${file} has a row with index ${k} that this list of ${sets.len()} sets cannot have; remove the file or choose another`;
        }
        for j in 0..names.len() {
            if row[1 + j] != sets[k][names[j]].to_float() {
                throw `sweep::run: ${file} row ${k} has ${names[j]} = ${row[1 + j]}, the list ${sets[k][names[j]]}: the file holds another study`;
            }
        }
        done[`${k}`] = row;
    }
    done
}

private fn settings(opts) {
    let o = merge_options("sweep::run", opts,
                          #{ file: "", outputs: (), batch: 8, stop_after: -1, failed: "retry" });
    if type_of(o.outputs) != "array" || !o.outputs.all(|k| type_of(k) == "string") {
        throw "sweep::run: ``outputs`` must name the result keys to record, e.g. [\"breakage_force\"]";
    }
    if o.batch < 1 {
        throw `sweep::run: ``batch`` must be a whole number >= 1, got ${o.batch}`;
    }
    if o.failed != "retry" && o.failed != "skip" {
        throw `sweep::run: ``failed`` must be "retry" or "skip", got ${o.failed}`;
    }
    o
}

// Where the failed runs of the sweep written to `file` are recorded: sweep.csv → sweep_failed.json.
private fn failures_file(file) {
    let stem = if file.ends_with(".csv") { file.sub_string(0, file.len() - 4) } else { file };
    `${stem}_failed.json`
}

// The failures recorded by an earlier call (set index as text → error message), checked against
// this list of sets.
private fn recorded_failures(path, sets) {
    if path == "" || !file_exists(path) { return #{}; }
    let failed = read_json(path);
    if type_of(failed) != "map" {
        throw `sweep::run: ${path} must hold a map of set index to error, got ${failed}`;
    }
    for k in failed.keys() {
        let i = parse_int(k);
        if i < 0 || i >= sets.len() {
            throw `sweep::run: ${path} records a failure of set ${k} that this list of ${sets.len()} sets cannot have; remove the file or choose another`;
        }
    }
    failed
}

// The error of a failed run, or () for a result.
private fn failure(result) {
    if type_of(result) != "map" { `the runner returned ${result}, not a map` }
    else if "error" in result { result.error }
    else { () }
}

// A value a run did not give: NaN, as the CSV file stores it.
private fn missing() { 0.0 / 0.0 }

// A row as the file gives it back: every value a float (the file keeps floats exactly).
private fn as_stored(row) {
    row.map(|v| if v == () { missing() } else { v.to_float() })
}

private fn run_batch(runner, sets, indices) {
    let batch = indices.map(|k| sets[k]);
    let results = runner.call(batch);
    if type_of(results) != "array" || results.len() != batch.len() {
        throw `sweep::run: the runner must return one result per set (${batch.len()}), got ${results}`;
    }
    for k in 0..results.len() {
        let why = failure(results[k]);
        if why != () { print(`sweep::run: set ${indices[k]} failed: ${why}`); }
    }
    results
}

// Runs every set of `sets` through `runner` in batches and returns one map per set (index,
// parameters, outputs as floats; NaN where a run gave no value), in the order of `sets`. A set
// whose run failed (its result holds `error`) has NaN outputs and the `error`.
// Options: outputs (required: the result keys recorded), file (CSV; rows already there are not
// run again), batch (sets per runner call, 8; batch k holds sets k·batch … (k+1)·batch − 1),
// stop_after (stop once this many new runs are done, at the end of a batch: a planned
// interruption; the result then holds the finished sets only), failed ("retry", the default:
// a set that failed in an earlier call runs again; "skip": it stays failed).
// A failed run is never written to `file`: it is recorded with its error in the file's
// `_failed.json` (sweep.csv → sweep_failed.json), which is removed once no failure is left.
fn run(sets, runner, opts) {
    expect("sweep::run", "sets", sets, "array of maps");
    expect("sweep::run", "runner", runner, "function");
    expect("sweep::run", "opts", opts, "map");
    let o = settings(opts);
    if sets.len() == 0 { return []; }
    let names = sets[0].keys();
    for s in sets {
        check_numbers(s, "run");
        if s.keys() != names {
            throw `sweep::run: every set needs the parameters ${names}, got ${s.keys()}`;
        }
    }
    let file = o.file != "";
    let table = ();
    if file {
        try {
            table = csv_appender(o.file, columns(names, o.outputs));
        } catch (e) {
            throw `sweep::run: ``file`` ${o.file}, for the columns ${columns(names, o.outputs)} ` +
                  `(the parameters, then ``outputs``): ${e}`;
        }
    }
    let done = finished(if file { table.rows } else { [] }, sets, names, o.file);
    let failures_path = if file { failures_file(o.file) } else { "" };
    let failed = recorded_failures(failures_path, sets);
    // Batches are fixed slices of the list, whatever was finished before: a run's samples can
    // depend on its batch companions (a batch samples at its finest interval), so a resumed sweep
    // gets the values of an uninterrupted one only if it runs the same batches.
    let added = 0;
    for first in range(0, sets.len(), o.batch) {
        if o.stop_after >= 0 && added >= o.stop_after { break; }
        let indices = [];
        for k in first..(first + o.batch).min(sets.len()) {
            let skipped = o.failed == "skip" && `${k}` in failed;
            if !(`${k}` in done) && !skipped { indices.push(k); }
        }
        if indices.len() == 0 { continue; }
        let results = run_batch(runner, sets, indices);
        let before = failed.len();
        for j in 0..indices.len() {
            let k = indices[j];
            let why = failure(results[j]);
            if why == () {
                let row = row_of(k, sets[k], names, o.outputs, results[j]);
                if file { table.add_row(row); }
                done[`${k}`] = as_stored(row);
                failed.remove(`${k}`);
            } else {
                failed[`${k}`] = why;
            }
            added += 1;
        }
        if file && (failed.len() > 0 || before > 0) {
            if failed.len() > 0 { write_json(failures_path, failed); } else { remove_file(failures_path); }
        }
    }
    let out = [];
    for k in 0..sets.len() {
        if `${k}` in done {
            out.push(as_map(done[`${k}`], names, o.outputs));
        } else if `${k}` in failed {
            let m = as_map(as_stored(row_of(k, sets[k], names, o.outputs, ())), names, o.outputs);
            m.error = failed[`${k}`];
            out.push(m);
        }
    }
    out
}
