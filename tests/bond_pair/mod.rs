//! A two-particle bonded set-up shared by the bond verification tests (validation.md "Bonds").
//!
//! Physical particle `p` sits at the origin of a frame, particle `q` at distance L₀ along the
//! frame's x axis. A frame may rotate the whole set-up and may add q before p, so that the solver's
//! bond runs from q to p: loads on p and q must not depend on either choice.

#![allow(dead_code)]

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::{BondLaw, BondModel, ElasticLimits, Interaction, Material, Scene};
use glam::{DQuat, DVec3};
use std::f64::consts::PI;

/// The example of validation.md: E = 1 GPa, ν = 0.3, d_b = 2 mm, L = 2 mm.
pub const E_B: f64 = 1e9;
pub const NU_B: f64 = 0.3;
pub const D_B: f64 = 2e-3;
pub const L0: f64 = 2e-3;
/// Spheres of 0.5 mm radius 2 mm apart: a 1 mm gap, so Hertz contact cannot interfere.
pub const RADIUS: f64 = 0.5e-3;
pub const DENSITY: f64 = 2500.0;

/// The closed forms of physics.md §3, computed here independently of the solver.
pub struct Closed {
    pub area: f64,
    pub inertia: f64,
    pub polar: f64,
    pub g: f64,
    pub k_n: f64,
    pub k_t: f64,
    pub k_bend: f64,
    pub k_tor: f64,
}

pub fn closed() -> Closed {
    let area = PI * D_B * D_B / 4.0;
    let inertia = PI * D_B.powi(4) / 64.0;
    let polar = 2.0 * inertia;
    let g = E_B / (2.0 * (1.0 + NU_B));
    Closed {
        area,
        inertia,
        polar,
        g,
        k_n: E_B * area / L0,
        k_t: g * area / L0,
        k_bend: E_B * inertia / L0,
        k_tor: g * polar / L0,
    }
}

/// How the set-up is placed: a rigid rotation, a shift, and the order the particles are added in.
#[derive(Copy, Clone, Debug)]
pub struct Frame {
    pub rotation: DQuat,
    pub origin: DVec3,
    pub swap: bool,
}

impl Frame {
    pub const PLAIN: Frame = Frame {
        rotation: DQuat::IDENTITY,
        origin: DVec3::ZERO,
        swap: false,
    };

    /// The plain frame, a rotated and shifted one, and both with the particles swapped.
    pub fn all() -> [Frame; 4] {
        let rotated = Frame {
            rotation: DQuat::from_axis_angle(DVec3::new(1.0, -2.0, 0.5).normalize(), 1.1),
            origin: DVec3::new(3e-3, -1e-3, 2e-3),
            swap: false,
        };
        [
            Frame::PLAIN,
            rotated,
            Frame {
                swap: true,
                ..Frame::PLAIN
            },
            Frame {
                swap: true,
                ..rotated
            },
        ]
    }

    /// A direction of the set-up's own axes in the scene.
    pub fn dir(&self, v: DVec3) -> DVec3 {
        self.rotation * v
    }
}

pub struct Pair {
    pub scene: Scene,
    /// Particle indices of p and q in the scene.
    pub p: usize,
    pub q: usize,
    pub frame: Frame,
}

pub fn pair(law: BondLaw, damping: f64, frame: Frame, dt: f64) -> Pair {
    let mut scene = Scene::new();
    let m = scene.add_material(Material::new("grain", DENSITY, E_B, NU_B).unwrap());
    scene
        .set_interaction(m, m, Interaction::new(0.5, 0.5, 0.0).unwrap())
        .unwrap();
    let x_p = frame.origin;
    let x_q = frame.origin + frame.dir(DVec3::new(L0, 0.0, 0.0));
    let (first, second) = if frame.swap { (x_q, x_p) } else { (x_p, x_q) };
    let i0 = scene.add_sphere(first, RADIUS, m).unwrap();
    let i1 = scene.add_sphere(second, RADIUS, m).unwrap();
    let model = scene.add_bond_model(BondModel {
        youngs: E_B,
        poisson: NU_B,
        law,
        damping,
    });
    scene.add_bond(i0, i1, D_B, model).unwrap();
    scene.options.dt = Some(dt);
    scene.options.bonded_contact = false;
    let (p, q) = if frame.swap { (1, 0) } else { (0, 1) };
    Pair { scene, p, q, frame }
}

impl Pair {
    /// Fixes particle `i` with a prescribed velocity and angular velocity, given in the set-up's axes.
    pub fn prescribe(&mut self, i: usize, v: DVec3, w: DVec3) {
        let s = &mut self.scene.particles;
        s.fixed[i] = true;
        s.velocity[i] = self.frame.dir(v);
        s.angular_velocity[i] = self.frame.dir(w);
    }

    pub fn advance(&mut self, steps: u64) {
        CpuBackend::new(None)
            .unwrap()
            .advance(&mut self.scene, steps)
            .unwrap();
    }

    /// Total force and torque on particle `i` in the last step, in the set-up's axes.
    pub fn load_on(&self, i: usize) -> (DVec3, DVec3) {
        let back = self.frame.rotation.inverse();
        (
            back * self.scene.particles.force[i],
            back * self.scene.particles.torque[i],
        )
    }

    /// Position of particle `i` in the set-up's axes, relative to the frame origin.
    pub fn position(&self, i: usize) -> DVec3 {
        self.frame.rotation.inverse() * (self.scene.particles.position[i] - self.frame.origin)
    }
}

/// |a − b| ≤ tol·scale, with a message naming the quantity.
pub fn assert_close(what: &str, a: DVec3, b: DVec3, tol: f64, scale: f64) {
    let err = (a - b).length();
    assert!(
        err <= tol * scale,
        "{what}: got {a:?}, expected {b:?} (error {err:.3e}, allowed {:.3e})",
        tol * scale
    );
}

/// Relative error |a − b|/|b|.
pub fn rel(a: f64, b: f64) -> f64 {
    ((a - b) / b).abs()
}

/// A bond law whose strengths no test reaches.
pub const UNBREAKABLE: BondLaw = BondLaw::Elastic(ElasticLimits {
    tensile_strength: 1e30,
    shear_strength: 1e30,
});
