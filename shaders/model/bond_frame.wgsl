// Twin of solver/src/model/bond_frame.rs (physics.md §3), in f32. Bond from a to b, axis from a to
// b, relative motion b minus a, loads acting on b. Rust's Option<Failure> is `failed` (0 = none)
// with `mode` and `ratio`. bond_kinematics takes the separation d = x_b − x_a, which the pass
// forms from grid positions, instead of the two positions. BondForces carries one field more than
// Rust's, `moment` (m_tor + m_bend, the part of the torques that is not the couple): the device
// stores the force and that moment, not both torques, and forms the couple again in the gather.

struct BondSection {
    diameter: f32,
    area: f32,
    inertia: f32,
    polar: f32,
}

fn bond_section(diameter: f32) -> BondSection {
    let d2 = diameter * diameter;
    let inertia = PI * d2 * d2 / 64.0;
    return BondSection(diameter, PI * d2 / 4.0, inertia, 2.0 * inertia);
}

struct BondConstants {
    section: BondSection,
    length0: f32,
    youngs: f32,
    shear_modulus: f32,
    k_n: f32,
    k_t: f32,
    k_tor: f32,
    k_bend: f32,
}

fn bond_constants(youngs: f32, shear_modulus: f32, diameter: f32, length0: f32) -> BondConstants {
    let s = bond_section(diameter);
    return BondConstants(
        s,
        length0,
        youngs,
        shear_modulus,
        youngs * s.area / length0,
        shear_modulus * s.area / length0,
        shear_modulus * s.polar / length0,
        youngs * s.inertia / length0,
    );
}

struct BondKinematics {
    n: vec3<f32>,
    length: f32,
    n_mid: vec3<f32>,
    v_rel: vec3<f32>,
    w_rel: vec3<f32>,
}

fn bond_kinematics(d: vec3<f32>, v_a: vec3<f32>, w_a: vec3<f32>, v_b: vec3<f32>, w_b: vec3<f32>, dt: f32) -> BondKinematics {
    let len = length(d);
    let d_mid = d - 0.5 * dt * (v_b - v_a);
    let length_mid = length(d_mid);
    let n_mid = d_mid / length_mid;
    var k: BondKinematics;
    k.n = d / len;
    k.length = len;
    k.n_mid = n_mid;
    k.v_rel = (v_b - v_a) - (0.5 * length_mid) * cross(w_a + w_b, n_mid);
    k.w_rel = w_b - w_a;
    return k;
}

fn perpendicular(u: vec3<f32>) -> vec3<f32> {
    let a = abs(u);
    var e = vec3<f32>(0.0, 0.0, 1.0);
    if a.x <= a.y && a.x <= a.z {
        e = vec3<f32>(1.0, 0.0, 0.0);
    } else if a.y <= a.z {
        e = vec3<f32>(0.0, 1.0, 0.0);
    }
    return normalize(cross(u, e));
}

// `from` and `to` of the Rust function are `src` and `dst` here (`from` is reserved in WGSL).
fn rotate_onto(v: vec3<f32>, src: vec3<f32>, dst: vec3<f32>) -> vec3<f32> {
    let c = dot(src, dst);
    let w = cross(src, dst);
    if 1.0 + c > ANTIPARALLEL {
        return v * c + cross(w, v) + w * (dot(w, v) / (1.0 + c));
    }
    let k = perpendicular(src);
    return 2.0 * dot(k, v) * k - v;
}

struct BondSprings {
    shear: vec3<f32>,
    torsion: vec3<f32>,
    bending: vec3<f32>,
}

fn update_springs(old: BondSprings, axis_old: vec3<f32>, kin: BondKinematics, c: BondConstants, dt: f32) -> BondSprings {
    let n = kin.n;
    let h = kin.n_mid;
    let v_t = kin.v_rel - dot(kin.v_rel, h) * h;
    let w_n = dot(kin.w_rel, h) * h;
    let w_t = kin.w_rel - w_n;
    let d_xi = rotate_onto(-v_t * dt, h, n);
    let d_m = rotate_onto(-c.k_tor * dt * w_n - c.k_bend * dt * w_t, h, n);
    let xi = rotate_onto(old.shear, axis_old, n) + d_xi;
    let m = rotate_onto(old.torsion + old.bending, axis_old, n) + d_m;
    let m_tor = dot(m, n) * n;
    return BondSprings(xi - dot(xi, n) * n, m_tor, m - m_tor);
}

struct Trial {
    strain: f32,
    plastic_strain: f32,
    springs: BondSprings,
}

struct BondLoads {
    f_n: f32,
    f_t: vec3<f32>,
    m_tor: vec3<f32>,
    m_bend: vec3<f32>,
}

fn loads_elastic(strain: f32, plastic_strain: f32, springs: BondSprings, c: BondConstants) -> BondLoads {
    return BondLoads(c.youngs * c.section.area * (strain - plastic_strain), c.k_t * springs.shear, springs.torsion, springs.bending);
}

fn loads_add(a: BondLoads, b: BondLoads) -> BondLoads {
    return BondLoads(a.f_n + b.f_n, a.f_t + b.f_t, a.m_tor + b.m_tor, a.m_bend + b.m_bend);
}

struct Failure {
    failed: u32,
    mode: u32,
    ratio: f32,
}

fn no_failure() -> Failure {
    return Failure(0u, 0u, 0.0);
}

struct LawResult {
    loads: BondLoads,
    shear: vec3<f32>,
    plastic_strain: f32,
    failure: Failure,
    cracks: u32,
    released: f32,
}

fn law_intact(strain: f32, plastic_strain: f32, springs: BondSprings, c: BondConstants) -> LawResult {
    return LawResult(loads_elastic(strain, plastic_strain, springs, c), springs.shear, plastic_strain, no_failure(), 0u, 0.0);
}

fn law_failed(failure: Failure, plastic_strain: f32, springs: BondSprings) -> LawResult {
    let zero = BondLoads(0.0, vec3<f32>(0.0), vec3<f32>(0.0), vec3<f32>(0.0));
    return LawResult(zero, springs.shear, plastic_strain, failure, 0u, 0.0);
}

struct BondForces {
    force_on_a: vec3<f32>,
    torque_on_a: vec3<f32>,
    torque_on_b: vec3<f32>,
    moment: vec3<f32>,
}

fn assemble(loads: BondLoads, n: vec3<f32>, length: f32) -> BondForces {
    let force_on_a = loads.f_n * n - loads.f_t;
    let couple = (0.5 * length) * cross(n, force_on_a);
    let moment = loads.m_tor + loads.m_bend;
    return BondForces(force_on_a, couple - moment, couple + moment, moment);
}
