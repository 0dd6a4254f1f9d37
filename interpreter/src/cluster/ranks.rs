//! The MPI side of [`super`]: the job, the requests rank 0 sends, and the serving loop.
//!
//! Every message is one byte buffer (bincode of a [`Request`] or a [`Reply`]) between rank 0
//! and one other rank; rank 0 talks to the ranks in order, so no tags are needed. All MPI calls
//! happen on the main thread (`Threading::Funneled`), where scripts run.

use super::{BatchResults, RankPlace, Role};
use crate::api::rig::spt::solve;
use crate::backend::{self, BackendKind};
use crate::errors::internal_error;
use dembpm_solver::rig::spt::{SptOutcome, SptRun};
use dembpm_solver::SolverError;
use mpi::environment::Universe;
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::{Destination, Source};
use mpi::Threading;
use serde::{Deserialize, Serialize};
use std::cell::RefCell;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::process::ExitCode;
use std::sync::Mutex;

#[derive(Serialize, Deserialize)]
enum Request {
    /// Run these runs on the backend of `kind`.
    Batch { kind: BackendKind, runs: Vec<SptRun> },
    /// Say where you run with the backend of this kind.
    Place(BackendKind),
    /// Rank 0 is done.
    Finish,
}

#[derive(Serialize, Deserialize)]
enum Reply {
    Batch(Vec<SptOutcome>),
    /// The share could not run at all (no backend, a panic): the reason.
    Failed(String),
    Place(RankPlace),
}

struct Job {
    world: SimpleCommunicator,
    place: Place,
    batches: u64,
    /// Runs each rank has been given so far (a batch of one stays on rank 0).
    dealt: Vec<u64>,
    // Dropping the universe finalises MPI, so it is dropped last (fields drop in order).
    _universe: Universe,
}

/// This rank's fixed place (the backend part of [`RankPlace`] comes when it is asked).
#[derive(Clone)]
struct Place {
    rank: usize,
    ranks: usize,
    host: String,
    local_rank: usize,
    local_ranks: usize,
}

thread_local! {
    static JOB: RefCell<Option<Job>> = const { RefCell::new(None) };
}

/// Where rank 0 stands, for the message when the launcher stops the job (a rank died): which
/// batch is out and which ranks have not answered, or which batch was the last to finish.
static STANDING: Mutex<String> = Mutex::new(String::new());

fn stand(what: String) {
    *STANDING.lock().unwrap_or_else(|e| e.into_inner()) = what;
}

/// The variables the common launchers set in each process they start: Open MPI's mpirun, the PMI
/// of MPICH, Intel MPI and Slurm's srun, and PMIx. A process started by hand has none of them and
/// runs as the only one, without initialising MPI.
const LAUNCHER_VARIABLES: [&str; 4] = ["OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMI_RANK", "PMIX_RANK"];

pub fn join() -> Role {
    if !LAUNCHER_VARIABLES.iter().any(|v| std::env::var_os(v).is_some()) {
        return Role::Lead;
    }
    let Some((universe, _)) = mpi::initialize_with_threading(Threading::Funneled) else {
        return Role::Lead;
    };
    let world = universe.world();
    let rank = world.rank() as usize;
    // The ranks on this host; the communicator is freed here, before MPI is finalised.
    let (local_rank, local_ranks) = {
        let local = world.split_shared(world.rank());
        (local.rank() as usize, local.size() as usize)
    };
    let place = Place {
        rank,
        ranks: world.size() as usize,
        host: mpi::environment::processor_name().unwrap_or_else(|_| "?".into()),
        local_rank,
        local_ranks,
    };
    share_the_node(&place);
    let ranks = place.ranks;
    let mut job = Job {
        world,
        place,
        batches: 0,
        dealt: vec![0; ranks],
        _universe: universe,
    };
    if rank == 0 {
        if ranks > 1 {
            name_the_batch_when_stopped();
        }
        JOB.with(|j| *j.borrow_mut() = Some(job));
        Role::Lead
    } else {
        let code = serve(&mut job);
        drop(job);
        Role::Served(code)
    }
}

/// Ranks on one host split its cores (unless RAYON_NUM_THREADS says otherwise) and take its GPUs
/// in turn: local rank i opens adapter i mod their count.
fn share_the_node(place: &Place) {
    if std::env::var_os("RAYON_NUM_THREADS").is_none() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let threads = (cores / place.local_ranks.max(1)).max(1);
        // Fails only if the pool already exists, which `join` runs before.
        let _ = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build_global();
    }
    dembpm_solver::gpu::set_adapter_slot(place.local_rank);
}

/// When one rank dies, the launcher stops the others with SIGTERM and names the dead rank; rank 0
/// adds which batch was out and which ranks still had it (or which batch had finished last), so
/// the user knows where the job stood.
fn name_the_batch_when_stopped() {
    let Ok(mut signals) = signal_hook::iterator::Signals::new([signal_hook::consts::SIGTERM]) else {
        return;
    };
    std::thread::spawn(move || {
        if signals.forever().next().is_some() {
            let standing = STANDING.lock().map(|s| s.clone()).unwrap_or_default();
            match standing.as_str() {
                "" => eprintln!("error: the job was stopped (SIGTERM) before any batch was dealt out"),
                what => eprintln!("error: the job was stopped {what}"),
            }
            std::process::exit(143);
        }
    });
}

fn send<T: Serialize>(world: &SimpleCommunicator, rank: usize, message: &T) {
    let bytes = bincode::serialize(message).expect("requests and replies are plain data");
    world.process_at_rank(rank as i32).send(&bytes[..]);
}

fn receive<T: for<'de> Deserialize<'de>>(world: &SimpleCommunicator, rank: usize) -> Result<T, String> {
    let (bytes, _) = world.process_at_rank(rank as i32).receive_vec::<u8>();
    bincode::deserialize(&bytes).map_err(|e| format!("a message from rank {rank} is unreadable: {e}"))
}

fn here(place: &Place, kind: BackendKind) -> RankPlace {
    let (backend, adapter) = match backend::with(kind, |b| Ok((b.name(), b.adapter()))) {
        Ok(found) => found,
        Err(e) => ("unavailable".into(), Some(e.to_string())),
    };
    RankPlace {
        rank: place.rank,
        host: place.host.clone(),
        local_rank: place.local_rank,
        local_ranks: place.local_ranks,
        cpu_threads: rayon::current_num_threads(),
        backend,
        adapter,
    }
}

/// The loop of every rank but 0: answer requests until told to finish.
fn serve(job: &mut Job) -> ExitCode {
    loop {
        let request = match receive::<Request>(&job.world, 0) {
            Ok(r) => r,
            Err(e) => {
                eprintln!("error: rank {}: {e}", job.place.rank);
                return ExitCode::FAILURE;
            }
        };
        let reply = match request {
            Request::Finish => return ExitCode::SUCCESS,
            Request::Place(kind) => Reply::Place(here(&job.place, kind)),
            Request::Batch { kind, mut runs } => {
                let ran = catch_unwind(AssertUnwindSafe(|| solve(kind, &mut runs, None, &mut |_, _| {})));
                match ran {
                    Ok(Ok(results)) => Reply::Batch(results),
                    Ok(Err(e)) => Reply::Failed(e.to_string()),
                    Err(panic) => Reply::Failed(internal_error(panic.as_ref())),
                }
            }
        };
        send(&job.world, 0, &reply);
    }
}

pub fn finish() {
    if let Some(job) = JOB.with(|j| j.borrow_mut().take()) {
        for rank in 1..job.place.ranks {
            send(&job.world, rank, &Request::Finish);
        }
    }
}

pub fn spread(
    kind: BackendKind,
    mut runs: Vec<SptRun>,
    here_share: &mut dyn FnMut(Vec<SptRun>) -> BatchResults,
) -> BatchResults {
    JOB.with(|j| match j.borrow_mut().as_mut() {
        Some(job) => spread_over(job, kind, &mut runs, here_share),
        None => here_share(runs),
    })
}

fn spread_over(
    job: &mut Job,
    kind: BackendKind,
    runs: &mut Vec<SptRun>,
    here_share: &mut dyn FnMut(Vec<SptRun>) -> BatchResults,
) -> BatchResults {
    let n = runs.len();
    let ranks = job.place.ranks.min(n);
    if ranks < 2 {
        job.dealt[0] += n as u64;
        return here_share(std::mem::take(runs));
    }
    job.batches += 1;
    let batch = job.batches;
    // Run k goes to rank k mod `ranks`: a fixed deal, and neighbouring (often similar) runs apart.
    let mut shares: Vec<Vec<SptRun>> = (0..ranks).map(|_| Vec::new()).collect();
    for (k, run) in runs.drain(..).enumerate() {
        shares[k % ranks].push(run);
        job.dealt[k % ranks] += 1;
    }
    let mine = std::mem::take(&mut shares[0]);
    for (rank, share) in shares.into_iter().enumerate().skip(1) {
        send(&job.world, rank, &Request::Batch { kind, runs: share });
    }
    let waiting = |from: usize| {
        let rest: Vec<String> = (from..ranks).map(|r| r.to_string()).collect();
        stand(format!(
            "while batch {batch} ({n} runs over {ranks} ranks) was out; ranks {} had not answered",
            rest.join(", ")
        ));
    };
    waiting(1);
    // Every rank's answer must be received whatever happens here, or the next request would
    // read a stale one: a panic of this share becomes its error.
    let local = catch_unwind(AssertUnwindSafe(|| here_share(mine)))
        .unwrap_or_else(|panic| Err(SolverError::Io(internal_error(panic.as_ref()))));
    let mut answers = vec![local];
    for rank in 1..ranks {
        let answer = match receive::<Reply>(&job.world, rank) {
            Ok(Reply::Batch(results)) => Ok(results),
            Ok(Reply::Failed(why)) => Err(SolverError::Io(format!(
                "rank {rank} could not run its share of batch {batch}: {why}"
            ))),
            Ok(Reply::Place(_)) => Err(SolverError::Io(format!(
                "rank {rank} answered batch {batch} out of turn"
            ))),
            Err(e) => Err(SolverError::Io(e)),
        };
        answers.push(answer);
        waiting(rank + 1);
    }
    stand(format!(
        "between batches; the last one dealt out, batch {batch} ({n} runs over {ranks} ranks), had finished"
    ));
    // Deal the results back: the j-th result of rank r is run r + j·ranks.
    let mut dealt: Vec<std::vec::IntoIter<SptOutcome>> = Vec::new();
    for answer in answers {
        dealt.push(answer?.into_iter());
    }
    let mut results = Vec::with_capacity(n);
    for k in 0..n {
        match dealt[k % ranks].next() {
            Some(r) => results.push(r),
            None => {
                return Err(SolverError::Io(format!(
                    "rank {} returned fewer results than runs in batch {batch}",
                    k % ranks
                )))
            }
        }
    }
    Ok(results)
}

pub fn dealt() -> Option<Vec<u64>> {
    JOB.with(|j| j.borrow().as_ref().map(|job| job.dealt.clone()))
}

pub fn places(kind: BackendKind) -> Option<Vec<RankPlace>> {
    JOB.with(|j| {
        let guard = j.borrow();
        let job = guard.as_ref()?;
        let mut all = vec![here(&job.place, kind)];
        for rank in 1..job.place.ranks {
            send(&job.world, rank, &Request::Place(kind));
            match receive::<Reply>(&job.world, rank) {
                Ok(Reply::Place(p)) => all.push(p),
                _ => all.push(RankPlace {
                    rank,
                    host: "?".into(),
                    local_rank: 0,
                    local_ranks: 0,
                    cpu_threads: 0,
                    backend: "no answer".into(),
                    adapter: None,
                }),
            }
        }
        Some(all)
    })
}
