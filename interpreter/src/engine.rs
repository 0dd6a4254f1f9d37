//! The one engine builder: script files, REPL lines and the reference's examples all run in an
//! engine made here, so they all see the same names.

use crate::api;
use crate::context::RunContext;
use crate::interrupt;
use crate::stdlib;
use rhai::{Dynamic, Engine, FnAccess};
use std::path::Path;
use std::sync::Arc;

pub fn build(run: Arc<RunContext>, library: Option<&Path>) -> Engine {
    let mut engine = Engine::new();
    let script_dir = run
        .script
        .as_deref()
        .and_then(Path::parent)
        .filter(|d| !d.as_os_str().is_empty());
    engine.set_module_resolver(stdlib::resolver(script_dir, library));
    engine.set_default_tag(Dynamic::from(run));
    // Ctrl-C ends a script at its next operation (a loop without simulations too).
    engine.on_progress(|_| interrupt::requested().then(|| Dynamic::from(interrupt::STOPPED)));
    api::register(&mut engine);
    engine
}

/// Every name a script can use: registered functions and properties, unit constants, `args`, and
/// the public functions of the library modules as `module::function`. Sorted, without operators.
pub fn names(engine: &Engine, library: Option<&Path>) -> Vec<String> {
    // Operators, closures (`anon$...`) and the printing hooks are not names a user types.
    let is_name = |name: &str| {
        name.chars().all(|c| c.is_alphanumeric() || c == '_') && !matches!(name, "to_string" | "to_debug")
    };
    let mut names: Vec<String> = engine
        .gen_fn_signatures(false)
        .iter()
        .filter_map(|sig| sig.split('(').next())
        .map(|name| {
            name.trim_start_matches("get$")
                .trim_start_matches("set$")
                .to_string()
        })
        .filter(|name| is_name(name))
        .collect();
    names.extend(api::units::UNITS.iter().map(|(name, _)| name.to_string()));
    names.push("args".into());
    if let Some(lib) = library {
        for module in stdlib::modules(lib) {
            let Ok(ast) = engine.compile_file(lib.join(format!("{module}.rhai"))) else {
                continue;
            };
            let public = ast
                .iter_functions()
                .filter(|f| f.access == FnAccess::Public && is_name(f.name));
            names.extend(public.map(|f| format!("{module}::{}", f.name)));
        }
    }
    names.sort();
    names.dedup();
    names
}
