//! One interface to both backends, and the choice between them (api.md: `--backend cpu|gpu|auto`).

use crate::cpu::CpuBackend;
use crate::error::SolverError;
use crate::gpu::{AdapterPreference, GpuBackend};
use crate::scene::Scene;
use rayon::prelude::*;

/// Advances scenes. Both backends run the same stage order (physics.md §4).
pub trait Backend {
    /// "cpu" or "gpu".
    fn name(&self) -> String;
    /// The GPU adapter in use, if any.
    fn adapter(&self) -> Option<String>;
    /// Runs `steps` steps of `scene`.
    fn advance(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError>;
    /// Runs `steps` steps of every scene; the scenes are independent. On failure the other
    /// scenes have still advanced; the error is the first failing scene's.
    fn advance_batch(&mut self, scenes: &mut [Scene], steps: u64) -> Result<(), SolverError>;
    /// Bytes this backend holds on a device (0 for the CPU).
    fn device_bytes(&self) -> u64;
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        "cpu".into()
    }

    fn adapter(&self) -> Option<String> {
        None
    }

    fn advance(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        CpuBackend::advance(self, scene, steps)
    }

    /// Scenes in parallel, one rayon task each (a scene's own passes split further).
    fn advance_batch(&mut self, scenes: &mut [Scene], steps: u64) -> Result<(), SolverError> {
        let this = &*self;
        let results: Vec<Result<(), SolverError>> =
            scenes.par_iter_mut().map(|s| CpuBackend::advance(this, s, steps)).collect();
        results.into_iter().collect()
    }

    fn device_bytes(&self) -> u64 {
        0
    }
}

impl Backend for GpuBackend {
    fn name(&self) -> String {
        "gpu".into()
    }

    fn adapter(&self) -> Option<String> {
        Some(GpuBackend::adapter(self).to_string())
    }

    fn advance(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        GpuBackend::advance(self, scene, steps)
    }

    fn advance_batch(&mut self, scenes: &mut [Scene], steps: u64) -> Result<(), SolverError> {
        GpuBackend::advance_batch(self, scenes, steps)
    }

    fn device_bytes(&self) -> u64 {
        GpuBackend::device_bytes(self)
    }
}

/// Which backend a run asks for.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum BackendKind {
    Cpu,
    /// Any GPU adapter, a software one included; an error if there is none.
    Gpu,
    /// A hardware GPU if there is one, else the CPU.
    Auto,
}

impl std::str::FromStr for BackendKind {
    type Err = SolverError;

    fn from_str(s: &str) -> Result<Self, SolverError> {
        match s {
            "cpu" => Ok(BackendKind::Cpu),
            "gpu" => Ok(BackendKind::Gpu),
            "auto" => Ok(BackendKind::Auto),
            other => Err(SolverError::invalid("backend", other, "must be \"cpu\", \"gpu\" or \"auto\"")),
        }
    }
}

/// The backend for `kind`: the CPU one uses rayon's global pool.
pub fn select(kind: BackendKind) -> Result<Box<dyn Backend>, SolverError> {
    match kind {
        BackendKind::Cpu => Ok(Box::new(CpuBackend::new(None)?)),
        BackendKind::Gpu => Ok(Box::new(GpuBackend::new(AdapterPreference::Any)?)),
        BackendKind::Auto => match GpuBackend::new(AdapterPreference::Hardware) {
            Ok(gpu) => Ok(Box::new(gpu)),
            Err(_) => Ok(Box::new(CpuBackend::new(None)?)),
        },
    }
}
