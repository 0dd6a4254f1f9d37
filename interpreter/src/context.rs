//! What one run (a script, a REPL session) shares with every binding: the output folder, the
//! `--set` arguments, the default backend, and the record of files, seeds and notes that ends up in
//! the manifest.
//!
//! The engine carries it as its tag, so bindings registered without closures (exported modules)
//! reach it through their call context.

use crate::backend::BackendKind;
use crate::errors::{bare_message, script_error, ScriptResult};
use dembpm_solver::output::manifest::Manifest;
use dembpm_solver::output::vtk::VtkSeries;
use rhai::{Map, NativeCallContext};
use sha2::{Digest, Sha256};
use std::collections::HashMap;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard, OnceLock};

pub struct RunContext {
    pub script: Option<PathBuf>,
    pub out_dir: PathBuf,
    pub args: Map,
    pub backend: BackendKind,
    /// Folders outside `out_dir` that scripts may write into (`--allow-write`), absolute.
    allowed: Vec<PathBuf>,
    /// `--checkpoint-every`: wall time [s] between the checkpoints of long rigs that keep one.
    pub checkpoint_every: OnceLock<f64>,
    record: Mutex<Record>,
}

#[derive(Default)]
struct Record {
    outputs: Vec<PathBuf>,
    /// Files the script named to read (the script itself first).
    inputs: Vec<PathBuf>,
    seeds: Vec<u64>,
    /// Each distinct set of effects the rigs ran with.
    effects: Vec<serde_json::Value>,
    notes: serde_json::Map<String, serde_json::Value>,
    /// One series per `.pvd` path, so that repeated saves with the same stem extend one series.
    vtk: HashMap<PathBuf, VtkSeries>,
}

impl RunContext {
    pub fn new(
        script: Option<PathBuf>,
        out_dir: PathBuf,
        args: Map,
        backend: BackendKind,
        allow_write: &[PathBuf],
    ) -> Arc<Self> {
        let record = Record {
            inputs: script.iter().cloned().collect(),
            ..Record::default()
        };
        Arc::new(RunContext {
            script,
            out_dir,
            args,
            backend,
            allowed: allow_write.iter().map(|p| absolute(p)).collect(),
            checkpoint_every: OnceLock::new(),
            record: Mutex::new(record),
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

    /// Where `what` (a function's name, for the message) may write `path`: a path inside the
    /// output folder or an `--allow-write` folder as it is; another relative path inside the
    /// output folder (`x.csv` is `out/x.csv`); anything else (an absolute path elsewhere, `..` out
    /// of the folder) is refused.
    pub fn write_path(&self, what: &str, path: &str) -> ScriptResult<PathBuf> {
        let p = Path::new(path);
        let out = absolute(&self.out_dir);
        let inside = |q: &Path| {
            let q = absolute(q);
            q.starts_with(&out) || self.allowed.iter().any(|a| q.starts_with(a))
        };
        if inside(p) {
            return Ok(p.to_path_buf());
        }
        let under_out = self.out_dir.join(p);
        if p.is_relative() && inside(&under_out) {
            return Ok(under_out);
        }
        Err(script_error(format!(
            "{what}: `{path}` is outside the output folder {}: write into out(...), or allow the folder with --allow-write",
            self.out_dir.display()
        )))
    }

    /// Records a file the script read.
    pub fn read(&self, path: &Path) {
        let mut r = self.record();
        if !r.inputs.iter().any(|p| p == path) {
            r.inputs.push(path.to_path_buf());
        }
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
        let (folder, name, key) = self.vtk_series(stem)?;
        let mut r = self.record();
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

    /// Opens the series of `stem` as a run resumed from a checkpoint at simulated time `until`
    /// left it (VtkSeries::resume): its next frame follows the last one written by then.
    /// Returns the number of frames kept.
    pub fn resume_vtk(&self, stem: &Path, until: f64) -> Result<usize, String> {
        let (folder, name, key) = self.vtk_series(stem)?;
        let series = VtkSeries::resume(&folder, &name, until).map_err(|e| e.to_string())?;
        let frames = series.frames();
        let mut r = self.record();
        let kept = series.pvd().entries().iter().map(|e| folder.join(&e.file));
        for file in kept.chain(std::iter::once(key.clone())) {
            if !r.outputs.contains(&file) {
                r.outputs.push(file);
            }
        }
        r.vtk.insert(key, series);
        Ok(frames)
    }

    /// The folder, file name stem and `.pvd` index of the VTK series named by `stem`.
    fn vtk_series(&self, stem: &Path) -> Result<(PathBuf, String, PathBuf), String> {
        let stem = &self
            .write_path("vtk", &stem.to_string_lossy())
            .map_err(|e| bare_message(&e))?;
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
        let key = folder.join(format!("{name}.pvd"));
        Ok((folder, name, key))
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
        let files: Vec<serde_json::Value> = [("read", &r.inputs), ("written", &r.outputs)]
            .iter()
            .flat_map(|(role, paths)| paths.iter().map(move |p| file_entry(role, p)))
            .collect();
        manifest.extra.insert("files".into(), files.into());
        for (k, v) in &r.notes {
            manifest.extra.insert(k.clone(), v.clone());
        }
    }
}

/// `p` from the root, with `.` and `..` resolved as written (the file need not exist yet).
fn absolute(p: &Path) -> PathBuf {
    let joined = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir().unwrap_or_default().join(p)
    };
    let mut out = PathBuf::new();
    for c in joined.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other),
        }
    }
    out
}

/// One file of the manifest's `files`: its path, whether the run read or wrote it, and the SHA-256
/// of its content at the end of the run (`()` for a file that is gone).
fn file_entry(role: &str, path: &Path) -> serde_json::Value {
    serde_json::json!({ "path": path.display().to_string(), "role": role, "sha256": sha256_of(path) })
}

/// The file's SHA-256, read in pieces: a papers'-scale bed or checkpoint is gigabytes, which a
/// whole read would hold in memory at once. None if it cannot be read.
fn sha256_of(path: &Path) -> Option<String> {
    let mut file = std::fs::File::open(path).ok()?;
    let mut hasher = Sha256::new();
    std::io::copy(&mut file, &mut hasher).ok()?;
    Some(format!("{:x}", hasher.finalize()))
}
