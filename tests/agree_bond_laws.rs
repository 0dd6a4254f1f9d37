//! The bond laws against their WGSL twins: bond_elastic.rs, bond_elastoplastic.rs (without and
//! with the shear cap) and bond_microcracking.rs (without and with the tensile plastic cap), each
//! on random trials loaded up to twice its strength, so that both outcomes occur. Gates and the
//! skip rule: agree_support.

mod agree_support;
mod gpu_support;

use agree_support::{
    device, mode_code, r32, random_springs, worst_of, Bond32, BondInputs, Loads32, Springs32, GATE,
    RANDOM_CASES,
};
use bytemuck::Pod;
use dembpm_solver::gpu::layout::from_v3;
use dembpm_solver::gpu::probe::{self, WgslType};
use dembpm_solver::model::bond_elastic::ElasticLimitsGpu;
use dembpm_solver::model::bond_elastoplastic::PlasticLimitsGpu;
use dembpm_solver::model::bond_frame::{BondConstants, LawResult, Trial};
use dembpm_solver::model::bond_microcracking::CrackLimitsGpu;
use dembpm_solver::model::params::Parameters;
use dembpm_solver::probe_record;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct Trial32 {
        strain: f32,
        plastic_strain: f32,
        springs: Springs32,
    }
    wgsl: "fn trial_of(t: Trial32) -> Trial {
    return Trial(t.strain, t.plastic_strain, springs_of(t.springs));
}"
}

impl From<&Trial> for Trial32 {
    fn from(t: &Trial) -> Self {
        Trial32 {
            strain: t.strain as f32,
            plastic_strain: t.plastic_strain as f32,
            springs: (&t.springs).into(),
        }
    }
}

probe_record! {
    /// A LawResult, failure flattened.
    struct Law32 {
        loads: Loads32,
        shear: [f32; 3],
        plastic_strain: f32,
        failed: u32,
        mode: u32,
        ratio: f32,
        cracks: u32,
        released: f32,
    }
    wgsl: "fn law32(r: LawResult) -> Law32 {
    return Law32(loads32(r.loads), a3(r.shear), r.plastic_strain, r.failure.failed, r.failure.mode, r.failure.ratio, r.cracks, r.released);
}"
}

/// Compares a law's result; loads on their own scale (force on E_bA·max(|ε|, |ε_p|) + k_t|ξ|,
/// moments on their spring values), energies on the energy scale. Returns the worst error.
fn compare_law(k: usize, want: &LawResult, got: &Law32, c: &BondConstants, t: &Trial) -> f64 {
    let f_scale = c.youngs * c.section.area * t.strain.abs().max(t.plastic_strain.abs())
        + c.k_t * t.springs.shear.length();
    let m_scale = t.springs.torsion.length() + t.springs.bending.length();
    let e_scale = 0.5 * (f_scale * f_scale / c.k_n + c.k_t * t.springs.shear.length_squared());
    assert_eq!(
        got.failed != 0,
        want.failure.is_some(),
        "case {k}: failure differs; Rust {want:?}"
    );
    assert_eq!(got.cracks, want.cracks, "case {k}: cracks differ; Rust {want:?}");
    if let Some(f) = want.failure {
        assert_eq!(got.mode, mode_code(f.mode), "case {k}: failure mode");
    }
    let l = &got.loads;
    let errs = [
        (l.f_n as f64 - want.loads.f_n).abs() / f_scale.max(1e-300),
        (from_v3(l.f_t) - want.loads.f_t).length() / f_scale.max(1e-300),
        (from_v3(l.m_tor) - want.loads.m_tor).length() / m_scale.max(1e-300),
        (from_v3(l.m_bend) - want.loads.m_bend).length() / m_scale.max(1e-300),
        (from_v3(got.shear) - want.shear).length() / (t.springs.shear.length()).max(1e-300),
        (got.plastic_strain as f64 - want.plastic_strain).abs()
            / t.strain.abs().max(t.plastic_strain.abs()).max(1e-300),
        want.failure
            .map_or(0.0, |f| (got.ratio as f64 - f.ratio).abs() / f.ratio),
        (got.released as f64 - want.released).abs() / e_scale.max(1e-300),
    ];
    let e = worst_of(&errs);
    assert!(e < GATE, "case {k}: errors {errs:?}; Rust {want:?}");
    e
}

/// True if a relative nudge of the strain by ±1e-5 changes the law's decisions.
fn law_near_threshold(law: impl Fn(&Trial) -> LawResult, t: &Trial) -> bool {
    let key = |r: &LawResult| (r.failure.map(|f| f.mode), r.cracks);
    let base = key(&law(t));
    [1.0 + 1e-5, 1.0 - 1e-5].iter().any(|f| {
        let mut n = *t;
        n.strain *= f;
        n.springs.shear *= f;
        key(&law(&n)) != base
    })
}

/// Runs a law over random trials on both sides. `record` makes the probe's input from the bond,
/// the trial and the law's parameters; `call` is the WGSL call of the law, on `t` (the trial) and
/// `c` (the constants) and the fields of the input `i`.
fn law_agrees<I: WgslType + Pod>(
    name: &str,
    seed: u64,
    strength: f64,
    record: impl Fn(Bond32, Trial32) -> I,
    call: &str,
    law: &dyn Fn(&Trial, &BondConstants) -> LawResult,
) {
    let Some(gpu) = device(name) else { return };
    let mut rng = SplitMix64::new(seed);
    let mut cases = Vec::new();
    for _ in 0..RANDOM_CASES {
        let b = BondInputs::random(&mut rng);
        let c = b.constants();
        let n = rng.unit_vector();
        let level = rng.range(0.0, 2.0);
        let strain = r32(rng.range(-level, level) * strength / b.youngs);
        let plastic = if rng.uniform() < 0.5 {
            0.0
        } else {
            r32(strain * rng.range(-0.5, 1.0))
        };
        let t = Trial {
            strain,
            plastic_strain: plastic,
            springs: random_springs(&mut rng, &c, n, strength, level),
        };
        cases.push((b, t));
    }
    let input: Vec<I> = cases.iter().map(|(b, t)| record(b.record(), t.into())).collect();
    let body = format!(
        "fn probe(i: ProbeIn) -> ProbeOut {{\n    let c = constants_of(i.bond);\n    let t = trial_of(i.trial);\n    return law32({call});\n}}\n"
    );
    let out: Vec<Law32> = probe::run(&gpu, &body, &input).expect("probe runs");
    let (mut worst, mut skipped, mut failed) = (0.0f64, 0, 0);
    for (k, ((b, t), got)) in cases.iter().zip(&out).enumerate() {
        let c = b.constants();
        if law_near_threshold(|t| law(t, &c), t) {
            skipped += 1;
            continue;
        }
        let want = law(t, &c);
        failed += want.failure.is_some() as usize;
        worst = worst.max(compare_law(k, &want, got, &c, t));
    }
    println!("{name}: {} cases ({failed} failing), worst relative error {worst:.2e}, {skipped} near a threshold skipped", cases.len());
    assert!(skipped * 50 < cases.len());
    assert!(failed > 0 && failed < cases.len(), "both outcomes occur");
}

probe_record! {
    struct ElasticIn {
        bond: Bond32,
        trial: Trial32,
        limits: ElasticLimitsGpu,
    }
}

#[test]
fn bond_elastic_agrees() {
    use dembpm_solver::model::bond_elastic::{bond_elastic, ElasticLimits};
    let (sigma, tau) = (5e6, 3e6);
    let limits = ElasticLimits {
        tensile_strength: sigma,
        shear_strength: tau,
    };
    law_agrees(
        "bond_elastic_agrees",
        0xe1a5,
        sigma,
        |bond, trial| ElasticIn {
            bond,
            trial,
            limits: limits.to_gpu(),
        },
        "bond_elastic(i.limits.tensile_strength, i.limits.shear_strength, t, c)",
        &|t, c| bond_elastic(r32(sigma), r32(tau), t, c),
    );
}

probe_record! {
    struct PlasticIn {
        bond: Bond32,
        trial: Trial32,
        limits: PlasticLimitsGpu,
    }
}

#[test]
fn bond_elastoplastic_agrees() {
    use dembpm_solver::model::bond_elastoplastic::{bond_elastoplastic, PlasticLimits};
    let y = 2e6;
    let limits = |cap: bool| PlasticLimits {
        yield_stress: y,
        compression_ratio: 1.5,
        breakage_strain: r32(3.0 * y / 1e9),
        compression_breakage_strain: Some(r32(4.0 * y / 1e9)),
        shear_cap: cap,
    };
    for cap in [false, true] {
        let l = limits(cap);
        law_agrees(
            "bond_elastoplastic_agrees",
            0xe1a50 + cap as u64,
            y,
            |bond, trial| PlasticIn {
                bond,
                trial,
                limits: l.to_gpu(),
            },
            "bond_elastoplastic(i.limits, t, c)",
            &|t, c| bond_elastoplastic(&l, t, c),
        );
    }
}

probe_record! {
    /// CrackStream, whose vec2 seed is two words here.
    struct Stream32 {
        seed: [u32; 2],
        bond: u32,
        events: u32,
    }
}

probe_record! {
    struct CrackIn {
        bond: Bond32,
        trial: Trial32,
        limits: CrackLimitsGpu,
        stream: Stream32,
    }
}

/// Without and with the tensile plastic cap (the `plasticity` effect).
#[test]
fn bond_microcracking_agrees() {
    use dembpm_solver::model::bond_microcracking::{bond_microcracking, CrackLimits, CrackStream};
    let y = 1e6;
    for (k, plastic_fraction) in [0.0, 0.6].into_iter().enumerate() {
        let limits = CrackLimits {
            yield_stress: y,
            compression_ratio: 2.0,
            shear_yield_stress: 0.8e6,
            weakening: 0.7,
            breakage_strain: r32(3.0 * y / 1e9),
            plastic_fraction,
        };
        let stream = CrackStream {
            seed: 0x1234_5678_9abc_def0,
            bond: 17,
            events: 5,
        };
        law_agrees(
            "bond_microcracking_agrees",
            0xc2ac + k as u64,
            y,
            |bond, trial| CrackIn {
                bond,
                trial,
                limits: limits.to_gpu(),
                stream: Stream32 {
                    seed: [stream.seed as u32, (stream.seed >> 32) as u32],
                    bond: stream.bond,
                    events: stream.events,
                },
            },
            "bond_microcracking(i.limits, CrackStream(vec2<u32>(i.stream.seed[0], i.stream.seed[1]), i.stream.bond, i.stream.events), t, c)",
            &|t, c| bond_microcracking(&limits, &stream, t, c),
        );
    }
}
