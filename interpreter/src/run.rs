//! `dembpm script FILE`: runs a script and writes the run's manifest beside its results.

use crate::backend::{self, BackendKind};
use crate::context::RunContext;
use crate::errors::{describe, guarded};
use crate::{cluster, engine, interrupt, stdlib, Failure};
use dembpm_solver::output::manifest::Manifest;
use rhai::{Dynamic, Engine, EvalAltResult, Map, Scope};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct ScriptArgs {
    /// The script to run (`.rhai`).
    #[arg(required_unless_present = "list_names")]
    pub file: Option<PathBuf>,
    /// Backend of every scene and rig that does not name its own.
    #[arg(long, value_name = "cpu|gpu|auto", value_parser = backend::parse, default_value = "auto")]
    pub backend: BackendKind,
    /// Output folder, available to the script as out_dir() and out(name) [default: out/<script name>].
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// A script argument, read as arg("key", default) or args.key; numbers and true/false are
    /// parsed, anything else stays text. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, Dynamic)>,
    /// A folder outside the output folder that the script may write into (every write goes under
    /// --out otherwise; relative paths are taken there). Repeatable.
    #[arg(long = "allow-write", value_name = "DIR")]
    pub allow_write: Vec<PathBuf>,
    /// Wall time between the checkpoints of long rigs given a `checkpoint` file (run_mpt);
    /// 0: after every sample [default: 600].
    #[arg(long = "checkpoint-every", value_name = "SECONDS", value_parser = parse_seconds)]
    pub checkpoint_every: Option<f64>,
    /// Print every name scripts can use, one per line, and exit.
    #[arg(long, hide = true)]
    pub list_names: bool,
}

/// A finite number of seconds >= 0.
fn parse_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("expected a number of seconds >= 0, got {text:?}")),
    }
}

/// `key=value` with a script-identifier key; the value becomes an integer, a float, a bool or text.
pub fn parse_set(text: &str) -> Result<(String, Dynamic), String> {
    let (key, value) = text
        .split_once('=')
        .ok_or_else(|| "expected KEY=VALUE".to_string())?;
    let identifier = key
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && key.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !identifier {
        return Err(format!(
            "`{key}` is not a valid argument name (letters, digits and _)"
        ));
    }
    let value = if let Ok(i) = value.parse::<rhai::INT>() {
        Dynamic::from(i)
    } else if let Ok(x) = value.parse::<f64>() {
        if !x.is_finite() {
            return Err(format!("{key}: `{value}` is not a finite number"));
        }
        Dynamic::from(x)
    } else if let Ok(b) = value.parse::<bool>() {
        Dynamic::from(b)
    } else {
        Dynamic::from(value.to_string())
    };
    Ok((key.to_string(), value))
}

pub fn arguments(set: &[(String, Dynamic)]) -> Map {
    set.iter().map(|(k, v)| (k.into(), v.clone())).collect()
}

/// Compiles and runs a script in `scope`; a panic that escaped every binding still becomes an
/// error message rather than a crash.
pub fn execute(
    engine: &Engine,
    scope: &mut Scope,
    source: &str,
    name: &str,
) -> Result<Dynamic, Box<EvalAltResult>> {
    let compiled = engine
        .compile_with_scope(scope, source)
        .map_err(Box::<EvalAltResult>::from);
    let mut ast = compiled?;
    ast.set_source(name);
    guarded(|| engine.eval_ast_with_scope::<Dynamic>(scope, &ast))
}

/// Appends where the library was looked for when an import failed because it is missing.
pub fn with_hint(err: &EvalAltResult, text: String, library: &Result<PathBuf, String>) -> String {
    let mut inner = err;
    while let EvalAltResult::ErrorInFunctionCall(_, _, next, _) | EvalAltResult::ErrorInModule(_, next, _) =
        inner
    {
        inner = next;
    }
    match (inner, library) {
        (EvalAltResult::ErrorModuleNotFound(..), Err(why)) => {
            format!("{text}\n  (the script library was not found: {why})")
        }
        _ => text,
    }
}

/// A manifest for a run starting now on the backend of `kind` (opened here, so that an
/// unavailable backend stops the run before the script starts).
pub fn start_manifest(kind: BackendKind) -> Result<Manifest, Failure> {
    let (name, adapter) =
        backend::with(kind, |b| Ok((b.name(), b.adapter()))).map_err(|e| Failure::Run(e.to_string()))?;
    let mut manifest = Manifest::new(name);
    manifest.arguments = std::env::args().collect();
    manifest.adapter = adapter;
    manifest
        .extra
        .insert("cpu_threads".into(), rayon::current_num_threads().into());
    if let Some(places) = cluster::places(kind) {
        let places = serde_json::to_value(places).map_err(|e| Failure::Run(e.to_string()))?;
        manifest.extra.insert("mpi_ranks".into(), places);
    }
    Ok(manifest)
}

fn list_names(kind: BackendKind, library: &Result<PathBuf, String>) {
    let run = RunContext::new(None, PathBuf::from("."), Map::new(), kind, &[]);
    let engine = engine::build(run, library.as_deref().ok());
    for name in engine::names(&engine, library.as_deref().ok()) {
        println!("{name}");
    }
}

/// Records the run and its outcome in the manifest, writes it, and turns the outcome into the
/// command's result.
pub fn finish(
    run: &RunContext,
    mut manifest: Manifest,
    error: Option<String>,
    out_dir: &Path,
) -> Result<(), Failure> {
    run.fill(&mut manifest);
    if let Some(dealt) = cluster::dealt() {
        manifest.extra.insert("mpi_runs_per_rank".into(), dealt.into());
    }
    if let Some(m) = &error {
        manifest.extra.insert("error".into(), m.clone().into());
    }
    let stopped = error.is_some() && interrupt::requested();
    if stopped {
        manifest.extra.insert("stopped_by".into(), "interrupt".into());
    }
    manifest.stop_clock();
    let written = manifest.write(out_dir.join("manifest.json"));
    match (error, written) {
        (Some(m), _) if stopped => Err(Failure::Interrupted(format!(
            "{m}\n(what was written so far, and the manifest, are in {})",
            out_dir.display()
        ))),
        (Some(m), _) => Err(Failure::Run(m)),
        (None, Err(e)) => Err(Failure::Run(format!("cannot write the manifest: {e}"))),
        (None, Ok(())) => Ok(()),
    }
}

pub fn run(args: &ScriptArgs) -> Result<(), Failure> {
    let library = stdlib::locate();
    let Some(file) = &args.file else {
        list_names(args.backend, &library);
        return Ok(());
    };
    let source = std::fs::read_to_string(file)
        .map_err(|e| Failure::Usage(format!("cannot read script {}: {e}", file.display())))?;
    let stem = file
        .file_stem()
        .map_or_else(|| "script".into(), |s| s.to_string_lossy().into_owned());
    let out_dir = args.out.clone().unwrap_or_else(|| Path::new("out").join(&stem));
    let manifest = start_manifest(args.backend)?;
    std::fs::create_dir_all(&out_dir)
        .map_err(|e| Failure::Run(format!("cannot create output folder {}: {e}", out_dir.display())))?;
    let run = RunContext::new(
        Some(file.clone()),
        out_dir.clone(),
        arguments(&args.set),
        args.backend,
        &args.allow_write,
    );
    if let Some(s) = args.checkpoint_every {
        let _ = run.checkpoint_every.set(s);
    }
    let engine = engine::build(run.clone(), library.as_deref().ok());
    let mut scope = Scope::new();
    scope.push_constant("args", run.args.clone());
    let name = file.display().to_string();
    let error = execute(&engine, &mut scope, &source, &name)
        .err()
        .map(|e| with_hint(&e, describe(&e, &name), &library));
    finish(&run, manifest, error, &out_dir)
}
