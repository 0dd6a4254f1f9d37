//! Bytes a scene holds on the host: the capacity of every column, so benchmarks report what is
//! actually allocated rather than an estimate.

use super::Scene;

fn bytes<T>(v: &Vec<T>) -> usize {
    v.capacity() * std::mem::size_of::<T>()
}

impl Scene {
    pub fn host_bytes(&self) -> usize {
        let p = &self.particles;
        let particles = bytes(&p.position)
            + bytes(&p.velocity)
            + bytes(&p.angular_velocity)
            + bytes(&p.radius)
            + bytes(&p.mass)
            + bytes(&p.inertia)
            + bytes(&p.material)
            + bytes(&p.fixed)
            + bytes(&p.external_force)
            + bytes(&p.force)
            + bytes(&p.torque);
        let c = &self.contacts;
        let pairs = &c.pairs;
        let contacts = bytes(&pairs.offsets)
            + bytes(&pairs.i)
            + bytes(&pairs.j)
            + bytes(&pairs.tangential)
            + bytes(&pairs.max_overlap)
            + bytes(&pairs.reverse_offsets)
            + bytes(&pairs.reverse_slots)
            + bytes(&pairs.force_on_j)
            + bytes(&pairs.torque_on_j)
            + bytes(&pairs.touching)
            + bytes(&c.built_at);
        let w = &c.walls;
        let walls = bytes(&w.offsets)
            + bytes(&w.particle)
            + bytes(&w.wall)
            + bytes(&w.tangential)
            + bytes(&w.max_overlap)
            + bytes(&w.force_on_wall)
            + bytes(&w.moment_on_wall)
            + bytes(&w.torque_on_particle)
            + bytes(&w.touching);
        particles + contacts + walls + self.bonds_bytes()
    }

    pub fn bonds_bytes(&self) -> usize {
        let b = &self.bonds;
        bytes(&b.a)
            + bytes(&b.b)
            + bytes(&b.model)
            + bytes(&b.diameter)
            + bytes(&b.length0)
            + bytes(&b.intact)
            + bytes(&b.axis)
            + bytes(&b.shear)
            + bytes(&b.torsion)
            + bytes(&b.bending)
            + bytes(&b.plastic_strain)
            + bytes(&b.events)
            + bytes(&b.evaluated)
            + bytes(&b.force_on_a)
            + bytes(&b.torque_on_a)
            + bytes(&b.torque_on_b)
            + bytes(&b.per_particle_offsets)
            + bytes(&b.per_particle)
    }
}
