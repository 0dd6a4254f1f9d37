//! Particle state as column arrays (structure of arrays): each step streams through a few columns,
//! and the GPU backend mirrors the same columns as buffers.

use super::ids::MaterialId;
use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, Default, Serialize, Deserialize)]
pub struct Particles {
    /// Centre position x [m].
    pub position: Vec<DVec3>,
    /// Velocity v [m/s] (at the half step under leap-frog).
    pub velocity: Vec<DVec3>,
    /// Angular velocity ω [rad/s].
    pub angular_velocity: Vec<DVec3>,
    pub radius: Vec<f64>,
    /// m = ρ (4/3) π r³
    pub mass: Vec<f64>,
    /// I = (2/5) m r²
    pub inertia: Vec<f64>,
    pub material: Vec<MaterialId>,
    /// Fixed particles keep their velocity (usually zero): boundary conditions in tests and rigs.
    pub fixed: Vec<bool>,
    /// A constant force added every step [N].
    pub external_force: Vec<DVec3>,
    /// Total force of the last step [N].
    pub force: Vec<DVec3>,
    /// Total torque of the last step [N·m].
    pub torque: Vec<DVec3>,
}

impl Particles {
    pub fn len(&self) -> usize {
        self.position.len()
    }

    pub fn is_empty(&self) -> bool {
        self.position.is_empty()
    }

    /// The smallest radius; infinite without particles.
    pub fn min_radius(&self) -> f64 {
        self.radius.iter().cloned().fold(f64::INFINITY, f64::min)
    }

    /// Appends a sphere; mass and inertia follow from the density.
    pub fn push(&mut self, position: DVec3, radius: f64, density: f64, material: MaterialId) -> usize {
        let mass = density * 4.0 / 3.0 * std::f64::consts::PI * radius.powi(3);
        self.position.push(position);
        self.velocity.push(DVec3::ZERO);
        self.angular_velocity.push(DVec3::ZERO);
        self.radius.push(radius);
        self.mass.push(mass);
        self.inertia.push(0.4 * mass * radius * radius);
        self.material.push(material);
        self.fixed.push(false);
        self.external_force.push(DVec3::ZERO);
        self.force.push(DVec3::ZERO);
        self.torque.push(DVec3::ZERO);
        self.position.len() - 1
    }

    /// Total kinetic energy, translational plus rotational [J].
    pub fn kinetic_energy(&self) -> f64 {
        self.kinetic_energy_at(|i| (self.velocity[i], self.angular_velocity[i]))
    }

    /// The kinetic energy these particles would have at the velocities and angular velocities
    /// `at(i)` (a device's, not yet read back into the columns), summed in the same order [J].
    pub fn kinetic_energy_at(&self, at: impl Fn(usize) -> (DVec3, DVec3)) -> f64 {
        (0..self.len())
            .map(|i| {
                let (v, w) = at(i);
                0.5 * self.mass[i] * v.length_squared() + 0.5 * self.inertia[i] * w.length_squared()
            })
            .sum()
    }

    /// Σ m v
    pub fn linear_momentum(&self) -> DVec3 {
        (0..self.len()).map(|i| self.mass[i] * self.velocity[i]).sum()
    }

    /// Σ (x × m v + I ω) about the origin.
    pub fn angular_momentum(&self) -> DVec3 {
        (0..self.len())
            .map(|i| {
                self.position[i].cross(self.mass[i] * self.velocity[i])
                    + self.inertia[i] * self.angular_velocity[i]
            })
            .sum()
    }
}
