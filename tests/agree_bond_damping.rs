//! bond_damping.rs against shaders/model/bond_damping.wgsl; gates: agree_support.

mod agree_support;
mod gpu_support;

use agree_support::{
    device, log_uniform, r32, worst_of, Bond32, BondInputs, Loads32, Motion, Motion32, GATE, RANDOM_CASES,
};
use dembpm_solver::gpu::layout::from_v3;
use dembpm_solver::gpu::probe;
use dembpm_solver::model::bond_damping::bond_damping;
use dembpm_solver::probe_record;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct DampingIn {
        bond: Bond32,
        motion: Motion32,
        zeta: f32,
        /// The reduced mass and moment of inertia of the ends.
        mass: f32,
        inertia: f32,
    }
}

const DAMPING_PROBE: &str = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    return loads32(bond_damping(i.zeta, kinematics_of(i.motion), constants_of(i.bond), i.mass, i.inertia));
}
"#;

#[test]
fn bond_damping_agrees() {
    let Some(gpu) = device("bond_damping_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0xda3b);
    let mut cases = Vec::new();
    for _ in 0..RANDOM_CASES {
        let b = BondInputs::random(&mut rng);
        let (n, strain) = (rng.unit_vector(), rng.range(-1e-2, 1e-2));
        let m = Motion::random(&mut rng, n, b.length0, strain);
        let mass = r32(log_uniform(&mut rng, 1e-9, 1e-3));
        let inertia = r32(mass * b.length0 * b.length0 * 0.1);
        cases.push((b, m, r32(rng.range(0.0, 1.0)), mass, inertia));
    }
    let input: Vec<DampingIn> = cases
        .iter()
        .map(|(b, m, zeta, mass, inertia)| DampingIn {
            bond: b.record(),
            motion: m.record(),
            zeta: *zeta as f32,
            mass: *mass as f32,
            inertia: *inertia as f32,
        })
        .collect();
    let out: Vec<Loads32> = probe::run(&gpu, DAMPING_PROBE, &input).expect("probe runs");
    let mut worst: f64 = 0.0;
    for (k, ((b, m, zeta, mass, inertia), got)) in cases.iter().zip(&out).enumerate() {
        let c = b.constants();
        let kin = m.kinematics(m.dt);
        let want = bond_damping(*zeta, &kin, &c, *mass, *inertia);
        let f_scale = want.f_n.abs() + want.f_t.length() + 1e-300;
        let m_scale = want.m_tor.length() + want.m_bend.length() + 1e-300;
        let errs = [
            (got.f_n as f64 - want.f_n).abs() / f_scale,
            (from_v3(got.f_t) - want.f_t).length() / f_scale,
            (from_v3(got.m_tor) - want.m_tor).length() / m_scale,
            (from_v3(got.m_bend) - want.m_bend).length() / m_scale,
        ];
        let e = worst_of(&errs);
        assert!(e < GATE, "case {k}: errors {errs:?}");
        worst = worst.max(e);
    }
    println!(
        "bond_damping: {} cases, worst relative error {worst:.2e}",
        cases.len()
    );
}
