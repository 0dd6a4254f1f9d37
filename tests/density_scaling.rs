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
        "settle_time=0.005",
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

fn number(m: &serde_json::Value, key: &str) -> f64 {
    m["extra"][key].as_f64().unwrap_or_else(|| panic!("{key} in {m}"))
}

#[test]
fn a_hundredfold_density_scaling_keeps_the_stress_strain_curve_within_five_percent() {
    let dir = scratch("density-scaling");
    let (plain, unscaled) = compress(&dir, "1.0");
    let (fast, scaled) = compress(&dir, "100.0");
    let step_ratio = number(&fast, "dt") / number(&plain, "dt");
    assert!((step_ratio - 10.0).abs() < 0.1, "time step × {step_ratio}");
    let (i_plain, i_fast) = (
        number(&plain, "max_inertia_number"),
        number(&fast, "max_inertia_number"),
    );
    println!("inertia number {i_plain:.2e} unscaled, {i_fast:.2e} scaled × 100");
    assert!(i_fast < 1.0e-3, "{i_fast}");
    assert!((i_fast / i_plain - 10.0).abs() < 1.0, "{i_plain} → {i_fast}");

    let peak = unscaled.iter().map(|p| p.1).fold(0.0, f64::max);
    assert!(peak > 1.0e5, "the agglomerate is loaded: {peak} Pa");
    assert_eq!(unscaled.len(), scaled.len());
    let worst = unscaled
        .iter()
        .zip(&scaled)
        .map(|(a, b)| (a.1 - b.1).abs())
        .fold(0.0, f64::max);
    println!("largest stress difference {worst:.3e} Pa of a {peak:.3e} Pa peak");
    assert!(worst <= 0.05 * peak, "{worst} Pa against a {peak} Pa peak");
}
