//! wall_contact.rs (plate and cylinder) against shaders/model/wall_contact.wgsl; gates:
//! agree_support. Cases within 1e-4 r of an edge where the answer switches are skipped.

mod agree_support;
mod gpu_support;

use agree_support::{device, log_uniform, r32, rel, v32, GATE, RANDOM_CASES};
use dembpm_solver::gpu::layout::{from_v3, v3};
use dembpm_solver::gpu::probe;
use dembpm_solver::model::wall_contact;
use dembpm_solver::probe_record;
use dembpm_solver::DVec3;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct WallIn {
        axis: [f32; 3],
        /// The WGSL functions take x − point, which the passes form from grid positions.
        x_minus_point: [f32; 3],
        /// Disk radius (0 = unbounded) or cylinder radius.
        radius: f32,
        height: f32,
        r: f32,
        cylinder: u32,
    }
}

probe_record! {
    struct WallOut {
        n: [f32; 3],
        point: [f32; 3],
        overlap: f32,
        hit: u32,
    }
}

const WALL_PROBE: &str = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    var t: WallTouch;
    if i.cylinder == 0u {
        t = plate(v3(i.axis), i.radius, v3(i.x_minus_point), i.r);
    } else {
        t = cylinder(v3(i.axis), i.radius, i.height, v3(i.x_minus_point), i.r);
    }
    return ProbeOut(a3(t.n), a3(t.point), t.overlap, t.hit);
}
"#;

#[derive(Clone, Copy, Debug)]
struct WallCase {
    cylinder: bool,
    point: DVec3,
    axis: DVec3,
    /// Disk radius (0 = unbounded) or cylinder radius.
    radius: f64,
    height: f64,
    x: DVec3,
    r: f64,
}

impl WallCase {
    fn rust(&self) -> Option<wall_contact::WallTouch> {
        if self.cylinder {
            wall_contact::cylinder(self.point, self.axis, self.radius, self.height, self.x, self.r)
        } else {
            wall_contact::plate(
                self.point,
                self.axis,
                (self.radius > 0.0).then_some(self.radius),
                self.x,
                self.r,
            )
        }
    }

    /// Distance of the case to the edges where the answer switches, relative to r.
    fn margin(&self) -> f64 {
        let rel = self.x - self.point;
        let h = rel.dot(self.axis);
        let radial = (rel - h * self.axis).length();
        if self.cylinder {
            [h.abs(), (h - self.height).abs(), radial]
                .into_iter()
                .fold(f64::INFINITY, f64::min)
                / self.r
        } else {
            let disk = if self.radius > 0.0 {
                (radial - self.radius).abs()
            } else {
                f64::INFINITY
            };
            (h + self.r).abs().min(disk) / self.r
        }
    }
}

fn random_wall(rng: &mut SplitMix64) -> WallCase {
    let cylinder = rng.uniform() < 0.5;
    let scale = log_uniform(rng, 1e-3, 1.0);
    let r = scale * rng.range(0.01, 0.2);
    let point = rng.in_box(DVec3::splat(-scale), DVec3::splat(scale));
    let axis = rng.unit_vector();
    let (radius, height) = if cylinder {
        (scale * rng.range(0.5, 1.0), scale * rng.range(0.5, 2.0))
    } else if rng.uniform() < 0.5 {
        (scale * rng.range(0.2, 1.0), 0.0)
    } else {
        (0.0, 0.0)
    };
    let x = if cylinder {
        // Near the mantle, inside or outside the height range.
        let u = rng.unit_vector();
        let radial = (u - u.dot(axis) * axis).normalize_or_zero();
        point + axis * height * rng.range(-0.2, 1.2) + radial * (radius + r * rng.range(-2.0, 1.0))
    } else {
        point + axis * r * rng.range(-2.0, 2.0) + rng.in_box(DVec3::splat(-scale), DVec3::splat(scale))
    };
    WallCase {
        cylinder,
        point: v32(point),
        axis: v32(axis),
        radius: r32(radius),
        height: r32(height),
        x: v32(x),
        r: r32(r),
    }
}

fn edge_walls() -> Vec<WallCase> {
    let plate = WallCase {
        cylinder: false,
        point: DVec3::ZERO,
        axis: DVec3::Z,
        radius: 0.0,
        height: 0.0,
        x: DVec3::new(0.3, -0.2, 0.9),
        r: 1.0,
    };
    let cyl = WallCase {
        cylinder: true,
        point: DVec3::ZERO,
        axis: DVec3::Z,
        radius: 10.0,
        height: 5.0,
        x: DVec3::new(9.5, 0.0, 1.0),
        r: 1.0,
    };
    vec![
        plate,
        WallCase {
            x: DVec3::new(0.0, 0.0, -1.5),
            ..plate
        },
        WallCase {
            radius: 0.5,
            x: DVec3::new(1.0, 0.0, 0.9),
            ..plate
        },
        WallCase {
            radius: 2.0,
            x: DVec3::new(1.0, 0.0, 0.9),
            ..plate
        },
        cyl,
        WallCase {
            x: DVec3::new(0.0, 0.0, 1.0),
            ..cyl
        },
        WallCase {
            x: DVec3::new(9.5, 0.0, 6.0),
            ..cyl
        },
        WallCase {
            x: DVec3::new(12.0, 0.0, 1.0),
            ..cyl
        },
    ]
}

#[test]
fn wall_contact_agrees() {
    let Some(gpu) = device("wall_contact_agrees") else {
        return;
    };
    let mut rng = SplitMix64::new(0x3a11_c0de);
    let mut cases = edge_walls();
    cases.extend((0..RANDOM_CASES).map(|_| random_wall(&mut rng)));
    let input: Vec<WallIn> = cases
        .iter()
        .map(|c| WallIn {
            axis: v3(c.axis),
            x_minus_point: v3(c.x - c.point),
            radius: c.radius as f32,
            height: c.height as f32,
            r: c.r as f32,
            cylinder: c.cylinder as u32,
        })
        .collect();
    let out: Vec<WallOut> = probe::run(&gpu, WALL_PROBE, &input).expect("probe runs");
    let (mut worst, mut skipped, mut hits) = (0.0f64, 0, 0);
    for (k, (c, got)) in cases.iter().zip(&out).enumerate() {
        if c.margin() < 1e-4 {
            skipped += 1;
            continue;
        }
        let want = c.rust();
        assert_eq!(got.hit != 0, want.is_some(), "case {k} {c:?}: hit differs");
        let Some(t) = want else { continue };
        hits += 1;
        let e = [
            (got.overlap as f64 - t.overlap).abs() / c.r,
            rel(from_v3(got.n), t.n, 0.0),
            rel(from_v3(got.point), t.point - c.point, c.r),
        ]
        .into_iter()
        .fold(0.0, f64::max);
        worst = worst.max(e);
        assert!(
            e < GATE,
            "case {k} {c:?}: error {e:.2e}, Rust {t:?}, WGSL {got:?}"
        );
    }
    println!("wall_contact: {} cases ({hits} touching), worst relative error {worst:.2e}, {skipped} near an edge skipped", cases.len());
    assert!(skipped * 50 < cases.len());
}
