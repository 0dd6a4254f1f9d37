//! Density (mass) scaling of the multi-particle test (`density_scale`): a single 0.8 mm LF
//! agglomerate in a 1.2 mm cylinder, settled, then compressed to 5 % strain by a punch at 3 mm/s,
//! once unscaled and once with the masses × 100. The scaled run takes a time step ten times as
//! long (√100) and reports an inertia number ten times as large, still below 1e-3; its
//! stress–strain curve stays within 5 % of the unscaled one (of its peak stress).

mod cli;

use cli::{dembpm, manifest, repo, scratch};
use std::path::Path;

fn compress(dir: &Path, scale: &str) -> (serde_json::Value, Vec<(f64, f64)>) {
    let script = repo().join("scripts/mpt.rhai");
    let script = script.to_string_lossy();
    let mut args = vec!["script", script.as_ref(), "--out", scale, "--backend", "cpu"];
    let density_scale = format!("density_scale={scale}");
    let settings = [
        "count=1",
        "diameter=0.8",
        "cylinder_diameter=1.2",
        "max_strain=0.05",
        "settle_time=0.03",
        "speed=0.003",
        "frame_every=1.0",
        &density_scale,
    ];
    for s in &settings {
        args.extend(["--set", s]);
    }
    let run = dembpm(&args, dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(!run.stdout.contains("warning"), "{}", run.stdout);
    let text = std::fs::read_to_string(dir.join(scale).join("mpt_curve.csv")).unwrap();
    let curve = text
        .lines()
        .skip(1)
        .map(|l| {
            let (x, y) = l.split_once(',').unwrap();
            (x.parse().unwrap(), y.parse().unwrap())
        })
        .collect();
    (manifest(&dir.join(scale)), curve)
}

fn column(path: &Path) -> Vec<f64> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    text.lines()
        .skip(1)
        .map(|l| l.split_once(',').unwrap().1.parse().unwrap())
        .collect()
}

/// The quasi-static compression's force balance (cli::assert_forces_balance): within 5 %
/// wherever the punch carries a tenth of its peak.
fn assert_forces_balance(out: &Path) {
    let punch = column(&out.join("mpt_forces.csv"));
    let bottom = column(&out.join("mpt_bottom.csv"));
    let wall = column(&out.join("mpt_wall.csv"));
    cli::assert_forces_balance(&punch, &bottom, &wall, 0.1, 0.05);
}

fn number(m: &serde_json::Value, key: &str) -> f64 {
    m["extra"][key].as_f64().unwrap_or_else(|| panic!("{key} in {m}"))
}

#[test]
fn a_hundredfold_density_scaling_keeps_the_stress_strain_curve_within_five_percent() {
    let dir = scratch("density-scaling");
    let (plain, unscaled) = compress(&dir, "1.0");
    let (fast, scaled) = compress(&dir, "100.0");
    assert_forces_balance(&dir.join("1.0"));
    let step_ratio = number(&fast, "dt") / number(&plain, "dt");
    assert!((step_ratio - 10.0).abs() < 0.1, "time step × {step_ratio}");
    let (i_plain, i_fast) = (
        number(&plain, "max_inertia_number"),
        number(&fast, "max_inertia_number"),
    );
    println!("inertia number {i_plain:.2e} unscaled, {i_fast:.2e} scaled × 100");
    assert!(i_fast < 1.0e-3, "{i_fast}");
    // I ∝ √(density / stress): ten times as large at equal stress. The maxima may sit at other
    // samples of the two curves, so the ratio is taken sample by sample (its median).
    let (a, b) = (
        column(&dir.join("1.0/mpt_inertia.csv")),
        column(&dir.join("100.0/mpt_inertia.csv")),
    );
    let mut ratios: Vec<f64> = a
        .iter()
        .zip(&b)
        .map(|(x, y)| y / x)
        .filter(|r| r.is_finite())
        .collect();
    ratios.sort_by(f64::total_cmp);
    let median = ratios[ratios.len() / 2];
    assert!(
        (median - 10.0).abs() < 1.0,
        "{i_plain} → {i_fast}, median ratio {median}"
    );

    let peak = unscaled.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(peak > 1.0e5, "the agglomerate is loaded: {peak} Pa");
    // Steps per sample are rounded for each step length: the last sample may land on either side
    // of max_strain, so one curve can have one sample more. The samples compared are those of both.
    assert!(
        unscaled.len().abs_diff(scaled.len()) <= 1,
        "{} and {} samples",
        unscaled.len(),
        scaled.len()
    );
    let worst = unscaled
        .iter()
        .zip(&scaled)
        .map(|(a, b)| (a.1 - b.1).abs())
        .fold(0.0, f64::max);
    println!("largest stress difference {worst:.3e} Pa of a {peak:.3e} Pa peak");
    assert!(worst <= 0.05 * peak, "{worst} Pa against a {peak} Pa peak");
}
