//! Particle–particle contact forces, one slot of the pair list at a time (physics.md §2).

use crate::model::hertz_mindlin::{contact_velocity, hertz_mindlin, ContactInput};
use crate::scene::{PairConstants, Scene};
use glam::DVec3;
use rayon::prelude::*;

pub fn run(scene: &mut Scene, constants: &[Option<PairConstants>], n_mat: usize, dt: f64) {
    let p = &scene.particles;
    let bonds = &scene.bonds;
    let skip_bonded = !scene.options.bonded_contact && !bonds.is_empty();
    let attractive = scene.options.attractive_normal;
    let list = &mut scene.contacts.pairs;
    let (ii, jj) = (&list.i, &list.j);
    list.force_on_j
        .par_iter_mut()
        .zip(list.torque_on_i.par_iter_mut())
        .zip(list.torque_on_j.par_iter_mut())
        .zip(list.tangential.par_iter_mut())
        .zip(list.touching.par_iter_mut())
        .enumerate()
        .with_min_len(512)
        .for_each(|(k, ((((f_j, t_i), t_j), xi), touching))| {
            let (i, j) = (ii[k] as usize, jj[k] as usize);
            let d = p.position[j] - p.position[i];
            let dist2 = d.length_squared();
            let reach = p.radius[i] + p.radius[j];
            if dist2 >= reach * reach || (skip_bonded && bonds.bonded(i as u32, j as u32)) {
                // Not touching: the history of this contact is deleted.
                *f_j = DVec3::ZERO;
                *t_i = DVec3::ZERO;
                *t_j = DVec3::ZERO;
                *xi = DVec3::ZERO;
                *touching = false;
                return;
            }
            let dist = dist2.sqrt();
            let n = d / dist;
            let overlap = reach - dist;
            let (arm_i, arm_j) = (p.radius[i] - 0.5 * overlap, p.radius[j] - 0.5 * overlap);
            let c = constants[p.material[i].index() * n_mat + p.material[j].index()]
                .expect("validated: every touching material pair has constants");
            let inp = ContactInput {
                n,
                overlap,
                arm_i,
                arm_j,
                v_rel: contact_velocity(
                    p.velocity[i],
                    p.angular_velocity[i],
                    arm_i,
                    p.velocity[j],
                    p.angular_velocity[j],
                    arm_j,
                    n,
                ),
                omega_rel: p.angular_velocity[i] - p.angular_velocity[j],
                r_star: p.radius[i] * p.radius[j] / reach,
                m_star: p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]),
                inv_inertia: 1.0 / p.inertia[i] + 1.0 / p.inertia[j],
            };
            let out = hertz_mindlin(&c, &inp, *xi, dt, attractive);
            *f_j = out.force_on_j;
            *t_i = out.torque_on_i;
            *t_j = out.torque_on_j;
            *xi = out.tangential;
            *touching = true;
        });
}
