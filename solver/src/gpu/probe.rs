//! Runs WGSL model functions on the device over arrays of test inputs, so the model agreement
//! tests can compare each WGSL twin with its Rust function without building a scene.

use super::buffers::{cast, Buffers};
use super::device::GpuDevice;
use super::kernels::{compile, groups};
use super::shader;
use crate::error::SolverError;

/// Runs `body` once per case on `gpu`. `body` is WGSL defining `fn probe(k: u32)`, which reads
/// `input: array<f32>` and writes `output: array<f32>` (both declared here, alongside the whole
/// model library and the constant `CASES`). Returns `output_words` words of output.
pub fn run(gpu: &GpuDevice, body: &str, cases: u32, input: &[f32], output_words: usize) -> Result<Vec<f32>, SolverError> {
    let source = format!(
        "{}\nconst CASES: u32 = {cases}u;\n\
         @group(0) @binding(0) var<storage, read> input: array<f32>;\n\
         @group(0) @binding(1) var<storage, read_write> output: array<f32>;\n\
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
    let mut buffers = Buffers::new();
    buffers.create_from(gpu, "input", input)?;
    buffers.create_zeroed::<f32>(gpu, "output", output_words)?;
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
    let out = buffers.read(gpu, &[("output", output_words * 4)])?;
    Ok(cast(&out[0]))
}
