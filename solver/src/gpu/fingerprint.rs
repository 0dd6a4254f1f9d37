//! A hash of the host scene columns the device keeps its own copy of. The backend compares it
//! with the hash taken when it last wrote the scene back: equal means the host did not touch the
//! scene in between, so the device copy (with its lists and grid positions) can go on; anything
//! else (a script moving a particle, a new sphere, a reset velocity) makes it upload again.
//! Walls, materials and parameters are small and are sent before every advance anyway.

use crate::scene::Scene;
use glam::DVec3;

struct Hasher(u64);

impl Hasher {
    fn word(&mut self, w: u64) {
        // FNV-1a over 64-bit words with a final rotation: fast, and any changed word changes it.
        self.0 = (self.0 ^ w).wrapping_mul(0x0000_0100_0000_01b3).rotate_left(29);
    }

    fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|x| self.word(x.to_bits()));
    }

    fn vecs(&mut self, v: &[DVec3]) {
        for x in v {
            self.word(x.x.to_bits());
            self.word(x.y.to_bits());
            self.word(x.z.to_bits());
        }
    }

    fn bools(&mut self, v: &[bool]) {
        v.chunks(64)
            .for_each(|c| self.word(c.iter().fold(0u64, |a, &b| (a << 1) | b as u64)));
    }
}

pub fn fingerprint(scene: &Scene) -> u64 {
    let mut h = Hasher(0xcbf2_9ce4_8422_2325);
    let p = &scene.particles;
    h.word(p.len() as u64);
    h.vecs(&p.position);
    h.vecs(&p.velocity);
    h.vecs(&p.angular_velocity);
    h.f64s(&p.radius);
    h.f64s(&p.mass);
    h.f64s(&p.inertia);
    p.material.iter().for_each(|m| h.word(m.0 as u64));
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
    b.events.iter().for_each(|&e| h.word(e as u64));
    h.0
}
