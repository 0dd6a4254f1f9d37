//! The benchmark scenes of rigs.md: n³ spheres (r = 1 mm, E = 1e8 Pa, ν = 0.3, ρ = 2500, e = 0.5,
//! μ = 0.5) on a cubic lattice of spacing 2.05 mm, in a box of five frictional planes.

use dembpm_solver::scene::{Interaction, Material, MaterialId, Scene, WallShape};
use dembpm_solver::DVec3;
use std::io::Read;
use std::path::Path;

pub const RADIUS: f64 = 1.0e-3;
pub const SPACING: f64 = 2.05e-3;
pub const DT: f64 = 1.0e-5;
/// 0.2 mm, as in the peer decks.
pub const SKIN: f64 = 2.0e-4;

/// An empty scene with the grain material, its interaction, gravity and Δt.
pub fn base_scene() -> (Scene, MaterialId) {
    let mut s = Scene::new();
    let m = s.add_material(Material::new("grain", 2500.0, 1.0e8, 0.3).expect("valid material"));
    s.set_interaction(m, m, Interaction::new(0.5, 0.5, 0.0).expect("valid"))
        .expect("material exists");
    s.options.gravity = DVec3::new(0.0, 0.0, -9.81);
    s.options.dt = Some(DT);
    s.options.skin = Some(SKIN);
    (s, m)
}

/// The five walls of the box of edge n·s (open top).
pub fn add_box(s: &mut Scene, m: MaterialId, n: usize) {
    let l = n as f64 * SPACING;
    let planes = [
        (DVec3::ZERO, DVec3::X),
        (DVec3::new(l, 0.0, 0.0), -DVec3::X),
        (DVec3::ZERO, DVec3::Y),
        (DVec3::new(0.0, l, 0.0), -DVec3::Y),
        (DVec3::ZERO, DVec3::Z),
    ];
    for (point, normal) in planes {
        s.add_wall(
            WallShape::Plate {
                point,
                normal,
                radius: None,
            },
            m,
        )
        .expect("valid plane");
    }
}

/// Centres ((i+½)s, (j+½)s, (k+½)s), x fastest.
pub fn lattice_points(n: usize) -> Vec<DVec3> {
    let mut pts = Vec::with_capacity(n * n * n);
    for k in 0..n {
        for j in 0..n {
            for i in 0..n {
                pts.push(DVec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * SPACING);
            }
        }
    }
    pts
}

/// Reads a packing file of lines `x y z r` (SI), gzip-compressed if the name ends in `.gz`.
pub fn read_packing(path: &Path) -> Result<Vec<(DVec3, f64)>, String> {
    let raw = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
    let text = if path.extension().is_some_and(|e| e == "gz") {
        let mut s = String::new();
        flate2::read::GzDecoder::new(&raw[..])
            .read_to_string(&mut s)
            .map_err(|e| format!("cannot decompress {}: {e}", path.display()))?;
        s
    } else {
        String::from_utf8(raw).map_err(|e| format!("{} is not text: {e}", path.display()))?
    };
    let mut out = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let v: Result<Vec<f64>, _> = line.split_whitespace().map(str::parse::<f64>).collect();
        match v {
            Ok(v) if v.len() >= 4 => out.push((DVec3::new(v[0], v[1], v[2]), v[3])),
            _ => {
                return Err(format!(
                    "{}:{}: expected `x y z r`, got `{line}`",
                    path.display(),
                    k + 1
                ))
            }
        }
    }
    Ok(out)
}

/// A small deterministic generator for the lattice's initial velocities.
pub struct SplitMix(pub u64);

impl SplitMix {
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}
