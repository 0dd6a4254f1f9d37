//! Blow-up checks (DEVELOPERS.md "Standards"): NaN, runaway speeds and particles leaving the domain
//! stop the run with an error that names the likely cause, never a panic.

use crate::error::SolverError;
use crate::model::timestep;
use crate::scene::{Scene, WallShape};
use glam::DVec3;
use rayon::prelude::*;

/// The box particles must stay in: the user's, or the initial bounding box of particles and
/// finite walls grown by its own size on every side (a particle that far out has escaped).
pub fn domain(scene: &Scene) -> (DVec3, DVec3) {
    if let Some(d) = scene.options.domain {
        return d;
    }
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    let p = &scene.particles;
    for i in 0..p.len() {
        lo = lo.min(p.position[i] - DVec3::splat(p.radius[i]));
        hi = hi.max(p.position[i] + DVec3::splat(p.radius[i]));
    }
    for w in &scene.walls {
        let pts = match w.shape {
            WallShape::Plate { point, .. } => vec![point],
            WallShape::Cylinder {
                base,
                axis,
                radius,
                height,
            } => {
                vec![
                    base - DVec3::splat(radius),
                    base + axis * height + DVec3::splat(radius),
                ]
            }
        };
        for q in pts {
            lo = lo.min(q);
            hi = hi.max(q);
        }
    }
    if !lo.is_finite() {
        return (DVec3::splat(-1.0), DVec3::splat(1.0));
    }
    let r_max = p.radius.iter().cloned().fold(0.0, f64::max);
    let grow = (hi - lo).max_element().max(20.0 * r_max);
    (lo - DVec3::splat(grow), hi + DVec3::splat(grow))
}

/// The domain of [`domain`], fixed on first use: kept in the scene (until particles or walls are added) so that it stays
/// the box of the initial scene over many `advance` calls (a rig samples every few hundred steps;
/// a box recomputed each time would follow an escaping particle).
pub fn fixed_domain(scene: &mut Scene) -> (DVec3, DVec3) {
    if let Some(d) = scene.options.domain.or(scene.derived_domain) {
        return d;
    }
    let d = domain(scene);
    scene.derived_domain = Some(d);
    d
}

/// What went wrong with one particle.
fn trouble(scene: &Scene, i: usize, domain: &(DVec3, DVec3)) -> Option<String> {
    let p = &scene.particles;
    let (x, v) = (p.position[i], p.velocity[i]);
    if !x.is_finite() || !v.is_finite() || !p.angular_velocity[i].is_finite() {
        return Some(format!(
            "particle {i} has a non-finite position or velocity (NaN)"
        ));
    }
    let m = &scene.materials[p.material[i].index()];
    // A grain faster than a tenth of its material's elastic wave speed √(E/ρ) implies strains far
    // beyond what the contact law describes: energy is being created, not transferred.
    let v_limit = 0.1 * (m.youngs / m.density).sqrt();
    if v.length() > v_limit {
        return Some(format!(
            "runaway kinetic energy: particle {i} moves at {:.3e} m/s, above 10 % of the elastic wave speed of `{}` ({v_limit:.3e} m/s)",
            v.length(),
            m.name
        ));
    }
    if x.cmplt(domain.0).any() || x.cmpgt(domain.1).any() {
        return Some(format!(
            "particle {i} left the domain at ({:.4e}, {:.4e}, {:.4e}) m",
            x.x, x.y, x.z
        ));
    }
    None
}

/// Largest overlap over contact pairs, as a fraction of the smaller radius.
pub fn max_overlap_ratio(scene: &Scene) -> f64 {
    let p = &scene.particles;
    let list = &scene.contacts.pairs;
    (0..list.len())
        .into_par_iter()
        .map(|k| {
            let (i, j) = (list.i[k] as usize, list.j[k] as usize);
            let d = (p.position[j] - p.position[i]).length();
            (p.radius[i] + p.radius[j] - d).max(0.0) / p.radius[i].min(p.radius[j])
        })
        .reduce(|| 0.0, f64::max)
}

/// A wall whose state is no longer finite (a NaN velocity, or a servo fed a NaN force).
fn wall_trouble(scene: &Scene) -> Option<String> {
    let k = scene
        .walls
        .iter()
        .position(|w| !(w.displacement.is_finite() && w.velocity.is_finite() && w.force.is_finite()))?;
    Some(format!(
        "wall {k} has a non-finite position, velocity or force (NaN)"
    ))
}

/// A particle whose centre lies more than its radius behind a plate (inside the disk of a bounded
/// one), and the plate: a plate only pushes from its front, so a particle there was pushed through
/// it, by a wall driven into the particles faster than the contacts can push them aside.
fn pushed_through(scene: &Scene) -> Option<(usize, usize)> {
    let p = &scene.particles;
    (0..p.len()).find_map(|i| {
        let k = scene.walls.iter().position(|w| match w.shape {
            WallShape::Plate {
                point,
                normal,
                radius,
            } => {
                let d = p.position[i] - point;
                let depth = d.dot(normal);
                let lateral = (d - depth * normal).length();
                depth < -p.radius[i] && radius.is_none_or(|r| lateral <= r)
            }
            WallShape::Cylinder { .. } => false,
        })?;
        Some((i, k))
    })
}

/// The fastest wall's speed and its travel per step as a fraction of the smallest radius.
fn fastest_wall(scene: &Scene, dt: f64) -> (f64, f64) {
    let v = scene
        .walls
        .iter()
        .map(|w| w.velocity.length())
        .fold(0.0, f64::max);
    (v, v * dt / scene.particles.min_radius())
}

pub fn check(scene: &Scene, domain: &(DVec3, DVec3)) -> Result<(), SolverError> {
    let what = match wall_trouble(scene) {
        Some(what) => what,
        None => {
            let bad = (0..scene.particles.len())
                .into_par_iter()
                .find_first(|&i| trouble(scene, i, domain).is_some());
            let Some(i) = bad else { return Ok(()) };
            trouble(scene, i, domain).unwrap_or_default()
        }
    };
    let advice = timestep::advise(scene);
    let dt = scene.options.dt.unwrap_or(f64::NAN);
    // The overlap that launched the particles is usually gone by now: take the largest one the
    // contact passes saw since the last check as well.
    let overlap = max_overlap_ratio(scene).max(scene.contacts.peak_overlap);
    // With non-finite velocities the advisor's Hertz estimate collapses to zero and would blame
    // any time step: only a positive critical step says something about dt.
    let cause = if advice.critical > 0.0 && dt > 0.2 * advice.critical {
        format!(
            "time step too large: dt = {dt:.3e} s is {:.2} of the critical {:.3e} s ({}-limited); use at most 0.1-0.2 of it",
            dt / advice.critical,
            advice.critical,
            advice.limiting
        )
    } else if let Some((i, k)) = pushed_through(scene) {
        let (v, per_step) = fastest_wall(scene, dt);
        format!(
            "wall motion: particle {i} was pushed through plate {k}; the fastest wall moves at {v:.3e} m/s, {:.2} % of the smallest radius per step (check the wall speeds and servo forces)",
            100.0 * per_step
        )
    } else if overlap > 0.05 {
        format!(
            "large overlap: {:.1} % of a particle radius in a contact (check the initial positions and the wall motion)",
            100.0 * overlap
        )
    } else {
        format!(
            "unknown: dt = {dt:.3e} s is {:.2} of the critical step and the largest overlap is {:.2} % of a radius; check forces and wall motion",
            dt / advice.critical,
            100.0 * overlap
        )
    };
    Err(SolverError::BlowUp {
        step: scene.steps,
        time: scene.time,
        what,
        cause,
    })
}
