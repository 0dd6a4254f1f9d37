//! rotate_onto, bond_kinematics, update_springs and assemble of bond_frame.rs against
//! shaders/model/bond_frame.wgsl; gates: agree_support.

mod agree_support;
mod gpu_support;

use agree_support::{
    device, log_uniform, r32, random_springs, rel, v32, worst_of, Bond32, BondInputs, Loads32, Motion,
    Motion32, Springs32, GATE, RANDOM_CASES,
};
use dembpm_solver::gpu::layout::{from_v3, v3};
use dembpm_solver::gpu::probe;
use dembpm_solver::model::bond_frame::{assemble, rotate_onto, update_springs, BondLoads, BondSprings};
use dembpm_solver::probe_record;
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct FrameIn {
        bond: Bond32,
        motion: Motion32,
        /// The springs and the axis of the last step.
        old: Springs32,
        axis_old: [f32; 3],
        loads: Loads32,
        /// rotate_onto(v, from, to)
        rot: [[f32; 3]; 3],
    }
}

probe_record! {
    struct FrameOut {
        n: [f32; 3],
        length: f32,
        n_mid: [f32; 3],
        v_rel: [f32; 3],
        w_rel: [f32; 3],
        springs: Springs32,
        force_on_a: [f32; 3],
        torque_on_a: [f32; 3],
        torque_on_b: [f32; 3],
        rotated: [f32; 3],
    }
}

const FRAME_PROBE: &str = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    let c = constants_of(i.bond);
    let kin = kinematics_of(i.motion);
    let springs = update_springs(springs_of(i.old), v3(i.axis_old), kin, c, i.motion.dt);
    let f = assemble(loads_of(i.loads), kin.n, kin.length);
    let rotated = rotate_onto(v3(i.rot[0]), v3(i.rot[1]), v3(i.rot[2]));
    return ProbeOut(a3(kin.n), kin.length, a3(kin.n_mid), a3(kin.v_rel), a3(kin.w_rel), springs32(springs), a3(f.force_on_a), a3(f.torque_on_a), a3(f.torque_on_b), a3(rotated));
}
"#;

#[test]
fn bond_frame_agrees() {
    let Some(gpu) = device("bond_frame_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0xf4a3e);
    struct Case {
        b: BondInputs,
        m: Motion,
        old: BondSprings,
        axis_old: DVec3,
        loads: BondLoads,
        rot: [DVec3; 3],
    }
    let mut cases = Vec::new();
    for k in 0..RANDOM_CASES {
        let b = BondInputs::random(&mut rng);
        let c = b.constants();
        let n = rng.unit_vector();
        let strain = rng.range(-1e-2, 1e-2);
        let m = Motion::random(&mut rng, n, b.length0, strain);
        // The stored axis of the last step: within a small turn of the current one.
        let axis_old = v32((n + rng.unit_vector() * log_uniform(&mut rng, 1e-9, 1e-2)).normalize());
        let old = random_springs(&mut rng, &c, axis_old, 1e6, 1.0);
        let loads = BondLoads {
            f_n: r32(rng.range(-1.0, 1.0)),
            f_t: v32(rng.unit_vector()),
            m_tor: v32(rng.unit_vector() * 1e-4),
            m_bend: v32(rng.unit_vector() * 1e-4),
        };
        // Rotations: random, identity, reversal (about a coordinate axis, whose length is 1 in
        // f32 and f64 alike: a reversal is a half turn about an arbitrary normal, so both sides
        // must see the same exact reversal to agree), and a tiny turn.
        let mut from = v32(rng.unit_vector());
        let to = match k % 4 {
            0 => v32(rng.unit_vector()),
            1 => from,
            2 => {
                from = [DVec3::X, DVec3::Y, -DVec3::Z][k / 4 % 3];
                -from
            }
            _ => v32((from + rng.unit_vector() * 1e-4).normalize()),
        };
        cases.push(Case {
            b,
            m,
            old,
            axis_old,
            loads,
            rot: [v32(rng.unit_vector()), from, to],
        });
    }
    let input: Vec<FrameIn> = cases
        .iter()
        .map(|c| FrameIn {
            bond: c.b.record(),
            motion: c.m.record(),
            old: (&c.old).into(),
            axis_old: v3(c.axis_old),
            loads: (&c.loads).into(),
            rot: c.rot.map(v3),
        })
        .collect();
    let out: Vec<FrameOut> = probe::run(&gpu, FRAME_PROBE, &input).expect("probe runs");
    let mut worst: f64 = 0.0;
    for (k, (cs, got)) in cases.iter().zip(&out).enumerate() {
        let c = cs.b.constants();
        let kin = cs.m.kinematics(cs.m.dt);
        let springs = update_springs(&cs.old, cs.axis_old, &kin, &c, cs.m.dt);
        let f = assemble(&cs.loads, kin.n, kin.length);
        let rot = rotate_onto(cs.rot[0], cs.rot[1], cs.rot[2]);
        let v_scale =
            cs.m.v_a.length() + cs.m.v_b.length() + kin.length * (cs.m.w_a.length() + cs.m.w_b.length());
        // Springs on their size plus this step's increments.
        let dt = cs.m.dt;
        let xi_scale = cs.old.shear.length() + v_scale * dt;
        let m_scale = cs.old.torsion.length()
            + cs.old.bending.length()
            + (c.k_tor + c.k_bend) * kin.w_rel.length() * dt;
        let l_scale = cs.loads.f_n.abs() + cs.loads.f_t.length();
        let t_scale = l_scale * kin.length + cs.loads.m_tor.length() + cs.loads.m_bend.length();
        let errs = [
            rel(from_v3(got.n), kin.n, 0.0),
            (got.length as f64 - kin.length).abs() / kin.length,
            rel(from_v3(got.n_mid), kin.n_mid, 0.0),
            (from_v3(got.v_rel) - kin.v_rel).length() / v_scale,
            rel(from_v3(got.w_rel), kin.w_rel, 1e-3 * kin.w_rel.length()),
            (from_v3(got.springs.shear) - springs.shear).length() / xi_scale,
            (from_v3(got.springs.torsion) - springs.torsion).length() / m_scale,
            (from_v3(got.springs.bending) - springs.bending).length() / m_scale,
            (from_v3(got.force_on_a) - f.force_on_a).length() / l_scale,
            (from_v3(got.torque_on_a) - f.torque_on_a).length() / t_scale,
            (from_v3(got.torque_on_b) - f.torque_on_b).length() / t_scale,
            (from_v3(got.rotated) - rot).length() / cs.rot[0].length(),
        ];
        let e = worst_of(&errs);
        assert!(e < GATE, "case {k}: errors {errs:?}");
        worst = worst.max(e);
    }
    println!(
        "bond_frame: {} cases, worst relative error {worst:.2e}",
        cases.len()
    );
}
