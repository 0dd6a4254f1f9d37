//! The one place where scenes meet a backend: scenes, rigs and batches all go through [`with`],
//! which opens the solver's backend for a kind (`backend::select`) once per run and keeps it.

use crate::interrupt;
use dembpm_solver::backend::{select, Backend};
use dembpm_solver::health;
use dembpm_solver::scene::Scene;
use dembpm_solver::SolverError;
use std::cell::RefCell;

pub use dembpm_solver::backend::BackendKind;

/// `--backend` on the command line: the solver's names, so its message explains a typo.
pub fn parse(name: &str) -> Result<BackendKind, String> {
    name.parse().map_err(|e: SolverError| e.to_string())
}

thread_local! {
    /// Opening a backend is expensive (a GPU compiles its kernels, `auto` probes for adapters),
    /// so each kind is opened once and kept. A script runs on one thread, hence thread-local: the
    /// backends need not be shareable between threads.
    static OPEN: RefCell<Vec<(BackendKind, Box<dyn Backend>)>> = const { RefCell::new(Vec::new()) };
}

/// Runs `work` on the backend of `kind`, opening it on first use. `work` must not call `with`.
pub fn with<T>(
    kind: BackendKind,
    work: impl FnOnce(&mut dyn Backend) -> Result<T, SolverError>,
) -> Result<T, SolverError> {
    OPEN.with(|open| {
        let mut open = open.borrow_mut();
        let k = match open.iter().position(|(k, _)| *k == kind) {
            Some(k) => k,
            None => {
                open.push((kind, select(kind)?));
                open.len() - 1
            }
        };
        work(open[k].1.as_mut())
    })
}

/// Advances one scene, unless Ctrl-C asked the command to stop (interrupt.rs).
pub fn advance(backend: &mut dyn Backend, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
    interrupt::check()?;
    backend.advance(scene, steps)
}

/// `advance`, reading back from a device only what a rig samples until `Backend::sync`.
pub fn advance_lean(backend: &mut dyn Backend, scene: &mut Scene, steps: u64) -> Result<(), SolverError> {
    interrupt::check()?;
    backend.advance_lean(scene, steps)
}

/// Advances independent scenes as one batch and answers for each, as the rigs' batch loop needs:
/// a scene that cannot run (no time step, a missing interaction) is set aside so that it does not
/// stop the others, and when the batch reports a failure — the backends name only the first —
/// each scene is checked on its own, so the healthy ones go on.
pub fn advance_each(
    backend: &mut dyn Backend,
    scenes: &mut [Scene],
    steps: u64,
) -> Vec<Result<(), SolverError>> {
    if let Err(stopped) = interrupt::check() {
        return scenes.iter().map(|_| Err(stopped.clone())).collect();
    }
    let mut results: Vec<Result<(), SolverError>> = scenes.iter().map(Scene::validate).collect();
    let runnable: Vec<usize> = (0..scenes.len()).filter(|&k| results[k].is_ok()).collect();
    let domains: Vec<_> = runnable
        .iter()
        .map(|&k| health::fixed_domain(&mut scenes[k]))
        .collect();
    let mut batch: Vec<Scene> = runnable.iter().map(|&k| std::mem::take(&mut scenes[k])).collect();
    let outcome = backend.advance_batch(&mut batch, steps);
    for ((&k, scene), domain) in runnable.iter().zip(batch).zip(&domains) {
        scenes[k] = scene;
        if outcome.is_err() {
            results[k] = health::check(&scenes[k], domain);
        }
    }
    if let Err(e) = outcome {
        // A failure no single scene shows (e.g. the device was lost) fails the whole batch.
        if runnable.iter().all(|&k| results[k].is_ok()) {
            for &k in &runnable {
                results[k] = Err(e.clone());
            }
        }
    }
    results
}
