//! Geometry of particle–wall contacts (physics.md §1): where a sphere touches a plate or the inner
//! surface of a cylinder. Forces then come from the Hertz–Mindlin law with the wall as body j.

use glam::DVec3;

/// A sphere–wall contact: unit normal from the sphere centre to the wall, overlap (negative =
/// gap), and the contact point on the wall side.
#[derive(Copy, Clone, Debug, PartialEq)]
pub struct WallTouch {
    pub n: DVec3,
    pub overlap: f64,
    pub point: DVec3,
}

/// Sphere (centre `x`, radius `r`) against a plane through `point` with unit `normal` facing the
/// particles, bounded to a disk of `radius` if given. `None` when the centre lies behind the plane
/// by more than a radius or outside the disk: such a sphere cannot touch it.
pub fn plate(point: DVec3, normal: DVec3, radius: Option<f64>, x: DVec3, r: f64) -> Option<WallTouch> {
    let s = (x - point).dot(normal);
    if s < -r {
        return None;
    }
    let foot = x - s * normal;
    if let Some(rd) = radius {
        // The rim itself is not modelled: the disk acts as a plane inside its radius.
        if (foot - point).length_squared() > rd * rd {
            return None;
        }
    }
    Some(WallTouch {
        n: -normal,
        overlap: r - s,
        point: foot,
    })
}

/// Sphere against the inner surface of a cylinder. `None` outside the height or on the axis.
pub fn cylinder(base: DVec3, axis: DVec3, radius: f64, height: f64, x: DVec3, r: f64) -> Option<WallTouch> {
    let rel = x - base;
    let h = rel.dot(axis);
    if h < 0.0 || h > height {
        return None;
    }
    let radial = rel - h * axis;
    let d = radial.length();
    if d == 0.0 {
        return None;
    }
    let n = radial / d;
    Some(WallTouch {
        n,
        overlap: r - (radius - d),
        point: base + h * axis + radius * n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plate_overlap_and_normal() {
        let t = plate(DVec3::ZERO, DVec3::Z, None, DVec3::new(1.0, 2.0, 0.9), 1.0).unwrap();
        assert!((t.overlap - 0.1).abs() < 1e-15);
        assert_eq!(t.n, -DVec3::Z);
        assert_eq!(t.point, DVec3::new(1.0, 2.0, 0.0));
        assert!(plate(DVec3::ZERO, DVec3::Z, Some(0.5), DVec3::new(1.0, 0.0, 0.9), 1.0).is_none());
    }

    #[test]
    fn cylinder_overlap_and_normal() {
        let t = cylinder(DVec3::ZERO, DVec3::Z, 10.0, 5.0, DVec3::new(9.5, 0.0, 1.0), 1.0).unwrap();
        assert!((t.overlap - 0.5).abs() < 1e-15);
        assert_eq!(t.n, DVec3::X);
        assert!(cylinder(DVec3::ZERO, DVec3::Z, 10.0, 5.0, DVec3::new(9.5, 0.0, 6.0), 1.0).is_none());
    }
}
