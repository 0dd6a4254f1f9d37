//! Scene-wide switches and numerical settings.

use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Options {
    pub gravity: DVec3,
    /// Time step Δt [s]; `None` until set (the advisor proposes one).
    pub dt: Option<f64>,
    /// Cundall local damping coefficient α (0 = off, physics.md §4).
    pub local_damping: f64,
    /// Verlet skin s [m]; `None` = 10 % of the smallest particle diameter.
    pub skin: Option<f64>,
    /// Whether particles joined by an intact bond also feel the Hertz contact (MUSEN: yes).
    pub bonded_contact: bool,
    /// Whether the total normal force may become attractive (damping pulling the pair together
    /// while it separates). Off by default: a contact can only push (physics.md §2).
    pub attractive_normal: bool,
    /// Constant attraction F_ad [N] of touching primaries whose bond broke (the `adhesion`
    /// effect, model/hertz_mindlin.rs); 0 = off.
    pub adhesion_force: f64,
    /// Seed of the scene's counter-based random numbers.
    pub seed: u64,
    /// Health checks run every this many steps.
    pub health_interval: u64,
    /// Axis-aligned box a particle must stay in; `None` = derived from the initial scene.
    pub domain: Option<(DVec3, DVec3)>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            gravity: DVec3::ZERO,
            dt: None,
            local_damping: 0.0,
            skin: None,
            bonded_contact: true,
            attractive_normal: false,
            adhesion_force: 0.0,
            seed: 0,
            health_interval: 50,
            domain: None,
        }
    }
}
