//! `dembpm info`: what this build can run on.

pub fn run() -> Result<(), String> {
    println!("dembpm {}", env!("CARGO_PKG_VERSION"));
    println!("cpu backend: {} threads (rayon), f64", rayon::current_num_threads());
    Ok(())
}
