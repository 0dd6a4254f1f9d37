//! Errors as scripts and users see them.
//!
//! Bindings raise errors without a position: Rhai stamps the position of the call that failed onto
//! them, so every message reaches the user with its script line. [`describe`] turns Rhai's nested
//! error (an error inside a library function inside the user's script) into one message plus one
//! `at FILE line N` per call level.

use rhai::{EvalAltResult, Position};
use std::any::Any;
use std::panic::{catch_unwind, AssertUnwindSafe};

pub type ScriptResult<T> = Result<T, Box<EvalAltResult>>;

/// A runtime error whose position Rhai fills in at the failing call.
pub fn script_error(message: impl Into<String>) -> Box<EvalAltResult> {
    EvalAltResult::ErrorRuntime(message.into().into(), Position::NONE).into()
}

/// Maps any library error (solver, agglomerate, output, plot) to a script error, unchanged in text:
/// library messages already name the key and the value.
pub trait OrScript<T> {
    fn or_script(self) -> ScriptResult<T>;
}

impl<T, E: std::fmt::Display> OrScript<T> for Result<T, E> {
    fn or_script(self) -> ScriptResult<T> {
        self.map_err(|e| script_error(e.to_string()))
    }
}

/// A binding error's text without Rhai's decoration, to prefix it with more context.
pub fn bare_message(e: &EvalAltResult) -> String {
    match e {
        EvalAltResult::ErrorRuntime(d, _) => d.to_string(),
        other => other.to_string(),
    }
}

/// Runs a library call and turns a panic inside it into a script error too, so that no panic ever
/// ends a user's session: the error carries the line of the call like any other.
pub fn guarded<T>(call: impl FnOnce() -> ScriptResult<T>) -> ScriptResult<T> {
    catch_unwind(AssertUnwindSafe(call))
        .unwrap_or_else(|payload| Err(script_error(internal_error(payload.as_ref()))))
}

/// What a user is told of a panic: a bug, with the panic's text.
pub fn internal_error(payload: &(dyn Any + Send)) -> String {
    format!(
        "internal error: {} (this is a bug, please report it with the script)",
        panic_message(payload)
    )
}

/// The text of a panic payload (`panic!` gives a `&str` or a `String`).
pub fn panic_message(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "unknown panic".to_string()
    }
}

/// One message for the user (without an `error:` prefix): the innermost error first, then where it
/// happened, innermost call level first, each as `at SOURCE line N, position M`. `script` names
/// the main script.
pub fn describe(err: &EvalAltResult, script: &str) -> String {
    // Outermost first: (function name, source of that function, position of the call).
    let mut calls: Vec<(&str, &str, Position)> = Vec::new();
    let mut inner = err;
    loop {
        match inner {
            EvalAltResult::ErrorInFunctionCall(name, source, next, pos) => {
                calls.push((name.as_str(), source.as_str(), *pos));
                inner = next;
            }
            EvalAltResult::ErrorInModule(name, next, pos) => {
                calls.push((name.as_str(), name.as_str(), *pos));
                inner = next;
            }
            _ => break,
        }
    }
    let mut text = message(inner);
    let source_of = |k: usize| -> &str {
        match k.checked_sub(1).map(|k| calls[k].1) {
            Some(s) if !s.is_empty() => s,
            _ => script,
        }
    };
    let mut locate = |pos: Position, source: &str, within: Option<&str>| {
        if let (Some(line), column) = (pos.line(), pos.position()) {
            text.push_str(&format!("\n  at {} line {line}", display_source(source, script)));
            if let Some(column) = column {
                text.push_str(&format!(", position {column}"));
            }
            if let Some(f) = within {
                text.push_str(&format!(" (in {})", function_label(f)));
            }
        }
    };
    let innermost = calls.last().map(|c| c.0);
    locate(inner.position(), source_of(calls.len()), innermost);
    for k in (0..calls.len()).rev() {
        let within = k.checked_sub(1).map(|j| calls[j].0);
        locate(calls[k].2, source_of(k), within);
    }
    text
}

/// The error text without Rhai's position suffix and without the generic "Runtime error:" prefix
/// that every binding error would otherwise carry.
fn message(err: &EvalAltResult) -> String {
    // A script stopped by the progress hook (Ctrl-C) says why, not just "Script terminated".
    if let EvalAltResult::ErrorTerminated(why, _) = err {
        if let Some(why) = why.read_lock::<rhai::ImmutableString>() {
            return why.to_string();
        }
    }
    let text = err.to_string();
    let suffix = format!(" ({})", err.position());
    let text = match text.strip_suffix(&suffix) {
        Some(bare) if !err.position().is_none() => bare,
        _ => &text,
    };
    text.strip_prefix("Runtime error: ").unwrap_or(text).to_string()
}

/// Where an error is, as a user finds it: the main script by its file name (`script` is its
/// path), a library module by its file (Rhai names it by its import path, `rigs`).
fn display_source(source: &str, script: &str) -> String {
    let path = std::path::Path::new(source);
    let name = path
        .file_name()
        .map_or_else(|| source.to_string(), |n| n.to_string_lossy().into_owned());
    if source == script || path.extension().is_some() {
        name
    } else {
        format!("{name}.rhai")
    }
}

fn function_label(name: &str) -> String {
    if name.starts_with("anon$") {
        "a closure".to_string()
    } else {
        format!("function '{name}'")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rhai::Engine;

    #[test]
    fn describe_names_every_call_level_innermost_first() {
        let engine = Engine::new();
        let mut ast = engine
            .compile("fn inner(x) {\n  throw `bad ${x}`;\n}\nfn outer() { inner(1) }\nouter();")
            .unwrap();
        ast.set_source("dir/main.rhai");
        let err = engine.run_ast(&ast).unwrap_err();
        let text = describe(&err, "dir/main.rhai");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "bad 1");
        assert!(
            lines[1].starts_with("  at main.rhai line 2") && lines[1].ends_with("(in function 'inner')"),
            "{text}"
        );
        assert!(
            lines[2].starts_with("  at main.rhai line 4") && lines[2].ends_with("(in function 'outer')"),
            "{text}"
        );
        assert!(lines[3].starts_with("  at main.rhai line 5"), "{text}");
        assert_eq!(lines.len(), 4, "{text}");
    }

    #[test]
    fn panics_in_library_calls_become_errors() {
        let err = guarded::<()>(|| panic!("index out of range")).unwrap_err();
        assert!(err.to_string().contains("internal error: index out of range"));
    }
}
