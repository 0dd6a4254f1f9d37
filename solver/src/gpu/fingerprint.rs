//! A hash of the host scene columns the device keeps its own copy of. The backend compares it
//! with the hash taken when it last wrote the scene back: equal means the host did not touch the
//! scene in between, so the device copy (with its lists and grid positions) can go on; anything
//! else (a script moving a particle, a new sphere, a reset velocity) makes it upload again.
//! Walls, materials and parameters are small and are sent before every advance anyway.

use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;

struct Hasher(u64);

const SEED: u64 = 0xcbf2_9ce4_8422_2325;

/// Values per parallel piece of a column. Each piece is hashed on its own and the pieces' hashes
/// are then hashed in order, so the result does not depend on the thread count. At the papers'
/// scale a scene has millions of particles and bonds and is hashed twice per advance.
const PIECE: usize = 1 << 15;

impl Hasher {
    fn word(&mut self, w: u64) {
        // FNV-1a over 64-bit words with a final rotation: fast, and any changed word changes it
        // (each step is one-to-one in the state and in the word, so a piece's hash changes too).
        self.0 = (self.0 ^ w).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
    }

    /// The column `v`, each value given to the hasher as words by `words`.
    fn column<T: Sync>(&mut self, v: &[T], words: impl Fn(&mut Hasher, &T) + Sync) {
        let pieces: Vec<u64> = v
            .par_chunks(PIECE)
            .map(|piece| {
                let mut h = Hasher(SEED);
                piece.iter().for_each(|x| words(&mut h, x));
                h.0
            })
            .collect();
        self.word(v.len() as u64);
        pieces.into_iter().for_each(|p| self.word(p));
    }

    fn f64s(&mut self, v: &[f64]) {
        self.column(v, |h, x| h.word(x.to_bits()));
    }

    fn vecs(&mut self, v: &[DVec3]) {
        self.column(v, |h, x| {
            h.word(x.x.to_bits());
            h.word(x.y.to_bits());
            h.word(x.z.to_bits());
        });
    }

    fn bools(&mut self, v: &[bool]) {
        let packed: Vec<u64> = v
            .par_chunks(64)
            .map(|c| c.iter().fold(0u64, |a, &b| (a << 1) | b as u64))
            .collect();
        self.column(&packed, |h, &w| h.word(w));
    }
}

pub fn fingerprint(scene: &Scene) -> u64 {
    let mut h = Hasher(SEED);
    let p = &scene.particles;
    h.word(p.len() as u64);
    h.vecs(&p.position);
    h.vecs(&p.velocity);
    h.vecs(&p.angular_velocity);
    h.f64s(&p.radius);
    h.f64s(&p.mass);
    h.f64s(&p.inertia);
    h.column(&p.material, |h, m| h.word(m.0 as u64));
    h.bools(&p.fixed);
    h.vecs(&p.external_force);
    h.word(scene.walls.len() as u64);
    h.word(scene.materials.len() as u64);
    let c = &scene.contacts;
    h.word(c.valid as u64);
    h.word(c.pairs.len() as u64);
    let b = &scene.bonds;
    h.word(b.len() as u64);
    h.bools(&b.intact);
    h.bools(&b.evaluated);
    h.vecs(&b.shear);
    h.vecs(&b.torsion);
    h.vecs(&b.bending);
    h.f64s(&b.plastic_strain);
    h.column(&b.events, |h, &e| h.word(e as u64));
    h.0
}
