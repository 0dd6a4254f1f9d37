//! The `bonds` case: the lattice with every nearest-neighbour pair bonded, compressed slowly by a
//! plate (the peers' bonded-lattice scene), timed per bond-step.

use super::lattice::{self, SPACING};
use super::report::{machine, summary, timed_runs, Figures};
use super::BenchArgs;
use dembpm_solver::scene::{BondModel, ParticleId, Scene, WallShape};
use dembpm_solver::DVec3;

/// Bond stiffness of the peer scene: k_n = 1e4 N/m, k_t = k_n/2, for d_b = 2 mm and L₀ = 2.05 mm:
/// E_b = k_n L₀ / A, and ν_b = 0 gives G_b = E_b/2.
fn bonded_lattice(args: &BenchArgs, n: usize) -> Result<Scene, String> {
    let (mut s, m) = lattice::base_scene();
    if let Some(skin) = args.skin {
        s.options.skin = Some(skin);
    }
    s.add_wall(
        WallShape::Plate {
            point: DVec3::ZERO,
            normal: DVec3::Z,
            radius: None,
        },
        m,
    )
    .map_err(|e| e.to_string())?;
    let top = s
        .add_wall(
            WallShape::Plate {
                point: DVec3::new(0.0, 0.0, n as f64 * SPACING),
                normal: -DVec3::Z,
                radius: None,
            },
            m,
        )
        .map_err(|e| e.to_string())?;
    s.walls[top.index()].velocity = DVec3::new(0.0, 0.0, -0.01);
    let d_b = 2.0e-3;
    let area = std::f64::consts::PI * d_b * d_b / 4.0;
    let youngs = 1.0e4 * SPACING / area;
    let model = BondModel::from_numbers(
        "elastic",
        &[
            ("youngs", youngs),
            ("poisson", 0.0),
            ("tensile_strength", 1e12),
            ("shear_strength", 1e12),
        ],
    )
    .map_err(|e| e.to_string())?;
    let model = s.add_bond_model(model);
    for x in lattice::lattice_points(n) {
        s.add_sphere(x, lattice::RADIUS, m).map_err(|e| e.to_string())?;
    }
    let id = |i: usize, j: usize, k: usize| ParticleId(((k * n + j) * n + i) as u32);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                let here = id(i, j, k);
                let neighbours = [
                    (i + 1 < n, id(i + 1, j, k)),
                    (j + 1 < n, id(i, j + 1, k)),
                    (k + 1 < n, id(i, j, k + 1)),
                ];
                for (ok, other) in neighbours {
                    if ok {
                        s.add_bond(here, other, d_b, model).map_err(|e| e.to_string())?;
                    }
                }
            }
        }
    }
    Ok(s)
}

pub fn run(args: &BenchArgs, n: usize) -> Result<Figures, String> {
    let (mut backend, threads) = args.backend()?;
    let start = bonded_lattice(args, n)?;
    let (walls, last) = timed_runs(backend.as_mut(), &start, args)?;
    let (np, nb) = (last.particles.len(), last.bonds.intact_count());
    if args.result_line {
        println!(
            "RESULT {}",
            serde_json::json!({"wall_s": walls[walls.len() - 1], "ntimed": args.timed_steps(), "N": np, "bonds": nb})
        );
    }
    let (med, min, max) = summary(walls);
    Ok(Figures {
        case: "bonds".into(),
        backend: backend.name(),
        adapter: backend.adapter(),
        threads,
        particles: np,
        bonds: Some(nb),
        contacts_per_particle: Some(2.0 * last.contacts.pairs.contact_count() as f64 / np as f64),
        steps: args.timed_steps(),
        wall_s: med,
        wall_s_min: min,
        wall_s_max: max,
        particle_steps_per_s: Some(np as f64 * args.timed_steps() as f64 / med),
        bond_steps_per_s: Some(nb as f64 * args.timed_steps() as f64 / med),
        bytes_host: Some(last.host_bytes()),
        bytes_device: (backend.name() == "gpu").then(|| backend.device_bytes() as usize),
        machine: machine(),
        ..Default::default()
    })
}
