//! Shared pieces of the model agreement tests (tests/agree_*.rs, one per model family): seeded random and edge-case inputs, rounded to f32 once, go through the Rust function
//! (in f64) and through its WGSL twin (in f32, in a tiny compute kernel, solver/src/gpu/probe.rs).
//! What differs is then only the f32 arithmetic of the shader, which the gates bound.
//!
//! Gate: relative error 2e-5 of each output vector, measured against its own size plus a small
//! floor on the scale of the case (forces on |F|, torques on arm·|F|, springs on |ξ| + |v|Δt),
//! so that an output that is nearly zero by cancellation is compared at the case's precision. A
//! case whose result jumps between branches (stick or slip, touching or not) within a 1e-4
//! change of the input is near its threshold, where f32 and f64 may legitimately decide
//! differently: such cases are counted and skipped, and must stay rare.
//!
//! The bond records below carry the inputs and results that several bond tests share; each comes
//! with the WGSL helpers that turn it into the library's structs and back.

#![allow(dead_code)] // each test file uses a part

use crate::gpu_support;
use dembpm_solver::gpu::layout::v3;
use dembpm_solver::gpu::GpuDevice;
use dembpm_solver::model::bond_frame::{
    bond_kinematics, BondConstants, BondKinematics, BondLoads, BondSprings,
};
use dembpm_solver::probe_record;
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

pub const GATE: f64 = 2e-5;
pub const RANDOM_CASES: usize = 4000;

pub fn device(test: &str) -> Option<GpuDevice> {
    gpu_support::gpu_device(test)
}

/// Rounds to f32 and back: the inputs both sides see.
pub fn r32(x: f64) -> f64 {
    x as f32 as f64
}

pub fn v32(v: DVec3) -> DVec3 {
    v.as_vec3().as_dvec3()
}

pub fn log_uniform(rng: &mut SplitMix64, lo: f64, hi: f64) -> f64 {
    (rng.range(lo.ln(), hi.ln())).exp()
}

/// |a − b| / (|b| + floor)
pub fn rel(a: DVec3, b: DVec3, floor: f64) -> f64 {
    (a - b).length() / (b.length() + floor).max(f64::MIN_POSITIVE)
}

/// The largest of a case's errors.
pub fn worst_of(errs: &[f64]) -> f64 {
    errs.iter().cloned().fold(0.0, f64::max)
}

/// Failure mode code of the device (shader::FAILURE_MODES index).
pub fn mode_code(m: dembpm_solver::scene::FailureMode) -> u32 {
    dembpm_solver::gpu::shader::FAILURE_MODES
        .iter()
        .position(|x| *x == m)
        .expect("every mode has a code") as u32
}

// ---------------------------------------------------------------------------------------------
// Bonds. Constants come from (E_b, G_b, d_b, L₀); the WGSL side rebuilds them with
// bond_constants, the twin of BondConstants::new.

#[derive(Clone, Copy, Debug)]
pub struct BondInputs {
    pub youngs: f64,
    pub shear_modulus: f64,
    pub diameter: f64,
    pub length0: f64,
}

probe_record! {
    pub struct Bond32 {
        youngs: f32,
        shear_modulus: f32,
        diameter: f32,
        length0: f32,
    }
    wgsl: "fn constants_of(b: Bond32) -> BondConstants {
    return bond_constants(b.youngs, b.shear_modulus, b.diameter, b.length0);
}"
}

impl BondInputs {
    pub fn random(rng: &mut SplitMix64) -> Self {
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

    pub fn constants(&self) -> BondConstants {
        BondConstants::new(self.youngs, self.shear_modulus, self.diameter, self.length0)
    }

    pub fn record(&self) -> Bond32 {
        Bond32 {
            youngs: self.youngs as f32,
            shear_modulus: self.shear_modulus as f32,
            diameter: self.diameter as f32,
            length0: self.length0 as f32,
        }
    }
}

/// Springs loaded to about `level` times `stress` in every mode.
pub fn random_springs(
    rng: &mut SplitMix64,
    c: &BondConstants,
    n: DVec3,
    stress: f64,
    level: f64,
) -> BondSprings {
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

probe_record! {
    pub struct Springs32 {
        shear: [f32; 3],
        torsion: [f32; 3],
        bending: [f32; 3],
    }
    wgsl: "fn springs_of(s: Springs32) -> BondSprings {
    return BondSprings(v3(s.shear), v3(s.torsion), v3(s.bending));
}
fn springs32(s: BondSprings) -> Springs32 {
    return Springs32(a3(s.shear), a3(s.torsion), a3(s.bending));
}"
}

impl From<&BondSprings> for Springs32 {
    fn from(s: &BondSprings) -> Self {
        Springs32 {
            shear: v3(s.shear),
            torsion: v3(s.torsion),
            bending: v3(s.bending),
        }
    }
}

probe_record! {
    pub struct Loads32 {
        f_n: f32,
        f_t: [f32; 3],
        m_tor: [f32; 3],
        m_bend: [f32; 3],
    }
    wgsl: "fn loads_of(l: Loads32) -> BondLoads {
    return BondLoads(l.f_n, v3(l.f_t), v3(l.m_tor), v3(l.m_bend));
}
fn loads32(l: BondLoads) -> Loads32 {
    return Loads32(l.f_n, a3(l.f_t), a3(l.m_tor), a3(l.m_bend));
}"
}

impl From<&BondLoads> for Loads32 {
    fn from(l: &BondLoads) -> Self {
        Loads32 {
            f_n: l.f_n as f32,
            f_t: v3(l.f_t),
            m_tor: v3(l.m_tor),
            m_bend: v3(l.m_bend),
        }
    }
}

/// Random relative motion of a bond of length about L₀ along `n`: velocities up to 1 m/s, spins
/// up to 1 m/s over L₀, Δt such that a step moves a small fraction of L₀.
pub struct Motion {
    pub d: DVec3,
    pub v_a: DVec3,
    pub w_a: DVec3,
    pub v_b: DVec3,
    pub w_b: DVec3,
    pub dt: f64,
}

probe_record! {
    pub struct Motion32 {
        d: [f32; 3],
        v_a: [f32; 3],
        w_a: [f32; 3],
        v_b: [f32; 3],
        w_b: [f32; 3],
        dt: f32,
    }
    wgsl: "fn kinematics_of(m: Motion32) -> BondKinematics {
    return bond_kinematics(v3(m.d), v3(m.v_a), v3(m.w_a), v3(m.v_b), v3(m.w_b), m.dt);
}"
}

impl Motion {
    pub fn random(rng: &mut SplitMix64, n: DVec3, length0: f64, strain: f64) -> Self {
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

    pub fn record(&self) -> Motion32 {
        Motion32 {
            d: v3(self.d),
            v_a: v3(self.v_a),
            w_a: v3(self.w_a),
            v_b: v3(self.v_b),
            w_b: v3(self.w_b),
            dt: self.dt as f32,
        }
    }

    pub fn kinematics(&self, dt: f64) -> BondKinematics {
        bond_kinematics(DVec3::ZERO, self.v_a, self.w_a, self.d, self.v_b, self.w_b, dt)
    }
}
