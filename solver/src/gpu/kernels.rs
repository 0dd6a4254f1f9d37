//! Compiled kernels, kept apart from the buffers they run on. Each entry point knows the names of
//! the bindings it uses (read from the WGSL by naga), so a dispatch binds buffers by name and no
//! binding number is written twice.

use super::device::GpuDevice;
use super::shader;
use crate::error::SolverError;
use std::collections::HashMap;
use wgpu::naga;

/// One entry point: its pipeline and the (name, binding) pairs it uses.
pub struct Kernel {
    pub label: String,
    pub pipeline: wgpu::ComputePipeline,
    pub bindings: Bindings,
}

impl Kernel {
    /// A bind group for this kernel, each binding resolved by name. Names the missing one.
    pub fn bind<'a>(
        &self,
        gpu: &GpuDevice,
        resolve: impl Fn(&str) -> Option<wgpu::BindingResource<'a>>,
    ) -> Result<wgpu::BindGroup, SolverError> {
        let mut entries = Vec::with_capacity(self.bindings.len());
        for (name, binding) in &self.bindings {
            let resource = resolve(name).ok_or_else(|| {
                SolverError::Gpu(format!("kernel `{}` needs a buffer named `{name}`", self.label))
            })?;
            entries.push(wgpu::BindGroupEntry {
                binding: *binding,
                resource,
            });
        }
        gpu.checked(&format!("binding kernel `{}`", self.label), || {
            gpu.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(&self.label),
                layout: &self.pipeline.get_bind_group_layout(0),
                entries: &entries,
            })
        })
    }
}

/// (name, binding number) of each global an entry point uses.
pub type Bindings = Vec<(String, u32)>;

/// Entry points and the names of the global bindings each one uses, from naga's analysis.
pub fn entry_bindings(source: &str) -> Result<Vec<(String, Bindings)>, SolverError> {
    let module = naga::front::wgsl::parse_str(source)
        .map_err(|e| SolverError::Gpu(format!("WGSL does not parse: {}", e.emit_to_string(source))))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| SolverError::Gpu(format!("WGSL does not validate: {}", e.emit_to_string(source))))?;
    let mut out = Vec::new();
    for (index, ep) in module.entry_points.iter().enumerate() {
        let uses = info.get_entry_point(index);
        let mut names = Vec::new();
        for (handle, var) in module.global_variables.iter() {
            if let (Some(rb), false) = (&var.binding, uses[handle].is_empty()) {
                if rb.group != 0 {
                    return Err(SolverError::Gpu(format!(
                        "entry `{}`: only bind group 0 is used",
                        ep.name
                    )));
                }
                let name = var.name.clone().unwrap_or_default();
                names.push((name, rb.binding));
            }
        }
        out.push((ep.name.clone(), names));
    }
    Ok(out)
}

/// All entry points of one module, compiled.
pub fn compile(gpu: &GpuDevice, label: &str, source: &str) -> Result<HashMap<String, Kernel>, SolverError> {
    let entries = entry_bindings(source)?;
    let module = gpu.checked(&format!("compiling `{label}`"), || {
        gpu.device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(label),
            source: wgpu::ShaderSource::Wgsl(source.into()),
        })
    })?;
    let mut kernels = HashMap::new();
    for (entry, bindings) in entries {
        let full = format!("{label}::{entry}");
        let pipeline = gpu.checked(&format!("creating pipeline `{full}`"), || {
            gpu.device
                .create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                    label: Some(&full),
                    layout: None,
                    module: &module,
                    entry_point: Some(&entry),
                    compilation_options: Default::default(),
                    cache: None,
                })
        })?;
        kernels.insert(
            entry,
            Kernel {
                label: full,
                pipeline,
                bindings,
            },
        );
    }
    Ok(kernels)
}

/// Every pass compiled once per device.
pub struct Kernels {
    passes: HashMap<String, HashMap<String, Kernel>>,
}

impl Kernels {
    pub fn new(gpu: &GpuDevice) -> Result<Self, SolverError> {
        let mut passes = HashMap::new();
        for (name, _) in shader::PASSES {
            let source = shader::pass_module(name).expect("listed pass");
            passes.insert(name.to_string(), compile(gpu, name, &source)?);
        }
        Ok(Kernels { passes })
    }

    /// The kernel `entry` of `pass`; both names are fixed in the code, so a miss is a bug.
    pub fn get(&self, pass: &str, entry: &str) -> &Kernel {
        self.passes
            .get(pass)
            .and_then(|p| p.get(entry))
            .unwrap_or_else(|| panic!("no kernel {pass}::{entry}"))
    }
}

/// Workgroups for `threads` threads, split over two dimensions when one would exceed the limit.
pub fn groups(threads: u32) -> [u32; 3] {
    let g = threads.div_ceil(shader::WORKGROUP);
    split_groups(g)
}

/// `g` workgroups as (x, y, 1) with x ≤ MAX_GROUPS_X; kernels linearise the index.
pub fn split_groups(g: u32) -> [u32; 3] {
    if g <= shader::MAX_GROUPS_X {
        [g, 1, 1]
    } else {
        let y = g.div_ceil(shader::MAX_GROUPS_X);
        [g.div_ceil(y), y, 1]
    }
}
