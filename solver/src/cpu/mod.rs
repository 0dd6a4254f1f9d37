//! The CPU backend: f64, parallel with rayon, deterministic for any thread count.
//!
//! Stage order of one step (the GPU backend follows the same order, physics.md §4):
//! neighbours → pair contacts → wall contacts → bonds → gather + gravity + kick + drift →
//! wall sums → servo and spring plates (Wall::update_motion) → move walls → health check.

mod bond_pass;
mod contact_pass;
mod integrate;
mod wall_pass;

use crate::error::SolverError;
use crate::health;
use crate::neighbours;
use crate::scene::Scene;

/// Advances scenes on the host. `threads = None` uses rayon's global pool.
pub struct CpuBackend {
    pool: Option<rayon::ThreadPool>,
}

impl CpuBackend {
    pub fn new(threads: Option<usize>) -> Result<Self, SolverError> {
        let pool = match threads {
            Some(t) => Some(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(t.max(1))
                    .build()
                    .map_err(|e| SolverError::Io(format!("cannot start {t} threads: {e}")))?,
            ),
            None => None,
        };
        Ok(CpuBackend { pool })
    }

    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }

    /// Runs `steps` steps of `scene`.
    pub fn advance(&self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        match &self.pool {
            Some(pool) => pool.install(|| advance(scene, steps)),
            // Inside the pool, the passes' parallel iterators start on a worker thread; called
            // from outside, every one of them would be handed to the pool and waited for.
            None => rayon::scope(|_| advance(scene, steps)),
        }
    }
}

fn advance(scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
    scene.validate()?;
    let dt = scene.dt()?;
    let constants = scene.pair_constants();
    let n_mat = scene.materials.len();
    let skin = scene.skin();
    scene.bonds.ensure_index(scene.particles.len());
    let domain = health::fixed_domain(scene);
    for _ in 0..steps {
        if neighbours::needs_rebuild(&scene.contacts, &scene.particles, &scene.walls, skin) {
            neighbours::rebuild(&mut scene.contacts, &scene.particles, &scene.walls, skin);
        }
        contact_pass::run(scene, &constants, n_mat, dt);
        wall_pass::run(scene, &constants, n_mat, dt);
        bond_pass::run(scene, dt);
        // Leap-frog: the first step kicks half a step, so velocities live at half steps.
        let kick = if scene.started { dt } else { 0.5 * dt };
        integrate::gather_kick_drift(scene, kick, dt);
        scene.started = true;
        wall_pass::sum_and_move(scene, dt);
        scene.time += dt;
        scene.steps += 1;
        if scene.steps.is_multiple_of(scene.options.health_interval.max(1)) {
            health::check(scene, &domain)?;
            scene.contacts.peak_overlap = 0.0;
        }
    }
    health::check(scene, &domain)?;
    scene.contacts.peak_overlap = 0.0;
    Ok(())
}
