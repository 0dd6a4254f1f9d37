// Twin of solver/src/model/wall_contact.rs (physics.md §1), in f32. Rust returns Option<WallTouch>;
// here `hit` = 0 stands for None. `radius` ≤ 0 means an unbounded plate (Rust: None).

struct WallTouch {
    n: vec3<f32>,
    overlap: f32,
    point: vec3<f32>,
    hit: u32,
}

fn no_touch() -> WallTouch {
    return WallTouch(vec3<f32>(0.0), 0.0, vec3<f32>(0.0), 0u);
}

// `x_minus_point` is x − point, computed by the caller from the split (hi + lo) positions so that
// the gap keeps its precision far from the scene origin.
fn plate(normal: vec3<f32>, radius: f32, x_minus_point: vec3<f32>, r: f32) -> WallTouch {
    let s = dot(x_minus_point, normal);
    if s < -r {
        return no_touch();
    }
    // Foot of the perpendicular, relative to the plate point.
    let foot = x_minus_point - s * normal;
    if radius > 0.0 && dot(foot, foot) > radius * radius {
        return no_touch();
    }
    return WallTouch(-normal, r - s, foot, 1u);
}

// `x_minus_base` is x − base; the returned point is relative to the base as well.
fn cylinder(axis: vec3<f32>, radius: f32, height: f32, x_minus_base: vec3<f32>, r: f32) -> WallTouch {
    let h = dot(x_minus_base, axis);
    if h < 0.0 || h > height {
        return no_touch();
    }
    let radial = x_minus_base - h * axis;
    let d = length(radial);
    if d == 0.0 {
        return no_touch();
    }
    let n = radial / d;
    return WallTouch(n, r - (radius - d), h * axis + radius * n, 1u);
}
