//! Viscous bond damping at the time-step advisor's step (physics.md §3–4, model/timestep.rs):
//! a single-particle compression test of a small LF agglomerate stays stable with damping ratios
//! up to 1 at the rig's default step, and a small damping ratio leaves a quasi-static curve
//! essentially unchanged.

use dembpm_solver::agglomerate::{generate_lf, Agglomerate, LfParams};
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::rig::paper::{PaperModel, PaperParameters};
use dembpm_solver::rig::spt::{run_batch, SptConfig, SptResult, SptRun};
use dembpm_solver::scene::Scene;

/// LF agglomerate of D = 1 mm from 0.25 mm primaries.
fn agglomerate() -> Agglomerate {
    generate_lf(&LfParams {
        diameter: 1.0e-3,
        ..Default::default()
    })
    .unwrap()
}

/// The SPT rig of the LF paper model with every bond model damped by `zeta`, at the rig's default
/// step (dt_safety 0.1 of the advisor's critical step).
fn spt(agg: &Agglomerate, zeta: f64, config: SptConfig) -> SptRun {
    let (mut scene, materials, steel) = PaperParameters::of(PaperModel::Lf228).scene(1).unwrap();
    for m in scene.bond_models.iter_mut() {
        m.damping = zeta;
    }
    SptRun::new(scene, agg, &materials, steel, config).unwrap()
}

/// The case: at 0.6 m/s and the rig's step, ζ = 0.2 lost every bond within 200 steps and
/// ζ = 0.3 stopped with a runaway speed. For ζ ∈ {0.2, 0.5, 1} and 4000 steps: no health error,
/// kinetic energy bounded by that of the whole agglomerate at ten times the plate speed, and at
/// least 90 % of the bonds intact while the plate has compressed the agglomerate by less than 1 %
/// of its diameter (the first bonds break near 3 %).
#[test]
fn bond_damping_up_to_one_is_stable_at_the_advisors_step() {
    let agg = agglomerate();
    let cpu = CpuBackend::new(None).unwrap();
    let speed = 0.6;
    for zeta in [0.2, 0.5, 1.0] {
        let config = SptConfig {
            speed,
            ..Default::default()
        };
        let mut run = spt(&agg, zeta, config);
        let s = &mut run.scene;
        let bonds = s.bonds.len();
        let mass: f64 = s.particles.mass.iter().sum();
        let ke_limit = 0.5 * mass * (10.0 * speed).powi(2);
        let gap = run.config.initial_gap * agg.diameter;
        let top = run.top.index();
        for chunk in 0..40 {
            if let Err(e) = cpu.advance(s, 100) {
                panic!("ζ = {zeta}: step {}: {e}", 100 * chunk);
            }
            let ke = s.particles.kinetic_energy();
            assert!(
                ke < ke_limit,
                "ζ = {zeta}: kinetic energy {ke:.3e} J after {} steps (limit {ke_limit:.3e} J)",
                s.steps
            );
            let compression = -s.walls[top].displacement.z - gap;
            let intact = s.bonds.intact_count() as f64 / bonds as f64;
            if compression < 0.01 * agg.diameter {
                assert!(
                    intact > 0.9,
                    "ζ = {zeta}: {:.1} % of the bonds intact after {} steps, plate {:.2} µm into the agglomerate",
                    100.0 * intact,
                    s.steps,
                    1e6 * compression
                );
            }
        }
        println!(
            "ζ = {zeta}: dt = {:.3e} s, {} of {bonds} bonds intact after {} steps",
            s.dt().unwrap(),
            s.bonds.intact_count(),
            s.steps
        );
    }
}

/// Plate force at displacement x, linear between samples.
fn force_at(r: &SptResult, x: f64) -> f64 {
    let s = &r.samples;
    let k = s.partition_point(|p| p.displacement <= x).clamp(1, s.len() - 1);
    let (a, b) = (&s[k - 1], &s[k]);
    a.force + (b.force - a.force) * (x - a.displacement) / (b.displacement - a.displacement)
}

/// ζ = 0.05 moves a quasi-static SPT curve (0.2 m/s, inertia number below 1e-3) by less than 2 %,
/// both at the rig's default step (the damped run's is 0.68 of the undamped one's). Compared: the
/// RMS difference of the curves up to the first bond break, relative to the force there, and that
/// force. After the first breaks the curve is chaotic: changing the time step alone moves it by
/// ~10 % (D = 1 mm, 0.3 mm of travel), which no damping check could resolve. Measured: RMS
/// 0.013 %, force at the first break 0.09 %.
#[test]
fn small_bond_damping_leaves_a_quasi_static_spt_curve_unchanged() {
    let agg = agglomerate();
    let cpu = CpuBackend::new(None).unwrap();
    let mut runs: Vec<SptRun> = [0.0, 0.05]
        .iter()
        .map(|&zeta| {
            let config = SptConfig {
                speed: 0.2,
                max_displacement: 0.1e-3,
                ..Default::default()
            };
            spt(&agg, zeta, config)
        })
        .collect();
    let mut advance =
        |scenes: &mut [Scene], steps: u64| scenes.iter_mut().map(|s| cpu.advance(s, steps)).collect();
    for status in run_batch(&mut runs, &mut advance, &mut |_, _| {}) {
        status.unwrap();
    }
    let r: Vec<SptResult> = runs.iter().map(SptRun::result).collect();
    for res in &r {
        assert!(res.inertia_number < 1e-3, "inertia number {}", res.inertia_number);
    }
    let (plain, damped) = (&r[0], &r[1]);
    let first = plain.first_break_displacement.expect("a bond breaks");
    let xs: Vec<f64> = plain
        .samples
        .iter()
        .map(|s| s.displacement)
        .filter(|&x| x <= first)
        .collect();
    assert!(xs.len() > 50, "{} samples before the first break", xs.len());
    let reference = force_at(plain, first);
    let rms = (xs
        .iter()
        .map(|&x| (force_at(damped, x) - force_at(plain, x)).powi(2))
        .sum::<f64>()
        / xs.len() as f64)
        .sqrt()
        / reference;
    let change = (force_at(damped, first) - reference).abs() / reference;
    println!(
        "first break at {:.2} µm, {:.4} N; ζ = 0.05: {:.4} N ({:.3} %), RMS curve difference {:.3} % of it; \
         dt {:.3e} and {:.3e} s; inertia number {:.2e}",
        1e6 * first,
        reference,
        force_at(damped, first),
        100.0 * change,
        100.0 * rms,
        plain.dt,
        damped.dt,
        plain.inertia_number
    );
    assert!(
        change < 0.02,
        "the force at the first break moved by {:.2} %",
        100.0 * change
    );
    assert!(
        rms < 0.02,
        "RMS curve difference {:.2} % of the force at the first break",
        100.0 * rms
    );
}
