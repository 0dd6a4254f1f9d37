//! What one run (a script, a REPL session) shares with every binding: the output folder, the
//! `--set` arguments, the default backend, and the record of files, seeds and notes that ends up in
//! the manifest.
//!
//! The engine carries it as its tag, so bindings registered without closures (exported modules)
//! reach it through their call context.

use crate::backend::BackendKind;
use crate::errors::{script_error, ScriptResult};
use dembpm_solver::output::manifest::Manifest;
use dembpm_solver::output::vtk::VtkSeries;
use rhai::{Map, NativeCallContext};
use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

pub struct RunContext {
    pub script: Option<PathBuf>,
    pub out_dir: PathBuf,
    pub args: Map,
    pub backend: BackendKind,
    record: Mutex<Record>,
}

#[derive(Default)]
struct Record {
    outputs: Vec<PathBuf>,
    seeds: Vec<u64>,
    /// Each distinct set of effects the rigs ran with.
    effects: Vec<serde_json::Value>,
    notes: serde_json::Map<String, serde_json::Value>,
    /// One series per `.pvd` path, so that repeated saves with the same stem extend one series.
    vtk: HashMap<PathBuf, VtkSeries>,
}

impl RunContext {
    pub fn new(script: Option<PathBuf>, out_dir: PathBuf, args: Map, backend: BackendKind) -> Arc<Self> {
        Arc::new(RunContext {
            script,
            out_dir,
            args,
            backend,
            record: Mutex::default(),
        })
    }

    /// The run of the engine that is calling.
    pub fn of(ctx: &NativeCallContext) -> Arc<RunContext> {
        ctx.tag()
            .and_then(|tag| tag.clone().try_cast::<Arc<RunContext>>())
            .expect("every engine is built with its run context as tag")
    }

    fn record(&self) -> MutexGuard<'_, Record> {
        // A panic caught while the record was held leaves plain data behind: keep using it.
        self.record.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// `name` inside the output folder, which is created on first use.
    pub fn out_path(&self, name: &str) -> ScriptResult<PathBuf> {
        std::fs::create_dir_all(&self.out_dir).map_err(|e| {
            script_error(format!(
                "cannot create output folder {}: {e}",
                self.out_dir.display()
            ))
        })?;
        Ok(self.out_dir.join(name))
    }

    pub fn wrote(&self, path: &Path) {
        let mut r = self.record();
        if !r.outputs.iter().any(|p| p == path) {
            r.outputs.push(path.to_path_buf());
        }
    }

    pub fn wrote_nothing(&self) -> bool {
        self.record().outputs.is_empty()
    }

    pub fn used_seed(&self, seed: u64) {
        let mut r = self.record();
        if !r.seeds.contains(&seed) {
            r.seeds.push(seed);
        }
    }

    pub fn used_effects(&self, effects: &serde_json::Value) {
        let mut r = self.record();
        if !r.effects.contains(effects) {
            r.effects.push(effects.clone());
        }
    }

    pub fn note(&self, key: &str, value: serde_json::Value) {
        self.record().notes.insert(key.to_string(), value);
    }

    /// Writes one VTK frame into the series whose files start with `stem` (a path without
    /// extension); the `.pvd` index is rewritten each time.
    pub fn vtk_frame(
        &self,
        stem: &Path,
        write: impl FnOnce(&mut VtkSeries) -> dembpm_solver::output::Result<Vec<PathBuf>>,
    ) -> Result<(), String> {
        let folder = match stem.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let name = stem
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .ok_or_else(|| {
                format!(
                    "`{}` has no file name to name the VTK frames after",
                    stem.display()
                )
            })?;
        let mut r = self.record();
        let key = folder.join(format!("{name}.pvd"));
        if !r.vtk.contains_key(&key) {
            let series = VtkSeries::new(&folder, &name).map_err(|e| e.to_string())?;
            r.vtk.insert(key.clone(), series);
        }
        let series = r.vtk.get_mut(&key).expect("inserted above");
        let files = write(series).map_err(|e| e.to_string())?;
        for f in files.iter().chain(std::iter::once(&key)) {
            if !r.outputs.contains(f) {
                r.outputs.push(f.clone());
            }
        }
        Ok(())
    }

    /// Fills the run's part of a manifest: outputs, seeds, notes and the arguments as parameters.
    pub fn fill(&self, manifest: &mut Manifest) {
        let r = self.record();
        manifest.script = self.script.as_ref().map(|p| p.display().to_string());
        manifest.parameters = rhai::serde::from_dynamic::<serde_json::Value>(&self.args.clone().into())
            .ok()
            .and_then(|v| v.as_object().cloned())
            .unwrap_or_default();
        manifest.seed = r.seeds.first().copied();
        if !r.effects.is_empty() {
            manifest.extra.insert("effects".into(), r.effects.clone().into());
        }
        if r.seeds.len() > 1 {
            manifest.extra.insert("seeds".into(), r.seeds.clone().into());
        }
        for f in &r.outputs {
            manifest.record_output(f);
        }
        for (k, v) in &r.notes {
            manifest.extra.insert(k.clone(), v.clone());
        }
    }
}
