//! The run a script is part of: `arg(name, default)` (the `--set` values), `out_dir()`,
//! `out(name)`, `record(key, value)` (into the manifest), `progress(label, done, total)` (a bar per
//! stage of a long script), `expect(what, name, value, kind)` and `merge_options(what, opts,
//! defaults)` (the argument checks of library functions) and `help(name)`.

use crate::context::RunContext;
use crate::errors::{script_error, ScriptResult};
use crate::options::{shown, with_article};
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

/// The kinds `expect` knows besides the registered value types (curve, scene, …): a typo in a
/// library's check is an error, not a check that always passes.
const KINDS: [&str; 9] = [
    "number", "integer", "string", "bool", "map", "array", "function", "()", "range",
];

/// Whether `value` is of `kind`: one of KINDS or a registered type name, `array of Xs` (every
/// element an X), `map with a, b` (a map holding those keys), `range` ([low, high], low < high), or alternatives joined by ` or `.
/// `Err` names a kind that is none of these.
fn is_kind(engine: &rhai::Engine, value: &Dynamic, kind: &str) -> Result<bool, String> {
    if kind.contains(" or ") {
        for k in kind.split(" or ") {
            if is_kind(engine, value, k)? {
                return Ok(true);
            }
        }
        return Ok(false);
    }
    if let Some(element) = kind.strip_prefix("array of ") {
        let element = singular(element);
        is_kind(engine, &Dynamic::UNIT, &element)?;
        return Ok(value
            .read_lock::<rhai::Array>()
            .is_some_and(|a| a.iter().all(|e| is_kind(engine, e, &element) == Ok(true))));
    }
    if let Some(keys) = kind.strip_prefix("map with ") {
        return Ok(value
            .read_lock::<rhai::Map>()
            .is_some_and(|m| keys.split(", ").all(|k| m.contains_key(k))));
    }
    let type_name = engine.map_type_name(value.type_name());
    Ok(match kind {
        "number" => value.is_int() || value.is_float(),
        "integer" => value.is_int(),
        "function" => value.is_fnptr(),
        "()" => value.is_unit(),
        "range" => value.read_lock::<rhai::Array>().is_some_and(|a| {
            let ends: Vec<f64> = a.iter().filter_map(crate::options::as_number).collect();
            a.len() == 2 && ends.len() == 2 && ends[0] < ends[1]
        }),
        _ if KINDS.contains(&kind) => type_name == kind,
        _ if crate::api::value_type_names(engine).contains(&kind) => type_name == kind,
        _ => return Err(format!("expect: unknown kind `{kind}`")),
    })
}

/// The element kind of `array of Xs`: `maps with a, b` → `map with a, b`, `curves` → `curve`.
fn singular(plural: &str) -> String {
    let (head, rest) = plural.split_once(' ').unwrap_or((plural, ""));
    let head = head.strip_suffix('s').unwrap_or(head);
    if rest.is_empty() {
        head.to_string()
    } else {
        format!("{head} {rest}")
    }
}

/// `a map`, `an integer`, `() or a string`: a kind as a sentence says it.
fn kind_in_words(kind: &str) -> String {
    kind.split(" or ")
        .map(|k| match k {
            "()" => k.to_string(),
            "range" => "a range [low, high] with low < high".to_string(),
            _ => with_article(k),
        })
        .collect::<Vec<_>>()
        .join(" or ")
}

/// `expect`'s check: `Err` names the function, the argument and what it got.
fn check(engine: &rhai::Engine, what: &str, name: &str, value: &Dynamic, kind: &str) -> ScriptResult<()> {
    if is_kind(engine, value, kind).map_err(script_error)? {
        return Ok(());
    }
    let got =
        if let (Some(keys), Some(map)) = (kind.strip_prefix("map with "), value.read_lock::<rhai::Map>()) {
            let missing: Vec<&str> = keys.split(", ").filter(|k| !map.contains_key(*k)).collect();
            format!("a map without {}", missing.join(", "))
        } else if let (Some(element), Some(array)) =
            (kind.strip_prefix("array of "), value.read_lock::<rhai::Array>())
        {
            let element = singular(element);
            let bad = array
                .iter()
                .position(|e| is_kind(engine, e, &element) != Ok(true));
            let k = bad.unwrap_or(0);
            format!("an array whose element {k} is {}", shown(engine, &array[k]))
        } else {
            shown(engine, value)
        };
    Err(script_error(format!(
        "{what}: `{name}` must be {}, got {got}",
        kind_in_words(kind)
    )))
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

    /// The argument check of a library function `what`: `name` must be of `kind` (see
    /// [`is_kind`]), else a message naming the function, the argument and what it got.
    #[rhai_fn(return_raw)]
    pub fn expect(
        ctx: NativeCallContext,
        what: &str,
        name: &str,
        value: Dynamic,
        kind: &str,
    ) -> ScriptResult<()> {
        check(ctx.engine(), what, name, &value, kind)
    }

    /// `defaults` with the entries of `opts`, the option map of library function `what`: every
    /// key must be one of the defaults' and its value of the default's kind (a `()` default takes
    /// anything; a `()` value counts as absent).
    #[rhai_fn(return_raw)]
    pub fn merge_options(
        ctx: NativeCallContext,
        what: &str,
        opts: Dynamic,
        defaults: rhai::Map,
    ) -> ScriptResult<rhai::Map> {
        let engine = ctx.engine();
        let Some(given) = opts.read_lock::<rhai::Map>() else {
            return Err(script_error(format!(
                "{what}: the options must be a map, got {}",
                shown(engine, &opts)
            )));
        };
        let mut merged = defaults.clone();
        for (key, value) in given.iter() {
            let Some(default) = defaults.get(key) else {
                let known: Vec<&str> = defaults.keys().map(|k| k.as_str()).collect();
                return Err(script_error(format!(
                    "{what}: unknown key `{key}` (known keys: {})",
                    known.join(", ")
                )));
            };
            let kind = if default.is_unit() {
                None
            } else if default.is_int() {
                Some("integer".to_string())
            } else if default.is_float() {
                Some("number".to_string())
            } else {
                Some(engine.map_type_name(default.type_name()).to_string())
            };
            // A `()` value counts as absent, as in the bindings' option maps: the default stays.
            if value.is_unit() {
                continue;
            }
            if let Some(kind) = kind {
                check(engine, what, key, value, &kind)?;
            }
            merged.insert(key.clone(), value.clone());
        }
        Ok(merged)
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
