//! Getting a GPU in a test: lavapipe counts as an adapter. Without any adapter the test prints a
//! notice and passes, unless DEMBPM_REQUIRE_GPU=1 asks for the GPU tests to be real.

#![allow(dead_code)] // each test file uses one of the two helpers

use dembpm_solver::gpu::{AdapterPreference, GpuBackend, GpuDevice};
use dembpm_solver::SolverError;

fn or_skip<T>(test: &str, got: Result<T, SolverError>) -> Option<T> {
    match got {
        Ok(x) => Some(x),
        Err(e) if std::env::var("DEMBPM_REQUIRE_GPU").is_ok_and(|v| v == "1") => {
            panic!("{test}: DEMBPM_REQUIRE_GPU=1 but no GPU: {e}")
        }
        Err(e) => {
            println!("{test}: skipped, no GPU ({e})");
            None
        }
    }
}

/// The GPU backend on any adapter.
pub fn gpu_backend(test: &str) -> Option<GpuBackend> {
    let b = or_skip(test, GpuBackend::new(AdapterPreference::Any))?;
    println!("{test}: running on {}", b.adapter());
    Some(b)
}

/// A bare device, for kernels that are not the backend's.
pub fn gpu_device(test: &str) -> Option<GpuDevice> {
    let d = or_skip(test, GpuDevice::open(AdapterPreference::Any))?;
    println!("{test}: running on {}", d.adapter);
    Some(d)
}
