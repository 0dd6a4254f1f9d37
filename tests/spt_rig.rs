//! The single-particle compression rig (rigs.md "SPT") on a small LF agglomerate: the curve and
//! derived results are consistent, and the test is quasi-static — halving the plate speed moves
//! the breakage force by less than 5 %. CI-sized: D = 1 mm (≈ 40 primaries). And a run of a batch
//! that blows up part-way still gives its curve up to the failure.

mod cli;

use cli::{scratch, script};
use dembpm_solver::agglomerate::{generate_lf, LfParams};
use dembpm_solver::effects::Effects;
use dembpm_solver::rig::spt::{SptConfig, SptResult, SptRun};
use dembpm_tests::spt::{finish_on_cpu, lf_spt};

fn run(speeds: &[f64]) -> Vec<SptResult> {
    let agg = generate_lf(&LfParams {
        diameter: 1.0e-3,
        ..Default::default()
    })
    .unwrap();
    let mut runs: Vec<SptRun> = speeds
        .iter()
        .map(|&speed| {
            let config = SptConfig {
                speed,
                max_displacement: 0.2e-3,
                ..Default::default()
            };
            lf_spt(&agg, Effects::default(), config, 1)
        })
        .collect();
    finish_on_cpu(&mut runs);
    runs.iter().map(SptRun::result).collect()
}

#[test]
fn spt_results_are_consistent_and_quasi_static() {
    let r = run(&[0.4, 0.2]);
    for res in &r {
        let s = &res.samples;
        assert!(s.len() > 20, "{} samples", s.len());
        assert_eq!(s[0].displacement, 0.0);
        assert!(s.windows(2).all(|w| w[1].displacement > w[0].displacement));
        assert!(res.bonds_broken > 0, "the agglomerate must break");
        let first = res.first_break_displacement.expect("a bond broke");
        assert!(first <= res.breakage_displacement + 1e-12);
        // The breakage force is a sampled force, the largest up to the breakage displacement.
        let upto: Vec<_> = s
            .iter()
            .filter(|x| x.displacement <= res.breakage_displacement)
            .collect();
        let max = upto.iter().map(|x| x.force).fold(0.0, f64::max);
        assert_eq!(res.breakage_force, max);
        // Energy: ∫F dx by trapezoids, bounded by the force envelope.
        assert!(res.energy_to_breakage > 0.0);
        assert!(res.energy_to_breakage <= res.breakage_force * res.breakage_displacement);
        assert!(res.inertia_number < 1e-3, "inertia number {}", res.inertia_number);
    }
    let change = (r[1].breakage_force - r[0].breakage_force).abs() / r[0].breakage_force;
    assert!(
        change < 0.05,
        "halving the speed moved the breakage force by {:.1} %",
        100.0 * change
    );
}

#[test]
fn a_run_samples_the_same_alone_and_in_a_batch() {
    // Each run keeps its own sampling schedule: a companion with another plate speed (hence
    // another sample interval) must not change a single sample of it.
    let alone = run(&[0.4]);
    let batched = run(&[0.4, 0.3]);
    assert_eq!(alone[0].samples, batched[0].samples);
}

#[test]
fn a_failed_run_of_a_batch_keeps_its_curve_up_to_the_failure() {
    // A time step at a quarter of the critical one blows this 0.8 mm agglomerate up within a few
    // samples; the same run told to stop before that point must have sampled exactly the same.
    let source = r#"
        import "lf" as lf;
        let r = lf::rig();
        r.diameter = 0.8 * mm;
        r.primary_diameter = 0.25 * mm;
        r.max_displacement = 0.6 * mm;
        r.speed = 1.6;
        r.sample_spacing = 0.25 * um;
        r.dt_safety = 0.25;
        let failed = run_spt_batch([lf::spt_options(lf::parameters(), r)])[0];
        if !("error" in failed) { throw "the run did not blow up"; }
        let c = failed.curve;
        if c.len < 3 { throw `only ${c.len} samples before the failure`; }
        r.max_displacement = 0.5 * (c.x[c.len - 2] + c.x[c.len - 1]);
        let short = run_spt_batch([lf::spt_options(lf::parameters(), r)])[0];
        if "error" in short { throw `the shorter run failed: ${short.error}`; }
        print(`failed=${c.len} short=${short.curve.len}`);
        for i in 0..short.curve.len {
            if short.curve.x[i] != c.x[i] || short.curve.y[i] != c.y[i] {
                throw `sample ${i}: (${c.x[i]}, ${c.y[i]}) against (${short.curve.x[i]}, ${short.curve.y[i]}) stopped early`;
            }
        }
    "#;
    let dir = scratch("spt-failed-curve");
    let run = script(&dir, "failed.rhai", source, &["--backend", "cpu"]);
    assert_eq!(run.code, 0, "{}", run.all());
    let count = |key: &str| -> usize {
        run.stdout
            .split_whitespace()
            .find_map(|w| w.strip_prefix(&format!("{key}=")))
            .unwrap_or_else(|| panic!("no {key} in {}", run.stdout))
            .parse()
            .unwrap()
    };
    // The shorter run stops at its first sample past its travel: the failed run's last sample
    // or the one before, so that nearly every sample of the failure was compared.
    assert!(count("short") + 1 >= count("failed"), "{}", run.stdout);
}
