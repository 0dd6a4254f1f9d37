//! The `contacts` case: a settled box of Hertz–Mindlin spheres, timed per particle-step.

use super::lattice::{self, SplitMix};
use super::report::{machine, summary, timed_runs, Figures};
use super::BenchArgs;
use dembpm_solver::backend::Backend;
use dembpm_solver::scene::Scene;
use dembpm_solver::DVec3;

/// Steps to settle the lattice when no packing is given. Local damping speeds the settling up;
/// it is switched off again before timing.
const SETTLE_STEPS: u64 = 15_000;

fn settled_scene(args: &BenchArgs, n: usize, backend: &mut dyn Backend) -> Result<Scene, String> {
    let (mut s, m) = lattice::base_scene();
    if let Some(skin) = args.skin {
        s.options.skin = Some(skin);
    }
    lattice::add_box(&mut s, m, n);
    match args.start.as_deref().filter(|p| !p.is_empty()) {
        Some(path) => {
            for (x, r) in lattice::read_packing(std::path::Path::new(path))? {
                s.add_sphere(x, r, m).map_err(|e| e.to_string())?;
            }
        }
        None => {
            let mut rng = SplitMix(12345);
            for x in lattice::lattice_points(n) {
                let i = s.add_sphere(x, lattice::RADIUS, m).map_err(|e| e.to_string())?;
                let mut u = || 0.2 * rng.next_f64() - 0.1;
                s.particles.velocity[i.index()] = DVec3::new(u(), u(), u());
            }
            s.options.local_damping = 0.3;
            backend.advance(&mut s, SETTLE_STEPS).map_err(|e| e.to_string())?;
            s.options.local_damping = 0.0;
            for v in s
                .particles
                .velocity
                .iter_mut()
                .chain(s.particles.angular_velocity.iter_mut())
            {
                *v = DVec3::ZERO;
            }
            // Start the timed runs like the peers: from rest, without tangential history.
            s.contacts.valid = false;
            s.contacts.pairs = Default::default();
            s.started = false;
        }
    }
    Ok(s)
}

pub fn run(args: &BenchArgs, n: usize) -> Result<Figures, String> {
    let (mut backend, threads) = args.backend()?;
    let settled = settled_scene(args, n, backend.as_mut())?;
    let (walls, last) = timed_runs(backend.as_mut(), &settled, args)?;
    let np = last.particles.len();
    let contacts = last.contacts.pairs.contact_count();
    if args.result_line {
        println!(
            "RESULT {}",
            serde_json::json!({"wall_s": walls[walls.len() - 1], "ntimed": args.timed_steps(), "N": np, "pp_end": contacts})
        );
    }
    let (med, min, max) = summary(walls);
    Ok(Figures {
        case: "contacts".into(),
        backend: backend.name(),
        adapter: backend.adapter(),
        threads,
        particles: np,
        contacts_per_particle: Some(2.0 * contacts as f64 / np as f64),
        steps: args.timed_steps(),
        wall_s: med,
        wall_s_min: min,
        wall_s_max: max,
        particle_steps_per_s: Some(np as f64 * args.timed_steps() as f64 / med),
        bytes_host: Some(last.host_bytes()),
        bytes_device: (backend.name() == "gpu").then(|| backend.device_bytes() as usize),
        machine: machine(),
        ..Default::default()
    })
}
