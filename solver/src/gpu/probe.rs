//! Runs WGSL model functions on the device over arrays of test inputs, so the model agreement
//! tests can compare each WGSL twin with its Rust function without building a scene.

use super::buffers::{Bound, Buffers};
use super::device::GpuDevice;
use super::kernels::{compile, groups};
use super::shader;
use crate::error::SolverError;

/// Runs `body` once per case on `gpu`. `body` is WGSL defining `fn probe(k: u32)`, which reads
/// 32-bit words from `input` and writes them to `output` (both `array<u32>`, declared here with
/// the whole model library, the constant `CASES` and the helpers `fin(i) -> f32`,
/// `vin(i) -> vec3<f32>`, `fout(i, f32)` and `vout(i, vec3<f32>)`, which move floats by their
/// bits). Returns `output_words` words of output.
pub fn run(
    gpu: &GpuDevice,
    body: &str,
    cases: u32,
    input: &[u32],
    output_words: usize,
) -> Result<Vec<u32>, SolverError> {
    let source = format!(
        "{}\nconst CASES: u32 = {cases}u;\n\
         @group(0) @binding(0) var<storage, read> input: array<u32>;\n\
         @group(0) @binding(1) var<storage, read_write> output: array<u32>;\n\
         fn fin(i: u32) -> f32 {{ return bitcast<f32>(input[i]); }}\n\
         fn vin(i: u32) -> vec3<f32> {{ return vec3<f32>(fin(i), fin(i + 1u), fin(i + 2u)); }}\n\
         fn fout(i: u32, v: f32) {{ output[i] = bitcast<u32>(v); }}\n\
         fn vout(i: u32, v: vec3<f32>) {{ fout(i, v.x); fout(i + 1u, v.y); fout(i + 2u, v.z); }}\n\
         {body}\n\
         @compute @workgroup_size(WG)\n\
         fn main(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {{\n\
             let k = linear_index(gid, nwg);\n\
             if k < CASES {{ probe(k); }}\n\
         }}\n",
        shader::library()
    );
    let kernels = compile(gpu, "probe", &source)?;
    let kernel = &kernels["main"];
    let mut buffers = Buffers::default();
    buffers.create_from(gpu, "input", input, Bound::Whole)?;
    buffers.create_zeroed::<u32>(gpu, "output", output_words, Bound::Whole)?;
    let group = kernel.bind(gpu, |name| buffers.binding(name))?;
    gpu.checked("running the probe", || {
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        {
            let mut pass = encoder.begin_compute_pass(&Default::default());
            pass.set_pipeline(&kernel.pipeline);
            pass.set_bind_group(0, &group, &[]);
            let [x, y, z] = groups(cases);
            pass.dispatch_workgroups(x, y, z);
        }
        gpu.queue.submit([encoder.finish()]);
    })?;
    buffers.read(gpu, "output", 0, output_words)
}
