//! The one place that decides what advances scenes: scenes, rigs and batches all ask [`select`].
//!
//! This build has the CPU backend only; `auto` resolves to it and `gpu` is refused with a clear
//! message. When the solver offers its own backend selection, [`select`] and [`Backend`] become a
//! thin wrapper of it and nothing else in the interpreter changes.

use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use rayon::prelude::*;

/// What a user asks for (`--backend`, `scene(#{ backend })`, rig options).
#[derive(Copy, Clone, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BackendKind {
    Cpu,
    Gpu,
    Auto,
}

impl BackendKind {
    pub fn parse(name: &str) -> Result<Self, SolverError> {
        match name {
            "cpu" => Ok(BackendKind::Cpu),
            "gpu" => Ok(BackendKind::Gpu),
            "auto" => Ok(BackendKind::Auto),
            other => Err(SolverError::invalid("backend", other, "expected \"cpu\", \"gpu\" or \"auto\"")),
        }
    }
}

/// A backend ready to advance scenes.
pub struct Backend {
    cpu: CpuBackend,
}

pub fn select(kind: BackendKind) -> Result<Backend, SolverError> {
    match kind {
        BackendKind::Cpu | BackendKind::Auto => Ok(Backend { cpu: CpuBackend::new(None)? }),
        BackendKind::Gpu => Err(SolverError::invalid("backend", "gpu", "no GPU backend in this build")),
    }
}

impl Backend {
    /// The name recorded in manifests.
    pub fn name(&self) -> &'static str {
        "cpu"
    }

    /// The GPU adapter in use, if any.
    pub fn adapter(&self) -> Option<String> {
        None
    }

    pub fn threads(&self) -> usize {
        self.cpu.threads()
    }

    pub fn advance(&self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        self.cpu.advance(scene, steps)
    }

    /// Advances independent scenes together: on the CPU each scene is one parallel task (and
    /// parallel inside as well), so a batch keeps every core busy even when its scenes are small.
    pub fn advance_batch(&self, scenes: &mut [Scene], steps: u64) -> Vec<Result<(), SolverError>> {
        scenes.par_iter_mut().map(|scene| self.cpu.advance(scene, steps)).collect()
    }
}
