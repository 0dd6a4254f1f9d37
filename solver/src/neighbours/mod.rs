//! Neighbour search (physics.md §5): a uniform cell grid feeds a Verlet list with skin s. The list
//! is rebuilt when the largest particle displacement plus the largest wall travel since the last
//! build exceeds s/2; tangential history is carried over to the new list by matching pairs.

mod grid;

pub use grid::CellGrid;

use crate::model::wall_contact;
use crate::scene::contacts::{Contacts, PairList, WallList};
use crate::scene::{Particles, Wall, WallShape};
use glam::DVec3;
use rayon::prelude::*;

/// Particles per parallel task of the displacement check: a few ns each, so only large scenes
/// split it (a split costs microseconds, every step).
const MOVED_GRAIN: usize = 8192;

/// True if the lists no longer cover every contact that can form within the next step.
pub fn needs_rebuild(contacts: &Contacts, particles: &Particles, walls: &[Wall], skin: f64) -> bool {
    if !contacts.valid
        || contacts.built_at.len() != particles.len()
        || contacts.walls_built_at.len() != walls.len()
    {
        return true;
    }
    let moved = particles
        .position
        .par_iter()
        .zip(contacts.built_at.par_iter())
        .with_min_len(MOVED_GRAIN)
        .map(|(x, x0)| (*x - *x0).length_squared())
        .reduce(|| 0.0, f64::max)
        .sqrt();
    let wall_moved = walls
        .iter()
        .zip(&contacts.walls_built_at)
        .map(|(w, d0)| (w.displacement - *d0).length())
        .fold(0.0, f64::max);
    moved + wall_moved > 0.5 * skin
}

/// Builds new pair and wall lists, carrying over the tangential history of surviving candidates.
pub fn rebuild(contacts: &mut Contacts, particles: &Particles, walls: &[Wall], skin: f64) {
    let pairs = build_pairs(particles, skin);
    let mut pairs = with_history(pairs, &contacts.pairs);
    // A slot with carried history counts as touching until the next force pass decides; the
    // pass only clears slots marked touching.
    pairs.touching = (pairs.tangential.iter().zip(&pairs.max_overlap))
        .map(|(xi, d)| *xi != DVec3::ZERO || *d != 0.0)
        .collect();
    pairs.force_on_j = vec![DVec3::ZERO; pairs.len()];
    pairs.torque_on_j = vec![DVec3::ZERO; pairs.len()];
    index_reverse(&mut pairs, particles.len());
    contacts.pairs = pairs;

    let mut wl = build_wall_list(particles, walls, skin);
    carry_wall_history(&mut wl, &contacts.walls);
    contacts.walls = wl;

    contacts.built_at = particles.position.clone();
    contacts.walls_built_at = walls.iter().map(|w| w.displacement).collect();
    contacts.valid = true;
    contacts.builds += 1;
}

/// Candidate pairs (i < j, centre distance < r_i + r_j + skin) as CSR by i, partners ascending.
fn build_pairs(particles: &Particles, skin: f64) -> PairList {
    let n = particles.len();
    let r_max = particles.radius.iter().cloned().fold(0.0, f64::max);
    let grid = CellGrid::new(&particles.position, 2.0 * r_max + skin);
    let x = &particles.position;
    let r = &particles.radius;
    let per_particle: Vec<Vec<u32>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let mut found = Vec::new();
            grid.for_each_near(x[i], |j| {
                let j = j as usize;
                if j > i {
                    let reach = r[i] + r[j] + skin;
                    if (x[j] - x[i]).length_squared() < reach * reach {
                        found.push(j as u32);
                    }
                }
            });
            found.sort_unstable();
            found
        })
        .collect();
    let mut list = PairList {
        offsets: Vec::with_capacity(n + 1),
        ..Default::default()
    };
    let total: usize = per_particle.iter().map(Vec::len).sum();
    list.i.reserve(total);
    list.j.reserve(total);
    list.offsets.push(0);
    for (i, js) in per_particle.into_iter().enumerate() {
        list.i.extend(std::iter::repeat_n(i as u32, js.len()));
        list.j.extend(js);
        list.offsets.push(list.j.len() as u32);
    }
    list
}

/// Copies ξ and δ_max from the old list for pairs present in both (both CSR segments are sorted).
fn with_history(mut new: PairList, old: &PairList) -> PairList {
    let n = new.offsets.len() - 1;
    let mut tangential = vec![DVec3::ZERO; new.len()];
    let mut max_overlap = vec![0.0; new.len()];
    if old.offsets.len() == n + 1 {
        let chunks: Vec<(usize, Vec<(DVec3, f64)>)> = (0..n)
            .into_par_iter()
            .filter_map(|i| {
                let (a0, a1) = (old.offsets[i] as usize, old.offsets[i + 1] as usize);
                let (b0, b1) = (new.offsets[i] as usize, new.offsets[i + 1] as usize);
                if a0 == a1 || b0 == b1 {
                    return None;
                }
                let mut out = vec![(DVec3::ZERO, 0.0); b1 - b0];
                let mut a = a0;
                for (k, slot) in out.iter_mut().enumerate() {
                    let j = new.j[b0 + k];
                    while a < a1 && old.j[a] < j {
                        a += 1;
                    }
                    if a < a1 && old.j[a] == j {
                        *slot = (old.tangential[a], old.max_overlap[a]);
                    }
                }
                Some((b0, out))
            })
            .collect();
        for (b0, out) in chunks {
            for (k, (xi, d)) in out.into_iter().enumerate() {
                (tangential[b0 + k], max_overlap[b0 + k]) = (xi, d);
            }
        }
    }
    new.tangential = tangential;
    new.max_overlap = max_overlap;
    new
}

/// For each particle, the slots where it is the upper index j, ascending.
pub(crate) fn index_reverse(list: &mut PairList, n: usize) {
    let mut offsets = vec![0u32; n + 1];
    for &j in &list.j {
        offsets[j as usize + 1] += 1;
    }
    for k in 0..n {
        offsets[k + 1] += offsets[k];
    }
    let mut fill = offsets.clone();
    let mut slots = vec![0u32; list.len()];
    for (k, &j) in list.j.iter().enumerate() {
        slots[fill[j as usize] as usize] = k as u32;
        fill[j as usize] += 1;
    }
    list.reverse_offsets = offsets;
    list.reverse_slots = slots;
}

/// Particle–wall candidates: the wall is within the skin of the sphere's surface.
fn build_wall_list(particles: &Particles, walls: &[Wall], skin: f64) -> WallList {
    let n = particles.len();
    let mut list = WallList {
        offsets: Vec::with_capacity(n + 1),
        ..Default::default()
    };
    list.offsets.push(0);
    for i in 0..n {
        let (x, r) = (particles.position[i], particles.radius[i]);
        for (w, wall) in walls.iter().enumerate() {
            if wall_within(wall, x, r + skin) {
                list.particle.push(i as u32);
                list.wall.push(w as u32);
            }
        }
        list.offsets.push(list.particle.len() as u32);
    }
    let m = list.len();
    list.tangential = vec![DVec3::ZERO; m];
    list.max_overlap = vec![0.0; m];
    list.force_on_wall = vec![DVec3::ZERO; m];
    list.moment_on_wall = vec![DVec3::ZERO; m];
    list.torque_on_particle = vec![DVec3::ZERO; m];
    list.touching = vec![false; m];
    list
}

/// Whether a sphere of radius `reach` around `x` reaches the wall.
fn wall_within(wall: &Wall, x: DVec3, reach: f64) -> bool {
    let touch = match wall.shape {
        WallShape::Plate {
            point,
            normal,
            radius,
        } => wall_contact::plate(point, normal, radius.map(|r| r + reach), x, reach),
        WallShape::Cylinder {
            base,
            axis,
            radius,
            height,
        } => wall_contact::cylinder(base - reach * axis, axis, radius, height + 2.0 * reach, x, reach),
    };
    touch.is_some_and(|t| t.overlap > 0.0)
}

fn carry_wall_history(new: &mut WallList, old: &WallList) {
    if old.offsets.len() != new.offsets.len() {
        return;
    }
    for i in 0..new.offsets.len() - 1 {
        for k in new.offsets[i] as usize..new.offsets[i + 1] as usize {
            for o in old.offsets[i] as usize..old.offsets[i + 1] as usize {
                if old.wall[o] == new.wall[k] {
                    new.tangential[k] = old.tangential[o];
                    new.max_overlap[k] = old.max_overlap[o];
                }
            }
        }
    }
}
