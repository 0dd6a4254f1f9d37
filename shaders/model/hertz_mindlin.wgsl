// Twin of solver/src/model/hertz_mindlin.rs (physics.md §2), in f32. Same structs, fields and
// steps; `attractive` is a u32 (0 = the total normal force may not pull), `adhesion` the pair's F_ad
// (0: none), `max_overlap` the contact's δ_max of the last step (Thornton's yield limit).

struct PairConstants {
    e_star: f32,
    g_star: f32,
    beta: f32,
    mu_s: f32,
    mu_r: f32,
    tangential_ratio: f32,
    yield_pressure: f32,
    yield_ratio: f32,
}

struct ContactInput {
    n: vec3<f32>,
    overlap: f32,
    arm_i: f32,
    arm_j: f32,
    v_rel: vec3<f32>,
    omega_rel: vec3<f32>,
    r_star: f32,
    m_star: f32,
    // I_i, I_j; a wall passes F32_MAX for its infinite inertia (WGSL has no infinity literal)
    inertia: vec2<f32>,
}

struct ContactOutput {
    force_on_j: vec3<f32>,
    torque_on_i: vec3<f32>,
    torque_on_j: vec3<f32>,
    tangential: vec3<f32>,
    max_overlap: f32,
}

struct NormalSpring {
    force: f32,
    radius: f32,
    max_overlap: f32,
}

fn hertz_spring(e_star: f32, r_star: f32, delta: f32, max_overlap: f32) -> NormalSpring {
    let a = sqrt(r_star * delta);
    return NormalSpring(2.0 / 3.0 * (2.0 * e_star * a) * delta, a, max_overlap);
}

// Hertz's spring, or Thornton's elastic–perfectly-plastic one where the pair can yield.
fn normal_spring(c: PairConstants, r_star: f32, delta: f32, max_overlap: f32) -> NormalSpring {
    if c.yield_pressure <= 0.0 {
        return hertz_spring(c.e_star, r_star, delta, 0.0);
    }
    let d_max = max(max_overlap, delta);
    let d_y = c.yield_ratio * r_star;
    if d_max <= d_y {
        return hertz_spring(c.e_star, r_star, delta, d_max);
    }
    let p_y = c.yield_pressure;
    let f_y = 2.0 / 3.0 * (2.0 * c.e_star * sqrt(r_star * d_y)) * d_y;
    let f_max = f_y + PI * p_y * r_star * (d_max - d_y);
    let a_p = sqrt((2.0 * f_max + f_y) / (2.0 * PI * p_y));
    let r_p = 4.0 * c.e_star * a_p * a_p * a_p / (3.0 * f_max);
    // The unloading curve's own overlap δ − δ_p: at δ_max it gives back F_max.
    let d_e = delta - d_max + 3.0 * f_max / (4.0 * c.e_star * a_p);
    if d_e <= 0.0 {
        return NormalSpring(0.0, 0.0, d_max);
    }
    let a = sqrt(r_p * d_e);
    return NormalSpring(2.0 / 3.0 * (2.0 * c.e_star * a) * d_e, a, d_max);
}

fn contact_velocity(v_i: vec3<f32>, w_i: vec3<f32>, arm_i: f32, v_j: vec3<f32>, w_j: vec3<f32>, arm_j: f32, n: vec3<f32>) -> vec3<f32> {
    return (v_j + cross(w_j, -arm_j * n)) - (v_i + cross(w_i, arm_i * n));
}

fn hertz_mindlin(c: PairConstants, inp: ContactInput, xi: vec3<f32>, max_overlap: f32, dt: f32, attractive: u32, adhesion: f32) -> ContactOutput {
    let n = inp.n;
    let spring = normal_spring(c, inp.r_star, inp.overlap, max_overlap);
    let a = spring.radius;
    let s_n = 2.0 * c.e_star * a;
    let s_t = 8.0 * c.g_star * a;

    // The spring plus damping; γ_t = γ_n √(S_t/S_n).
    let f_el = spring.force;
    let v_n = dot(inp.v_rel, n);
    let gamma_n = DAMPING_PREFACTOR * (-c.beta) * sqrt(s_n * inp.m_star);
    let gamma_t = gamma_n * c.tangential_ratio;
    var f_n = f_el - gamma_n * v_n;
    if attractive == 0u {
        f_n = max(f_n, 0.0);
    }
    // The load of the friction limits: the contact force plus the adhesion pressing it on.
    let load = max(f_n + adhesion, 0.0);

    // Rotate the spring into the current tangent plane keeping its length, then add this step.
    let v_t = inp.v_rel - v_n * n;
    let xi_len2 = dot(xi, xi);
    var xi_t = xi - dot(xi, n) * n;
    let proj_len2 = dot(xi_t, xi_t);
    if proj_len2 > 0.0 {
        xi_t *= sqrt(xi_len2 / proj_len2);
    }
    xi_t += v_t * dt;
    var f_t = -s_t * xi_t - gamma_t * v_t;
    // Coulomb limit on the total trial force against the compressive load.
    let limit = c.mu_s * load;
    let f_t_len2 = dot(f_t, f_t);
    if f_t_len2 > limit * limit {
        if f_t_len2 > 0.0 {
            f_t *= limit / sqrt(f_t_len2);
        } else {
            f_t = vec3<f32>(0.0);
        }
        if s_t > 0.0 {
            xi_t = -f_t / s_t;
        } else {
            xi_t = vec3<f32>(0.0);
        }
    }

    var out: ContactOutput;
    out.force_on_j = (f_n - adhesion) * n + f_t;
    out.torque_on_i = cross(inp.arm_i * n, -f_t);
    out.torque_on_j = cross(-inp.arm_j * n, f_t);

    // Rolling resistance, capped so it stops (never reverses) the rolling within this step.
    if c.mu_r > 0.0 {
        let w = inp.omega_rel - dot(inp.omega_rel, n) * n;
        let w_len = length(w);
        if w_len > 0.0 {
            var m = c.mu_r * inp.r_star * (f_el + adhesion);
            let inv_inertia = 1.0 / inp.inertia.x + 1.0 / inp.inertia.y;
            if inv_inertia > 0.0 {
                m = min(m, w_len / (dt * inv_inertia));
            }
            let m_r = -m * w / w_len;
            out.torque_on_i += m_r;
            out.torque_on_j -= m_r;
        }
    }
    out.tangential = xi_t;
    out.max_overlap = spring.max_overlap;
    return out;
}
