//! Host mirrors of the structs in shaders/layout.wgsl and shaders/model/*.wgsl, byte for byte.
//! WGSL aligns a vec4 to 16 bytes, so every vec4 field sits at a multiple of 16 and each struct
//! is padded to its alignment. [`check_wgsl_layout`] compares a host struct with naga's own
//! layout of the WGSL text: the test at the end runs it on every struct here, probe.rs on its
//! records.

use bytemuck::{Pod, Zeroable};
use wgpu::naga;

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Particle {
    pub radius: f32,
    pub mass: f32,
    pub inertia: f32,
    pub packed: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Position {
    pub grid: [i32; 3],
    pub off: [f32; 3],
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneParams {
    pub gravity: [f32; 4],
    pub domain_lo: [f32; 4],
    pub domain_hi: [f32; 4],
    pub particle_base: u32,
    pub particle_count: u32,
    pub wall_base: u32,
    pub wall_count: u32,
    pub material_base: u32,
    pub material_count: u32,
    pub pair_base: u32,
    pub bond_base: u32,
    pub bond_count: u32,
    pub local_damping: f32,
    pub attractive: u32,
    pub bonded_contact: u32,
    pub quantum: f32,
    pub seed_lo: u32,
    pub seed_hi: u32,
    pub external_forces: u32,
    pub adhesion: f32,
    pub pad0: u32,
    pub pad1: u32,
    pub pad2: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct SceneStatus {
    pub started: u32,
    pub steps: u32,
    pub halted: u32,
    pub before: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Control {
    pub paused: u32,
    pub building: u32,
    pub builds: u32,
    pub particles: u32,
    pub chunks: u32,
    pub bucket_mask: u32,
    pub gated_a: u32,
    pub gated_b: u32,
    pub gated_end: u32,
    pub templates: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct Chunk {
    pub first: u32,
    pub count: u32,
    pub csr: u32,
    pub index: u32,
    pub capacity: u32,
    pub bond_window: u32,
    pub block_base: u32,
    pub block_count: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct BondChunk {
    pub first: u32,
    pub count: u32,
    pub pad0: u32,
    pub pad1: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Wall {
    pub point_grid: [i32; 4],
    pub point_off: [f32; 4],
    pub normal: [f32; 4],
    pub velocity: [f32; 4],
    pub travel_grid: [i32; 4],
    pub travel_off: [f32; 4],
    pub built: [f32; 4],
    pub force: [f32; 4],
    pub moment: [f32; 4],
    pub kind: u32,
    pub motion: u32,
    pub material: u32,
    pub scene: u32,
    pub motion_params: [f32; 4],
    pub partial_base: u32,
    pub partial_count: u32,
    pub lag: f32,
    pub pad0: u32,
}

impl Wall {
    /// Its motion and loads are finite numbers (health.rs checks the host's copy the same way).
    pub fn is_finite(&self) -> bool {
        [
            self.point_off,
            self.velocity,
            self.travel_off,
            self.force,
            self.moment,
        ]
        .iter()
        .flatten()
        .all(|x| x.is_finite())
    }
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct ReduceBlock {
    pub wall: u32,
    pub start: u32,
    pub end: u32,
    pub out: u32,
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct Bond {
    pub a: u32,
    pub b: u32,
    pub diameter: f32,
    pub length0_whole: u32,
    pub length0_frac: f32,
    pub status: u32,
    pub events: u32,
    pub plastic_strain: f32,
}

/// Float bit patterns, or a break record (shaders/layout.wgsl).
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BondHistory {
    pub d: [u32; 3],
    pub shear: [u32; 3],
    pub moment: [u32; 3],
}

#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct BondOut {
    pub force: [f32; 3],
    pub moment: [f32; 3],
}

/// The f32 twin of scene::BondModel lives beside the bond-law registry.
pub use crate::model::bond_laws::BondModelGpu as BondModel;

/// f32 twin of scene::PairConstants (shaders/model/hertz_mindlin.wgsl).
#[repr(C)]
#[derive(Copy, Clone, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct PairConstants {
    pub e_star: f32,
    pub g_star: f32,
    pub beta: f32,
    pub mu_s: f32,
    pub mu_r: f32,
    pub tangential_ratio: f32,
    pub yield_pressure: f32,
    pub yield_ratio: f32,
}

impl From<&crate::scene::PairConstants> for PairConstants {
    fn from(c: &crate::scene::PairConstants) -> Self {
        PairConstants {
            e_star: c.e_star as f32,
            g_star: c.g_star as f32,
            beta: c.beta as f32,
            mu_s: c.mu_s as f32,
            mu_r: c.mu_r as f32,
            tangential_ratio: c.tangential_ratio as f32,
            yield_pressure: c.yield_pressure as f32,
            yield_ratio: c.yield_ratio as f32,
        }
    }
}

/// A vec4 from a 3-vector and a fourth component.
pub fn vec4(v: glam::DVec3, w: f32) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, w]
}

/// A local position as whole quanta `h` plus an f32 offset (shaders/layout.wgsl, GridPoint).
pub fn to_grid(x: glam::DVec3, h: f64) -> ([i32; 4], [f32; 4]) {
    let q = (x / h).round();
    let off = (x - q * h).as_vec3();
    (
        [q.x as i32, q.y as i32, q.z as i32, 0],
        [off.x, off.y, off.z, 0.0],
    )
}

/// The f64 value of a grid point.
pub fn from_grid(grid: [i32; 4], off: [f32; 4], h: f64) -> glam::DVec3 {
    glam::DVec3::new(grid[0] as f64, grid[1] as f64, grid[2] as f64) * h + xyz(off)
}

/// The xyz of a vec4 in f64.
pub fn xyz(v: [f32; 4]) -> glam::DVec3 {
    glam::DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// A packed 3-vector in f32.
pub fn v3(v: glam::DVec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

/// A packed 3-vector in f64.
pub fn from_v3(v: [f32; 3]) -> glam::DVec3 {
    glam::DVec3::new(v[0] as f64, v[1] as f64, v[2] as f64)
}

/// The bits of a packed 3-vector, and back.
pub fn bits3(v: [f32; 3]) -> [u32; 3] {
    v.map(f32::to_bits)
}

pub fn floats3(u: [u32; 3]) -> [f32; 3] {
    u.map(f32::from_bits)
}

/// Compares a host struct (`size` bytes, `fields` as (name, byte offset)) with the WGSL struct
/// `name` of `module`: the Rust size must be the WGSL array stride, and the field names and
/// offsets the same. Says what differs.
pub fn check_wgsl_layout(
    module: &naga::Module,
    layouter: &naga::proc::Layouter,
    name: &str,
    size: usize,
    fields: &[(&str, usize)],
) -> Result<(), String> {
    let (handle, ty) = module
        .types
        .iter()
        .find(|(_, t)| t.name.as_deref() == Some(name))
        .ok_or_else(|| format!("struct {name} missing from WGSL"))?;
    let naga::TypeInner::Struct { members, span } = &ty.inner else {
        return Err(format!("{name} is not a struct"));
    };
    // An array stride is the size rounded up to the alignment: that is what Rust's size is.
    let stride = layouter[handle].to_stride() as usize;
    if size != stride {
        return Err(format!(
            "{name}: Rust size {size} vs WGSL stride {stride} (span {span})"
        ));
    }
    let wgsl: Vec<(&str, usize)> = members
        .iter()
        .map(|m| (m.name.as_deref().unwrap_or(""), m.offset as usize))
        .collect();
    if fields != wgsl {
        return Err(format!(
            "{name}: field names and offsets differ: Rust {fields:?}, WGSL {wgsl:?}"
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader;
    use crate::model::bond_elastic::ElasticLimits;
    use crate::model::bond_elastoplastic::PlasticLimits;
    use crate::model::bond_microcracking::CrackLimits;
    use crate::model::params::Parameters;
    use std::mem::{offset_of, size_of};

    macro_rules! fields {
        ($t:ty { $($f:ident),* $(,)? }) => {
            (stringify!($t), size_of::<$t>(), vec![$((stringify!($f), offset_of!($t, $f))),*])
        };
    }

    /// A parameter struct's GPU twin: 4-byte scalars in field order.
    fn params_layout<P: Parameters>(name: &'static str) -> HostLayout {
        let size = size_of::<P::Gpu>();
        assert_eq!(size, 4 * P::PARAMS.len(), "{name}: only 4-byte fields");
        let fields = P::PARAMS
            .iter()
            .enumerate()
            .map(|(k, p)| (p.key, 4 * k))
            .collect();
        (name, size, fields)
    }

    /// A struct's name, size and (field, offset) list.
    type HostLayout = (&'static str, usize, Vec<(&'static str, usize)>);

    /// Every host struct with its WGSL twin.
    fn host_layouts() -> Vec<HostLayout> {
        vec![
            fields!(Particle {
                radius,
                mass,
                inertia,
                packed
            }),
            fields!(Position { grid, off }),
            fields!(SceneParams {
                gravity,
                domain_lo,
                domain_hi,
                particle_base,
                particle_count,
                wall_base,
                wall_count,
                material_base,
                material_count,
                pair_base,
                bond_base,
                bond_count,
                local_damping,
                attractive,
                bonded_contact,
                quantum,
                seed_lo,
                seed_hi,
                external_forces,
                adhesion,
                pad0,
                pad1,
                pad2
            }),
            fields!(SceneStatus {
                started,
                steps,
                halted,
                before
            }),
            fields!(Control {
                paused,
                building,
                builds,
                particles,
                chunks,
                bucket_mask,
                gated_a,
                gated_b,
                gated_end,
                templates
            }),
            fields!(Chunk {
                first,
                count,
                csr,
                index,
                capacity,
                bond_window,
                block_base,
                block_count
            }),
            fields!(BondChunk {
                first,
                count,
                pad0,
                pad1
            }),
            fields!(Wall {
                point_grid,
                point_off,
                normal,
                velocity,
                travel_grid,
                travel_off,
                built,
                force,
                moment,
                kind,
                motion,
                material,
                scene,
                motion_params,
                partial_base,
                partial_count,
                lag,
                pad0
            }),
            fields!(ReduceBlock {
                wall,
                start,
                end,
                out
            }),
            fields!(PairConstants {
                e_star,
                g_star,
                beta,
                mu_s,
                mu_r,
                tangential_ratio,
                yield_pressure,
                yield_ratio
            }),
            fields!(Bond {
                a,
                b,
                diameter,
                length0_whole,
                length0_frac,
                status,
                events,
                plastic_strain
            }),
            fields!(BondHistory { d, shear, moment }),
            fields!(BondOut { force, moment }),
            fields!(BondModel {
                youngs,
                poisson,
                damping,
                law,
                elastic,
                elastoplastic,
                microcracking
            }),
            params_layout::<ElasticLimits>("ElasticLimits"),
            params_layout::<PlasticLimits>("PlasticLimits"),
            params_layout::<CrackLimits>("CrackLimits"),
        ]
    }

    #[test]
    fn host_structs_match_wgsl_layout() {
        let source = shader::library();
        let module = naga::front::wgsl::parse_str(&source).expect("library parses");
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).expect("layout");
        for (name, size, fields) in host_layouts() {
            check_wgsl_layout(&module, &layouter, name, size, &fields).unwrap_or_else(|e| panic!("{e}"));
        }
    }
}
