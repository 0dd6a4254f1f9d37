//! Particle–wall contacts, and the per-wall sums of force and moment that rigs record.

use crate::model::hertz_mindlin::{contact_velocity, hertz_mindlin, ContactInput};
use crate::model::wall_contact::{self, WallTouch};
use crate::scene::{PairConstants, Scene, Wall, WallShape};
use glam::DVec3;
use rayon::prelude::*;

/// Where the sphere touches the wall, if it does.
pub fn touch(wall: &Wall, x: DVec3, r: f64) -> Option<WallTouch> {
    let t = match wall.shape {
        WallShape::Plate {
            point,
            normal,
            radius,
        } => wall_contact::plate(point, normal, radius, x, r),
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => wall_contact::cylinder(base, axis, radius, height, x, r),
    }?;
    (t.overlap > 0.0).then_some(t)
}

pub fn run(scene: &mut Scene, constants: &[Option<PairConstants>], n_mat: usize, dt: f64) {
    let p = &scene.particles;
    let walls = &scene.walls;
    let attractive = scene.options.attractive_normal;
    let list = &mut scene.contacts.walls;
    let (pp, ww) = (&list.particle, &list.wall);
    let peak = list
        .force_on_wall
        .par_iter_mut()
        .zip(list.moment_on_wall.par_iter_mut())
        .zip(list.torque_on_particle.par_iter_mut())
        .zip(list.tangential.par_iter_mut())
        .zip(list.max_overlap.par_iter_mut())
        .zip(list.touching.par_iter_mut())
        .enumerate()
        .with_min_len(256)
        .map(|(k, (((((f_w, m_w), t_p), xi), d_max), touching))| {
            let (i, wall) = (pp[k] as usize, &walls[ww[k] as usize]);
            let Some(t) = touch(wall, p.position[i], p.radius[i]) else {
                *f_w = DVec3::ZERO;
                *m_w = DVec3::ZERO;
                *t_p = DVec3::ZERO;
                *xi = DVec3::ZERO;
                *d_max = 0.0;
                *touching = false;
                return 0.0;
            };
            let arm = p.radius[i] - 0.5 * t.overlap;
            let c = constants[p.material[i].index() * n_mat + wall.material.index()]
                .expect("validated: every particle material has constants with every wall");
            let inp = ContactInput {
                n: t.n,
                overlap: t.overlap,
                arm_i: arm,
                arm_j: 0.0,
                v_rel: contact_velocity(
                    p.velocity[i],
                    p.angular_velocity[i],
                    arm,
                    wall.velocity,
                    DVec3::ZERO,
                    0.0,
                    t.n,
                ),
                omega_rel: p.angular_velocity[i],
                r_star: p.radius[i],
                m_star: p.mass[i],
                inertia: [p.inertia[i], f64::INFINITY],
            };
            // Walls never adhere.
            let out = hertz_mindlin(&c, &inp, *xi, *d_max, dt, attractive, 0.0);
            *f_w = out.force_on_j;
            *m_w = (p.position[i] + arm * t.n - wall.reference_point()).cross(out.force_on_j);
            *t_p = out.torque_on_i;
            *xi = out.tangential;
            *d_max = out.max_overlap;
            *touching = true;
            t.overlap / p.radius[i]
        })
        .reduce(|| 0.0, f64::max);
    scene.contacts.peak_overlap = scene.contacts.peak_overlap.max(peak);
}

/// Sums the slot forces per wall (in slot order: deterministic), then moves the walls.
pub fn sum_and_move(scene: &mut Scene, dt: f64) {
    for w in scene.walls.iter_mut() {
        w.force = DVec3::ZERO;
        w.moment = DVec3::ZERO;
    }
    let list = &scene.contacts.walls;
    for k in 0..list.len() {
        if list.touching[k] {
            let w = &mut scene.walls[list.wall[k] as usize];
            w.force += list.force_on_wall[k];
            w.moment += list.moment_on_wall[k];
        }
    }
    for w in scene.walls.iter_mut() {
        w.update_motion(dt);
        w.translate(w.velocity * dt);
    }
}
