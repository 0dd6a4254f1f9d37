//! One interface to both backends, and the choice between them (api.md: `--backend cpu|gpu|auto`).

use crate::cpu::CpuBackend;
use crate::error::SolverError;
use crate::gpu::{AdapterPreference, AdvanceTimes, GpuBackend};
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
    /// Runs `steps` steps of `scene`, reading back from a device only the walls, the clock, the
    /// bond tallies and the kinetic energy (Scene::unsynced) until `sync`. For the CPU, `advance`.
    fn advance_lean(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        self.advance(scene, steps)
    }
    /// Brings back what lean advances left on a device.
    fn sync(&mut self, _scene: &mut Scene) -> Result<(), SolverError> {
        Ok(())
    }
    /// Bytes this backend holds on a device (0 for the CPU).
    fn device_bytes(&self) -> u64;
    /// Where the time of the last advance went, for a backend that splits it between a device
    /// and the host.
    fn last_times(&self) -> Option<AdvanceTimes> {
        None
    }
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
        let results: Vec<Result<(), SolverError>> = scenes
            .par_iter_mut()
            .map(|s| CpuBackend::advance(this, s, steps))
            .collect();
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

    fn advance_lean(&mut self, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
        GpuBackend::advance_lean(self, scene, steps)
    }

    fn sync(&mut self, scene: &mut Scene) -> Result<(), SolverError> {
        GpuBackend::sync(self, scene)
    }

    fn device_bytes(&self) -> u64 {
        GpuBackend::device_bytes(self)
    }

    fn last_times(&self) -> Option<AdvanceTimes> {
        Some(GpuBackend::last_times(self))
    }
}

/// Which backend a run asks for.
#[derive(Copy, Clone, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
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
            other => Err(SolverError::invalid(
                "backend",
                other,
                "must be \"cpu\", \"gpu\" or \"auto\"",
            )),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Interaction, Material};
    use glam::DVec3;

    fn pair(speed: f64) -> Scene {
        let mut s = Scene::new();
        let m = s.add_material(Material::new("glass", 2800.0, 48e9, 0.2).unwrap());
        s.set_interaction(m, m, Interaction::new(0.7, 0.3, 0.0).unwrap())
            .unwrap();
        for (x, v) in [(-1.05e-2, speed), (1.05e-2, -speed)] {
            let p = s.add_sphere(DVec3::new(x, 1e-3, 0.0), 1e-2, m).unwrap();
            s.particles.velocity[p.index()] = DVec3::new(v, 0.0, 0.0);
        }
        s.options.dt = Some(1e-7);
        s
    }

    #[test]
    fn cpu_batch_equals_scenes_run_alone() {
        let mut batch: Vec<Scene> = [1.0, 2.0, 3.0].iter().map(|&v| pair(v)).collect();
        let mut alone = batch.clone();
        let mut cpu = CpuBackend::new(Some(2)).unwrap();
        cpu.advance_batch(&mut batch, 400).unwrap();
        for s in alone.iter_mut() {
            Backend::advance(&mut cpu, s, 400).unwrap();
        }
        for (b, a) in batch.iter().zip(&alone) {
            assert_eq!(b.particles.position, a.particles.position);
            assert_eq!(b.particles.velocity, a.particles.velocity);
        }
        assert_eq!(cpu.name(), "cpu");
        assert_eq!(cpu.adapter(), None);
    }

    #[test]
    fn backend_names_parse() {
        assert_eq!("auto".parse::<BackendKind>().unwrap(), BackendKind::Auto);
        assert!("fast"
            .parse::<BackendKind>()
            .unwrap_err()
            .to_string()
            .contains("backend"));
        // The CPU backend is always there.
        assert_eq!(select(BackendKind::Cpu).unwrap().name(), "cpu");
    }

    #[test]
    fn auto_never_picks_a_software_adapter() {
        let b = select(BackendKind::Auto).unwrap();
        if let Some(adapter) = b.adapter() {
            assert!(!adapter.contains(", Cpu"), "auto chose {adapter}");
        }
        println!("auto: {} {:?}", b.name(), b.adapter());
    }
}
