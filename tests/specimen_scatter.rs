//! The scatter model of the discrepancy workflow's fits (stdlib/group_fit.rhai): one specimen's
//! curve is its group's mean times a scale factor plus a shape error at each point, and misfits are
//! measured in units of that scatter. Known answers: the model's parameters are recovered from
//! many synthetic replicates drawn with them, the Sherman–Morrison form equals the quadratic form of
//! the explicitly inverted covariance, and the truth scores about 1 against a mean of replicates.
//! And an effect's signature in those units (discrepancy::signatures) grows with its strength, and
//! a refit of the base model takes it over with the modulus that the effect's physics implies; the
//! held-out replicates that would make an improvement significant follow from the same scatter. A
//! simulation that failed part-way is compared over the travel it reached, with the leading block
//! of the covariance.

mod cli;

use cli::{scratch, script};

/// Replicates y_k = a_k·μ + e_k of μ = 10 N·s^1.5 on 60 points, a_k = 1 + 0.15·N(0, 1) and e_k
/// of σ = 0.05 N correlated along the curve as 0.8^|i−j| (e_i = 0.8·e_{i−1} + 0.6·ξ_i), from
/// counter-based draws (so the test is the same on every run).
const REPLICATES: &str = r#"
    import "group_fit" as gf;
    let normal = |seed, k, i| {
        let u1 = counter_uniform(seed, k, i, 0, 0);
        let u2 = counter_uniform(seed, k, i, 0, 1);
        sqrt(-2.0 * ln(u1)) * cos(2.0 * PI() * u2)
    };
    let xs = linspace(0.0, 0.3e-3, 60);
    let mu = xs.map(|x| 10.0 * (x / 0.3e-3) ** 1.5);
    let curves = [];
    for k in 0..REPLICATE_COUNT {
        let a = 1.0 + 0.15 * normal.call(3, k, 1000);
        let ys = [];
        let e = normal.call(5, k, 0);
        for i in 0..xs.len() {
            if i > 0 { e = 0.8 * e + 0.6 * normal.call(5, k, i); }
            ys.push(a * mu[i] + 0.05 * e);
        }
        curves.push(#{ group: 0, model: "lf", file: `${k}.csv`, curve: curve(xs, ys),
                       diameter: 0.8e-3, primary_diameter: 0.2e-3, speed: 1.0 });
    }
    let problem = gf::problem(#{ curves: curves }, #{ points: 60 });
    let g = problem.groups[0];
"#;

fn run(name: &str, source: &str) -> String {
    let dir = scratch(name);
    let run = script(&dir, "case.rhai", source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    run.stdout
}

/// The numbers after `key=` in the script's output.
fn value(out: &str, key: &str) -> f64 {
    out.split_whitespace()
        .find_map(|w| w.strip_prefix(&format!("{key}=")))
        .unwrap_or_else(|| panic!("no {key} in {out}"))
        .parse()
        .unwrap()
}

#[test]
fn the_scale_and_shape_of_the_scatter_are_recovered_from_replicates() {
    let source = REPLICATES.replace("REPLICATE_COUNT", "400")
        + r#"
        let shape = g.scatter.shape;
        // Past the first points (where the floor may act), the shape variance is σ² = 0.0025 N².
        let mean_shape = 0.0;
        for i in 10..60 { mean_shape += shape[i] / 50.0; }
        print(`scale=${g.scatter.scale} shape=${mean_shape} length=${g.scatter.length}`);
        // The truth against the mean of the 200 fitted replicates: the simulated mean is exact,
        // so its share is nil (a vast number of specimens).
        let truth = #{ curves: [mu], error: "" };
        print(`score=${gf::score(problem, truth, "fit", 1000000000)}`);
        // Twice as far from the mean as the scatter of that mean along the scale: score √(4/60 + 1).
        let off = #{ curves: [g.fit_mean], error: "" };
        for i in 0..60 { off.curves[0][i] = g.fit_mean[i] * (1.0 + 2.0 * 0.15 / sqrt(200.0)); }
        print(`off=${gf::score(problem, off, "fit", 1000000000)}`);
    "#;
    let out = run("scatter-recovered", &source);
    let scale = value(&out, "scale");
    assert!(
        (scale / 0.0225 - 1.0).abs() < 0.2,
        "scale variance {scale}, drawn 0.0225: {out}"
    );
    // Approximate: each replicate's fitted scale also takes the part of its smooth shape error that
    // lies along μ, so v comes out somewhat low (here by some 15 %).
    let shape = value(&out, "shape");
    assert!(
        (shape / 0.0025 - 1.0).abs() < 0.2,
        "shape variance {shape}, drawn 0.0025: {out}"
    );
    // 0.8^k falls below 1/e at k = 5.
    let length = value(&out, "length");
    assert!(
        (4.0..=6.0).contains(&length),
        "correlation length {length}, drawn 5: {out}"
    );
    // rᵀΣ⁻¹r over n points averages 1 for the truth, whatever the correlation along the curve (it
    // widens the spread: about √(2L/n) ≈ 0.4 of the mean square).
    let score = value(&out, "score");
    assert!(
        (score - 1.0).abs() < 0.3,
        "the truth scores {score}, expected about 1: {out}"
    );
    // A residual of two scale deviations of the mean adds 4 to rᵀΣ⁻¹r, about 4/60 per point, and
    // no more: the scale direction weighs as little as its scatter.
    let off = value(&out, "off");
    assert!(
        (off * off - 4.0 / 60.0).abs() < 0.03,
        "a scale offset of two standard errors scores {off}, expected √(4/60): {out}"
    );
}

#[test]
fn the_whitened_square_is_the_quadratic_form_of_the_inverted_covariance() {
    // Σ = diag(v) + s²·μμᵀ on four points, inverted explicitly here.
    let v = [0.04, 0.09, 0.25, 0.16];
    let mu = [1.0, 2.0, 3.0, 3.5];
    let s2 = 0.3;
    let r = [0.5, -0.2, 0.7, 0.1];
    let share = 0.75;
    let q = explicit_square(&v, &mu, s2, &r) / share;
    let source = format!(
        r#"import "group_fit" as gf;
        let g = #{{ mean: {mu:?}, scatter: #{{ scale: {s2:?}, shape: {v:?}, length: 1 }} }};
        print(`q=${{gf::whitened_square(g, {r:?}, {share:?})}}`);"#
    );
    let out = run("whitened-square", &source);
    let got = value(&out, "q");
    assert!((got - q).abs() < 1e-9 * q, "Sherman–Morrison {got}, explicit {q}");
}

#[test]
fn the_whitened_square_of_a_shorter_residual_is_that_of_the_leading_block() {
    // A simulation that failed part-way is compared over its first points: the covariance is then
    // the leading block of Σ = diag(v) + s²·μμᵀ, inverted explicitly here.
    let v = [0.04, 0.09, 0.25, 0.16];
    let mu = [1.0, 2.0, 3.0, 3.5];
    let s2 = 0.3;
    let r = [0.5, -0.2, 0.7];
    let q = explicit_square(&v, &mu, s2, &r);
    let source = format!(
        r#"import "group_fit" as gf;
        let g = #{{ mean: {mu:?}, scatter: #{{ scale: {s2:?}, shape: {v:?}, length: 1 }} }};
        print(`q=${{gf::whitened_square(g, {r:?}, 1.0)}}`);"#
    );
    let out = run("whitened-prefix", &source);
    let got = value(&out, "q");
    assert!((got - q).abs() < 1e-9 * q, "Sherman–Morrison {got}, explicit {q}");
}

#[test]
fn a_simulation_that_failed_late_is_compared_over_the_travel_all_reached() {
    // Four simulations of the 60-point group: one complete, two that failed late (at 50 and 45
    // points), one that failed early (at 20, below half the curve).
    let source = REPLICATES.replace("REPLICATE_COUNT", "4")
        + r#"
        import "discrepancy" as d;
        let sim = |reach, error| #{ curves: [mu], error: error, reach: [reach] };
        let sims = [sim.call(60, ""), sim.call(50, "blew up at 50"), sim.call(45, "blew up at 45"),
                    sim.call(20, "blew up at 20")];
        let reach = gf::common_reach(problem, sims, 0.5);
        let cut = sims.map(|s| gf::upto(s, reach));
        print(`reach=${reach[0]} points=${cut[1].curves[0].len()}`);
        let failure = |k| d::held_out_failure([["the fit", cut[0]], ["the base", cut[k]]]);
        print(`late=${failure.call(2) == ()} cut_by=${cut[2].cut_by}`);
        print(`early=${failure.call(3)}`);
        // The late one compares over its 45 points: the truth's own misfit there, as a whole.
        let whole = gf::misfit(problem, #{ curves: [mu.extract(0, 45)], error: "" }, "held");
        print(`same=${gf::misfit(problem, cut[2], "held") == whole}`);
    "#;
    let out = run("held-out-reach", &source);
    assert_eq!(value(&out, "reach"), 45.0, "{out}");
    assert_eq!(value(&out, "points"), 45.0, "{out}");
    assert!(
        out.contains("late=true"),
        "a late failure is compared, not failed: {out}"
    );
    assert!(out.contains("cut_by=blew up at 45"), "{out}");
    assert!(
        out.contains("early=the base on the unseen specimens: blew up at 20"),
        "an early failure stays failed and is named: {out}"
    );
    assert!(out.contains("same=true"), "{out}");
}

#[test]
fn a_stronger_effect_has_the_larger_signature() {
    // Machine compliance of 1e5 N/m against 1e6 N/m: the plate's spring takes ten times the
    // travel F/k_m, on 0.8 mm agglomerates whose own stiffness is some 5e4 N/m.
    let source = r#"import "discrepancy" as d;
        let at = |k, dir| d::signatures(dir, #{ effects: ["compliance"], replicates: 4, speeds: [1.0],
            diameter: 0.8 * mm, max_displacement: 0.08 * mm,
            magnitudes: #{ compliance: #{ stiffness: [k, k, "linear"] } } })[0];
        let weak = at.call(1.0e6, "weak");
        let strong = at.call(1.0e5, "strong");
        print(`weak=${weak.q_total} strong=${strong.q_total} needed=${strong.replicates_needed}`);"#;
    let dir = scratch("signatures");
    let run = script(&dir, "case.rhai", source, &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
    let (weak, strong) = (value(&run.stdout, "weak"), value(&run.stdout, "strong"));
    assert!(
        weak > 0.0 && strong > 2.0 * weak,
        "q: weak {weak}, strong {strong}"
    );
    assert!(value(&run.stdout, "needed") >= 1.0, "{}", run.stdout);
}

#[test]
fn a_refit_base_takes_over_an_effect_with_the_modulus_its_physics_implies() {
    // A machine spring in series makes the agglomerate look softer, a stiff coating stiffer: a
    // base model refitted to either moves Young's modulus that way from the truth (600 MPa), and
    // what is left of the signature is no larger than before.
    let source = r#"import "discrepancy" as d;
        let rows = d::signatures("data", #{ effects: ["compliance", "coating"], replicates: 4,
            speeds: [1.0], diameter: 0.8 * mm, max_displacement: 0.08 * mm, refit_evaluations: 16,
            youngs: [6.0e8, 6.0e8], breakage_strain: [0.005, 0.005] });
        for r in rows {
            print(`${r.effect}_e=${r.refit.youngs / MPa} ${r.effect}_q=${r.q_total} ${r.effect}_refit=${r.q_refit_total} ${r.effect}_floor=${r.q_floor_total}`);
        }"#;
    let dir = scratch("refit-signatures");
    let run = script(&dir, "case.rhai", source, &["--allow-write=."]);
    assert_eq!(run.code, 0, "{}", run.all());
    let v = |key: &str| value(&run.stdout, key);
    assert!(v("compliance_e") < 590.0, "{}", run.stdout);
    assert!(v("coating_e") > 610.0, "{}", run.stdout);
    for effect in ["compliance", "coating"] {
        let (q, refit, floor) = (
            v(&format!("{effect}_q")),
            v(&format!("{effect}_refit")),
            v(&format!("{effect}_floor")),
        );
        assert!(refit <= q && refit > floor, "{effect}: {}", run.stdout);
    }
}

#[test]
fn the_replicates_a_held_out_test_needs_count_the_simulated_specimens_scatter_too() {
    // z of a held-out improvement scales as 1/sqrt(1/m + 1/S) for m held-out replicates per group
    // against S unseen simulated specimens (the whitened square scales as 1/share, above), so the
    // count that lifts z to 2.5 is found here from that law, and past z·sqrt(S·(1/m + 1/S)) no
    // count suffices; n replicates against n specimens then would.
    let cases: [(f64, f64, f64); 4] = [
        (2.49, 4.0, 16.0),
        (1.89, 4.0, 16.0),
        (1.2, 8.0, 6.0),
        (0.95, 4.0, 16.0),
    ];
    let mut source = String::from(r#"import "discrepancy" as d;"#);
    for (k, (z, m, s)) in cases.iter().enumerate() {
        source += &format!(
            r#"let r = d::replicates_for({z:?}, {m:?}, {s:?}, 2.5);
            print(`need{k}=${{r.replicates_needed ?? -1}} limit{k}=${{r.z_unlimited}} both{k}=${{r.balanced_needed}}`);"#
        );
    }
    source += r#"print(`weaker=${d::replicates_for(-0.3, 4, 16, 2.5).replicates_needed ?? -1}`);
        print(`met=${d::replicates_for(3.0, 4, 16, 2.5).replicates_needed}`);"#;
    let out = run("replicates-for", &source);
    let z_at = |z: f64, m: f64, s: f64, m2: f64| z * ((1.0 / m + 1.0 / s) / (1.0 / m2 + 1.0 / s)).sqrt();
    for (k, &(z, m, s)) in cases.iter().enumerate() {
        // n replicates against n specimens: share 2/n.
        let both = value(&out, &format!("both{k}"));
        let z_both = |n: f64| z * ((1.0 / m + 1.0 / s) * n / 2.0).sqrt();
        assert!(
            z_both(both) >= 2.5 && z_both(both - 1.0) < 2.5,
            "case {k}: {both} replicates and specimens: {out}"
        );
        let limit = z * (s * (1.0 / m + 1.0 / s)).sqrt();
        assert!((value(&out, &format!("limit{k}")) - limit).abs() < 1e-9, "{out}");
        let need = value(&out, &format!("need{k}"));
        if limit < 2.5 {
            assert_eq!(need, -1.0, "case {k}: no count reaches 2.5 ({limit}): {out}");
            continue;
        }
        assert!(
            need >= 1.0 && z_at(z, m, s, need) >= 2.5,
            "case {k}: {need} too few: {out}"
        );
        assert!(
            z_at(z, m, s, need - 1.0) < 2.5,
            "case {k}: {need} more than needed: {out}"
        );
    }
    // Four held-out replicates and sixteen specimens at z 2.49 need five, not the eight or nine of
    // a law that ignores the specimens.
    assert_eq!(value(&out, "need0"), 5.0, "{out}");
    assert_eq!(value(&out, "weaker"), -1.0, "no improvement, no count: {out}");
    assert_eq!(
        value(&out, "met"),
        4.0,
        "already significant: the replicates there are: {out}"
    );
}

/// rᵀΣ⁻¹r for Σ = diag(v) + s²·μμᵀ over the first r.len() points, Σ built and solved explicitly.
fn explicit_square(v: &[f64], mu: &[f64], s2: f64, r: &[f64]) -> f64 {
    let n = r.len();
    let m: Vec<Vec<f64>> = (0..n)
        .map(|i| {
            (0..n)
                .map(|j| s2 * mu[i] * mu[j] + if i == j { v[i] } else { 0.0 })
                .collect()
        })
        .collect();
    let x = solve(m, r.to_vec());
    r.iter().zip(&x).map(|(a, b)| a * b).sum()
}

/// Σ x = r by Gaussian elimination with partial pivoting.
fn solve(mut m: Vec<Vec<f64>>, mut r: Vec<f64>) -> Vec<f64> {
    let n = r.len();
    for c in 0..n {
        let p = (c..n)
            .max_by(|&a, &b| m[a][c].abs().total_cmp(&m[b][c].abs()))
            .unwrap();
        m.swap(c, p);
        r.swap(c, p);
        let pivot = m[c].clone();
        for row in c + 1..n {
            let f = m[row][c] / pivot[c];
            for (a, b) in m[row].iter_mut().zip(&pivot).skip(c) {
                *a -= f * b;
            }
            r[row] -= f * r[c];
        }
    }
    let mut x = vec![0.0; n];
    for c in (0..n).rev() {
        let s: f64 = (c + 1..n).map(|k| m[c][k] * x[k]).sum();
        x[c] = (r[c] - s) / m[c][c];
    }
    x
}
