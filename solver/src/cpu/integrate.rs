//! Gather of contact and bond forces per particle, gravity, and the leap-frog update (physics.md §4).

use crate::scene::Scene;
use glam::DVec3;
use rayon::prelude::*;

/// Sums each particle's forces in a fixed order, then kicks (v += F/m·kick) and drifts (x += v·dt).
pub fn gather_kick_drift(scene: &mut Scene, kick: f64, dt: f64) {
    let pairs = &scene.contacts.pairs;
    let walls = &scene.contacts.walls;
    let bonds = &scene.bonds;
    let g = scene.options.gravity;
    let alpha = scene.options.local_damping;
    let p = &mut scene.particles;
    let (mass, inertia, fixed, ext) = (&p.mass, &p.inertia, &p.fixed, &p.external_force);
    p.position
        .par_iter_mut()
        .zip(p.velocity.par_iter_mut())
        .zip(p.angular_velocity.par_iter_mut())
        .zip(p.force.par_iter_mut())
        .zip(p.torque.par_iter_mut())
        .enumerate()
        .with_min_len(512)
        .for_each(|(i, ((((x, v), w), f_out), t_out))| {
            // The contact pass left i's own side of its pair slots here.
            let mut f = *f_out;
            let mut t = *t_out;
            for r in pairs.reverse_offsets[i] as usize..pairs.reverse_offsets[i + 1] as usize {
                let k = pairs.reverse_slots[r] as usize;
                f += pairs.force_on_j[k];
                t += pairs.torque_on_j[k];
            }
            for k in walls.offsets[i] as usize..walls.offsets[i + 1] as usize {
                f -= walls.force_on_wall[k];
                t += walls.torque_on_particle[k];
            }
            if !bonds.is_empty() {
                for r in bonds.per_particle_offsets[i] as usize..bonds.per_particle_offsets[i + 1] as usize {
                    let k = bonds.per_particle[r] as usize;
                    if bonds.a[k] as usize == i {
                        f += bonds.force_on_a[k];
                        t += bonds.torque_on_a[k];
                    } else {
                        f -= bonds.force_on_a[k];
                        t += bonds.torque_on_b[k];
                    }
                }
            }
            f += mass[i] * g + ext[i];
            if alpha > 0.0 {
                f -= alpha * f.abs() * v.signum_or_zero();
                t -= alpha * t.abs() * w.signum_or_zero();
            }
            *f_out = f;
            *t_out = t;
            if !fixed[i] {
                // Two divisions instead of six.
                *v += f * (kick / mass[i]);
                *w += t * (kick / inertia[i]);
            }
            *x += *v * dt;
        });
}

trait SignumOrZero {
    fn signum_or_zero(&self) -> Self;
}

impl SignumOrZero for DVec3 {
    /// Component-wise sign with sign(0) = 0, as Cundall's local damping needs.
    fn signum_or_zero(&self) -> Self {
        let s = |a: f64| {
            if a > 0.0 {
                1.0
            } else if a < 0.0 {
                -1.0
            } else {
                0.0
            }
        };
        DVec3::new(s(self.x), s(self.y), s(self.z))
    }
}
