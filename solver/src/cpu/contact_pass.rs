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
    // Adhesion needs a bond that broke; the lookup runs only for touching pairs, and only then.
    let adhesion = scene.options.adhesion_force;
    let adhesive = adhesion > 0.0 && !bonds.is_empty();
    let list = &mut scene.contacts.pairs;
    let (ii, jj) = (&list.i, &list.j);
    // Fixed-size chunks of slots, each a plain loop: cheap to iterate, and a chunk's work does
    // not depend on the thread count (the results are per slot anyway). Each chunk also returns
    // its largest overlap ratio for the health check (a max: the same for any thread count).
    let peak = list
        .force_on_j
        .par_chunks_mut(CHUNK)
        .zip(list.torque_on_i.par_chunks_mut(CHUNK))
        .zip(list.torque_on_j.par_chunks_mut(CHUNK))
        .zip(list.tangential.par_chunks_mut(CHUNK))
        .zip(list.touching.par_chunks_mut(CHUNK))
        .enumerate()
        .map(|(chunk, ((((f_j, t_i), t_j), xi), touching))| {
            let base = chunk * CHUNK;
            let mut peak: f64 = 0.0;
            let pairs = ii[base..base + f_j.len()].iter().zip(&jj[base..base + f_j.len()]);
            for (s, (&i, &j)) in pairs.enumerate() {
                let (i, j) = (i as usize, j as usize);
                let d = p.position[j] - p.position[i];
                let dist2 = d.length_squared();
                let reach = p.radius[i] + p.radius[j];
                if dist2 >= reach * reach || (skip_bonded && bonds.bonded(i as u32, j as u32)) {
                    // Not touching: the history of this contact is deleted. Most candidates
                    // stay apart for many steps, so only a contact that just opened is cleared.
                    if touching[s] {
                        f_j[s] = DVec3::ZERO;
                        t_i[s] = DVec3::ZERO;
                        t_j[s] = DVec3::ZERO;
                        xi[s] = DVec3::ZERO;
                        touching[s] = false;
                    }
                    continue;
                }
                let dist = dist2.sqrt();
                let n = d * (1.0 / dist);
                let overlap = reach - dist;
                peak = peak.max(overlap / p.radius[i].min(p.radius[j]));
                let (arm_i, arm_j) = (p.radius[i] - 0.5 * overlap, p.radius[j] - 0.5 * overlap);
                let c = constants[p.material[i].index() * n_mat + p.material[j].index()]
                    .as_ref()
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
                    inertia: [p.inertia[i], p.inertia[j]],
                };
                let f_ad = if adhesive && bonds.broken_bond(i as u32, j as u32) {
                    adhesion
                } else {
                    0.0
                };
                let out = hertz_mindlin(c, &inp, xi[s], dt, attractive, f_ad);
                f_j[s] = out.force_on_j;
                t_i[s] = out.torque_on_i;
                t_j[s] = out.torque_on_j;
                xi[s] = out.tangential;
                touching[s] = true;
            }
            peak
        })
        .reduce(|| 0.0, f64::max);
    scene.contacts.peak_overlap = scene.contacts.peak_overlap.max(peak);
}

/// Slots per parallel work item.
const CHUNK: usize = 1024;
