//! `dembpm info`: what this build can run on.

use dembpm_solver::gpu::list_adapters;

pub fn run() -> Result<(), String> {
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
