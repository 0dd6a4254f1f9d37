//! Each WGSL model function against its Rust twin (style.md "Adding a model in one place"): seeded
//! random and edge-case inputs, rounded to f32 once, go through the Rust function (in f64) and
//! through the WGSL function (in f32, in a tiny compute kernel). What differs is then only the
//! f32 arithmetic of the shader, which the gates bound.
//!
//! Gate: relative error 2e-5 of each output vector, measured against its own size plus a small
//! floor on the scale of the case (forces on |F|, torques on arm·|F|, springs on |ξ| + |v|Δt),
//! so that an output that is nearly zero by cancellation is compared at the case's precision. A
//! case whose result jumps between branches (stick or slip, touching or not) within a 1e-4
//! change of the input is near its threshold, where f32 and f64 may legitimately decide
//! differently: such cases are counted and skipped, and must stay rare.

mod gpu_support;

use dembpm_solver::gpu::{probe, GpuDevice};
use dembpm_solver::model::hertz_mindlin::{hertz_mindlin, ContactInput, ContactOutput};
use dembpm_solver::model::wall_contact;
use dembpm_solver::scene::PairConstants;
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

const GATE: f64 = 2e-5;
const RANDOM_CASES: usize = 4000;
/// Random Hertz–Mindlin cases with adhesion, after the others.
const ADHESION_CASES: usize = 1500;

fn device(test: &str) -> Option<GpuDevice> {
    gpu_support::gpu_device(test)
}

/// Rounds to f32 and back: the inputs both sides see.
fn r32(x: f64) -> f64 {
    x as f32 as f64
}

fn v32(v: DVec3) -> DVec3 {
    v.as_vec3().as_dvec3()
}

fn log_uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    (rng.range(lo.ln(), hi.ln())).exp()
}

/// Input words for a probe: floats go as their f32 bits.
#[derive(Default)]
struct Words(Vec<u32>);

impl Words {
    fn f(&mut self, x: f64) {
        self.0.push((x as f32).to_bits());
    }

    fn v(&mut self, v: DVec3) {
        [v.x, v.y, v.z].into_iter().for_each(|x| self.f(x));
    }

    fn u(&mut self, x: u32) {
        self.0.push(x);
    }
}

fn get(v: &[u32], at: usize) -> f64 {
    f32::from_bits(v[at]) as f64
}

fn get3(v: &[u32], at: usize) -> DVec3 {
    DVec3::new(get(v, at), get(v, at + 1), get(v, at + 2))
}

/// |a − b| / (|b| + floor)
fn rel(a: DVec3, b: DVec3, floor: f64) -> f64 {
    (a - b).length() / (b.length() + floor).max(f64::MIN_POSITIVE)
}

// ---------------------------------------------------------------------------------------------
// hertz_mindlin

#[derive(Clone, Copy)]
struct HmCase {
    c: PairConstants,
    inp: ContactInput,
    xi: DVec3,
    dt: f64,
    attractive: bool,
    /// F_ad of an adhering pair (0: none).
    adhesion: f64,
}

const HM_IN: usize = 28;
const HM_OUT: usize = 12;

const HM_PROBE: &str = r#"
fn probe(k: u32) {
    let b = k * 28u;
    let c = PairConstants(fin(b), fin(b + 1u), fin(b + 2u), fin(b + 3u), fin(b + 4u), fin(b + 5u));
    var inp: ContactInput;
    inp.n = vin(b + 6u);
    inp.overlap = fin(b + 9u);
    inp.arm_i = fin(b + 10u);
    inp.arm_j = fin(b + 11u);
    inp.v_rel = vin(b + 12u);
    inp.omega_rel = vin(b + 15u);
    inp.r_star = fin(b + 18u);
    inp.m_star = fin(b + 19u);
    inp.inertia = vec2<f32>(fin(b + 20u), fin(b + 21u));
    let out = hertz_mindlin(c, inp, vin(b + 22u), fin(b + 25u), input[b + 26u], fin(b + 27u));
    let o = k * 12u;
    vout(o, out.force_on_j);
    vout(o + 3u, out.torque_on_i);
    vout(o + 6u, out.torque_on_j);
    vout(o + 9u, out.tangential);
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
        self.dt = r32(self.dt);
        self.adhesion = r32(self.adhesion);
        self
    }

    fn encode(&self, w: &mut Words) {
        let c = &self.c;
        [c.e_star, c.g_star, c.beta, c.mu_s, c.mu_r, c.tangential_ratio]
            .into_iter()
            .for_each(|x| w.f(x));
        w.v(self.inp.n);
        [self.inp.overlap, self.inp.arm_i, self.inp.arm_j]
            .into_iter()
            .for_each(|x| w.f(x));
        w.v(self.inp.v_rel);
        w.v(self.inp.omega_rel);
        // An infinite inertia (a wall) goes to the shader as F32_MAX, as the wall pass sends it.
        [
            self.inp.r_star,
            self.inp.m_star,
            self.inp.inertia[0].min(f32::MAX as f64),
            self.inp.inertia[1].min(f32::MAX as f64),
        ]
        .into_iter()
        .for_each(|x| w.f(x));
        w.v(self.xi);
        w.f(self.dt);
        w.u(self.attractive as u32);
        w.f(self.adhesion);
    }

    fn run(&self) -> ContactOutput {
        hertz_mindlin(
            &self.c,
            &self.inp,
            self.xi,
            self.dt,
            self.attractive,
            self.adhesion,
        )
    }

    /// True if nudging the friction or the normal velocity by 1e-4 switches a branch.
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
        a || b || far(slower)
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
    }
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
        dt,
        attractive: rng.uniform() < 0.3,
        adhesion: 0.0,
    }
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
    let cases: Vec<HmCase> = cases.into_iter().map(HmCase::rounded).collect();
    let mut input = Words::default();
    cases.iter().for_each(|c| c.encode(&mut input));
    assert_eq!(input.0.len(), cases.len() * HM_IN);
    let out =
        probe::run(&gpu, HM_PROBE, cases.len() as u32, &input.0, cases.len() * HM_OUT).expect("probe runs");
    let (mut worst, mut worst_adhering, mut skipped) = (0.0f64, 0.0f64, 0);
    for (k, case) in cases.iter().enumerate() {
        if case.near_threshold() {
            skipped += 1;
            continue;
        }
        let want = case.run();
        let o = k * HM_OUT;
        let f_scale = want.force_on_j.length();
        let arm = case.inp.arm_i.max(case.inp.arm_j);
        let xi_scale = case.xi.length() + case.inp.v_rel.length() * case.dt;
        let errs = [
            rel(get3(&out, o), want.force_on_j, 1e-3 * f_scale),
            rel(get3(&out, o + 3), want.torque_on_i, 1e-3 * arm * f_scale),
            rel(get3(&out, o + 6), want.torque_on_j, 1e-3 * arm * f_scale),
            rel(get3(&out, o + 9), want.tangential, 1e-3 * xi_scale),
        ];
        let e = errs.iter().cloned().fold(0.0, f64::max);
        worst = worst.max(e);
        if case.adhesion > 0.0 {
            worst_adhering = worst_adhering.max(e);
        }
        assert!(
            e < GATE,
            "case {k}: errors {errs:?}\nRust {want:?}\nWGSL {:?}",
            (0..HM_OUT).map(|i| get(&out, o + i)).collect::<Vec<_>>()
        );
    }
    println!(
        "hertz_mindlin: {} cases, worst relative error {worst:.2e} ({worst_adhering:.2e} with adhesion), {skipped} near a threshold skipped",
        cases.len()
    );
    assert!(
        skipped * 50 < cases.len(),
        "{skipped} of {} cases sit near a threshold",
        cases.len()
    );
}

// ---------------------------------------------------------------------------------------------
// wall_contact

const WALL_PROBE: &str = r#"
// input per case: kind, axis (3), radius, height, x − point (3), r; output: hit, overlap, n, point
fn probe(k: u32) {
    let b = k * 10u;
    var t: WallTouch;
    if input[b] == 0u {
        t = plate(vin(b + 1u), fin(b + 4u), vin(b + 6u), fin(b + 9u));
    } else {
        t = cylinder(vin(b + 1u), fin(b + 4u), fin(b + 5u), vin(b + 6u), fin(b + 9u));
    }
    let o = k * 8u;
    output[o] = t.hit;
    fout(o + 1u, t.overlap);
    vout(o + 2u, t.n);
    vout(o + 5u, t.point);
}
"#;

#[derive(Clone, Copy, Debug)]
struct WallCase {
    cylinder: bool,
    point: DVec3,
    axis: DVec3,
    /// Disk radius (0 = unbounded) or cylinder radius.
    radius: f64,
    height: f64,
    x: DVec3,
    r: f64,
}

impl WallCase {
    fn rust(&self) -> Option<wall_contact::WallTouch> {
        if self.cylinder {
            wall_contact::cylinder(self.point, self.axis, self.radius, self.height, self.x, self.r)
        } else {
            wall_contact::plate(
                self.point,
                self.axis,
                (self.radius > 0.0).then_some(self.radius),
                self.x,
                self.r,
            )
        }
    }

    /// Distance of the case to the edges where the answer switches, relative to r.
    fn margin(&self) -> f64 {
        let rel = self.x - self.point;
        let h = rel.dot(self.axis);
        let radial = (rel - h * self.axis).length();
        if self.cylinder {
            [h.abs(), (h - self.height).abs(), radial]
                .into_iter()
                .fold(f64::INFINITY, f64::min)
                / self.r
        } else {
            let disk = if self.radius > 0.0 {
                (radial - self.radius).abs()
            } else {
                f64::INFINITY
            };
            (h + self.r).abs().min(disk) / self.r
        }
    }
}

fn random_wall(rng: &mut SplitMix64) -> WallCase {
    let cylinder = rng.uniform() < 0.5;
    let scale = log_uniform(rng, 1e-3, 1.0);
    let r = scale * rng.range(0.01, 0.2);
    let point = rng.in_box(DVec3::splat(-scale), DVec3::splat(scale));
    let axis = rng.unit_vector();
    let (radius, height) = if cylinder {
        (scale * rng.range(0.5, 1.0), scale * rng.range(0.5, 2.0))
    } else if rng.uniform() < 0.5 {
        (scale * rng.range(0.2, 1.0), 0.0)
    } else {
        (0.0, 0.0)
    };
    let x = if cylinder {
        // Near the mantle, inside or outside the height range.
        let u = rng.unit_vector();
        let radial = (u - u.dot(axis) * axis).normalize_or_zero();
        point + axis * height * rng.range(-0.2, 1.2) + radial * (radius + r * rng.range(-2.0, 1.0))
    } else {
        point + axis * r * rng.range(-2.0, 2.0) + rng.in_box(DVec3::splat(-scale), DVec3::splat(scale))
    };
    WallCase {
        cylinder,
        point: v32(point),
        axis: v32(axis),
        radius: r32(radius),
        height: r32(height),
        x: v32(x),
        r: r32(r),
    }
}

fn edge_walls() -> Vec<WallCase> {
    let plate = WallCase {
        cylinder: false,
        point: DVec3::ZERO,
        axis: DVec3::Z,
        radius: 0.0,
        height: 0.0,
        x: DVec3::new(0.3, -0.2, 0.9),
        r: 1.0,
    };
    let cyl = WallCase {
        cylinder: true,
        point: DVec3::ZERO,
        axis: DVec3::Z,
        radius: 10.0,
        height: 5.0,
        x: DVec3::new(9.5, 0.0, 1.0),
        r: 1.0,
    };
    vec![
        plate,
        WallCase {
            x: DVec3::new(0.0, 0.0, -1.5),
            ..plate
        },
        WallCase {
            radius: 0.5,
            x: DVec3::new(1.0, 0.0, 0.9),
            ..plate
        },
        WallCase {
            radius: 2.0,
            x: DVec3::new(1.0, 0.0, 0.9),
            ..plate
        },
        cyl,
        WallCase {
            x: DVec3::new(0.0, 0.0, 1.0),
            ..cyl
        },
        WallCase {
            x: DVec3::new(9.5, 0.0, 6.0),
            ..cyl
        },
        WallCase {
            x: DVec3::new(12.0, 0.0, 1.0),
            ..cyl
        },
    ]
}

#[test]
fn wall_contact_agrees() {
    let Some(gpu) = device("wall_contact_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0x3a11_c0de);
    let mut cases = edge_walls();
    cases.extend((0..RANDOM_CASES).map(|_| random_wall(&mut rng)));
    let mut input = Words::default();
    for c in &cases {
        input.u(c.cylinder as u32);
        input.v(c.axis);
        input.f(c.radius);
        input.f(c.height);
        // The WGSL function takes x − point, which the passes form from grid positions.
        input.v(c.x - c.point);
        input.f(c.r);
    }
    let out =
        probe::run(&gpu, WALL_PROBE, cases.len() as u32, &input.0, cases.len() * 8).expect("probe runs");
    let (mut worst, mut skipped, mut hits) = (0.0f64, 0, 0);
    for (k, c) in cases.iter().enumerate() {
        if c.margin() < 1e-4 {
            skipped += 1;
            continue;
        }
        let o = k * 8;
        let want = c.rust();
        assert_eq!(out[o] != 0, want.is_some(), "case {k} {c:?}: hit differs");
        let Some(t) = want else { continue };
        hits += 1;
        let e = [
            (get(&out, o + 1) - t.overlap).abs() / c.r,
            rel(get3(&out, o + 2), t.n, 0.0),
            rel(get3(&out, o + 5), t.point - c.point, c.r),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        worst = worst.max(e);
        assert!(
            e < GATE,
            "case {k} {c:?}: error {e:.2e}, Rust {t:?}, WGSL {:?}",
            (1..8).map(|i| get(&out, o + i)).collect::<Vec<_>>()
        );
    }
    println!("wall_contact: {} cases ({hits} touching), worst relative error {worst:.2e}, {skipped} near an edge skipped", cases.len());
    assert!(skipped * 50 < cases.len());
}

// ---------------------------------------------------------------------------------------------
// counter_rng: bit for bit.

#[test]
fn counter_rng_agrees_bit_for_bit() {
    use dembpm_solver::model::counter_rng::{philox4x32, uniform};
    let Some(gpu) = device("counter_rng_agrees_bit_for_bit") else {
        return;
    };
    let mut rng = SplitMix64::new(0x0c07_7e12);
    let mut keys: Vec<(u64, u32, u32)> = vec![
        (0, 0, 0),
        (u64::MAX, u32::MAX, u32::MAX),
        (1234, 0, 7),
        (1 << 32, 1, u32::MAX),
    ];
    keys.extend((0..RANDOM_CASES).map(|_| (rng.next_u64(), rng.next_u64() as u32, rng.next_u64() as u32)));
    let mut input = Words::default();
    for &(seed, stream, counter) in &keys {
        [seed as u32, (seed >> 32) as u32, stream, counter]
            .into_iter()
            .for_each(|x| input.u(x));
    }
    let body = r#"
fn probe(k: u32) {
    let b = k * 4u;
    let seed = vec2<u32>(input[b], input[b + 1u]);
    let w = philox4x32(vec4<u32>(input[b + 3u], input[b + 2u], 0u, 0u), seed);
    let o = k * 5u;
    output[o] = w.x;
    output[o + 1u] = w.y;
    output[o + 2u] = w.z;
    output[o + 3u] = w.w;
    fout(o + 4u, uniform(seed, input[b + 2u], input[b + 3u]));
}
"#;
    let out = probe::run(&gpu, body, keys.len() as u32, &input.0, keys.len() * 5).expect("probe runs");
    for (k, &(seed, stream, counter)) in keys.iter().enumerate() {
        let want = philox4x32([counter, stream, 0, 0], [seed as u32, (seed >> 32) as u32]);
        assert_eq!(&out[5 * k..5 * k + 4], &want, "case {k}: Philox words");
        let u = uniform(seed, stream, counter);
        assert_eq!(f32::from_bits(out[5 * k + 4]) as f64, u, "case {k}: U");
    }
    println!("counter_rng: {} keys, identical", keys.len());
}

// ---------------------------------------------------------------------------------------------
// Bonds: shared inputs. Constants come from (E_b, G_b, d_b, L₀); the WGSL side rebuilds them
// with bond_constants, the twin of BondConstants::new.

use dembpm_solver::model::bond_frame::{
    assemble, bond_kinematics, rotate_onto, update_springs, BondConstants, BondKinematics, BondLoads,
    BondSprings, LawResult, Trial,
};

#[derive(Clone, Copy, Debug)]
struct BondInputs {
    youngs: f64,
    shear_modulus: f64,
    diameter: f64,
    length0: f64,
}

impl BondInputs {
    fn random(rng: &mut SplitMix64) -> Self {
        let youngs = r32(log_uniform(rng, 1e8, 5e9));
        let nu = rng.range(0.2, 0.35);
        let diameter = r32(log_uniform(rng, 5e-5, 2e-3));
        BondInputs {
            youngs,
            shear_modulus: r32(youngs / (2.0 * (1.0 + nu))),
            diameter,
            length0: r32(diameter * rng.range(0.8, 1.5)),
        }
    }

    fn constants(&self) -> BondConstants {
        BondConstants::new(self.youngs, self.shear_modulus, self.diameter, self.length0)
    }

    fn encode(&self, w: &mut Words) {
        [self.youngs, self.shear_modulus, self.diameter, self.length0]
            .into_iter()
            .for_each(|x| w.f(x));
    }
}

/// Springs loaded to about `level` times `stress` in every mode.
fn random_springs(rng: &mut SplitMix64, c: &BondConstants, n: DVec3, stress: f64, level: f64) -> BondSprings {
    let s = &c.section;
    let normal_part = |v: DVec3| v - v.dot(n) * n;
    BondSprings {
        shear: v32(normal_part(rng.unit_vector()) * rng.range(0.0, level) * stress * s.area / c.k_t),
        torsion: v32(n * rng.range(-level, level) * stress * s.polar / (0.5 * s.diameter)),
        bending: v32(
            normal_part(rng.unit_vector()) * rng.range(0.0, level) * stress * s.inertia / (0.5 * s.diameter),
        ),
    }
}

/// WGSL helpers shared by the bond probes.
const BOND_WGSL: &str = r#"
fn constants_at(b: u32) -> BondConstants {
    return bond_constants(fin(b), fin(b + 1u), fin(b + 2u), fin(b + 3u));
}

fn springs_at(b: u32) -> BondSprings {
    return BondSprings(vin(b), vin(b + 3u), vin(b + 6u));
}

// 19 words
fn write_law(o: u32, r: LawResult) {
    fout(o, r.loads.f_n);
    vout(o + 1u, r.loads.f_t);
    vout(o + 4u, r.loads.m_tor);
    vout(o + 7u, r.loads.m_bend);
    vout(o + 10u, r.shear);
    fout(o + 13u, r.plastic_strain);
    output[o + 14u] = r.failure.failed;
    output[o + 15u] = r.failure.mode;
    fout(o + 16u, r.failure.ratio);
    output[o + 17u] = r.cracks;
    fout(o + 18u, r.released);
}
"#;

const LAW_OUT: usize = 19;

fn encode_trial(w: &mut Words, t: &Trial) {
    w.f(t.strain);
    w.f(t.plastic_strain);
    w.v(t.springs.shear);
    w.v(t.springs.torsion);
    w.v(t.springs.bending);
}

/// Failure mode code of the device (shader::FAILURE_MODES index).
fn mode_code(m: dembpm_solver::scene::FailureMode) -> u32 {
    dembpm_solver::gpu::shader::FAILURE_MODES
        .iter()
        .position(|x| *x == m)
        .expect("every mode has a code") as u32
}

/// Compares a law's result; loads on their own scale (force on E_bA·max(|ε|, |ε_p|) + k_t|ξ|,
/// moments on their spring values), energies on the energy scale. Returns the worst error.
fn compare_law(k: usize, want: &LawResult, out: &[u32], o: usize, c: &BondConstants, t: &Trial) -> f64 {
    let f_scale = c.youngs * c.section.area * t.strain.abs().max(t.plastic_strain.abs())
        + c.k_t * t.springs.shear.length();
    let m_scale = t.springs.torsion.length() + t.springs.bending.length();
    let e_scale = 0.5 * (f_scale * f_scale / c.k_n + c.k_t * t.springs.shear.length_squared());
    assert_eq!(
        out[o + 14] != 0,
        want.failure.is_some(),
        "case {k}: failure differs; Rust {want:?}"
    );
    assert_eq!(out[o + 17], want.cracks, "case {k}: cracks differ; Rust {want:?}");
    if let Some(f) = want.failure {
        assert_eq!(out[o + 15], mode_code(f.mode), "case {k}: failure mode");
    }
    let errs = [
        (get(out, o) - want.loads.f_n).abs() / f_scale.max(1e-300),
        (get3(out, o + 1) - want.loads.f_t).length() / f_scale.max(1e-300),
        (get3(out, o + 4) - want.loads.m_tor).length() / m_scale.max(1e-300),
        (get3(out, o + 7) - want.loads.m_bend).length() / m_scale.max(1e-300),
        (get3(out, o + 10) - want.shear).length() / (t.springs.shear.length()).max(1e-300),
        (get(out, o + 13) - want.plastic_strain).abs()
            / t.strain.abs().max(t.plastic_strain.abs()).max(1e-300),
        want.failure
            .map_or(0.0, |f| (get(out, o + 16) - f.ratio).abs() / f.ratio),
        (get(out, o + 18) - want.released).abs() / e_scale.max(1e-300),
    ];
    let e = errs.iter().cloned().fold(0.0, f64::max);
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

/// Runs a law over random trials on both sides: `limits` encodes the law's parameters after the
/// constants and the trial, `wgsl` is the call of the law.
fn law_agrees(
    name: &str,
    seed: u64,
    strength: f64,
    call: &str,
    params: &dyn Fn(&mut Words),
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
    let mut input = Words::default();
    for (b, t) in &cases {
        b.encode(&mut input);
        encode_trial(&mut input, t);
        params(&mut input);
    }
    let per = input.0.len() / cases.len();
    let body = format!(
        "{BOND_WGSL}\nfn probe(k: u32) {{\n    let b = k * {per}u;\n    let c = constants_at(b);\n    let t = Trial(fin(b + 4u), fin(b + 5u), springs_at(b + 6u));\n    let p = b + 15u;\n    write_law(k * {LAW_OUT}u, {call});\n}}\n"
    );
    let out =
        probe::run(&gpu, &body, cases.len() as u32, &input.0, cases.len() * LAW_OUT).expect("probe runs");
    let (mut worst, mut skipped, mut failed) = (0.0f64, 0, 0);
    for (k, (b, t)) in cases.iter().enumerate() {
        let c = b.constants();
        if law_near_threshold(|t| law(t, &c), t) {
            skipped += 1;
            continue;
        }
        let want = law(t, &c);
        failed += want.failure.is_some() as usize;
        worst = worst.max(compare_law(k, &want, &out, k * LAW_OUT, &c, t));
    }
    println!("{name}: {} cases ({failed} failing), worst relative error {worst:.2e}, {skipped} near a threshold skipped", cases.len());
    assert!(skipped * 50 < cases.len());
    assert!(failed > 0 && failed < cases.len(), "both outcomes occur");
}

#[test]
fn bond_elastic_agrees() {
    use dembpm_solver::model::bond_elastic::bond_elastic;
    let (sigma, tau) = (5e6, 3e6);
    law_agrees(
        "bond_elastic_agrees",
        0xe1a5,
        sigma,
        "bond_elastic(fin(p), fin(p + 1u), t, c)",
        &|w| {
            w.f(sigma);
            w.f(tau);
        },
        &|t, c| bond_elastic(r32(sigma), r32(tau), t, c),
    );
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
            "bond_elastoplastic(PlasticLimits(fin(p), fin(p + 1u), fin(p + 2u), fin(p + 3u), input[p + 4u]), t, c)",
            &|w| {
                [l.yield_stress, l.compression_ratio, l.breakage_strain, l.compression_breakage_strain.unwrap_or(0.0)].into_iter().for_each(|x| w.f(x));
                w.u(l.shear_cap as u32);
            },
            &|t, c| bond_elastoplastic(&l, t, c),
        );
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
            "bond_microcracking(CrackLimits(fin(p), fin(p + 1u), fin(p + 2u), fin(p + 3u), fin(p + 4u), fin(p + 5u)), CrackStream(vec2<u32>(input[p + 6u], input[p + 7u]), input[p + 8u], input[p + 9u]), t, c)",
            &|w| {
                let l = &limits;
                [l.yield_stress, l.compression_ratio, l.shear_yield_stress, l.weakening, l.breakage_strain, l.plastic_fraction].into_iter().for_each(|x| w.f(x));
                [stream.seed as u32, (stream.seed >> 32) as u32, stream.bond, stream.events].into_iter().for_each(|x| w.u(x));
            },
            &|t, c| bond_microcracking(&limits, &stream, t, c),
        );
    }
}

/// Random relative motion of a bond of length about L₀ along `n`: velocities up to 1 m/s, spins
/// up to 1 m/s over L₀, Δt such that a step moves a small fraction of L₀.
struct Motion {
    d: DVec3,
    v_a: DVec3,
    w_a: DVec3,
    v_b: DVec3,
    w_b: DVec3,
    dt: f64,
}

impl Motion {
    fn random(rng: &mut SplitMix64, n: DVec3, length0: f64, strain: f64) -> Self {
        let speed = log_uniform(rng, 1e-4, 1.0);
        let spin = speed / length0;
        Motion {
            d: v32(n * length0 * (1.0 + strain)),
            v_a: v32(rng.unit_vector() * speed * rng.uniform()),
            w_a: v32(rng.unit_vector() * spin * rng.uniform()),
            v_b: v32(rng.unit_vector() * speed * rng.uniform()),
            w_b: v32(rng.unit_vector() * spin * rng.uniform()),
            dt: r32(length0 * log_uniform(rng, 1e-8, 1e-4) / speed),
        }
    }

    fn encode(&self, w: &mut Words) {
        [self.d, self.v_a, self.w_a, self.v_b, self.w_b]
            .into_iter()
            .for_each(|v| w.v(v));
        w.f(self.dt);
    }

    fn kinematics(&self, dt: f64) -> BondKinematics {
        bond_kinematics(DVec3::ZERO, self.v_a, self.w_a, self.d, self.v_b, self.w_b, dt)
    }
}

/// rotate_onto, bond_kinematics, update_springs and assemble of bond_frame.rs.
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
    let mut input = Words::default();
    for c in &cases {
        c.b.encode(&mut input);
        c.m.encode(&mut input);
        [c.old.shear, c.old.torsion, c.old.bending, c.axis_old]
            .into_iter()
            .for_each(|v| input.v(v));
        input.f(c.loads.f_n);
        [c.loads.f_t, c.loads.m_tor, c.loads.m_bend]
            .into_iter()
            .for_each(|v| input.v(v));
        c.rot.into_iter().for_each(|v| input.v(v));
    }
    let per = input.0.len() / cases.len();
    let body = format!(
        "{BOND_WGSL}
fn probe(k: u32) {{
    let b = k * {per}u;
    let c = constants_at(b);
    let kin = bond_kinematics(vin(b + 4u), vin(b + 7u), vin(b + 10u), vin(b + 13u), vin(b + 16u), fin(b + 19u));
    let springs = update_springs(springs_at(b + 20u), vin(b + 29u), kin, c, fin(b + 19u));
    let loads = BondLoads(fin(b + 32u), vin(b + 33u), vin(b + 36u), vin(b + 39u));
    let f = assemble(loads, kin.n, kin.length);
    let o = k * 34u;
    vout(o, kin.n);
    fout(o + 3u, kin.length);
    vout(o + 4u, kin.n_mid);
    vout(o + 7u, kin.v_rel);
    vout(o + 10u, kin.w_rel);
    vout(o + 13u, springs.shear);
    vout(o + 16u, springs.torsion);
    vout(o + 19u, springs.bending);
    vout(o + 22u, f.force_on_a);
    vout(o + 25u, f.torque_on_a);
    vout(o + 28u, f.torque_on_b);
    vout(o + 31u, rotate_onto(vin(b + 42u), vin(b + 45u), vin(b + 48u)));
}}
"
    );
    let out = probe::run(&gpu, &body, cases.len() as u32, &input.0, cases.len() * 34).expect("probe runs");
    let mut worst: f64 = 0.0;
    for (k, cs) in cases.iter().enumerate() {
        let o = k * 34;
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
            rel(get3(&out, o), kin.n, 0.0),
            (get(&out, o + 3) - kin.length).abs() / kin.length,
            rel(get3(&out, o + 4), kin.n_mid, 0.0),
            (get3(&out, o + 7) - kin.v_rel).length() / v_scale,
            rel(get3(&out, o + 10), kin.w_rel, 1e-3 * kin.w_rel.length()),
            (get3(&out, o + 13) - springs.shear).length() / xi_scale,
            (get3(&out, o + 16) - springs.torsion).length() / m_scale,
            (get3(&out, o + 19) - springs.bending).length() / m_scale,
            (get3(&out, o + 22) - f.force_on_a).length() / l_scale,
            (get3(&out, o + 25) - f.torque_on_a).length() / t_scale,
            (get3(&out, o + 28) - f.torque_on_b).length() / t_scale,
            (get3(&out, o + 31) - rot).length() / cs.rot[0].length(),
        ];
        let e = errs.iter().cloned().fold(0.0, f64::max);
        assert!(e < GATE, "case {k}: errors {errs:?}");
        worst = worst.max(e);
    }
    println!(
        "bond_frame: {} cases, worst relative error {worst:.2e}",
        cases.len()
    );
}

#[test]
fn bond_damping_agrees() {
    use dembpm_solver::model::bond_damping::bond_damping;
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
    let mut input = Words::default();
    for (b, m, zeta, mass, inertia) in &cases {
        b.encode(&mut input);
        m.encode(&mut input);
        [*zeta, *mass, *inertia].into_iter().for_each(|x| input.f(x));
    }
    let per = input.0.len() / cases.len();
    let body = format!(
        "{BOND_WGSL}
fn probe(k: u32) {{
    let b = k * {per}u;
    let kin = bond_kinematics(vin(b + 4u), vin(b + 7u), vin(b + 10u), vin(b + 13u), vin(b + 16u), fin(b + 19u));
    let l = bond_damping(fin(b + 20u), kin, constants_at(b), fin(b + 21u), fin(b + 22u));
    let o = k * 10u;
    fout(o, l.f_n);
    vout(o + 1u, l.f_t);
    vout(o + 4u, l.m_tor);
    vout(o + 7u, l.m_bend);
}}
"
    );
    let out = probe::run(&gpu, &body, cases.len() as u32, &input.0, cases.len() * 10).expect("probe runs");
    let mut worst: f64 = 0.0;
    for (k, (b, m, zeta, mass, inertia)) in cases.iter().enumerate() {
        let c = b.constants();
        let kin = m.kinematics(m.dt);
        let want = bond_damping(*zeta, &kin, &c, *mass, *inertia);
        let o = k * 10;
        let f_scale = want.f_n.abs() + want.f_t.length() + 1e-300;
        let m_scale = want.m_tor.length() + want.m_bend.length() + 1e-300;
        let errs = [
            (get(&out, o) - want.f_n).abs() / f_scale,
            (get3(&out, o + 1) - want.f_t).length() / f_scale,
            (get3(&out, o + 4) - want.m_tor).length() / m_scale,
            (get3(&out, o + 7) - want.m_bend).length() / m_scale,
        ];
        let e = errs.iter().cloned().fold(0.0, f64::max);
        assert!(e < GATE, "case {k}: errors {errs:?}");
        worst = worst.max(e);
    }
    println!(
        "bond_damping: {} cases, worst relative error {worst:.2e}",
        cases.len()
    );
}

/// The whole step of bond_step.rs, every law, with and without damping, first and later steps.
#[test]
fn bond_step_agrees() {
    use dembpm_solver::gpu::layout::BondModel as DeviceModel;
    use dembpm_solver::model::bond_step::{bond_step, BondEnds, BondState};
    use dembpm_solver::scene::{BondLaw, BondModel, CrackLimits, ElasticLimits, PlasticLimits};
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
            0 => BondLaw::Elastic(ElasticLimits {
                tensile_strength: 5e6,
                shear_strength: 3e6,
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
    let mut input = Words::default();
    for cs in &cases {
        let dm = DeviceModel::from(&cs.model);
        [dm.youngs, dm.poisson, dm.damping]
            .into_iter()
            .for_each(|x| input.f(x as f64));
        input.u(dm.law);
        let (el, pl, cr) = (dm.elastic, dm.elastoplastic, dm.microcracking);
        [el.tensile_strength, el.shear_strength]
            .into_iter()
            .for_each(|x| input.f(x as f64));
        [
            pl.yield_stress,
            pl.compression_ratio,
            pl.breakage_strain,
            pl.compression_breakage_strain,
        ]
        .into_iter()
        .for_each(|x| input.f(x as f64));
        input.u(pl.shear_cap);
        [
            cr.yield_stress,
            cr.compression_ratio,
            cr.shear_yield_stress,
            cr.weakening,
            cr.breakage_strain,
            cr.plastic_fraction,
        ]
        .into_iter()
        .for_each(|x| input.f(x as f64));
        input.f(cs.b.diameter);
        input.f(cs.b.length0);
        input.u(cs.id);
        let e = &cs.ends;
        input.v(cs.m.d);
        // The stretch as the bond pass delivers it: L − L₀ to f32 precision of the stretch itself.
        input.f(cs.m.d.length() - cs.b.length0);
        [e.v_a, e.w_a].into_iter().for_each(|v| input.v(v));
        input.f(e.m_a);
        input.f(e.i_a);
        [e.v_b, e.w_b].into_iter().for_each(|v| input.v(v));
        input.f(e.m_b);
        input.f(e.i_b);
        let s = &cs.state;
        [s.axis, s.springs.shear, s.springs.torsion, s.springs.bending]
            .into_iter()
            .for_each(|v| input.v(v));
        input.f(s.plastic_strain);
        input.u(s.events);
        input.u(s.evaluated as u32);
        input.f(cs.m.dt);
        input.u(cs.seed as u32);
        input.u((cs.seed >> 32) as u32);
    }
    let per = input.0.len() / cases.len();
    let body = format!(
        "
fn probe(k: u32) {{
    let b = k * {per}u;
    let model = BondModel(fin(b), fin(b + 1u), fin(b + 2u), input[b + 3u], ElasticLimits(fin(b + 4u), fin(b + 5u)), PlasticLimits(fin(b + 6u), fin(b + 7u), fin(b + 8u), fin(b + 9u), input[b + 10u]), CrackLimits(fin(b + 11u), fin(b + 12u), fin(b + 13u), fin(b + 14u), fin(b + 15u), fin(b + 16u)));
    let c = bond_constants(model.youngs, bond_shear_modulus(model), fin(b + 17u), fin(b + 18u));
    let e = BondEnds(vin(b + 20u), fin(b + 23u), vin(b + 24u), vin(b + 27u), fin(b + 30u), fin(b + 31u), vin(b + 32u), vin(b + 35u), fin(b + 38u), fin(b + 39u));
    let st = BondState(vin(b + 40u), BondSprings(vin(b + 43u), vin(b + 46u), vin(b + 49u)), fin(b + 52u), input[b + 53u], input[b + 54u]);
    let r = bond_step(model, c, input[b + 19u], e, st, fin(b + 55u), vec2<u32>(input[b + 56u], input[b + 57u]));
    let o = k * 28u;
    vout(o, r.forces.force_on_a);
    vout(o + 3u, r.forces.torque_on_a);
    vout(o + 6u, r.forces.torque_on_b);
    vout(o + 9u, r.state.axis);
    vout(o + 12u, r.state.springs.shear);
    vout(o + 15u, r.state.springs.torsion);
    vout(o + 18u, r.state.springs.bending);
    fout(o + 21u, r.state.plastic_strain);
    output[o + 22u] = r.state.events;
    output[o + 23u] = r.failure.failed;
    output[o + 24u] = r.failure.mode;
    fout(o + 25u, r.failure.ratio);
    output[o + 26u] = r.cracks;
    fout(o + 27u, r.released);
}}
"
    );
    let out = probe::run(&gpu, &body, cases.len() as u32, &input.0, cases.len() * 28).expect("probe runs");
    let (mut worst, mut skipped, mut broken, mut cracked) = (0.0f64, 0, 0, 0);
    for (k, cs) in cases.iter().enumerate() {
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
        let o = k * 28;
        assert_eq!(
            out[o + 23] != 0,
            want.failure.is_some(),
            "case {k}: failure differs: Rust {want:?}"
        );
        assert_eq!(
            (out[o + 26], out[o + 22]),
            (want.cracks, want.state.events),
            "case {k}: cracks differ"
        );
        if let Some(f) = want.failure {
            assert_eq!(out[o + 24], mode_code(f.mode));
            broken += 1;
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
            (get3(&out, o) - want.forces.force_on_a).length() / f_scale,
            (get3(&out, o + 3) - want.forces.torque_on_a).length() / t_scale,
            (get3(&out, o + 6) - want.forces.torque_on_b).length() / t_scale,
            (get3(&out, o + 9) - want.state.axis).length(),
            (get3(&out, o + 12) - want.state.springs.shear).length() / xi_scale,
            (get3(&out, o + 15) - want.state.springs.torsion).length() / m_scale,
            (get3(&out, o + 18) - want.state.springs.bending).length() / m_scale,
            (get(&out, o + 21) - want.state.plastic_strain).abs() / 1e-3,
            want.failure
                .map_or(0.0, |f| (get(&out, o + 25) - f.ratio).abs() / f.ratio),
            (get(&out, o + 27) - want.released).abs()
                / (0.5 * f_scale * f_scale / c.k_n + 0.5 * c.k_t * xi_scale * xi_scale),
        ];
        let e = errs.iter().cloned().fold(0.0, f64::max);
        assert!(e < GATE, "case {k}: errors {errs:?}; Rust {want:?}");
        worst = worst.max(e);
    }
    println!("bond_step: {} cases ({broken} breaking, {cracked} cracking), worst relative error {worst:.2e}, {skipped} near a threshold skipped", cases.len());
    assert!(skipped * 50 < cases.len() && broken > 0 && cracked > 0);
}
