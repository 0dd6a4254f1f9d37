//! Where `import "rigs" as rigs;` finds the shared script library.
//!
//! In order: the folder named by `DEMBPM_STDLIB`; `stdlib/` beside the binary (an installed copy);
//! `stdlib/` in a folder above the binary (a source tree, where the binary sits in
//! `target/release/`). A folder counts only if it holds `rigs.rhai`, so an unrelated `stdlib/`
//! higher up is never picked. A script's own folder is searched after the library, so a script
//! can ship helper modules beside itself under names the library does not use.

use rhai::module_resolvers::{FileModuleResolver, ModuleResolversCollection};
use std::path::{Path, PathBuf};

pub const ENV: &str = "DEMBPM_STDLIB";

fn is_stdlib(dir: &Path) -> bool {
    dir.join("rigs.rhai").is_file()
}

/// The library folder, or a message saying why none was found.
pub fn locate() -> Result<PathBuf, String> {
    if let Some(dir) = std::env::var_os(ENV) {
        let dir = PathBuf::from(dir);
        return if is_stdlib(&dir) {
            Ok(dir)
        } else {
            Err(format!(
                "{ENV}={} is not a script library folder (it has no rigs.rhai)",
                dir.display()
            ))
        };
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot locate the program: {e}"))?;
    exe.ancestors()
        .skip(1)
        .map(|dir| dir.join("stdlib"))
        .find(|dir| is_stdlib(dir))
        .ok_or_else(|| format!("no stdlib/ folder beside or above {}; set {ENV}", exe.display()))
}

/// Module resolution for a script in `script_dir` (none for the REPL: the working folder). The
/// library comes first: its module names are reserved, so a script named like a library module
/// (scripts/sensitivity.rhai importing "sensitivity") gets the library, not itself.
pub fn resolver(script_dir: Option<&Path>, library: Option<&Path>) -> ModuleResolversCollection {
    let mut all = ModuleResolversCollection::new();
    if let Some(lib) = library {
        all.push(FileModuleResolver::new_with_path(lib));
    }
    all.push(FileModuleResolver::new_with_path(
        script_dir.unwrap_or(Path::new(".")),
    ));
    all
}

/// The names of the library modules (file stems), sorted.
pub fn modules(library: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(library)
        .into_iter()
        .flatten()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e == "rhai"))
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    names.sort();
    names
}
