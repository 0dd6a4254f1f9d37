//! Choosing a GPU adapter and opening a device on it.
//!
//! The device is opened with the adapter's own limits, not wgpu's portable defaults: the defaults
//! allow only eight storage buffers per shader stage and 128 MiB per binding, and the passes bind
//! more than eight arrays each.

use crate::error::SolverError;
use std::sync::atomic::{AtomicUsize, Ordering};

/// What `dembpm info` shows about one adapter.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct AdapterSummary {
    pub name: String,
    /// "Vulkan", "Metal", "Dx12", "Gl", ...
    pub backend: String,
    /// "DiscreteGpu", "IntegratedGpu", "VirtualGpu", "Cpu" or "Other".
    pub device_type: String,
    pub driver: String,
    /// A software rasteriser (lavapipe, WARP, SwiftShader): correct but slow.
    pub software: bool,
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}, {}", self.name, self.backend, self.device_type)?;
        if !self.driver.is_empty() {
            write!(f, ", {}", self.driver)?;
        }
        write!(f, ")")
    }
}

fn summary(info: &wgpu::AdapterInfo) -> AdapterSummary {
    AdapterSummary {
        name: info.name.clone(),
        backend: format!("{:?}", info.backend),
        device_type: format!("{:?}", info.device_type),
        driver: [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .cloned()
            .collect::<Vec<_>>()
            .join(" "),
        software: info.device_type == wgpu::DeviceType::Cpu,
    }
}

/// Which of several equally good adapters this process opens (the slot modulo their count).
/// Processes that share a node, such as MPI ranks, set their rank on the node here so that they
/// spread over its GPUs instead of all opening the first.
static ADAPTER_SLOT: AtomicUsize = AtomicUsize::new(0);

pub fn set_adapter_slot(slot: usize) {
    ADAPTER_SLOT.store(slot, Ordering::Relaxed);
}

/// Which adapters the backend may use.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum AdapterPreference {
    /// Any adapter that runs compute shaders, a software one included.
    Any,
    /// Only hardware: a software adapter counts as none (what `auto` wants).
    Hardware,
}

fn instance() -> wgpu::Instance {
    // Vulkan, Metal and DX12 by default: probing GL on a headless Linux machine prints display
    // warnings and never finds better compute. WGPU_BACKEND (e.g. "gl") overrides the choice.
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle();
    descriptor.backends = wgpu::Backends::PRIMARY;
    wgpu::Instance::new(descriptor.with_env())
}

fn usable(adapter: &wgpu::Adapter) -> bool {
    adapter
        .get_downlevel_capabilities()
        .flags
        .contains(wgpu::DownlevelFlags::COMPUTE_SHADERS | wgpu::DownlevelFlags::INDIRECT_EXECUTION)
}

/// Rank of an adapter: discrete before integrated before virtual before software, and Vulkan,
/// Metal or DX12 before GL (whose compute limits are tighter) for the same kind.
fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let api = if info.backend == wgpu::Backend::Gl { 1 } else { 0 };
    (kind, api)
}

/// The adapter of `slot` among `admitted` (best first): the slot, modulo their count, among those
/// as good as the best one (a node's identical GPUs), so that a lesser adapter is never taken
/// while a better one exists.
fn pick_for_slot<T>(mut admitted: Vec<T>, rank: impl Fn(&T) -> (u8, u8), slot: usize) -> Option<T> {
    let best = rank(admitted.first()?);
    admitted.retain(|a| rank(a) == best);
    let n = admitted.len();
    Some(admitted.swap_remove(slot % n))
}

/// Every adapter that can run the compute passes, best first.
pub fn list_adapters() -> Vec<AdapterSummary> {
    let mut found: Vec<wgpu::Adapter> =
        pollster::block_on(instance().enumerate_adapters(wgpu::Backends::all()))
            .into_iter()
            .filter(usable)
            .collect();
    found.sort_by_key(|a| rank(&a.get_info()));
    found.iter().map(|a| summary(&a.get_info())).collect()
}

/// An open device, its queue and what the adapter allows.
pub struct GpuDevice {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub limits: wgpu::Limits,
    pub adapter: AdapterSummary,
}

impl GpuDevice {
    /// Opens the best adapter that `preference` admits. The error says what was found instead.
    pub fn open(preference: AdapterPreference) -> Result<GpuDevice, SolverError> {
        let instance = instance();
        let mut adapters: Vec<wgpu::Adapter> =
            pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
                .into_iter()
                .filter(usable)
                .collect();
        adapters.sort_by_key(|a| rank(&a.get_info()));
        let all: Vec<AdapterSummary> = adapters.iter().map(|a| summary(&a.get_info())).collect();
        let admitted: Vec<wgpu::Adapter> = adapters
            .into_iter()
            .filter(|a| {
                preference == AdapterPreference::Any || a.get_info().device_type != wgpu::DeviceType::Cpu
            })
            .collect();
        let chosen = pick_for_slot(
            admitted,
            |a| rank(&a.get_info()),
            ADAPTER_SLOT.load(Ordering::Relaxed),
        );
        let Some(adapter) = chosen else {
            return Err(SolverError::Gpu(if all.is_empty() {
                "no GPU adapter found (no Vulkan, Metal, DX12 or GL driver with compute shaders); \
                 install a GPU driver, or mesa-vulkan-drivers for the software adapter, or use the CPU backend"
                    .to_string()
            } else {
                format!(
                    "no hardware GPU adapter found, only software ones: {}; ask for the gpu backend explicitly to use them",
                    all.iter().map(|a| a.to_string()).collect::<Vec<_>>().join("; ")
                )
            }));
        };
        let limits = adapter.limits();
        let info = summary(&adapter.get_info());
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("dembpm"),
            required_features: wgpu::Features::empty(),
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| SolverError::Gpu(format!("cannot open a device on {info}: {e}")))?;
        Ok(GpuDevice {
            device,
            queue,
            limits,
            adapter: info,
        })
    }

    /// Waits until the queue has finished all submitted work.
    pub fn wait(&self) -> Result<(), SolverError> {
        self.device
            .poll(wgpu::PollType::wait_indefinitely())
            .map(|_| ())
            .map_err(|e| SolverError::Gpu(format!("waiting for the device failed: {e}")))
    }

    /// Runs `f` and turns any validation or out-of-memory error it raised into a `SolverError`.
    pub fn checked<T>(&self, what: &str, f: impl FnOnce() -> T) -> Result<T, SolverError> {
        let oom = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let out = f();
        let v = pollster::block_on(validation.pop());
        let m = pollster::block_on(oom.pop());
        match (v, m) {
            (None, None) => Ok(out),
            (Some(e), _) | (None, Some(e)) => Err(SolverError::Gpu(format!("{what}: {e}"))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::pick_for_slot;

    #[test]
    fn slots_take_the_best_adapters_in_turn() {
        // Two discrete GPUs (rank (0, 0)) and a software adapter (4, 0), best first.
        let adapters = || vec![("gpu0", (0, 0)), ("gpu1", (0, 0)), ("lavapipe", (4, 0))];
        let name = |slot| pick_for_slot(adapters(), |a| a.1, slot).map(|a| a.0);
        assert_eq!(name(0), Some("gpu0"));
        assert_eq!(name(1), Some("gpu1"));
        assert_eq!(
            name(2),
            Some("gpu0"),
            "a third rank shares the first GPU, not the software one"
        );
        assert_eq!(
            pick_for_slot(vec![("lavapipe", (4, 0))], |a| a.1, 5).map(|a| a.0),
            Some("lavapipe")
        );
        assert_eq!(pick_for_slot(Vec::<(&str, (u8, u8))>::new(), |a| a.1, 0), None);
    }
}
