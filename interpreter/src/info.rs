//! `dembpm info`: what this build can run on; `dembpm info --effects`: the effect library.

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
    Ok(())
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
