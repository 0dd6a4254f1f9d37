//! The `size_spread` effect (solver/src/effects/mod.rs): primary diameters drawn log-normal by the
//! agglomerate generators. Its signature — more scatter between replicates, earlier micro-cracks —
//! on CI-sized LF agglomerates: D = 1 mm, d = 0.25 mm, about 40 primaries, cv = 0.2. Both tests
//! fail with the effect off.

use dembpm_solver::agglomerate::{generate_lf, Agglomerate, LfParams};
use dembpm_solver::effects::{Effects, SizeSpread};
use dembpm_solver::rig::spt::{SptConfig, SptRun};
use dembpm_tests::spt::{finish_on_cpu, lf_spt};

const CV: f64 = 0.2;

fn spread() -> Effects {
    Effects {
        size_spread: Some(SizeSpread { cv: CV }),
        ..Effects::default()
    }
}

/// The replicate of `seed` that a scene with these effects asks the generator for.
fn replicate(effects: &Effects, seed: u64) -> Agglomerate {
    generate_lf(&LfParams {
        diameter: 1.0e-3,
        size_cv: effects.size_cv(),
        seed,
        ..LfParams::default()
    })
    .unwrap()
}

fn mean_and_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (
        mean,
        (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt(),
    )
}

#[test]
fn replicates_scatter_in_primary_size_only_with_the_spread() {
    let seeds = 1..=12;
    let means = |fx: &Effects| -> (Vec<f64>, f64) {
        let aggs: Vec<Agglomerate> = seeds.clone().map(|s| replicate(fx, s)).collect();
        let n = aggs.iter().map(|a| a.particle_count()).sum::<usize>() as f64 / aggs.len() as f64;
        let m = aggs.iter().map(|a| mean_and_sd(&a.radii).0 * 2.0).collect();
        (m, n)
    };
    let (off, _) = means(&Effects::default());
    assert!(
        off.iter().all(|&m| m == off[0]),
        "equal primaries: one mean diameter"
    );

    // Independent draws: the replicates' mean diameters scatter by about cv/√n. With 12 replicates
    // the sample standard deviation is known to about ±21 %, so the band [0.5, 2] is wide.
    let (on, n) = means(&spread());
    let (mean, sd) = mean_and_sd(&on);
    let expected = CV / n.sqrt();
    let ratio = sd / mean / expected;
    assert!(
        (0.5..2.0).contains(&ratio),
        "replicate scatter of the mean diameter {:.2} %, expected ≈ {:.2} %",
        100.0 * sd / mean,
        100.0 * expected
    );
}

/// Plate displacement of each replicate's first micro-crack in the SPT.
fn first_microcracks(effects: Effects, seeds: &[u64]) -> Vec<f64> {
    // The first micro-cracks come at 48–85 µm of plate travel.
    let config = SptConfig {
        speed: 0.4,
        max_displacement: 0.1e-3,
        ..SptConfig::default()
    };
    let mut runs: Vec<SptRun> = seeds
        .iter()
        .map(|&seed| lf_spt(&replicate(&effects, seed), effects, config.clone(), 1))
        .collect();
    finish_on_cpu(&mut runs);
    runs.iter()
        .map(|r| {
            let res = r.result();
            res.samples
                .iter()
                .find(|s| s.microcracks > 0)
                .map(|s| s.displacement)
                .expect("a bond cracked within 0.1 mm")
        })
        .collect()
}

#[test]
fn spread_primaries_crack_earlier_in_the_spt() {
    // Spread sizes concentrate the load on fewer, thinner bonds (a bond's diameter follows the
    // smaller primary of its pair), so the first micro-crack comes earlier. Per-seed values
    // scatter by about 10 µm around 60–75 µm; six seeds bring the error of each mean to ≈ 4 µm.
    let seeds = [1, 2, 3, 4, 5, 6];
    let (off, _) = mean_and_sd(&first_microcracks(Effects::default(), &seeds));
    let (on, _) = mean_and_sd(&first_microcracks(spread(), &seeds));
    assert!(
        on < 0.9 * off,
        "first micro-crack at {:.1} µm with the spread, {:.1} µm without",
        on * 1e6,
        off * 1e6
    );
}
