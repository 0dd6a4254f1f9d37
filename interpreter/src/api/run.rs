//! The run a script is part of: `arg(name, default)` (the `--set` values), `out_dir()`,
//! `out(name)`, `record(key, value)` (into the manifest) and `help(name)`.

use crate::context::RunContext;
use crate::errors::{script_error, ScriptResult};
use crate::options::shown;
use crate::reference;
use rhai::plugin::*;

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
