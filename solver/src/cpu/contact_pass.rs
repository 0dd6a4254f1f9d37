//! Particle–particle contact forces (physics.md §2), particle by particle: each particle i runs
//! through its own slots of the pair list (the pairs (i, j) with i < j), so its data is loaded once,
//! and sums the forces and torques on itself as it goes. The gather then adds only what i feels
//! as the upper particle of other slots (cpu/integrate.rs).

use crate::model::hertz_mindlin::{contact_velocity, hertz_mindlin, ContactInput};
use crate::scene::{PairConstants, Scene};
use glam::DVec3;
use rayon::prelude::*;

pub fn run(scene: &mut Scene, constants: &[Option<PairConstants>], n_mat: usize, dt: f64) {
    let p = &mut scene.particles;
    let bonds = &scene.bonds;
    let skip_bonded = !scene.options.bonded_contact && !bonds.is_empty();
    let attractive = scene.options.attractive_normal;
    // Adhesion needs a bond that broke; the lookup runs only for touching pairs, and only then.
    let adhesion = scene.options.adhesion_force;
    let adhesive = adhesion > 0.0 && !bonds.is_empty();
    let list = &mut scene.contacts.pairs;
    let (offsets, jj) = (&list.offsets, &list.j);
    let (x, v, w) = (&p.position, &p.velocity, &p.angular_velocity);
    let (radius, mass, inertia, material) = (&p.radius, &p.mass, &p.inertia, &p.material);
    // The slot columns cut at the particle blocks' slot boundaries, so that each block owns its
    // slots. Blocks are fixed-size: the split does not depend on the thread count, and every
    // result is per slot or per particle anyway.
    let mut blocks = Vec::with_capacity(p.force.len().div_ceil(BLOCK));
    let (mut f_j, mut t_j) = (&mut list.force_on_j[..], &mut list.torque_on_j[..]);
    let (mut xi, mut touching) = (&mut list.tangential[..], &mut list.touching[..]);
    let mut d_max = &mut list.max_overlap[..];
    for (b, (force, torque)) in p
        .force
        .chunks_mut(BLOCK)
        .zip(p.torque.chunks_mut(BLOCK))
        .enumerate()
    {
        let first = b * BLOCK;
        let len = (offsets[first + force.len()] - offsets[first]) as usize;
        let (f_j_b, f_j_rest) = std::mem::take(&mut f_j).split_at_mut(len);
        let (t_j_b, t_j_rest) = std::mem::take(&mut t_j).split_at_mut(len);
        let (xi_b, xi_rest) = std::mem::take(&mut xi).split_at_mut(len);
        let (touching_b, touching_rest) = std::mem::take(&mut touching).split_at_mut(len);
        let (d_max_b, d_max_rest) = std::mem::take(&mut d_max).split_at_mut(len);
        (f_j, t_j, xi, touching, d_max) = (f_j_rest, t_j_rest, xi_rest, touching_rest, d_max_rest);
        blocks.push((first, force, torque, f_j_b, t_j_b, (xi_b, d_max_b), touching_b));
    }
    // Each block also returns its largest overlap ratio for the health check (a max: the same for
    // any thread count).
    let peak = blocks
        .into_par_iter()
        .map(|(first, force, torque, f_j, t_j, (xi, d_max), touching)| {
            let mut peak: f64 = 0.0;
            let base = offsets[first] as usize;
            for (di, (f_own, t_own)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
                let i = first + di;
                let (x_i, r_i) = (x[i], radius[i]);
                let mut f = DVec3::ZERO;
                let mut t = DVec3::ZERO;
                let slots = offsets[i] as usize..offsets[i + 1] as usize;
                // s: the slot within this block's columns.
                for (s, &j) in (slots.start - base..).zip(&jj[slots]) {
                    let j = j as usize;
                    let d = x[j] - x_i;
                    let dist2 = d.length_squared();
                    let reach = r_i + radius[j];
                    if dist2 >= reach * reach || (skip_bonded && bonds.bonded(i as u32, j as u32)) {
                        // Not touching: the history of this contact is deleted. Most candidates
                        // stay apart for many steps, so only a contact that just opened is cleared.
                        if touching[s] {
                            f_j[s] = DVec3::ZERO;
                            t_j[s] = DVec3::ZERO;
                            xi[s] = DVec3::ZERO;
                            d_max[s] = 0.0;
                            touching[s] = false;
                        }
                        continue;
                    }
                    let dist = dist2.sqrt();
                    let n = d * (1.0 / dist);
                    let overlap = reach - dist;
                    // Divided only where it may be a new largest ratio (rarely, once the block's
                    // largest is known).
                    let r_min = r_i.min(radius[j]);
                    if overlap > peak * r_min {
                        peak = peak.max(overlap / r_min);
                    }
                    let (arm_i, arm_j) = (r_i - 0.5 * overlap, radius[j] - 0.5 * overlap);
                    let c = constants[material[i].index() * n_mat + material[j].index()]
                        .as_ref()
                        .expect("validated: every touching material pair has constants");
                    let inp = ContactInput {
                        n,
                        overlap,
                        arm_i,
                        arm_j,
                        v_rel: contact_velocity(v[i], w[i], arm_i, v[j], w[j], arm_j, n),
                        omega_rel: w[i] - w[j],
                        r_star: r_i * radius[j] / reach,
                        m_star: mass[i] * mass[j] / (mass[i] + mass[j]),
                        inertia: [inertia[i], inertia[j]],
                    };
                    let f_ad = if adhesive && bonds.broken_bond(i as u32, j as u32) {
                        adhesion
                    } else {
                        0.0
                    };
                    let out = hertz_mindlin(c, &inp, xi[s], d_max[s], dt, attractive, f_ad);
                    f_j[s] = out.force_on_j;
                    t_j[s] = out.torque_on_j;
                    xi[s] = out.tangential;
                    d_max[s] = out.max_overlap;
                    touching[s] = true;
                    // In slot order, as the gather summed them before: the same bits (a slot
                    // that does not touch carries zero).
                    f -= out.force_on_j;
                    t += out.torque_on_i;
                }
                // i's own side of its contacts; the gather adds the rest of its forces.
                *f_own = f;
                *t_own = t;
            }
            peak
        })
        .reduce(|| 0.0, f64::max);
    scene.contacts.peak_overlap = scene.contacts.peak_overlap.max(peak);
}

/// Particles per parallel work item.
const BLOCK: usize = 256;
