//! Analytic rigid walls (physics.md §1): planes (optionally bounded to a disk) and the inner surface
//! of a finite cylinder. Walls are kinematic: prescribed velocity or a force servo.

use super::ids::MaterialId;
use glam::DVec3;

#[derive(Clone, Debug, PartialEq)]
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

#[derive(Copy, Clone, Debug, PartialEq)]
pub enum WallMotion {
    /// The wall moves at its `velocity`.
    Prescribed,
    /// A plate that moves along its normal to hold a compressive force `target` [N]:
    /// speed = gain · (target − measured), limited to `max_speed` (a proportional controller).
    Servo { target: f64, gain: f64, max_speed: f64 },
}

#[derive(Clone, Debug, PartialEq)]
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

    /// Updates a servo wall's velocity from the force of the step just computed.
    pub fn update_servo(&mut self) {
        if let (
            WallMotion::Servo {
                target,
                gain,
                max_speed,
            },
            WallShape::Plate { normal, .. },
        ) = (self.motion, &self.shape)
        {
            let speed = (gain * (target - self.normal_force())).clamp(-max_speed, max_speed);
            self.velocity = *normal * speed;
        }
    }
}
