//! A scene as one VTK frame: particles, bonds and walls in the solver's output format.

use dembpm_solver::output::vtk::{BondFrame, ParticleFrame, VtkSeries, Wall, WallShape as Drawn};
use dembpm_solver::output::Result;
use dembpm_solver::scene::{Scene, WallShape};
use dembpm_solver::DVec3;
use std::path::PathBuf;

/// Infinite plates are drawn as squares this much larger than the particle cloud, so that they
/// frame the particles in ParaView without dwarfing them.
const PLATE_MARGIN: f64 = 1.5;

/// Centre and radius of the particle cloud (a millimetre around the origin when it is empty).
fn cloud(scene: &Scene) -> (DVec3, f64) {
    let p = &scene.particles;
    if p.is_empty() {
        return (DVec3::ZERO, 1.0e-3);
    }
    let centre = p.position.iter().copied().sum::<DVec3>() / p.len() as f64;
    let radius = (0..p.len())
        .map(|i| (p.position[i] - centre).length() + p.radius[i])
        .fold(0.0, f64::max);
    (centre, radius)
}

fn drawn(shape: &WallShape, centre: DVec3, radius: f64) -> Drawn {
    match *shape {
        WallShape::Plate {
            point,
            normal,
            radius: Some(r),
        } => Drawn::Disk {
            center: point,
            normal,
            radius: r,
        },
        WallShape::Plate {
            point,
            normal,
            radius: None,
        } => Drawn::Square {
            center: centre - normal * normal.dot(centre - point),
            normal,
            half_size: PLATE_MARGIN * radius,
        },
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => Drawn::Cylinder {
            base,
            axis,
            radius,
            height,
        },
    }
}

/// Writes the scene as the next frame of `series`; returns the files written.
pub fn write(series: &mut VtkSeries, scene: &Scene) -> Result<Vec<PathBuf>> {
    let p = &scene.particles;
    let materials: Vec<u32> = p.material.iter().map(|m| m.0).collect();
    let particles = ParticleFrame {
        positions: &p.position,
        radii: &p.radius,
        velocities: &p.velocity,
        angular_velocities: &p.angular_velocity,
        materials: &materials,
        ..Default::default()
    };
    let b = &scene.bonds;
    let pairs: Vec<(u32, u32)> = b.a.iter().copied().zip(b.b.iter().copied()).collect();
    let models: Vec<u32> = b.model.iter().map(|m| m.0).collect();
    let forces: Vec<f64> = b.force_on_a.iter().map(|f| f.length()).collect();
    let bonds = BondFrame {
        positions: &p.position,
        pairs: &pairs,
        intact: &b.intact,
        model: &models,
        force: &forces,
        ..Default::default()
    };
    let (centre, radius) = cloud(scene);
    let walls: Vec<Wall> = scene
        .walls
        .iter()
        .enumerate()
        .map(|(k, w)| Wall {
            id: k as u32,
            shape: drawn(&w.shape, centre, radius),
        })
        .collect();
    series.write_frame(scene.time, &particles, (!b.is_empty()).then_some(&bonds), &walls)
}
