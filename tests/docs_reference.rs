//! docs/scripting.md is the script reference: it documents exactly the names a script can use, and
//! every example in it runs.

mod cli;

use cli::{dembpm, repo, scratch};
use std::collections::BTreeSet;

fn reference() -> String {
    std::fs::read_to_string(repo().join("docs/scripting.md")).expect("docs/scripting.md")
}

/// `### name` headings outside code blocks.
fn documented_names(text: &str) -> BTreeSet<String> {
    let mut in_code = false;
    let mut names = BTreeSet::new();
    for line in text.lines() {
        if line.starts_with("```") {
            in_code = !in_code;
        } else if let (false, Some(name)) = (in_code, line.strip_prefix("### ")) {
            names.insert(name.trim().to_string());
        }
    }
    names
}

fn examples(text: &str) -> Vec<String> {
    text.split("```rhai\n")
        .skip(1)
        .map(|rest| rest.split("```").next().unwrap_or("").to_string())
        .collect()
}

#[test]
fn the_reference_documents_exactly_the_registered_names() {
    let dir = scratch("docs-names");
    let run = dembpm(&["script", "--list-names"], &dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    let registered: BTreeSet<String> = run.stdout.lines().map(str::to_string).collect();
    assert!(
        registered.len() > 80 && registered.contains("rigs::spt"),
        "{registered:?}"
    );
    let documented = documented_names(&reference());
    let missing: Vec<_> = registered.difference(&documented).collect();
    let stale: Vec<_> = documented.difference(&registered).collect();
    assert!(missing.is_empty(), "registered but not documented: {missing:?}");
    assert!(stale.is_empty(), "documented but not registered: {stale:?}");
}

#[test]
fn every_documented_name_has_an_example() {
    let text = reference();
    for entry in text.split("\n### ").skip(1) {
        let name = entry.lines().next().unwrap_or("");
        let body = entry.split("\n## ").next().unwrap_or("");
        assert!(body.contains("```rhai\n"), "`{name}` has no example");
    }
}

#[test]
fn every_example_runs() {
    let dir = scratch("docs-examples");
    let all = examples(&reference());
    assert!(all.len() > 80);
    for (k, source) in all.iter().enumerate() {
        let name = format!("example{k}.rhai");
        std::fs::write(dir.join(&name), source).unwrap();
        let out = format!("out{k}");
        let run = dembpm(&["script", &name, "--out", &out], &dir, "");
        assert_eq!(run.code, 0, "example {k} failed:\n{source}\n{}", run.all());
    }
}

#[test]
fn help_prints_the_reference_entry() {
    let dir = scratch("docs-help");
    std::fs::write(dir.join("h.rhai"), "help(\"cross\");").unwrap();
    let run = dembpm(&["script", "h.rhai"], &dir, "");
    assert_eq!(run.code, 0, "{}", run.all());
    let text = reference();
    let entry = text
        .split("### cross\n")
        .nth(1)
        .unwrap()
        .split("\n### ")
        .next()
        .unwrap()
        .trim_end();
    assert!(
        run.stdout.contains(entry),
        "help(\"cross\") printed:\n{}",
        run.stdout
    );
    assert!(run.stdout.contains("[vec3]"), "{}", run.stdout);
}
