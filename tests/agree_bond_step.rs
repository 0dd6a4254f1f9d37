//! The whole step of bond_step.rs against shaders/model/bond_step.wgsl: every law, with and
//! without damping, first and later steps. Gates and the skip rule: agree_support.

mod agree_support;
mod gpu_support;

use agree_support::{
    device, log_uniform, mode_code, r32, random_springs, v32, worst_of, BondInputs, Motion, Springs32, GATE,
    RANDOM_CASES,
};
use dembpm_solver::gpu::layout::{from_v3, v3};
use dembpm_solver::gpu::probe;
use dembpm_solver::model::bond_frame::BondLoads;
use dembpm_solver::model::bond_laws::BondModelGpu;
use dembpm_solver::model::bond_step::{bond_step, BondEnds, BondState};
use dembpm_solver::probe_record;
use dembpm_solver::scene::{BondLaw, BondModel, CrackLimits, ElasticLimits, PlasticLimits};
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct Ends32 {
        d: [f32; 3],
        stretch: f32,
        v_a: [f32; 3],
        w_a: [f32; 3],
        m_a: f32,
        i_a: f32,
        v_b: [f32; 3],
        w_b: [f32; 3],
        m_b: f32,
        i_b: f32,
    }
    wgsl: "fn ends_of(e: Ends32) -> BondEnds {
    return BondEnds(v3(e.d), e.stretch, v3(e.v_a), v3(e.w_a), e.m_a, e.i_a, v3(e.v_b), v3(e.w_b), e.m_b, e.i_b);
}"
}

impl Ends32 {
    fn of(e: &BondEnds, length0: f64) -> Self {
        let d = e.x_b - e.x_a;
        Ends32 {
            d: v3(d),
            // The stretch as the bond pass delivers it: L − L₀ to f32 precision of the stretch itself.
            stretch: (d.length() - length0) as f32,
            v_a: v3(e.v_a),
            w_a: v3(e.w_a),
            m_a: e.m_a as f32,
            i_a: e.i_a as f32,
            v_b: v3(e.v_b),
            w_b: v3(e.w_b),
            m_b: e.m_b as f32,
            i_b: e.i_b as f32,
        }
    }
}

probe_record! {
    struct State32 {
        axis: [f32; 3],
        springs: Springs32,
        plastic_strain: f32,
        events: u32,
        evaluated: u32,
    }
    wgsl: "fn state_of(s: State32) -> BondState {
    return BondState(v3(s.axis), springs_of(s.springs), s.plastic_strain, s.events, s.evaluated);
}
fn state32(s: BondState) -> State32 {
    return State32(a3(s.axis), springs32(s.springs), s.plastic_strain, s.events, s.evaluated);
}"
}

probe_record! {
    struct StepIn {
        model: BondModelGpu,
        diameter: f32,
        length0: f32,
        id: u32,
        ends: Ends32,
        state: State32,
        dt: f32,
        /// The seed's low and high words.
        seed: [u32; 2],
    }
}

probe_record! {
    struct StepOut {
        force_on_a: [f32; 3],
        torque_on_a: [f32; 3],
        torque_on_b: [f32; 3],
        state: State32,
        failed: u32,
        mode: u32,
        ratio: f32,
        cracks: u32,
        released: f32,
    }
}

const STEP_PROBE: &str = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    let c = bond_constants(i.model.youngs, bond_shear_modulus(i.model), i.diameter, i.length0);
    let r = bond_step(i.model, c, i.id, ends_of(i.ends), state_of(i.state), i.dt, vec2<u32>(i.seed[0], i.seed[1]));
    let f = r.forces;
    return ProbeOut(a3(f.force_on_a), a3(f.torque_on_a), a3(f.torque_on_b), state32(r.state), r.failure.failed, r.failure.mode, r.failure.ratio, r.cracks, r.released);
}
"#;

#[test]
fn bond_step_agrees() {
    let Some(gpu) = device("bond_step_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0x57e9);
    struct Case {
        model: BondModel,
        b: BondInputs,
        m: Motion,
        ends: BondEnds,
        state: BondState,
        seed: u64,
        id: u32,
    }
    let mut cases = Vec::new();
    for k in 0..RANDOM_CASES {
        let y = 1e6;
        let law = match k % 3 {
            // Every other elastic bond is weak enough for the springs' stresses (up to 1.5 Y) to
            // break it in shear, torsion or bending, not only by the strain in tension.
            0 => BondLaw::Elastic(ElasticLimits {
                tensile_strength: if k % 2 == 0 { 5e6 } else { 1.2e6 },
                shear_strength: if k % 2 == 0 { 3e6 } else { 0.9e6 },
            }),
            1 => BondLaw::Elastoplastic(PlasticLimits {
                yield_stress: y,
                compression_ratio: 1.5,
                breakage_strain: 3e-3,
                compression_breakage_strain: Some(4e-3),
                shear_cap: k % 2 == 0,
            }),
            _ => BondLaw::Microcracking(CrackLimits {
                yield_stress: y,
                compression_ratio: 1.0,
                shear_yield_stress: 0.8e6,
                weakening: 0.8,
                breakage_strain: 3e-3,
                plastic_fraction: if k % 2 == 0 { 0.6 } else { 0.0 },
            }),
        };
        let b = BondInputs::random(&mut rng);
        let model = BondModel {
            youngs: b.youngs,
            poisson: r32(b.youngs / (2.0 * b.shear_modulus) - 1.0),
            law,
            damping: if rng.uniform() < 0.5 {
                0.0
            } else {
                r32(rng.range(0.0, 0.5))
            },
        };
        let b = BondInputs {
            shear_modulus: model.shear_modulus(),
            ..b
        };
        let c = b.constants();
        let n = rng.unit_vector();
        let strain = rng.range(-4e-3, 4e-3);
        let m = Motion::random(&mut rng, n, b.length0, strain);
        let mass = |rng: &mut SplitMix64| r32(log_uniform(rng, 1e-9, 1e-4));
        let (m_a, m_b) = (mass(&mut rng), mass(&mut rng));
        let ends = BondEnds {
            x_a: DVec3::ZERO,
            v_a: m.v_a,
            w_a: m.w_a,
            m_a,
            i_a: r32(0.1 * m_a * b.length0 * b.length0),
            x_b: m.d,
            v_b: m.v_b,
            w_b: m.w_b,
            m_b,
            i_b: r32(0.1 * m_b * b.length0 * b.length0),
        };
        let axis = v32((n + rng.unit_vector() * log_uniform(&mut rng, 1e-9, 1e-3)).normalize());
        let level = rng.range(0.0, 1.5);
        let state = BondState {
            axis,
            springs: random_springs(&mut rng, &c, axis, y, level),
            plastic_strain: if rng.uniform() < 0.5 {
                0.0
            } else {
                r32(rng.range(-1e-3, 1e-3))
            },
            events: (rng.next_u64() % 10) as u32,
            evaluated: rng.uniform() < 0.8,
        };
        cases.push(Case {
            model,
            b,
            m,
            ends,
            state,
            seed: rng.next_u64(),
            id: (rng.next_u64() % 1000) as u32,
        });
    }
    let input: Vec<StepIn> = cases
        .iter()
        .map(|cs| {
            let s = &cs.state;
            StepIn {
                model: BondModelGpu::from(&cs.model),
                diameter: cs.b.diameter as f32,
                length0: cs.b.length0 as f32,
                id: cs.id,
                ends: Ends32::of(&cs.ends, cs.b.length0),
                state: State32 {
                    axis: v3(s.axis),
                    springs: (&s.springs).into(),
                    plastic_strain: s.plastic_strain as f32,
                    events: s.events,
                    evaluated: s.evaluated as u32,
                },
                dt: cs.m.dt as f32,
                seed: [cs.seed as u32, (cs.seed >> 32) as u32],
            }
        })
        .collect();
    let out: Vec<StepOut> = probe::run(&gpu, STEP_PROBE, &input).expect("probe runs");
    let (mut worst, mut skipped, mut broken, mut cracked) = (0.0f64, 0, 0, 0);
    let mut modes = std::collections::BTreeSet::new();
    for (k, (cs, got)) in cases.iter().zip(&out).enumerate() {
        let c = cs.b.constants();
        let run = |ends: &BondEnds| bond_step(&cs.model, &c, cs.id, ends, &cs.state, cs.m.dt, cs.seed);
        let want = run(&cs.ends);
        let decision = |r: &dembpm_solver::model::bond_step::BondStep| (r.failure.map(|f| f.mode), r.cracks);
        let near = [1.0 + 1e-5, 1.0 - 1e-5].iter().any(|f| {
            let mut e = cs.ends;
            e.x_b = cs.m.d * *f;
            decision(&run(&e)) != decision(&want)
        });
        if near {
            skipped += 1;
            continue;
        }
        assert_eq!(
            got.failed != 0,
            want.failure.is_some(),
            "case {k}: failure differs: Rust {want:?}"
        );
        assert_eq!(
            (got.cracks, got.state.events),
            (want.cracks, want.state.events),
            "case {k}: cracks differ"
        );
        if let Some(f) = want.failure {
            assert_eq!(got.mode, mode_code(f.mode));
            broken += 1;
            modes.insert(got.mode);
        }
        cracked += (want.cracks > 0) as usize;
        let loads = BondLoads::elastic(
            cs.ends.x_b.length() / c.length0 - 1.0,
            cs.state.plastic_strain,
            &want.state.springs,
            &c,
        );
        let f_scale = loads.f_n.abs() + loads.f_t.length() + c.k_n * c.length0 * 1e-6;
        let xi_scale = cs.state.springs.shear.length()
            + (cs.m.v_a.length() + cs.m.v_b.length() + c.length0 * (cs.m.w_a.length() + cs.m.w_b.length()))
                * cs.m.dt;
        let m_scale =
            cs.state.springs.torsion.length() + cs.state.springs.bending.length() + c.length0 * f_scale;
        let t_scale = f_scale * c.length0 + m_scale;
        let errs = [
            (from_v3(got.force_on_a) - want.forces.force_on_a).length() / f_scale,
            (from_v3(got.torque_on_a) - want.forces.torque_on_a).length() / t_scale,
            (from_v3(got.torque_on_b) - want.forces.torque_on_b).length() / t_scale,
            (from_v3(got.state.axis) - want.state.axis).length(),
            (from_v3(got.state.springs.shear) - want.state.springs.shear).length() / xi_scale,
            (from_v3(got.state.springs.torsion) - want.state.springs.torsion).length() / m_scale,
            (from_v3(got.state.springs.bending) - want.state.springs.bending).length() / m_scale,
            (got.state.plastic_strain as f64 - want.state.plastic_strain).abs() / 1e-3,
            want.failure
                .map_or(0.0, |f| (got.ratio as f64 - f.ratio).abs() / f.ratio),
            (got.released as f64 - want.released).abs()
                / (0.5 * f_scale * f_scale / c.k_n + 0.5 * c.k_t * xi_scale * xi_scale),
        ];
        let e = worst_of(&errs);
        assert!(e < GATE, "case {k}: errors {errs:?}; Rust {want:?}");
        worst = worst.max(e);
    }
    println!("bond_step: {} cases ({broken} breaking, {cracked} cracking), worst relative error {worst:.2e}, {skipped} near a threshold skipped", cases.len());
    assert!(skipped * 50 < cases.len() && broken > 0 && cracked > 0);
    // Tension, shear, bending and torsion failures all pass through the whole step.
    assert!(modes.len() >= 4, "failure modes seen: {modes:?}");
}
