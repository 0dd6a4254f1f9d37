//! `dembpm bench`: throughput and memory figures of the cases in rigs.md ("Benchmarks"). A
//! benchmark prints figures and never decides pass or fail. Every figure is the median of
//! `--repeats` runs, each after its own warm-up.

mod bonds;
mod contacts;
mod lattice;
mod mpt_scale;
mod report;
mod spt;

use clap::Args;
use dembpm_solver::backend::{self, Backend, BackendKind};
use dembpm_solver::cpu::CpuBackend;
use dembpm_solver::rig::paper::PaperModel;
use report::Figures;

#[derive(Args, Debug, Clone)]
pub struct BenchArgs {
    /// Cases to run (default: contacts bonds). `box-hertz` and `bonded-lattice` are aliases of
    /// contacts and bonds under the names the peer decks use.
    pub cases: Vec<String>,
    /// One JSON object per line and case.
    #[arg(long)]
    pub json: bool,
    /// Lattice edge count n (N = n³); default: both 20 and 40.
    #[arg(long)]
    pub n: Option<usize>,
    /// Worker threads of the CPU backend (default: all cores).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Untimed steps before the timed ones (default 1000; mpt-scale: 1).
    #[arg(long)]
    pub warm: Option<u64>,
    /// Timed steps (default 2000; mpt-scale: 3).
    #[arg(long)]
    pub timed: Option<u64>,
    /// Separate runs per figure (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeats: usize,
    /// A settled packing (lines `x y z r`, SI; `.gz` allowed) to start the contacts case from.
    /// (An empty value means none, so one command template serves every peer scene.)
    #[arg(long)]
    pub start: Option<String>,
    /// Verlet skin [m] (default 0.2 mm, the peers' setting).
    #[arg(long)]
    pub skin: Option<f64>,
    /// Also print `RESULT {json}` lines with the timed wall time of the last run (peer driver format).
    #[arg(long)]
    pub result_line: bool,
    /// `cpu`, `gpu` (any adapter, a software one included) or `auto` (default: cpu; mpt-scale
    /// runs the CPU and, if there is one, a GPU adapter).
    #[arg(long)]
    pub backend: Option<String>,
    /// Agglomerates of the mpt-scale beds (default 2306, the papers' count); scenes of the spread
    /// batch (default 16).
    #[arg(long)]
    pub count: Option<usize>,
}

impl BenchArgs {
    pub fn warm_steps(&self) -> u64 {
        self.warm.unwrap_or(1000)
    }

    pub fn timed_steps(&self) -> u64 {
        self.timed.unwrap_or(2000)
    }

    /// The backend `--backend` names, with the worker threads it reports: the CPU one runs
    /// `--threads` workers, a GPU is driven by one host thread.
    pub fn backend(&self) -> Result<(Box<dyn Backend>, usize), String> {
        let name = self.backend.as_deref().unwrap_or("cpu");
        let kind: BackendKind = name
            .parse()
            .map_err(|e: dembpm_solver::SolverError| e.to_string())?;
        if kind == BackendKind::Cpu {
            let cpu = CpuBackend::new(self.threads).map_err(|e| e.to_string())?;
            let threads = cpu.threads();
            return Ok((Box::new(cpu), threads));
        }
        let b = backend::select(kind).map_err(|e| e.to_string())?;
        let threads = if b.name() == "cpu" {
            rayon::current_num_threads()
        } else {
            1
        };
        Ok((b, threads))
    }
}

pub fn run(args: &BenchArgs) -> Result<(), String> {
    let cases = if args.cases.is_empty() {
        vec!["contacts".to_string(), "bonds".to_string()]
    } else {
        args.cases.clone()
    };
    let sizes = match args.n {
        Some(n) => vec![n],
        None => vec![20, 40],
    };
    for case in &cases {
        match case.as_str() {
            "spt" => {
                spt::run_single(args, PaperModel::Lf228)?.print(args.json);
                spt::run_single(args, PaperModel::Hf228)?.print(args.json);
                continue;
            }
            "spt-lf" => {
                spt::run_single(args, PaperModel::Lf228)?.print(args.json);
                continue;
            }
            "batch" => {
                for k in [1, 8, 32] {
                    spt::run_batch_case(args, k)?.print(args.json);
                }
                continue;
            }
            "spread" => {
                spt::run_spread_case(args, args.count.unwrap_or(16))?.print(args.json);
                continue;
            }
            "mpt-scale" => {
                for model in [PaperModel::Lf228, PaperModel::Hf228] {
                    for figures in mpt_scale::run(args, model)? {
                        figures.print(args.json);
                    }
                }
                continue;
            }
            _ => {}
        }
        for &n in &sizes {
            let figures: Figures = match case.as_str() {
                "contacts" | "box-hertz" => contacts::run(args, n)?,
                "bonds" | "bonded-lattice" => bonds::run(args, n)?,
                other => {
                    return Err(format!(
                    "unknown bench case `{other}` (known: contacts, bonds, spt, spt-lf, batch, spread, mpt-scale)"
                ))
                }
            };
            figures.print(args.json);
        }
    }
    Ok(())
}
