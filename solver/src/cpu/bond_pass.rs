//! The bond stage of a step (physics.md §3): every intact bond advanced in parallel, each writing
//! only its own columns; breaks and micro-crack totals are then gathered in bond order, so the log
//! and the released energy are the same for any number of threads.

use crate::model::bond_frame::{BondConstants, BondForces, BondSprings, Failure};
use crate::model::bond_step::{bond_step, BondEnds, BondState};
use crate::scene::{BreakRecord, Scene};
use glam::DVec3;
use rayon::prelude::*;

/// What a bond did in this step that the scene-wide totals and the break log need.
struct Incident {
    bond: usize,
    cracks: u32,
    released: f64,
    failure: Option<(Failure, DVec3)>,
}

pub fn run(scene: &mut Scene, dt: f64) {
    if scene.bonds.is_empty() {
        return;
    }
    let (time, step, seed) = (scene.time, scene.steps, scene.options.seed);
    let p = &scene.particles;
    let models = &scene.bond_models;
    let b = &mut scene.bonds;
    let (ia, ib, model, diameter, length0) = (&b.a, &b.b, &b.model, &b.diameter, &b.length0);
    let columns = (
        b.intact.par_iter_mut(),
        b.axis.par_iter_mut(),
        b.shear.par_iter_mut(),
        b.torsion.par_iter_mut(),
        b.bending.par_iter_mut(),
        b.plastic_strain.par_iter_mut(),
        b.events.par_iter_mut(),
        b.evaluated.par_iter_mut(),
        b.force_on_a.par_iter_mut(),
        b.torque_on_a.par_iter_mut(),
        b.torque_on_b.par_iter_mut(),
    );
    let incidents: Vec<Incident> = columns
        .into_par_iter()
        .enumerate()
        .with_min_len(256)
        .filter_map(
            |(k, (intact, axis, shear, torsion, bending, eps_p, events, evaluated, f_a, t_a, t_b))| {
                if !*intact {
                    (*f_a, *t_a, *t_b) = (DVec3::ZERO, DVec3::ZERO, DVec3::ZERO);
                    return None;
                }
                let (i, j) = (ia[k] as usize, ib[k] as usize);
                let m = &models[model[k].index()];
                let c = BondConstants::new(m.youngs, m.shear_modulus(), diameter[k], length0[k]);
                let ends = BondEnds {
                    x_a: p.position[i],
                    v_a: p.velocity[i],
                    w_a: p.angular_velocity[i],
                    m_a: p.mass[i],
                    i_a: p.inertia[i],
                    x_b: p.position[j],
                    v_b: p.velocity[j],
                    w_b: p.angular_velocity[j],
                    m_b: p.mass[j],
                    i_b: p.inertia[j],
                };
                let state = BondState {
                    axis: *axis,
                    springs: BondSprings {
                        shear: *shear,
                        torsion: *torsion,
                        bending: *bending,
                    },
                    plastic_strain: *eps_p,
                    events: *events,
                    evaluated: *evaluated,
                };
                let out = bond_step(m, &c, k as u32, &ends, &state, dt, seed);
                let s = out.state;
                (*axis, *shear, *torsion, *bending) =
                    (s.axis, s.springs.shear, s.springs.torsion, s.springs.bending);
                (*eps_p, *events, *evaluated) = (s.plastic_strain, s.events, s.evaluated);
                let BondForces {
                    force_on_a,
                    torque_on_a,
                    torque_on_b,
                } = out.forces;
                (*f_a, *t_a, *t_b) = (force_on_a, torque_on_a, torque_on_b);
                *intact = out.failure.is_none();
                (out.cracks > 0 || out.failure.is_some()).then(|| Incident {
                    bond: k,
                    cracks: out.cracks,
                    released: out.released,
                    failure: out.failure.map(|f| (f, 0.5 * (ends.x_a + ends.x_b))),
                })
            },
        )
        .collect();
    for inc in incidents {
        b.microcracks += inc.cracks as u64;
        b.microcrack_energy += inc.released;
        if let Some((f, mid)) = inc.failure {
            b.breaks.push(BreakRecord {
                time,
                step,
                bond: inc.bond as u32,
                a: b.a[inc.bond],
                b: b.b[inc.bond],
                midpoint: mid.to_array(),
                mode: f.mode,
                ratio: f.ratio,
            });
        }
    }
}
