//! Ctrl-C (SIGINT). The first one asks the running work to stop: a simulation stops before its
//! next chunk of steps (a sample interval of a rig, at most a hundredth of a `step` call), a script
//! stops at its next operation, and the command then ends with [`STOPPED`]: `dembpm script`
//! writes its manifest with `stopped_by: interrupt` and exits with 130, the REPL drops the command
//! and goes on. A second Ctrl-C while the first is pending ends the process at once, with 130.

use dembpm_solver::SolverError;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};

/// What an interrupted command ends with.
pub const STOPPED: &str = "interrupted by Ctrl-C";

/// The exit code of a command stopped by Ctrl-C (128 + SIGINT, as shells report it).
pub const EXIT_CODE: u8 = 130;

static REQUESTED: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Catches SIGINT from now on. Without it (a failed registration) Ctrl-C ends the process as usual.
pub fn install() {
    let flag = REQUESTED.get_or_init(|| Arc::new(AtomicBool::new(false)));
    let sigint = signal_hook::consts::SIGINT;
    // The first registration exits on a signal that finds the flag already set, the second sets it.
    let _ = signal_hook::flag::register_conditional_shutdown(sigint, EXIT_CODE.into(), Arc::clone(flag))
        .and_then(|_| signal_hook::flag::register(sigint, Arc::clone(flag)));
}

pub fn requested() -> bool {
    REQUESTED.get().is_some_and(|f| f.load(Ordering::Relaxed))
}

/// The REPL is ready for the next command.
pub fn clear() {
    if let Some(f) = REQUESTED.get() {
        f.store(false, Ordering::Relaxed);
    }
}

/// An error once Ctrl-C was pressed: simulations call it before each chunk of steps.
pub fn check() -> Result<(), SolverError> {
    if requested() {
        Err(SolverError::Io(STOPPED.into()))
    } else {
        Ok(())
    }
}
