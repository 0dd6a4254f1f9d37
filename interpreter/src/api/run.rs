//! The run a script is part of: `arg(name, default)` (the `--set` values), `out_dir()`,
//! `out(name)`, `record(key, value)` (into the manifest), `progress(label, done, total)` (a bar per
//! stage of a long script) and `help(name)`.

use crate::context::RunContext;
use crate::errors::{script_error, ScriptResult};
use crate::options::shown;
use crate::progress::Progress;
use crate::reference;
use rhai::plugin::*;
use std::sync::Mutex;

/// The bar of the stage a script reports now: a new label ends the previous one.
static STAGE: Mutex<Option<(String, Progress)>> = Mutex::new(None);

/// A `--set` value checked against the type of the script's default, so `--set count=abc` is
/// reported where it is read instead of failing later in arithmetic.
fn typed(ctx: &NativeCallContext, name: &str, value: Dynamic, default: &Dynamic) -> ScriptResult<Dynamic> {
    let fits = if default.is_float() {
        value.is_float() || value.is_int()
    } else if default.is_int() {
        value.is_int()
    } else if default.is_bool() {
        value.is_bool()
    } else if default.is_string() {
        true
    } else {
        default.is_unit() || value.type_id() == default.type_id()
    };
    if !fits {
        return Err(script_error(format!(
            "--set {name}: expected a value like the default {}, got {}",
            shown(ctx.engine(), default),
            shown(ctx.engine(), &value)
        )));
    }
    Ok(if default.is_float() {
        crate::options::as_number(&value).map_or(value, Dynamic::from)
    } else if default.is_string() && !value.is_string() {
        // `--set data=2024` still names a file: numbers parsed from the command line go back to text.
        value.to_string().into()
    } else {
        value
    })
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn arg(ctx: NativeCallContext, name: &str, default: Dynamic) -> ScriptResult<Dynamic> {
        match RunContext::of(&ctx).args.get(name) {
            Some(value) => typed(&ctx, name, value.clone(), &default),
            None => Ok(default),
        }
    }

    pub fn out_dir(ctx: NativeCallContext) -> String {
        RunContext::of(&ctx).out_dir.display().to_string()
    }

    #[rhai_fn(return_raw)]
    pub fn out(ctx: NativeCallContext, name: &str) -> ScriptResult<String> {
        Ok(RunContext::of(&ctx).out_path(name)?.display().to_string())
    }

    #[rhai_fn(return_raw)]
    pub fn record(ctx: NativeCallContext, key: &str, value: Dynamic) -> ScriptResult<()> {
        let json = rhai::serde::from_dynamic::<serde_json::Value>(&value).map_err(|_| {
            script_error(format!(
                "record: `{key}` must be a number, string, bool, array or map, got {}",
                shown(ctx.engine(), &value)
            ))
        })?;
        RunContext::of(&ctx).note(key, json);
        Ok(())
    }

    /// Shows `done` of `total` for the stage `label` (a bar on a terminal, nothing otherwise); a
    /// stage ends when `done` reaches `total` or another label is reported.
    #[rhai_fn(return_raw)]
    pub fn progress(label: &str, done: i64, total: i64) -> ScriptResult<()> {
        if total < 1 || done < 0 {
            return Err(script_error(format!(
                "progress: `total` must be >= 1 and `done` >= 0, got done = {done}, total = {total}"
            )));
        }
        let mut stage = STAGE.lock().unwrap_or_else(|e| e.into_inner());
        if stage.as_ref().is_none_or(|(current, _)| current != label) {
            *stage = Some((label.to_string(), Progress::new(label, total as u64)));
        }
        if let Some((_, bar)) = stage.as_mut() {
            bar.set(done as u64, String::new);
        }
        if done >= total {
            *stage = None;
        }
        Ok(())
    }

    #[rhai_fn(name = "help")]
    pub fn help_index() {
        println!("{}", reference::index());
    }

    #[rhai_fn(return_raw)]
    pub fn help(name: &str) -> ScriptResult<()> {
        let text = reference::help(name).ok_or_else(|| {
            script_error(format!(
                "help: nothing is documented under `{name}`; help() lists the names"
            ))
        })?;
        println!("{text}");
        Ok(())
    }
}
