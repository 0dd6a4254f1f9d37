//! `dembpm info`: what this build can run on; `dembpm info --effects`: the effect library.

use crate::backend::BackendKind;
use crate::cluster::{self, RankPlace};
use dembpm_solver::effects::EFFECTS;
use dembpm_solver::gpu::list_adapters;
use dembpm_solver::model::params::{Fallback, Param};

#[derive(clap::Args)]
pub struct InfoArgs {
    /// List the effects of the effect library with their parameters, units and ranges.
    #[arg(long)]
    effects: bool,
}

pub fn run(args: &InfoArgs) -> Result<(), String> {
    if args.effects {
        print!("{}", effects_text());
        return Ok(());
    }
    println!("dembpm {}", env!("CARGO_PKG_VERSION"));
    println!("backends:");
    println!("  cpu: {} threads (rayon), f64", rayon::current_num_threads());
    let adapters = list_adapters();
    if adapters.is_empty() {
        println!("  gpu: no adapter found (install a Vulkan driver; `--backend gpu` will fail)");
    }
    for a in &adapters {
        let note = if a.software {
            " (software: correct but slow; `auto` uses the cpu)"
        } else {
            ""
        };
        println!("  gpu: {a}{note}");
    }
    print!("{}", mpi_text(cluster::places(BackendKind::Auto)));
    Ok(())
}

/// Whether MPI is built in and, in a launched job, where each rank runs (with the backend `auto`
/// opens there).
fn mpi_text(places: Option<Vec<RankPlace>>) -> String {
    let Some(places) = places else {
        return if cluster::BUILT_IN {
            "mpi: built in; not started by mpirun or srun, so one process\n".into()
        } else {
            "mpi: not built in (cargo build --release -p dembpm --features mpi)\n".into()
        };
    };
    let mut s = format!(
        "mpi: {} ranks; batches of runs are spread over them\n",
        places.len()
    );
    for p in &places {
        let adapter = p.adapter.as_ref().map_or(String::new(), |a| format!(" ({a})"));
        s += &format!(
            "  rank {} on {} (local rank {} of {}): {} thread(s), backend {}{adapter}\n",
            p.rank, p.host, p.local_rank, p.local_ranks, p.cpu_threads, p.backend
        );
    }
    s
}

fn param_line(p: &Param) -> String {
    let default = match p.fallback {
        Fallback::Required => String::new(),
        Fallback::Value(x) => format!(", default {x}"),
        Fallback::Off => ", default off".into(),
    };
    format!(
        "    {} [{}] in {}{default}: {}\n",
        p.key,
        p.unit,
        p.accepts.text(),
        p.doc.trim()
    )
}

/// The effect library as `dembpm info --effects` prints it (registry order).
pub fn effects_text() -> String {
    let mut s = format!(
        "{} effects (scripts: `effects: #{{ name: #{{ key: value }} }}` on scene(...) and the rigs; all off by default):\n",
        EFFECTS.len()
    );
    for e in &EFFECTS {
        s += &format!("  {}: {}\n", e.name, e.doc);
        for p in e.params {
            s += &param_line(p);
        }
        s += &format!("    signature: {}\n", e.signature);
    }
    s
}
