//! `dembpm bench`: throughput and memory figures of the cases in rigs.md ("Benchmarks"). A
//! benchmark prints figures and never decides pass or fail. Every figure is the median of
//! `--repeats` runs, each after its own warm-up.

mod bonds;
mod contacts;
mod lattice;
mod report;
mod spt;

use clap::Args;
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
    /// Untimed steps before the timed ones.
    #[arg(long, default_value_t = 1000)]
    pub warm: u64,
    /// Timed steps.
    #[arg(long, default_value_t = 2000)]
    pub timed: u64,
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
            _ => {}
        }
        for &n in &sizes {
            let figures: Figures = match case.as_str() {
                "contacts" | "box-hertz" => contacts::run(args, n)?,
                "bonds" | "bonded-lattice" => bonds::run(args, n)?,
                other => {
                    return Err(format!(
                        "unknown bench case `{other}` (known: contacts, bonds, spt, spt-lf, batch)"
                    ))
                }
            };
            figures.print(args.json);
        }
    }
    Ok(())
}
