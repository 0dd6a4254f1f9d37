//! hertz_mindlin.rs against shaders/model/hertz_mindlin.wgsl; gates and the skip rule:
//! agree_support. Where the normal force is a small difference of the spring and the damping
//! (F_el/|F_n| = κ > 10) it carries their f32 errors times κ, and so do the friction and the
//! torques: the gate of such a case is κ/10 times the common one. The yielding cases (Thornton's
//! spring) are drawn as plain ones, then given a yield pressure and a δ_max.

mod agree_support;
mod gpu_support;

use agree_support::{device, log_uniform, r32, rel, v32, worst_of, GATE, RANDOM_CASES};
use dembpm_solver::gpu::layout::PairConstants as PairConstants32;
use dembpm_solver::gpu::layout::{from_v3, v3};
use dembpm_solver::gpu::probe;
use dembpm_solver::model::hertz_mindlin::{hertz_mindlin, normal_spring, ContactInput, ContactOutput};
use dembpm_solver::probe_record;
use dembpm_solver::scene::PairConstants;
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

/// Random cases with adhesion, then with yield, after the others.
const ADHESION_CASES: usize = 1500;
const PLASTIC_CASES: usize = 1500;

#[derive(Clone, Copy)]
struct HmCase {
    c: PairConstants,
    inp: ContactInput,
    xi: DVec3,
    /// δ_max of the last step (0: a new contact, or one that cannot yield).
    max_overlap: f64,
    dt: f64,
    attractive: bool,
    /// F_ad of an adhering pair (0: none).
    adhesion: f64,
}

probe_record! {
    struct HmIn {
        c: PairConstants32,
        n: [f32; 3],
        overlap: f32,
        arm_i: f32,
        arm_j: f32,
        v_rel: [f32; 3],
        omega_rel: [f32; 3],
        r_star: f32,
        m_star: f32,
        inertia: [f32; 2],
        xi: [f32; 3],
        max_overlap: f32,
        dt: f32,
        attractive: u32,
        adhesion: f32,
    }
}

probe_record! {
    struct HmOut {
        force_on_j: [f32; 3],
        torque_on_i: [f32; 3],
        torque_on_j: [f32; 3],
        tangential: [f32; 3],
        max_overlap: f32,
    }
}

const HM_PROBE: &str = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    let inp = ContactInput(v3(i.n), i.overlap, i.arm_i, i.arm_j, v3(i.v_rel), v3(i.omega_rel), i.r_star, i.m_star, vec2<f32>(i.inertia[0], i.inertia[1]));
    let out = hertz_mindlin(i.c, inp, v3(i.xi), i.max_overlap, i.dt, i.attractive, i.adhesion);
    return ProbeOut(a3(out.force_on_j), a3(out.torque_on_i), a3(out.torque_on_j), a3(out.tangential), out.max_overlap);
}
"#;

impl HmCase {
    /// The same case with every input rounded to f32.
    fn rounded(mut self) -> Self {
        let c = &mut self.c;
        for x in [
            &mut c.e_star,
            &mut c.g_star,
            &mut c.beta,
            &mut c.mu_s,
            &mut c.mu_r,
            &mut c.tangential_ratio,
            &mut c.yield_pressure,
            &mut c.yield_ratio,
        ] {
            *x = r32(*x);
        }
        let i = &mut self.inp;
        i.n = v32(i.n);
        i.v_rel = v32(i.v_rel);
        i.omega_rel = v32(i.omega_rel);
        for x in [
            &mut i.overlap,
            &mut i.arm_i,
            &mut i.arm_j,
            &mut i.r_star,
            &mut i.m_star,
        ] {
            *x = r32(*x);
        }
        i.inertia = i.inertia.map(r32);
        self.xi = v32(self.xi);
        self.max_overlap = r32(self.max_overlap);
        self.dt = r32(self.dt);
        self.adhesion = r32(self.adhesion);
        self
    }

    fn record(&self) -> HmIn {
        let i = &self.inp;
        HmIn {
            c: (&self.c).into(),
            n: v3(i.n),
            overlap: i.overlap as f32,
            arm_i: i.arm_i as f32,
            arm_j: i.arm_j as f32,
            v_rel: v3(i.v_rel),
            omega_rel: v3(i.omega_rel),
            r_star: i.r_star as f32,
            m_star: i.m_star as f32,
            // An infinite inertia (a wall) goes to the shader as F32_MAX, as the wall pass sends it.
            inertia: i.inertia.map(|x| x.min(f32::MAX as f64) as f32),
            xi: v3(self.xi),
            max_overlap: self.max_overlap as f32,
            dt: self.dt as f32,
            attractive: self.attractive as u32,
            adhesion: self.adhesion as f32,
        }
    }

    fn run(&self) -> ContactOutput {
        hertz_mindlin(
            &self.c,
            &self.inp,
            self.xi,
            self.max_overlap,
            self.dt,
            self.attractive,
            self.adhesion,
        )
    }

    /// F_el/|F_n|: how much the normal force F_n = F_el − γ_n v_n (before the adhesion) is a
    /// difference of the spring and the damping. F_n then carries their f32 errors times this, and
    /// so do the Coulomb limit, the sliding force and the torques it makes.
    fn cancellation(&self) -> f64 {
        let f_el = normal_spring(&self.c, self.inp.r_star, self.inp.overlap, self.max_overlap).force;
        let f_n = self.run().force_on_j.dot(self.inp.n) + self.adhesion;
        f_el / f_n.abs().max(f64::MIN_POSITIVE)
    }

    /// True if nudging the friction, the normal velocity or the overlap by 1e-4 switches a branch
    /// (stick or slip, elastic or plastic, touching or let go on unloading).
    fn near_threshold(&self) -> bool {
        let base = self.run();
        let mut nudged = *self;
        let far = |alt: HmCase| {
            let o = alt.run();
            let scale = base.tangential.length() + o.tangential.length() + 1e-300;
            (o.tangential - base.tangential).length() > 1e-2 * scale
                || (o.force_on_j - base.force_on_j).length() > 1e-2 * (base.force_on_j.length() + 1e-300)
        };
        nudged.c.mu_s *= 1.0 + 1e-4;
        let a = far(nudged);
        nudged.c.mu_s = self.c.mu_s * (1.0 - 1e-4);
        let b = far(nudged);
        let mut slower = *self;
        slower.inp.v_rel *= 1.0 + 1e-4;
        let mut deeper = *self;
        deeper.inp.overlap *= 1.0 + 1e-4;
        let mut shallower = *self;
        shallower.inp.overlap *= 1.0 - 1e-4;
        a || b || far(slower) || far(deeper) || far(shallower)
    }
}

fn constants(e_star: f64, g_ratio: f64, beta: f64, mu_s: f64, mu_r: f64) -> PairConstants {
    let g_star = e_star * g_ratio;
    PairConstants {
        e_star,
        g_star,
        beta,
        mu_s,
        mu_r,
        tangential_ratio: (4.0 * g_star / e_star).sqrt(),
        yield_pressure: 0.0,
        yield_ratio: 0.0,
    }
}

/// `case` made to yield at δ_y = `ratio`·δ: p_y from δ_y/R* = (π p_y / 2E*)².
fn yielding(mut case: HmCase, ratio: f64) -> HmCase {
    let c = &mut case.c;
    c.yield_ratio = ratio * case.inp.overlap / case.inp.r_star;
    c.yield_pressure = 2.0 * c.e_star / std::f64::consts::PI * c.yield_ratio.sqrt();
    case
}

fn random_hm(rng: &mut SplitMix64) -> HmCase {
    let e_star = log_uniform(rng, 1e7, 2e11);
    let mu_r = if rng.uniform() < 0.5 {
        0.0
    } else {
        rng.range(0.0, 0.2)
    };
    let c = constants(
        e_star,
        rng.range(0.3, 0.5),
        -rng.range(0.0, 1.0),
        rng.range(0.0, 1.0),
        mu_r,
    );
    let r_i = log_uniform(rng, 1e-4, 0.1);
    let r_j = r_i * rng.range(0.5, 2.0);
    let rho = rng.range(500.0, 8000.0);
    let m = |r: f64| rho * 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
    let (m_i, m_j) = (m(r_i), m(r_j));
    let overlap = r_i.min(r_j) * log_uniform(rng, 1e-6, 1e-2);
    let n = rng.unit_vector();
    let r_star = r_i * r_j / (r_i + r_j);
    let speed = log_uniform(rng, 1e-4, 10.0);
    let dt = log_uniform(rng, 1e-8, 1e-5);
    let s_t = 8.0 * c.g_star * (r_star * overlap).sqrt();
    let f_n = 4.0 / 3.0 * e_star * r_star.sqrt() * overlap.powf(1.5);
    // Springs around the Coulomb limit, so that both sticking and sliding occur.
    let xi = rng.unit_vector() * rng.range(0.0, 2.0) * c.mu_s * f_n / s_t;
    HmCase {
        c,
        inp: ContactInput {
            n,
            overlap,
            arm_i: r_i - 0.5 * overlap,
            arm_j: r_j - 0.5 * overlap,
            v_rel: rng.unit_vector() * speed,
            omega_rel: rng.unit_vector() * speed / r_i * rng.range(0.0, 2.0),
            r_star,
            m_star: m_i * m_j / (m_i + m_j),
            // One case in five is a wall: j's inertia infinite.
            inertia: [
                0.4 * m_i * r_i * r_i,
                if rng.uniform() < 0.2 {
                    f64::INFINITY
                } else {
                    0.4 * m_j * r_j * r_j
                },
            ],
        },
        xi,
        max_overlap: 0.0,
        dt,
        attractive: rng.uniform() < 0.3,
        adhesion: 0.0,
    }
}

/// `case` with a yield pressure that puts δ_y between a fiftieth and twice δ; half of them on
/// first loading, half unloading from a δ_max up to 20 % deeper, some of which have let go.
fn plastic(case: HmCase, rng: &mut SplitMix64) -> HmCase {
    let mut case = yielding(case, log_uniform(rng, 0.02, 2.0));
    if rng.uniform() < 0.5 {
        case.max_overlap = case.inp.overlap * (1.0 + log_uniform(rng, 1e-3, 0.2));
    }
    case
}

/// `case` with an adhesion F_ad from a tenth to ten times its Hertz force F_el, drawn again where
/// F_n − F_ad or F_n + F_ad (F_n: the case's normal force) would nearly cancel: a small difference
/// of two large forces carries the f32 errors of the large ones, which no gate on the result can
/// bound.
fn adhering(mut case: HmCase, rng: &mut SplitMix64) -> HmCase {
    let f_n = case.run().force_on_j.dot(case.inp.n);
    let i = &case.inp;
    let f_el = 4.0 / 3.0 * case.c.e_star * i.r_star.sqrt() * i.overlap.powf(1.5);
    let cancels = |f_ad: f64| (f_n.abs() - f_ad).abs() < 0.3 * f_n.abs().max(f_ad);
    case.adhesion = loop {
        let f_ad = f_el * log_uniform(rng, 0.1, 10.0);
        if !cancels(f_ad) {
            break f_ad;
        }
    };
    case
}

/// Cases at the corners of the law: no spring, a spring along n, no motion, no damping, no
/// friction, fast separation with and without attraction, rolling along n, a rolling torque
/// capped by one step's stop, counter-rotating equal spheres; adhesion below and above the Hertz
/// force, with a spring, rolling, fast separation and attraction.
fn edge_hm() -> Vec<HmCase> {
    let base = HmCase {
        c: constants(1e9, 0.4, -0.3, 0.5, 0.0),
        inp: ContactInput {
            n: DVec3::X,
            overlap: 1e-6,
            arm_i: 1e-3 - 0.5e-6,
            arm_j: 1e-3 - 0.5e-6,
            v_rel: DVec3::new(-0.1, 0.02, 0.0),
            omega_rel: DVec3::new(0.0, 0.0, 3.0),
            r_star: 0.5e-3,
            m_star: 5e-6,
            inertia: [4e-12, 4e-12],
        },
        xi: DVec3::ZERO,
        max_overlap: 0.0,
        dt: 1e-7,
        attractive: false,
        adhesion: 0.0,
    };
    let mut out = vec![base];
    let mut add = |f: &dyn Fn(&mut HmCase)| {
        let mut c = base;
        f(&mut c);
        out.push(c);
    };
    add(&|c| c.xi = DVec3::X * 1e-9);
    add(&|c| c.inp.v_rel = DVec3::ZERO);
    add(&|c| c.c.beta = 0.0);
    add(&|c| c.c.mu_s = 0.0);
    add(&|c| c.inp.v_rel = DVec3::X * 50.0);
    add(&|c| {
        c.inp.v_rel = DVec3::X * 50.0;
        c.attractive = true;
    });
    add(&|c| {
        c.c.mu_r = 0.1;
        c.inp.omega_rel = DVec3::X * 5.0;
    });
    add(&|c| {
        c.c.mu_r = 0.1;
        c.inp.omega_rel = DVec3::Z * 1e-9;
    });
    add(&|c| {
        c.c.mu_r = 0.1;
        c.inp.omega_rel = DVec3::Z * 1e3;
        c.inp.inertia = [4e-12, f64::INFINITY];
    });
    add(&|c| {
        c.inp.v_rel = DVec3::new(-0.2, 0.0, 0.0);
        c.inp.omega_rel = DVec3::new(0.0, 0.0, 2.0);
        c.xi = DVec3::new(0.0, 3e-8, 0.0);
    });
    // The Hertz force of the base case is 0.030 N.
    add(&|c| c.adhesion = 0.008);
    add(&|c| {
        c.adhesion = 0.05;
        c.xi = DVec3::new(0.0, 1e-7, 0.0);
    });
    add(&|c| {
        c.adhesion = 0.01;
        c.c.mu_r = 0.1;
    });
    add(&|c| {
        c.adhesion = 0.01;
        c.inp.v_rel = DVec3::X * 50.0;
    });
    add(&|c| {
        c.adhesion = 0.01;
        c.inp.v_rel = DVec3::X * 50.0;
        c.attractive = true;
    });
    // Yield: plastic loading, elastic below δ_y with a deeper δ_max kept, unloading from a deeper
    // δ_max, let go (δ below δ_p), and the same with a spring and attraction.
    let plastic = |ratio: f64, d_max: f64| {
        let mut c = yielding(base, ratio);
        c.max_overlap = d_max;
        c
    };
    out.push(plastic(0.2, 0.0));
    out.push(plastic(2.0, 1.5e-6));
    out.push(plastic(0.2, 1.05e-6));
    out.push(plastic(0.2, 2e-6));
    let mut sticky = plastic(0.2, 1.05e-6);
    sticky.xi = DVec3::new(0.0, 3e-8, 0.0);
    sticky.inp.v_rel = DVec3::X * 50.0;
    sticky.attractive = true;
    out.push(sticky);
    out
}

#[test]
fn hertz_mindlin_agrees() {
    let Some(gpu) = device("hertz_mindlin_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0x4e52_7a11);
    let mut cases: Vec<HmCase> = edge_hm();
    cases.extend((0..RANDOM_CASES).map(|_| random_hm(&mut rng)));
    for _ in 0..ADHESION_CASES {
        let case = random_hm(&mut rng);
        cases.push(adhering(case, &mut rng));
    }
    for _ in 0..PLASTIC_CASES {
        let case = random_hm(&mut rng);
        cases.push(plastic(case, &mut rng));
    }
    let cases: Vec<HmCase> = cases.into_iter().map(HmCase::rounded).collect();
    let input: Vec<HmIn> = cases.iter().map(HmCase::record).collect();
    let out: Vec<HmOut> = probe::run(&gpu, HM_PROBE, &input).expect("probe runs");
    let (mut worst, mut skipped) = (0.0f64, 0);
    for (k, (case, got)) in cases.iter().zip(&out).enumerate() {
        if case.near_threshold() {
            skipped += 1;
            continue;
        }
        let want = case.run();
        let f_scale = want.force_on_j.length();
        let arm = case.inp.arm_i.max(case.inp.arm_j);
        let xi_scale = case.xi.length() + case.inp.v_rel.length() * case.dt;
        let errs = [
            rel(from_v3(got.force_on_j), want.force_on_j, 1e-3 * f_scale),
            rel(from_v3(got.torque_on_i), want.torque_on_i, 1e-3 * arm * f_scale),
            rel(from_v3(got.torque_on_j), want.torque_on_j, 1e-3 * arm * f_scale),
            rel(from_v3(got.tangential), want.tangential, 1e-3 * xi_scale),
            (got.max_overlap as f64 - want.max_overlap).abs() / case.inp.overlap,
        ];
        let e = worst_of(&errs);
        // The gate grows with a cancellation of the normal force beyond tenfold.
        let gate = GATE * (case.cancellation() / 10.0).max(1.0);
        worst = worst.max(e / gate);
        assert!(e < gate, "case {k}: errors {errs:?}\nRust {want:?}\nWGSL {got:?}");
    }
    println!(
        "hertz_mindlin: {} cases, worst error {worst:.2} of its gate, {skipped} near a threshold skipped",
        cases.len()
    );
    assert!(
        skipped * 50 < cases.len(),
        "{skipped} of {} cases sit near a threshold",
        cases.len()
    );
}
