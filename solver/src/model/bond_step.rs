//! One step of one solid bond (physics.md §3): frame update, the law of the bond's model, damping,
//! and the forces and torques on the two particles. Pure: the backends only gather the inputs and
//! store the outputs, so the CPU pass and the GPU kernel run the same recipe.

use super::bond_damping::bond_damping;
use super::bond_frame::{
    assemble, bond_kinematics, update_springs, BondConstants, BondForces, BondSprings, Failure, Trial,
};
use super::bond_microcracking::CrackStream;
use crate::scene::BondModel;
use glam::DVec3;

/// The two particles of a bond as the step sees them (velocities at the half step under leap-frog).
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondEnds {
    pub x_a: DVec3,
    pub v_a: DVec3,
    pub w_a: DVec3,
    pub m_a: f64,
    /// Moment of inertia of a [kg·m²]
    pub i_a: f64,
    pub x_b: DVec3,
    pub v_b: DVec3,
    pub w_b: DVec3,
    pub m_b: f64,
    pub i_b: f64,
}

/// The history a bond carries from step to step.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondState {
    /// Axis n_b of the last step.
    pub axis: DVec3,
    pub springs: BondSprings,
    /// ε_p
    pub plastic_strain: f64,
    /// Micro-cracks so far.
    pub events: u32,
    /// False before the bond's first step.
    pub evaluated: bool,
}

#[derive(Copy, Clone, Debug, PartialEq)]
pub struct BondStep {
    /// Zero when the bond failed in this step: a failed bond carries nothing.
    pub forces: BondForces,
    pub state: BondState,
    pub failure: Option<Failure>,
    pub cracks: u32,
    /// Elastic energy released by this step's micro-cracks [J].
    pub released: f64,
}

/// Advances bond `id` by one step of length `dt`; `seed` keys the micro-crack random numbers.
#[inline(always)]
pub fn bond_step(
    model: &BondModel,
    c: &BondConstants,
    id: u32,
    ends: &BondEnds,
    state: &BondState,
    dt: f64,
    seed: u64,
) -> BondStep {
    let e = ends;
    // The velocities seen by a bond's first step moved the particles before the bond existed
    // (or, at the start of a run, belong to the initial state): its springs start from zero.
    let increment = if state.evaluated { dt } else { 0.0 };
    let kin = bond_kinematics(e.x_a, e.v_a, e.w_a, e.x_b, e.v_b, e.w_b, increment);
    let trial = Trial {
        strain: c.strain(kin.length),
        plastic_strain: state.plastic_strain,
        springs: update_springs(&state.springs, state.axis, &kin, c, increment),
    };
    let stream = CrackStream {
        seed,
        bond: id,
        events: state.events,
    };
    let law = model.law.apply(&stream, &trial, c);
    let forces = if law.failure.is_some() {
        BondForces::default()
    } else if model.damping > 0.0 {
        let m_star = e.m_a * e.m_b / (e.m_a + e.m_b);
        let i_star = e.i_a * e.i_b / (e.i_a + e.i_b);
        let loads = law
            .loads
            .add(&bond_damping(model.damping, &kin, c, m_star, i_star));
        assemble(&loads, kin.n, kin.length)
    } else {
        assemble(&law.loads, kin.n, kin.length)
    };
    BondStep {
        forces,
        state: BondState {
            axis: kin.n,
            springs: BondSprings {
                shear: law.shear,
                ..trial.springs
            },
            plastic_strain: law.plastic_strain,
            events: state.events.wrapping_add(law.cracks),
            evaluated: true,
        },
        failure: law.failure,
        cracks: law.cracks,
        released: law.released,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bond_elastic::ElasticLimits;
    use crate::model::bond_frame::BondLoads;
    use crate::scene::BondLaw;

    fn model(law: BondLaw) -> BondModel {
        BondModel {
            youngs: 1e9,
            poisson: 0.3,
            law,
            damping: 0.0,
        }
    }

    fn ends(x_b: DVec3, v_b: DVec3, w_a: DVec3, w_b: DVec3) -> BondEnds {
        BondEnds {
            x_a: DVec3::ZERO,
            v_a: DVec3::ZERO,
            w_a,
            m_a: 1e-5,
            i_a: 4e-12,
            x_b,
            v_b,
            w_b,
            m_b: 1e-5,
            i_b: 4e-12,
        }
    }

    const ELASTIC: BondLaw = BondLaw::Elastic(ElasticLimits {
        tensile_strength: 1e12,
        shear_strength: 1e12,
    });

    fn fresh(axis: DVec3) -> BondState {
        BondState {
            axis,
            springs: BondSprings::default(),
            plastic_strain: 0.0,
            events: 0,
            evaluated: false,
        }
    }

    #[test]
    fn first_step_takes_no_increment() {
        let m = model(ELASTIC);
        let c = BondConstants::new(m.youngs, m.shear_modulus(), 2e-3, 2e-3);
        let e = ends(
            DVec3::new(2e-3, 0.0, 0.0),
            DVec3::new(0.0, 1.0, 0.0),
            DVec3::Z,
            -DVec3::Z,
        );
        let s = bond_step(&m, &c, 0, &e, &fresh(DVec3::X), 1e-7, 0);
        assert_eq!(s.state.springs, BondSprings::default());
        assert!(s.state.evaluated);
        // The second step takes v_t Δt (the mid-step axis is tilted by 2.5e-5 rad: a 3e-10
        // shortening).
        let s = bond_step(&m, &c, 0, &e, &s.state, 1e-7, 0);
        assert!((s.state.springs.shear.y + 1e-7).abs() < 1e-9 * 1e-7);
    }

    /// A loaded bond carried round by a rigid rotation of the pair keeps its loads, rotated.
    #[test]
    fn loads_follow_a_rigid_rotation_of_the_pair() {
        let m = model(ELASTIC);
        let c = BondConstants::new(m.youngs, m.shear_modulus(), 2e-3, 2e-3);
        let springs = BondSprings {
            shear: DVec3::new(0.0, 1e-8, -2e-8),
            torsion: DVec3::new(3e-5, 0.0, 0.0),
            bending: DVec3::new(0.0, -1e-5, 2e-5),
        };
        let x_b = DVec3::new(2.001e-3, 0.0, 0.0);
        let state = BondState {
            springs,
            evaluated: true,
            ..fresh(DVec3::X)
        };
        let at_rest = bond_step(
            &m,
            &c,
            0,
            &ends(x_b, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO),
            &state,
            0.0,
            0,
        );
        // The same bond after the pair turned by 0.3 rad about an axis normal to the bond: the
        // state is stored in the old frame and dt = 0, so only the frame rotation acts.
        let q = glam::DQuat::from_axis_angle(DVec3::new(0.0, 0.6, 0.8), 0.3);
        let turned = bond_step(
            &m,
            &c,
            0,
            &ends(q * x_b, DVec3::ZERO, DVec3::ZERO, DVec3::ZERO),
            &state,
            0.0,
            0,
        );
        let f = (at_rest.forces, turned.forces);
        let tol = 1e-12;
        assert!((q * f.0.force_on_a - f.1.force_on_a).length() < tol * f.0.force_on_a.length());
        assert!((q * f.0.torque_on_a - f.1.torque_on_a).length() < tol * f.0.torque_on_a.length());
        assert!((q * f.0.torque_on_b - f.1.torque_on_b).length() < tol * f.0.torque_on_b.length());
        let loads = BondLoads::elastic(0.0, 0.0, &turned.state.springs, &c);
        assert!(
            (loads.energy(&c) - BondLoads::elastic(0.0, 0.0, &springs, &c).energy(&c)).abs()
                < 1e-12 * loads.energy(&c)
        );
    }

    #[test]
    fn a_failed_bond_carries_nothing() {
        let law = BondLaw::Elastic(ElasticLimits {
            tensile_strength: 1.0,
            shear_strength: 1e12,
        });
        let m = model(law);
        let c = BondConstants::new(m.youngs, m.shear_modulus(), 2e-3, 2e-3);
        let e = ends(
            DVec3::new(2.1e-3, 0.0, 0.0),
            DVec3::ZERO,
            DVec3::ZERO,
            DVec3::ZERO,
        );
        let s = bond_step(&m, &c, 0, &e, &fresh(DVec3::X), 1e-7, 0);
        assert_eq!(s.forces, BondForces::default());
        assert_eq!(
            s.failure.map(|f| f.mode),
            Some(crate::scene::FailureMode::Tension)
        );
    }
}
