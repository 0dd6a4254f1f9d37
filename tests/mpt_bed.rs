//! The bed of the multi-particle test: built from a library of agglomerates of several diameters
//! (rigs::agglomerate_library), poured and settled until its kinetic energy criterion holds, saved
//! in a `bed` file and compressed again from it; settling with scaled masses against unscaled
//! settling; a library the rig cannot use.

mod cli;

use cli::{scratch, script};
use serde_json::Value;
use std::path::Path;

/// A bed of small LF agglomerates of 0.6–0.9 mm (three bins) in a narrow cylinder, settled and
/// compressed a little at 0.5 m/s; the main results go to out/r.json.
const BED: &str = r#"
import "rigs" as rigs;
let m = material(arg("material", "poraver"), #{ density: 400.0, youngs: 364.0 * MPa, poisson: 0.2 });
let steel = material("steel", #{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 });
let bm = bond_model("microcracking", #{ youngs: 364.0 * MPa, poisson: 0.2, yield_stress: 1.5 * MPa,
                                        weakening: 0.5, breakage_strain: 0.0043 });
let make = |d, k| agglomerate_lf(#{ diameter: d, primary_diameter: 0.25 * mm, material: m, bond: bm, seed: k });
let lib = rigs::agglomerate_library(make, #{ min_diameter: 0.6 * mm, max_diameter: 0.9 * mm, bins: 3, per_bin: 1 });
let r = rigs::mpt(#{ agglomerate: lib, wall_material: steel, count: 4, cylinder_diameter: 1.8 * mm,
                     speed: arg("speed", 0.5), max_strain: arg("max_strain", 0.02), settle_time: 0.05,
                     settle_energy: 1.0e-11, settle_density_scale: arg("scale", 100.0), seed: arg("seed", 1),
                     bed: out("bed.ckpt"), contact: #{ restitution: 0.5, sliding_friction: 0.5 } });
write_json(out("r.json"), #{ particles: r.particles, sizes: lib.map(|a| a.particle_count),
                             bed_height: r.bed_height, settle_time: r.settle_time, settled: r.settled,
                             steps: r.steps, warnings: r.warnings, punch: r.punch_force.y,
                             bottom: r.bottom_force.y, wall: r.wall_force.y, strain: r.curve.x,
                             work: r.punch_work.y, microcracks: r.microcrack_energy.y });
"#;

fn run(dir: &Path, settings: &[&str]) -> cli::Output {
    let mut extra = vec!["--backend", "cpu"];
    for s in settings {
        extra.extend(["--set", s]);
    }
    script(dir, "bed.rhai", BED, &extra)
}

/// The curve `k` of the run's results.
fn series(r: &Value, k: &str) -> Vec<f64> {
    r[k].as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect()
}

/// The force balance (cli::assert_forces_balance) within 10 % of the punch force wherever it
/// carries a fifth of its peak (the test is slow, not static: inertia takes a little). The wall
/// touches the bed and carries a share in the punch's direction; in this loose bed of four the
/// share is small (measured 4e-5 N of 1.5 N), so the balance mostly checks the bottom plate.
fn assert_forces_balance(r: &Value) {
    let y = |k: &str| series(r, k);
    let (peak, wall_peak) = cli::assert_forces_balance(&y("punch"), &y("bottom"), &y("wall"), 0.2, 0.1);
    assert!(wall_peak > 0.0, "the wall carries {wall_peak} N of {peak} N");
    println!("peak punch force {peak:.3e} N, the wall's largest share {wall_peak:.3e} N");
}

/// The punch's work is its force integrated over its travel (strain × bed height), recomputed
/// here from the returned force and strain curves, and micro-cracks cannot dissipate more than
/// the punch put in (the bed's weight adds some 1e-8 J). Measured: 1.2e-4 J of work, 1.4e-5 J
/// dissipated by micro-cracks.
fn assert_energies_add_up(r: &Value) {
    let y = |k: &str| series(r, k);
    let (strain, punch, work, cracks) = (y("strain"), y("punch"), y("work"), y("microcracks"));
    let height = r["bed_height"].as_f64().unwrap();
    let integral: f64 = (1..strain.len())
        .map(|k| 0.5 * (punch[k] + punch[k - 1]) * (strain[k] - strain[k - 1]) * height)
        .sum();
    let (w, c) = (*work.last().unwrap(), *cracks.last().unwrap());
    println!("punch work {w:.3e} J, micro-crack energy {c:.3e} J");
    assert!(
        w > 0.0 && (w - integral).abs() <= 0.01 * integral,
        "work {w} J, ∫F dz {integral} J"
    );
    assert!(c >= 0.0 && c <= w, "micro-cracks dissipated {c} J of {w} J");
}

fn result(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("out/r.json")).expect("the run wrote r.json");
    serde_json::from_str(&text).unwrap()
}

/// The copies come from every member of the library, the energy criterion ends settling before
/// its time limit, and a second compression of the saved bed (at another speed) starts from the
/// very same bed without settling. A bed file of another seed is refused.
#[test]
fn a_bed_drawn_from_a_library_settles_by_its_energy_and_is_compressed_again_from_its_file() {
    let dir = scratch("mpt-bed-library");
    let first = run(&dir, &[]);
    assert_eq!(first.code, 0, "{}", first.all());
    assert!(
        first.stderr.contains("mpt: the bed settled for"),
        "{}",
        first.stderr
    );
    let r = result(&dir);
    let sizes: Vec<u64> = r["sizes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let particles = r["particles"].as_u64().unwrap();
    // Four copies of one member would give 4 × its size; a mix lies strictly between.
    assert!(sizes.windows(2).all(|w| w[0] < w[1]), "bins grow: {sizes:?}");
    assert!(
        sizes.iter().all(|n| particles != 4 * n),
        "{particles} from {sizes:?}"
    );
    assert!(
        particles > 4 * sizes[0] && particles < 4 * sizes[2],
        "{particles} from {sizes:?}"
    );
    assert_eq!(r["settled"], Value::Bool(true), "{r}");
    let settle_time = r["settle_time"].as_f64().unwrap();
    assert!(settle_time > 1.0e-3 && settle_time < 0.05, "{settle_time}");
    assert!(dir.join("out/bed.ckpt").exists());

    let again = run(&dir, &["speed=0.05", "max_strain=0.15"]);
    assert_eq!(again.code, 0, "{}", again.all());
    assert!(
        again.stderr.contains("mpt: the settled bed of"),
        "{}",
        again.stderr
    );
    assert!(
        !again.stderr.contains("mpt: the bed settled for"),
        "{}",
        again.stderr
    );
    let r2 = result(&dir);
    assert_eq!(r2["bed_height"], r["bed_height"], "the same bed");
    assert_eq!(r2["settle_time"], r["settle_time"]);
    assert_forces_balance(&r2);
    assert_energies_add_up(&r2);

    let other = run(&dir, &["seed=2"]);
    assert_eq!(other.code, 1, "{}", other.all());
    assert!(
        other.stderr.contains("`bed`") && other.stderr.contains("other agglomerates or settings"),
        "{}",
        other.stderr
    );
}

/// Density scaling × 100 while the bed settles: the fall takes the same simulated time (within
/// 10 %) on a tenth of the steps, and the bed comes to the same height as an unscaled pour within
/// 5 % (the scaled weight, some 1e-3 N, compacts nothing; what differs is the random way the
/// agglomerates land). Measured: 2.3 % on a bed of six.
#[test]
fn settling_with_masses_scaled_a_hundredfold_gives_the_bed_of_unscaled_settling() {
    let fast = scratch("mpt-bed-scaled");
    let plain = scratch("mpt-bed-unscaled");
    for (dir, scale) in [(&fast, "scale=100.0"), (&plain, "scale=1.0")] {
        let done = run(dir, &[scale, "max_strain=0.001"]);
        assert_eq!(done.code, 0, "{}", done.all());
    }
    let (a, b) = (result(&fast), result(&plain));
    for r in [&a, &b] {
        assert_eq!(r["settled"], Value::Bool(true), "{r}");
    }
    let number = |r: &Value, k: &str| r[k].as_f64().unwrap();
    let time_ratio = number(&a, "settle_time") / number(&b, "settle_time");
    assert!((time_ratio - 1.0).abs() < 0.1, "settling time × {time_ratio}");
    let steps_ratio = number(&a, "steps") / number(&b, "steps");
    assert!(steps_ratio < 0.2, "steps × {steps_ratio}");
    let height = number(&a, "bed_height") / number(&b, "bed_height");
    println!("bed height × {height} with settling × 100, steps × {steps_ratio}");
    assert!((height - 1.0).abs() < 0.05, "bed height × {height}");
}

/// A library whose members differ in material, an empty one, and a member that is not an
/// agglomerate: each is refused with the element it is about.
#[test]
fn a_library_the_rig_cannot_use_is_refused() {
    let dir = scratch("mpt-bed-bad");
    let cases = [
        (
            "let a = agglomerate_lf(#{ diameter: 0.6 * mm, material: m, bond: bm });
             let b = agglomerate_lf(#{ diameter: 0.6 * mm, material: other, bond: bm });
             run_mpt(#{ agglomerate: [a, b], wall_material: steel, count: 2, cylinder_diameter: 2.0 * mm });",
            "`agglomerate`[1] has other materials",
        ),
        (
            "run_mpt(#{ agglomerate: [], wall_material: steel, count: 2 });",
            "`agglomerate` is an empty library",
        ),
        (
            "let a = agglomerate_lf(#{ diameter: 0.6 * mm, material: m, bond: bm });
             run_mpt(#{ agglomerate: [a, 3], wall_material: steel, count: 2 });",
            "`agglomerate`[1] must be an agglomerate, got i64",
        ),
    ];
    for (call, expected) in cases {
        let source = format!(
            r#"let m = material("poraver", #{{ density: 400.0, youngs: 364.0 * MPa, poisson: 0.2 }});
let other = material("glass", #{{ density: 2500.0, youngs: 60.0 * GPa, poisson: 0.2 }});
let steel = material("steel", #{{ density: 7850.0, youngs: 210.0 * GPa, poisson: 0.3 }});
let bm = bond_model("microcracking", #{{ youngs: 364.0 * MPa, poisson: 0.2, yield_stress: 1.5 * MPa,
                                        weakening: 0.5, breakage_strain: 0.0043 }});
{call}
"#
        );
        let out = script(&dir, "bad.rhai", &source, &["--backend", "cpu"]);
        assert_eq!(out.code, 1, "{}", out.all());
        assert!(out.stderr.contains(expected), "{expected}: {}", out.stderr);
        assert!(out.stderr.contains("bad.rhai line"), "{}", out.stderr);
    }
}
