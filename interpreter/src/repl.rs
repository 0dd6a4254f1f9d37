//! `dembpm repl`: an interactive session. Variables and functions survive from one input to the
//! next, an error ends only the input that caused it, input continues over several lines while
//! brackets are open, Tab completes the names scripts can use, and the library modules are loaded
//! up front (`rigs::spt(...)` works without an import).

use crate::backend::{self, BackendKind};
use crate::context::RunContext;
use crate::errors::{describe, guarded};
use crate::run::{arguments, finish, parse_set, start_manifest, with_hint};
use crate::{engine, interrupt, stdlib, Failure};
use rhai::{Dynamic, Engine, Module, Scope, AST};
use rustyline::completion::Completer;
use rustyline::error::ReadlineError;
use rustyline::highlight::Highlighter;
use rustyline::hint::Hinter;
use rustyline::history::DefaultHistory;
use rustyline::validate::{ValidationContext, ValidationResult, Validator};
use rustyline::{Context, Editor, Helper};
use std::path::{Path, PathBuf};

#[derive(clap::Args, Debug)]
pub struct ReplArgs {
    /// Backend of every scene and rig that does not name its own.
    #[arg(long, value_name = "cpu|gpu|auto", value_parser = backend::parse, default_value = "auto")]
    pub backend: BackendKind,
    /// Output folder for out(name) and the session's manifest.
    #[arg(long, value_name = "DIR", default_value = "out/repl")]
    pub out: PathBuf,
    /// A script argument, as for `dembpm script`. Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE", value_parser = parse_set)]
    pub set: Vec<(String, Dynamic)>,
    /// A folder outside the output folder that the session may write into. Repeatable.
    #[arg(long = "allow-write", value_name = "DIR")]
    pub allow_write: Vec<PathBuf>,
}

/// True while `input` has an open bracket or an unfinished string or block comment.
pub fn needs_more(input: &str) -> bool {
    let mut depth = 0i64;
    let mut chars = input.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '(' | '[' | '{' => depth += 1,
            ')' | ']' | '}' => depth -= 1,
            '"' | '`' | '\'' => {
                let mut closed = false;
                while let Some(d) = chars.next() {
                    if d == '\\' {
                        chars.next();
                    } else if d == c {
                        closed = true;
                        break;
                    }
                }
                if !closed {
                    return true;
                }
            }
            '/' if chars.peek() == Some(&'/') => {
                chars.find(|&d| d == '\n');
            }
            '/' if chars.peek() == Some(&'*') => {
                chars.next();
                let mut last = ' ';
                let closed = chars.any(|d| std::mem::replace(&mut last, d) == '*' && d == '/');
                if !closed {
                    return true;
                }
            }
            _ => {}
        }
    }
    depth > 0
}

struct Assist {
    names: Vec<String>,
}

impl Completer for Assist {
    type Candidate = String;

    fn complete(&self, line: &str, pos: usize, _: &Context<'_>) -> rustyline::Result<(usize, Vec<String>)> {
        let head = &line[..pos];
        let start = head
            .char_indices()
            .rev()
            .find(|(_, c)| !(c.is_alphanumeric() || *c == '_' || *c == ':'))
            .map_or(0, |(i, c)| i + c.len_utf8());
        let word = &head[start..];
        Ok((
            start,
            self.names
                .iter()
                .filter(|n| n.starts_with(word))
                .cloned()
                .collect(),
        ))
    }
}

impl Hinter for Assist {
    type Hint = String;
}

impl Highlighter for Assist {}

impl Validator for Assist {
    fn validate(&self, ctx: &mut ValidationContext<'_>) -> rustyline::Result<ValidationResult> {
        Ok(if needs_more(ctx.input()) {
            ValidationResult::Incomplete
        } else {
            ValidationResult::Valid(None)
        })
    }
}

impl Helper for Assist {}

fn history_file() -> Option<PathBuf> {
    std::env::var_os("HOME").map(|home| Path::new(&home).join(".dembpm_history"))
}

/// Registers every library module under its own name, as if imported.
fn preload(engine: &mut Engine, library: &Path) {
    for name in stdlib::modules(library) {
        let loaded = engine
            .compile_file(library.join(format!("{name}.rhai")))
            .map_err(|e| e.to_string())
            .and_then(|ast| Module::eval_ast_as_new(Scope::new(), &ast, engine).map_err(|e| e.to_string()));
        match loaded {
            Ok(module) => {
                engine.register_static_module(name.as_str(), module.into());
            }
            Err(e) => eprintln!("warning: library module `{name}` not loaded: {e}"),
        }
    }
}

/// How a result is echoed: the value's own debug text (`vec3(1, 0, 0)`), through the engine so
/// that registered types print as they do in scripts.
fn shown(engine: &Engine, value: Dynamic) -> String {
    let mut scope = Scope::new();
    scope.push("value", value);
    engine
        .eval_with_scope::<String>(&mut scope, "to_debug(value)")
        .unwrap_or_else(|e| e.to_string())
}

/// Compiles and runs one input; its functions join `functions`, its statements are dropped after.
fn evaluate(
    engine: &Engine,
    scope: &mut Scope,
    functions: &mut AST,
    input: &str,
) -> Result<Dynamic, Box<rhai::EvalAltResult>> {
    let ast = engine.compile_with_scope(scope, input)?;
    *functions += ast;
    functions.set_source("repl");
    let result = guarded(|| engine.eval_ast_with_scope::<Dynamic>(scope, functions));
    functions.clear_statements();
    result
}

type LineEditor = Editor<Assist, DefaultHistory>;

fn line_editor(names: Vec<String>) -> Result<LineEditor, Failure> {
    let mut editor = Editor::new().map_err(|e| Failure::Run(format!("cannot start the line editor: {e}")))?;
    editor.set_helper(Some(Assist { names }));
    if let Some(h) = history_file() {
        // A first session has no history yet.
        let _ = editor.load_history(&h);
    }
    Ok(editor)
}

/// Reads and evaluates inputs until `exit`, `quit` or the end of input.
fn session(
    editor: &mut LineEditor,
    engine: &Engine,
    scope: &mut Scope,
    library: &Result<PathBuf, String>,
) -> Result<(), Failure> {
    let mut functions = AST::empty();
    loop {
        let input = match editor.readline("dembpm> ") {
            Ok(line) => line,
            Err(ReadlineError::Interrupted) => continue,
            Err(ReadlineError::Eof) => return Ok(()),
            Err(e) => return Err(Failure::Run(format!("cannot read input: {e}"))),
        };
        match input.trim() {
            "" => continue,
            "exit" | "quit" => return Ok(()),
            _ => {}
        }
        let _ = editor.add_history_entry(input.as_str());
        let outcome = evaluate(engine, scope, &mut functions, &input);
        if interrupt::requested() {
            // Ctrl-C dropped the command; the session goes on.
            interrupt::clear();
            eprintln!("{}", interrupt::STOPPED);
            continue;
        }
        match outcome {
            Ok(value) if value.is_unit() => {}
            Ok(value) => println!("{}", shown(engine, value)),
            Err(e) => eprintln!("error: {}", with_hint(&e, describe(&e, "repl"), library)),
        }
    }
}

pub fn run(args: &ReplArgs) -> Result<(), Failure> {
    let library = stdlib::locate();
    let manifest = start_manifest(args.backend)?;
    let run = RunContext::new(
        None,
        args.out.clone(),
        arguments(&args.set),
        args.backend,
        &args.allow_write,
    );
    let mut engine = engine::build(run.clone(), library.as_deref().ok());
    if let Ok(lib) = &library {
        preload(&mut engine, lib);
    }
    let mut editor = line_editor(engine::names(&engine, library.as_deref().ok()))?;
    let mut scope = Scope::new();
    scope.push_constant("args", run.args.clone());
    println!(
        "dembpm {} — help() lists the names, help(\"name\") explains one, exit leaves",
        env!("CARGO_PKG_VERSION")
    );
    let outcome = session(&mut editor, &engine, &mut scope, &library);
    if let Some(h) = history_file() {
        let _ = editor.save_history(&h);
    }
    outcome?;
    // A session that wrote nothing leaves no output folder behind.
    if run.wrote_nothing() {
        return Ok(());
    }
    finish(&run, manifest, None, &args.out)
}

#[cfg(test)]
mod tests {
    use super::{needs_more, Assist};
    use rustyline::completion::Completer;
    use rustyline::history::DefaultHistory;

    #[test]
    fn tab_completes_names_and_module_functions() {
        let names = ["add_plate", "add_sphere", "rigs::spt", "rigs::spt_batch", "scene"];
        let assist = Assist {
            names: names.iter().map(|n| n.to_string()).collect(),
        };
        let history = DefaultHistory::new();
        let ctx = rustyline::Context::new(&history);
        let (start, hits) = assist.complete("s.add_s", 7, &ctx).unwrap();
        assert_eq!((start, hits), (2, vec!["add_sphere".to_string()]));
        let (start, hits) = assist.complete("let r = rigs::sp", 16, &ctx).unwrap();
        assert_eq!((start, hits.len()), (8, 2));
    }

    #[test]
    fn open_brackets_strings_and_comments_ask_for_more() {
        assert!(needs_more("let m = #{ a: 1,"));
        assert!(needs_more("fn f(x) {\n  x +"));
        assert!(needs_more("let s = \"abc"));
        assert!(needs_more("/* note"));
        assert!(!needs_more("let s = \"(\"; // )"));
        assert!(!needs_more("let a = [1, 2]; /* { */"));
        assert!(!needs_more("x)"));
    }
}
