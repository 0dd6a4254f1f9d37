//! `dembpm`: the command line. Each subcommand is a thin layer over the solver crate.
//!
//! Exit codes: 0 success, 1 an error in a script or a simulation, 2 a bad command line.

mod api;
mod backend;
mod bench;
mod cluster;
mod context;
mod curve;
mod engine;
mod errors;
mod frames;
#[cfg(test)]
mod fuzz;
mod info;
mod interrupt;
mod options;
mod plot;
mod progress;
mod reference;
mod repl;
mod run;
mod stdlib;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "dembpm",
    version,
    about = "DEM + bonded particle simulator for crushable granules"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run a Rhai script.
    Script(run::ScriptArgs),
    /// An interactive session: history, multi-line input, Tab completion, help(name).
    Repl(repl::ReplArgs),
    /// Version, backends and the GPU adapters found; `--effects` lists the effect library.
    Info(info::InfoArgs),
    /// Throughput and memory figures (cases: contacts, bonds, spt, batch, spread, mpt-scale).
    Bench(bench::BenchArgs),
}

/// Why a command failed, which decides the exit code.
pub enum Failure {
    /// The command line itself is wrong (exit code 2).
    Usage(String),
    /// The script or the simulation failed (exit code 1).
    Run(String),
    /// Ctrl-C stopped the command (exit code 130).
    Interrupted(String),
}

/// Panics inside bindings become script errors with a line; the default hook would print a second,
/// confusing report first. `RUST_BACKTRACE` keeps it, for debugging.
fn quiet_panics(command: impl FnOnce() -> Result<(), Failure>) -> Result<(), Failure> {
    if std::env::var_os("RUST_BACKTRACE").is_none() {
        std::panic::set_hook(Box::new(|_| {}));
    }
    command()
}

/// Mesa's Vulkan drivers print "XDG_RUNTIME_DIR is invalid" on every adapter probe when the
/// variable is unset (headless machines, CI): point it at a private folder before any thread or
/// adapter exists, so the warning does not look like an error of the run.
fn give_vulkan_a_runtime_dir() {
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        let dir = std::env::temp_dir().join("dembpm-runtime");
        if std::fs::create_dir_all(&dir).is_ok() {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

fn main() -> ExitCode {
    give_vulkan_a_runtime_dir();
    let cli = Cli::parse();
    if let cluster::Role::Served(code) = cluster::join() {
        return code;
    }
    interrupt::install();
    let result = match cli.command {
        Command::Script(args) => quiet_panics(|| run::run(&args)),
        Command::Repl(args) => quiet_panics(|| repl::run(&args)),
        Command::Info(args) => info::run(&args).map_err(Failure::Run),
        Command::Bench(args) => bench::run(&args).map_err(Failure::Run),
    };
    cluster::finish();
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Usage(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(2)
        }
        Err(Failure::Run(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
        Err(Failure::Interrupted(message)) => {
            eprintln!("{message}");
            ExitCode::from(interrupt::EXIT_CODE)
        }
    }
}
