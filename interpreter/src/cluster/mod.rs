//! Batches spread over MPI ranks (docs/cluster.md). Built with `--features mpi` and started under
//! a launcher (`mpirun`, `srun`), rank 0 runs the command and every other rank serves: each
//! `run_spt_batch` of two or more runs is dealt out round-robin (run k to rank k mod R), every
//! rank advances its share on its own backend, and rank 0 puts the results back in order. A run's
//! result does not depend on the runs it is batched with, so the outcome is the one-process one.
//!
//! Without the feature, or outside a launcher, there is one process and [`spread`] runs the whole
//! batch here.

#[cfg(feature = "mpi")]
mod ranks;

use crate::backend::BackendKind;
use dembpm_solver::rig::spt::{SptOutcome, SptRun};
use dembpm_solver::SolverError;
use serde::{Deserialize, Serialize};

/// What this process does in the job.
pub enum Role {
    /// Runs the command: the only process, or rank 0 of a launched job.
    Lead,
    /// Serves rank 0's batches until it finishes: the exit code when done.
    #[cfg_attr(not(feature = "mpi"), allow(dead_code))]
    Served(std::process::ExitCode),
}

/// Where one rank runs: what `dembpm info` prints and the manifest records.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct RankPlace {
    pub rank: usize,
    pub host: String,
    /// Its place among the ranks of its host, which picks its GPU and its share of the cores.
    pub local_rank: usize,
    pub local_ranks: usize,
    pub cpu_threads: usize,
    /// The backend it opens and, for a GPU, the adapter.
    pub backend: String,
    pub adapter: Option<String>,
}

/// The results of a batch, one per run, as `solve` gives them.
pub type BatchResults = Result<Vec<SptOutcome>, SolverError>;

/// Joins the job the process was launched into, if any; ranks other than 0 serve here until
/// rank 0 finishes. Call once, before any thread pool or backend exists.
pub fn join() -> Role {
    #[cfg(feature = "mpi")]
    return ranks::join();
    #[cfg(not(feature = "mpi"))]
    Role::Lead
}

/// Rank 0 is done: the serving ranks stop and MPI is finalised. Nothing without a job.
pub fn finish() {
    #[cfg(feature = "mpi")]
    ranks::finish();
}

/// Runs `runs` over the job's ranks, `here` doing this process's share; without a job, or for
/// a batch of one, `here` runs them all.
pub fn spread(
    kind: BackendKind,
    runs: Vec<SptRun>,
    here: &mut dyn FnMut(Vec<SptRun>) -> BatchResults,
) -> BatchResults {
    #[cfg(feature = "mpi")]
    return ranks::spread(kind, runs, here);
    #[cfg(not(feature = "mpi"))]
    {
        let _ = kind;
        here(runs)
    }
}

/// Each rank's place with the backend of `kind`, rank 0 first; `None` without a job.
pub fn places(kind: BackendKind) -> Option<Vec<RankPlace>> {
    #[cfg(feature = "mpi")]
    return ranks::places(kind);
    #[cfg(not(feature = "mpi"))]
    {
        let _ = kind;
        None
    }
}

/// How many runs each rank has been given so far, rank 0 first; `None` without a job.
pub fn dealt() -> Option<Vec<u64>> {
    #[cfg(feature = "mpi")]
    return ranks::dealt();
    #[cfg(not(feature = "mpi"))]
    None
}

/// Whether this build can join an MPI job.
pub const BUILT_IN: bool = cfg!(feature = "mpi");
