//! Analytic rigid walls (physics.md §1): planes (optionally bounded to a disk) and the inner surface
//! of a finite cylinder. Walls are kinematic (prescribed velocity or a force servo), except a plate
//! hung on a spring from a crosshead, whose velocity follows from the forces on it.

use super::ids::MaterialId;
use crate::error::{finite, positive, SolverError};
use glam::DVec3;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallShape {
    /// A plane through `point` with unit `normal` facing the particles; `radius` bounds it to a disk.
    Plate {
        point: DVec3,
        normal: DVec3,
        radius: Option<f64>,
    },
    /// The inner surface of a cylinder from `base` along unit `axis` over `height`.
    Cylinder {
        base: DVec3,
        axis: DVec3,
        radius: f64,
        height: f64,
    },
}

#[derive(Copy, Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum WallMotion {
    /// The wall moves at its `velocity`.
    Prescribed,
    /// A plate that moves along its normal to hold a compressive force `target` [N]:
    /// speed = gain · (target − measured), limited to `max_speed` (a proportional controller).
    Servo { target: f64, gain: f64, max_speed: f64 },
    /// A plate of mass `mass` [kg] joined by a spring `stiffness` [N/m] with damping ratio 1 to a
    /// crosshead that moves along the plate's normal at `crosshead_speed` [m/s] (the compliance
    /// effect, effects/mod.rs). `lag` [m] is the state of the spring: crosshead travel minus plate
    /// travel along the normal since the spring was attached (0: unstretched; positive: the spring
    /// pushes the plate towards the particles). Set it up with [`Wall::hang_on_spring`].
    Spring {
        stiffness: f64,
        mass: f64,
        crosshead_speed: f64,
        lag: f64,
    },
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wall {
    pub shape: WallShape,
    pub material: MaterialId,
    pub motion: WallMotion,
    pub velocity: DVec3,
    /// Travel since creation [m].
    pub displacement: DVec3,
    /// Total force the particles exert on the wall [N] (last step).
    pub force: DVec3,
    /// Total moment of that force about the wall's reference point (plate point, cylinder base).
    pub moment: DVec3,
}

impl Wall {
    pub fn new(shape: WallShape, material: MaterialId) -> Self {
        Wall {
            shape,
            material,
            motion: WallMotion::Prescribed,
            velocity: DVec3::ZERO,
            displacement: DVec3::ZERO,
            force: DVec3::ZERO,
            moment: DVec3::ZERO,
        }
    }

    /// The point moments are taken about.
    pub fn reference_point(&self) -> DVec3 {
        match self.shape {
            WallShape::Plate { point, .. } => point,
            WallShape::Cylinder { base, .. } => base,
        }
    }

    /// The compressive force on a plate: the part of the particles' push against its normal.
    /// Zero for a cylinder (rigs read its full force vector instead).
    pub fn normal_force(&self) -> f64 {
        match self.shape {
            WallShape::Plate { normal, .. } => -self.force.dot(normal),
            WallShape::Cylinder { .. } => 0.0,
        }
    }

    pub fn translate(&mut self, d: DVec3) {
        match &mut self.shape {
            WallShape::Plate { point, .. } => *point += d,
            WallShape::Cylinder { base, .. } => *base += d,
        }
        self.displacement += d;
    }

    /// Hangs a plate on a spring from a crosshead ([`WallMotion::Spring`]). The spring starts
    /// unstretched and the plate moving with the crosshead, as it would after a long approach.
    pub fn hang_on_spring(
        &mut self,
        stiffness: f64,
        mass: f64,
        crosshead_speed: f64,
    ) -> Result<(), SolverError> {
        let WallShape::Plate { normal, .. } = self.shape else {
            return Err(SolverError::invalid(
                "spring",
                "a cylinder wall",
                "only a plate can hang on a spring",
            ));
        };
        let motion = WallMotion::Spring {
            stiffness: positive("stiffness", stiffness)?,
            mass: positive("plate mass", mass)?,
            crosshead_speed: finite("crosshead speed", crosshead_speed)?,
            lag: 0.0,
        };
        self.motion = motion;
        self.velocity = normal * crosshead_speed;
        Ok(())
    }

    /// Crosshead travel along a plate's normal since the wall was created [m]: the plate's travel
    /// plus the spring's lag for a plate on a spring, the plate's own travel otherwise (0 for a
    /// cylinder). The spring is taken as attached when the plate was created.
    pub fn crosshead_travel(&self) -> f64 {
        let WallShape::Plate { normal, .. } = self.shape else {
            return 0.0;
        };
        let lag = match self.motion {
            WallMotion::Spring { lag, .. } => lag,
            _ => 0.0,
        };
        self.displacement.dot(normal) + lag
    }

    /// Checks the parameters of the wall's motion (they can be written into a scene directly).
    pub fn validate_motion(&self) -> Result<(), SolverError> {
        if let WallMotion::Spring {
            stiffness,
            mass,
            crosshead_speed,
            lag,
        } = self.motion
        {
            positive("stiffness", stiffness)?;
            positive("plate mass", mass)?;
            finite("crosshead speed", crosshead_speed)?;
            finite("spring lag", lag)?;
        }
        Ok(())
    }

    /// Updates a servo or spring wall's velocity from the force of the step just computed, before
    /// the wall moves by velocity · Δt.
    ///
    /// A spring plate, with v_p its velocity along the normal, F_n the compressive force of the
    /// particles, v_c the crosshead speed, L the lag and c = 2√(k m_p) (damping ratio 1):
    ///
    ///   v_p ← v_p + Δt (k L + c (v_c − v_p) − F_n) / m_p;   L ← L + (v_c − v_p) Δt
    ///
    /// with the new v_p in the second update and in the move (semi-implicit Euler, the order of
    /// the particles' leap-frog; stable for ω Δt < 2, and the SPT rig keeps the plate's period at
    /// 20 steps or more). shaders/pass/step_end.wgsl does the same steps.
    pub fn update_motion(&mut self, dt: f64) {
        let WallShape::Plate { normal, .. } = self.shape else {
            return;
        };
        match &mut self.motion {
            WallMotion::Prescribed => {}
            WallMotion::Servo {
                target,
                gain,
                max_speed,
            } => {
                let force = -self.force.dot(normal);
                let speed = (*gain * (*target - force)).clamp(-*max_speed, *max_speed);
                self.velocity = normal * speed;
            }
            WallMotion::Spring {
                stiffness,
                mass,
                crosshead_speed,
                lag,
            } => {
                let force = -self.force.dot(normal);
                let damping = 2.0 * (*stiffness * *mass).sqrt();
                let v = self.velocity.dot(normal);
                let v = v + dt * (*stiffness * *lag + damping * (*crosshead_speed - v) - force) / *mass;
                *lag += (*crosshead_speed - v) * dt;
                self.velocity = normal * v;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn top_plate() -> Wall {
        let shape = WallShape::Plate {
            point: DVec3::ZERO,
            normal: -DVec3::Z,
            radius: None,
        };
        Wall::new(shape, MaterialId(0))
    }

    #[test]
    fn spring_plate_follows_the_critically_damped_step_response() {
        // A constant push F on the plate from the start: m L'' + c L' + k L = F with L(0) = L'(0) = 0
        // and c = 2√(km) has L(t) = F/k (1 − (1 + ωt) e^{−ωt}), ω = √(k/m), never overshooting F/k.
        let (k, m, vc, f): (f64, f64, f64, f64) = (2.0e5, 1.0e-3, 0.05, 3.0);
        let omega = (k / m).sqrt();
        let dt = 1e-3 / omega;
        let mut w = top_plate();
        w.hang_on_spring(k, m, vc).unwrap();
        w.force = DVec3::new(0.0, 0.0, f);
        assert_eq!(w.normal_force(), f);
        let lag = |w: &Wall| match w.motion {
            WallMotion::Spring { lag, .. } => lag,
            _ => unreachable!(),
        };
        let mut worst: f64 = 0.0;
        for step in 1..=12_000u32 {
            w.update_motion(dt);
            w.translate(w.velocity * dt);
            let t = step as f64 * dt;
            let want = f / k * (1.0 - (1.0 + omega * t) * (-omega * t).exp());
            worst = worst.max((lag(&w) - want).abs() * k / f);
            assert!(lag(&w) <= f / k * (1.0 + 1e-9), "overshoot at ωt = {}", omega * t);
            // Crosshead travel is v_c t whatever the plate does.
            assert!((w.crosshead_travel() - vc * t).abs() < 1e-12 * vc * t.max(dt));
        }
        assert!(worst < 2e-3, "largest error {worst:e} of F/k");
        // Settled: the plate moves with the crosshead again, the spring holding F.
        assert!((lag(&w) * k / f - 1.0).abs() < 1e-3);
        assert!((w.velocity.z + vc).abs() < 1e-3 * vc);
    }

    #[test]
    fn spring_needs_a_plate_and_valid_numbers() {
        let mut cyl = Wall::new(
            WallShape::Cylinder {
                base: DVec3::ZERO,
                axis: DVec3::Z,
                radius: 1.0,
                height: 1.0,
            },
            MaterialId(0),
        );
        assert!(cyl
            .hang_on_spring(1.0, 1.0, 0.0)
            .unwrap_err()
            .to_string()
            .contains("plate"));
        let mut w = top_plate();
        let err = w.hang_on_spring(-1.0, 1.0, 0.0).unwrap_err().to_string();
        assert!(err.contains("stiffness") && err.contains("-1"), "{err}");
        assert!(w.hang_on_spring(1.0, 0.0, 0.0).is_err());
        assert!(w.hang_on_spring(1.0, 1.0, f64::NAN).is_err());
        w.motion = WallMotion::Spring {
            stiffness: 1.0,
            mass: f64::INFINITY,
            crosshead_speed: 0.0,
            lag: 0.0,
        };
        assert!(w
            .validate_motion()
            .unwrap_err()
            .to_string()
            .contains("plate mass"));
    }
}
