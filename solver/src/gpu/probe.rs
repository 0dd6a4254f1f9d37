//! Runs WGSL model functions on the device over arrays of typed test inputs, so the model
//! agreement tests (tests/agree_*.rs) can compare each WGSL twin with its Rust function without
//! building a scene.
//!
//! A probe's input and output are records: `#[repr(C)]` Pod structs declared with
//! [`probe_record!`](crate::probe_record), whose fields are f32, u32, arrays of them, the GPU
//! twins of the model parameter structs or other records. The WGSL struct of each record is
//! written from the same field list, and before the kernel runs naga's layout of it is compared
//! with Rust's, field by field, so a record that the device would read differently fails, naming
//! the record and both layouts, instead of producing garbage. Every field is 4-byte aligned (a 3-vector is an
//! `array<f32, 3>`, not a vec3, whose storage alignment is 16), so the two layouts agree without
//! padding.

use super::buffers::{Bound, Buffers};
use super::device::GpuDevice;
use super::kernels::{compile, groups};
use super::layout::{self, check_wgsl_layout};
use super::shader;
use crate::error::SolverError;
use crate::model::bond_laws::BondModelGpu;
use bytemuck::Pod;
use wgpu::naga;

/// A record's WGSL struct and its host layout.
pub struct Declaration {
    pub name: &'static str,
    /// The struct and any WGSL helpers that come with it.
    pub text: String,
    pub size: usize,
    /// (field, byte offset) in order.
    pub fields: Vec<(&'static str, usize)>,
}

/// A host type with a WGSL twin of the same layout.
pub trait WgslType {
    /// The type as WGSL names it.
    fn wgsl() -> String;
    /// Adds the declarations this type needs (its fields' before its own) to `out`, each once.
    /// Types of the shader library need none.
    fn declare(_out: &mut Vec<Declaration>) {}
}

macro_rules! library_types {
    ($($t:ty => $name:literal),* $(,)?) => {
        $(impl WgslType for $t {
            fn wgsl() -> String {
                $name.into()
            }
        })*
    };
}

library_types! {
    f32 => "f32",
    u32 => "u32",
    layout::PairConstants => "PairConstants",
    BondModelGpu => "BondModel",
}

impl<T: WgslType, const N: usize> WgslType for [T; N] {
    fn wgsl() -> String {
        format!("array<{}, {N}>", T::wgsl())
    }
    fn declare(out: &mut Vec<Declaration>) {
        T::declare(out)
    }
}

/// Declares a probe record: the struct (`#[repr(C)]`, Pod) and its WGSL twin, optionally with
/// WGSL helpers that use it (`wgsl: "fn ..."`), which go into every probe whose records include
/// it. The WGSL struct takes the Rust name, which must therefore differ from the library's
/// structs (a clash fails to compile, naming the struct).
#[macro_export]
macro_rules! probe_record {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident {
            $( $(#[$fmeta:meta])* $field:ident : $ty:ty ),* $(,)?
        }
        $(wgsl: $helpers:expr)?
    ) => {
        $(#[$meta])*
        #[repr(C)]
        #[derive(Copy, Clone, Debug, bytemuck::Pod, bytemuck::Zeroable)]
        $vis struct $name {
            $( $(#[$fmeta])* pub $field: $ty, )*
        }

        impl $crate::gpu::probe::WgslType for $name {
            fn wgsl() -> String {
                stringify!($name).into()
            }
            fn declare(out: &mut Vec<$crate::gpu::probe::Declaration>) {
                use $crate::gpu::probe::WgslType;
                $( <$ty as WgslType>::declare(out); )*
                if out.iter().any(|d| d.name == stringify!($name)) {
                    return;
                }
                let members: Vec<String> = vec![
                    $( format!("    {}: {},", stringify!($field), <$ty as WgslType>::wgsl()) ),*
                ];
                let helpers: &[&str] = &[$($helpers)?];
                out.push($crate::gpu::probe::Declaration {
                    name: stringify!($name),
                    text: format!(
                        "struct {} {{\n{}\n}}\n{}\n",
                        stringify!($name),
                        members.join("\n"),
                        helpers.concat()
                    ),
                    size: std::mem::size_of::<$name>(),
                    fields: vec![$( (stringify!($field), std::mem::offset_of!($name, $field)) ),*],
                });
            }
        }
    };
}

/// Runs `body` once per input on `gpu` and returns one output per input. `body` is WGSL defining
/// `fn probe(i: ProbeIn) -> ProbeOut`, where ProbeIn and ProbeOut stand for the records `I` and
/// `O`; it sees the whole model library and `v3(array<f32, 3>) -> vec3<f32>` and
/// `a3(vec3<f32>) -> array<f32, 3>`, which move 3-vectors in and out of records.
pub fn run<I: WgslType + Pod, O: WgslType + Pod>(
    gpu: &GpuDevice,
    body: &str,
    inputs: &[I],
) -> Result<Vec<O>, SolverError> {
    let source = source::<I, O>(body, inputs.len())?;
    let kernels = compile(gpu, "probe", &source)?;
    let kernel = &kernels["main"];
    let mut buffers = Buffers::default();
    buffers.create_from(gpu, "input", inputs, Bound::Whole)?;
    buffers.create_zeroed::<O>(gpu, "output", inputs.len(), Bound::Whole)?;
    let group = kernel.bind(gpu, |name| buffers.binding(name))?;
    gpu.checked("running the probe", || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&kernel.pipeline);
            pass.set_bind_group(0, &group, &[]);
            let [x, y, z] = groups(inputs.len() as u32);
            pass.dispatch_workgroups(x, y, z);
        }
        gpu.queue.submit([encoder.finish()]);
    })?;
    buffers.read(gpu, "output", 0, inputs.len())
}

/// The probe's module, its records checked against their Rust layouts.
fn source<I: WgslType, O: WgslType>(body: &str, cases: usize) -> Result<String, SolverError> {
    let mut records = Vec::new();
    I::declare(&mut records);
    O::declare(&mut records);
    let declarations: String = records.iter().map(|d| d.text.as_str()).collect();
    let source = format!(
        "{}\n\
         fn v3(a: array<f32, 3>) -> vec3<f32> {{ return vec3<f32>(a[0], a[1], a[2]); }}\n\
         fn a3(v: vec3<f32>) -> array<f32, 3> {{ return array<f32, 3>(v.x, v.y, v.z); }}\n\
         {declarations}\
         alias ProbeIn = {};\n\
         alias ProbeOut = {};\n\
         const CASES: u32 = {}u;\n\
         @group(0) @binding(0) var<storage, read> input: array<ProbeIn>;\n\
         @group(0) @binding(1) var<storage, read_write> output: array<ProbeOut>;\n\
         {body}\n\
         @compute @workgroup_size(WG)\n\
         fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {{\n\
             let k = linear_index(gid, nwg);\n\
             if k < CASES {{ output[k] = probe(input[k]); }}\n\
         }}\n",
        shader::library(),
        I::wgsl(),
        O::wgsl(),
        cases
    );
    check_records(&source, &records)?;
    Ok(source)
}

/// Every record's WGSL layout against its Rust one.
fn check_records(source: &str, records: &[Declaration]) -> Result<(), SolverError> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| SolverError::Gpu(format!("probe WGSL does not parse: {}", e.emit_to_string(source))))?;
    let mut layouter = naga::proc::Layouter::default();
    layouter
        .update(module.to_ctx())
        .map_err(|e| SolverError::Gpu(format!("probe WGSL has no layout: {e}")))?;
    for d in records {
        check_wgsl_layout(&module, &layouter, d.name, d.size, &d.fields)
            .map_err(|e| SolverError::Gpu(format!("probe record {e}")))?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::probe_record! {
        struct Inner {
            a: f32,
            v: [f32; 3],
        }
        wgsl: "fn inner_v(i: Inner) -> vec3<f32> { return v3(i.v); }"
    }

    crate::probe_record! {
        struct Outer {
            first: Inner,
            model: BondModelGpu,
            seed: [u32; 2],
            grid: [[f32; 3]; 2],
            second: Inner,
        }
    }

    const ECHO: &str = "fn probe(i: ProbeIn) -> ProbeOut { return i; }";

    #[test]
    fn nested_records_are_declared_once_and_match() {
        let source = source::<Outer, Outer>(ECHO, 1).expect("the records match their WGSL");
        assert_eq!(source.matches("struct Inner {").count(), 1);
        assert_eq!(source.matches("fn inner_v").count(), 1);
        assert!(source.contains("    grid: array<array<f32, 3>, 2>,"));
        crate::gpu::kernels::entry_bindings(&source).expect("the probe validates");
    }

    /// A record the device would read with other offsets than the host's is refused by name.
    #[test]
    fn a_record_that_the_device_reads_differently_is_refused() {
        #[repr(C)]
        #[derive(Copy, Clone, bytemuck::Pod, bytemuck::Zeroable)]
        struct Packed {
            a: f32,
            v: [f32; 3],
        }
        impl WgslType for Packed {
            fn wgsl() -> String {
                "Packed".into()
            }
            // A vec3 in storage is 16-byte aligned: WGSL puts `v` at 16, Rust at 4.
            fn declare(out: &mut Vec<Declaration>) {
                out.push(Declaration {
                    name: "Packed",
                    text: "struct Packed { a: f32, v: vec3<f32> }\n".into(),
                    size: std::mem::size_of::<Packed>(),
                    fields: vec![("a", 0), ("v", 4)],
                });
            }
        }
        let e = source::<Packed, u32>("fn probe(i: ProbeIn) -> ProbeOut { return 0u; }", 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("probe record Packed"), "{e}");
    }
}
