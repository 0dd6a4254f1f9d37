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

fn push3(out: &mut Vec<f32>, v: DVec3) {
    out.extend([v.x as f32, v.y as f32, v.z as f32]);
}

fn get3(v: &[f32], at: usize) -> DVec3 {
    DVec3::new(v[at] as f64, v[at + 1] as f64, v[at + 2] as f64)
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
}

const HM_IN: usize = 27;
const HM_OUT: usize = 12;

const HM_PROBE: &str = r#"
fn v3(at: u32) -> vec3<f32> {
    return vec3<f32>(input[at], input[at + 1u], input[at + 2u]);
}

fn probe(k: u32) {
    let b = k * 27u;
    let c = PairConstants(input[b], input[b + 1u], input[b + 2u], input[b + 3u], input[b + 4u], input[b + 5u]);
    var inp: ContactInput;
    inp.n = v3(b + 6u);
    inp.overlap = input[b + 9u];
    inp.arm_i = input[b + 10u];
    inp.arm_j = input[b + 11u];
    inp.v_rel = v3(b + 12u);
    inp.omega_rel = v3(b + 15u);
    inp.r_star = input[b + 18u];
    inp.m_star = input[b + 19u];
    inp.inertia = vec2<f32>(input[b + 20u], input[b + 21u]);
    let out = hertz_mindlin(c, inp, v3(b + 22u), input[b + 25u], u32(input[b + 26u]));
    let o = k * 12u;
    let r = array<vec3<f32>, 4>(out.force_on_j, out.torque_on_i, out.torque_on_j, out.tangential);
    for (var k = 0u; k < 4u; k++) {
        output[o + 3u * k] = r[k].x;
        output[o + 3u * k + 1u] = r[k].y;
        output[o + 3u * k + 2u] = r[k].z;
    }
}
"#;

impl HmCase {
    /// The same case with every input rounded to f32.
    fn rounded(mut self) -> Self {
        let c = &mut self.c;
        for x in [&mut c.e_star, &mut c.g_star, &mut c.beta, &mut c.mu_s, &mut c.mu_r, &mut c.tangential_ratio] {
            *x = r32(*x);
        }
        let i = &mut self.inp;
        i.n = v32(i.n);
        i.v_rel = v32(i.v_rel);
        i.omega_rel = v32(i.omega_rel);
        for x in [&mut i.overlap, &mut i.arm_i, &mut i.arm_j, &mut i.r_star, &mut i.m_star] {
            *x = r32(*x);
        }
        i.inertia = i.inertia.map(r32);
        self.xi = v32(self.xi);
        self.dt = r32(self.dt);
        self
    }

    fn encode(&self, out: &mut Vec<f32>) {
        let c = &self.c;
        out.extend([c.e_star, c.g_star, c.beta, c.mu_s, c.mu_r, c.tangential_ratio].map(|x| x as f32));
        push3(out, self.inp.n);
        out.extend([self.inp.overlap, self.inp.arm_i, self.inp.arm_j].map(|x| x as f32));
        push3(out, self.inp.v_rel);
        push3(out, self.inp.omega_rel);
        // An infinite inertia (a wall) goes to the shader as F32_MAX, as the wall pass sends it.
        out.extend([self.inp.r_star, self.inp.m_star, self.inp.inertia[0], self.inp.inertia[1]].map(|x| (x as f32).min(f32::MAX)));
        push3(out, self.xi);
        out.extend([self.dt as f32, self.attractive as u32 as f32]);
    }

    fn run(&self) -> ContactOutput {
        hertz_mindlin(&self.c, &self.inp, self.xi, self.dt, self.attractive)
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
    PairConstants { e_star, g_star, beta, mu_s, mu_r, tangential_ratio: (4.0 * g_star / e_star).sqrt() }
}

fn random_hm(rng: &mut SplitMix64) -> HmCase {
    let e_star = log_uniform(rng, 1e7, 2e11);
    let mu_r = if rng.uniform() < 0.5 { 0.0 } else { rng.range(0.0, 0.2) };
    let c = constants(e_star, rng.range(0.3, 0.5), -rng.range(0.0, 1.0), rng.range(0.0, 1.0), mu_r);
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
            inertia: [0.4 * m_i * r_i * r_i, if rng.uniform() < 0.2 { f64::INFINITY } else { 0.4 * m_j * r_j * r_j }],
        },
        xi,
        dt,
        attractive: rng.uniform() < 0.3,
    }
}

/// Cases at the corners of the law: no spring, a spring along n, no motion, no damping, no
/// friction, fast separation with and without attraction, rolling along n, a rolling torque
/// capped by one step's stop, counter-rotating equal spheres.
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
    out
}

#[test]
fn hertz_mindlin_agrees() {
    let Some(gpu) = device("hertz_mindlin_agrees") else { return };
    let mut rng = SplitMix64::new(0x4e52_7a11);
    let mut cases: Vec<HmCase> = edge_hm();
    cases.extend((0..RANDOM_CASES).map(|_| random_hm(&mut rng)));
    let cases: Vec<HmCase> = cases.into_iter().map(HmCase::rounded).collect();
    let mut input = Vec::with_capacity(cases.len() * HM_IN);
    cases.iter().for_each(|c| c.encode(&mut input));
    let out = probe::run(&gpu, HM_PROBE, cases.len() as u32, &input, cases.len() * HM_OUT).expect("probe runs");
    let (mut worst, mut skipped) = (0.0f64, 0);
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
        assert!(e < GATE, "case {k}: errors {errs:?}\nRust {want:?}\nWGSL {:?}", &out[o..o + HM_OUT]);
    }
    println!("hertz_mindlin: {} cases, worst relative error {worst:.2e}, {skipped} near a threshold skipped", cases.len());
    assert!(skipped * 50 < cases.len(), "{skipped} of {} cases sit near a threshold", cases.len());
}

// ---------------------------------------------------------------------------------------------
// wall_contact

const WALL_PROBE: &str = r#"
fn v3(at: u32) -> vec3<f32> {
    return vec3<f32>(input[at], input[at + 1u], input[at + 2u]);
}

// input per case: kind, axis (3), radius, height, x − point (3), r; output: hit, overlap, n, point
fn probe(k: u32) {
    let b = k * 10u;
    var t: WallTouch;
    if input[b] == 0.0 {
        t = plate(v3(b + 1u), input[b + 4u], v3(b + 6u), input[b + 9u]);
    } else {
        t = cylinder(v3(b + 1u), input[b + 4u], input[b + 5u], v3(b + 6u), input[b + 9u]);
    }
    let o = k * 8u;
    output[o] = f32(t.hit);
    output[o + 1u] = t.overlap;
    output[o + 2u] = t.n.x;
    output[o + 3u] = t.n.y;
    output[o + 4u] = t.n.z;
    output[o + 5u] = t.point.x;
    output[o + 6u] = t.point.y;
    output[o + 7u] = t.point.z;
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
            wall_contact::plate(self.point, self.axis, (self.radius > 0.0).then_some(self.radius), self.x, self.r)
        }
    }

    /// Distance of the case to the edges where the answer switches, relative to r.
    fn margin(&self) -> f64 {
        let rel = self.x - self.point;
        let h = rel.dot(self.axis);
        let radial = (rel - h * self.axis).length();
        if self.cylinder {
            [h.abs(), (h - self.height).abs(), radial].into_iter().fold(f64::INFINITY, f64::min) / self.r
        } else {
            let disk = if self.radius > 0.0 { (radial - self.radius).abs() } else { f64::INFINITY };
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
    WallCase { cylinder, point: v32(point), axis: v32(axis), radius: r32(radius), height: r32(height), x: v32(x), r: r32(r) }
}

fn edge_walls() -> Vec<WallCase> {
    let plate = WallCase { cylinder: false, point: DVec3::ZERO, axis: DVec3::Z, radius: 0.0, height: 0.0, x: DVec3::new(0.3, -0.2, 0.9), r: 1.0 };
    let cyl = WallCase { cylinder: true, point: DVec3::ZERO, axis: DVec3::Z, radius: 10.0, height: 5.0, x: DVec3::new(9.5, 0.0, 1.0), r: 1.0 };
    vec![
        plate,
        WallCase { x: DVec3::new(0.0, 0.0, -1.5), ..plate },
        WallCase { radius: 0.5, x: DVec3::new(1.0, 0.0, 0.9), ..plate },
        WallCase { radius: 2.0, x: DVec3::new(1.0, 0.0, 0.9), ..plate },
        cyl,
        WallCase { x: DVec3::new(0.0, 0.0, 1.0), ..cyl },
        WallCase { x: DVec3::new(9.5, 0.0, 6.0), ..cyl },
        WallCase { x: DVec3::new(12.0, 0.0, 1.0), ..cyl },
    ]
}

#[test]
fn wall_contact_agrees() {
    let Some(gpu) = device("wall_contact_agrees") else { return };
    let mut rng = SplitMix64::new(0x3a11_c0de);
    let mut cases = edge_walls();
    cases.extend((0..RANDOM_CASES).map(|_| random_wall(&mut rng)));
    let mut input = Vec::with_capacity(cases.len() * 10);
    for c in &cases {
        input.push(c.cylinder as u32 as f32);
        push3(&mut input, c.axis);
        input.extend([c.radius as f32, c.height as f32]);
        // The WGSL function takes x − point, which the passes form from grid positions.
        push3(&mut input, c.x - c.point);
        input.push(c.r as f32);
    }
    let out = probe::run(&gpu, WALL_PROBE, cases.len() as u32, &input, cases.len() * 8).expect("probe runs");
    let (mut worst, mut skipped, mut hits) = (0.0f64, 0, 0);
    for (k, c) in cases.iter().enumerate() {
        if c.margin() < 1e-4 {
            skipped += 1;
            continue;
        }
        let o = k * 8;
        let want = c.rust();
        assert_eq!(out[o] != 0.0, want.is_some(), "case {k} {c:?}: hit differs");
        let Some(t) = want else { continue };
        hits += 1;
        let e = [
            (out[o + 1] as f64 - t.overlap).abs() / c.r,
            rel(get3(&out, o + 2), t.n, 0.0),
            rel(get3(&out, o + 5), t.point - c.point, c.r),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        worst = worst.max(e);
        assert!(e < GATE, "case {k} {c:?}: error {e:.2e}, Rust {t:?}, WGSL {:?}", &out[o..o + 8]);
    }
    println!("wall_contact: {} cases ({hits} touching), worst relative error {worst:.2e}, {skipped} near an edge skipped", cases.len());
    assert!(skipped * 50 < cases.len());
}
