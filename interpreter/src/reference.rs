//! The script reference, docs/scripting.md, compiled into the program: `help(name)` prints the
//! entries of the reference itself, so the REPL and the documentation can never disagree.
//!
//! Layout the reader relies on: `## group` headings (a type or a family of functions) and one
//! `### name` heading per registered name, each entry running to the next heading (headings inside
//! code blocks do not count).

const REFERENCE: &str = include_str!("../../docs/scripting.md");

struct Entry {
    group: &'static str,
    name: &'static str,
    text: &'static str,
}

fn entries() -> Vec<Entry> {
    let mut out = Vec::new();
    let mut group = "";
    let mut open: Option<(&'static str, usize)> = None;
    let mut offset = 0;
    let mut in_code = false;
    for line in REFERENCE.split_inclusive('\n') {
        if line.starts_with("```") {
            in_code = !in_code;
        }
        let heading = !in_code && (line.starts_with("## ") || line.starts_with("### "));
        if heading {
            if let Some((name, start)) = open.take() {
                out.push(Entry {
                    group,
                    name,
                    text: REFERENCE[start..offset].trim_end(),
                });
            }
        }
        if heading {
            if let Some(g) = line.strip_prefix("## ") {
                group = g.trim();
            } else if let Some(n) = line.strip_prefix("### ") {
                open = Some((n.trim(), offset));
            }
        }
        offset += line.len();
    }
    if let Some((name, start)) = open {
        out.push(Entry {
            group,
            name,
            text: REFERENCE[start..].trim_end(),
        });
    }
    out
}

/// The reference entries for `name` (one per group that has it), or `None` if there is none.
pub fn help(name: &str) -> Option<String> {
    let found: Vec<String> = entries()
        .into_iter()
        .filter(|e| e.name == name)
        .map(|e| format!("[{}]\n{}", e.group, e.text))
        .collect();
    (!found.is_empty()).then(|| found.join("\n\n"))
}

/// Every documented name, grouped as in the reference.
pub fn index() -> String {
    let mut text = String::from("help(name) shows one entry; documented names:\n");
    let mut group = "";
    for e in entries() {
        if e.group != group {
            group = e.group;
            text.push_str(&format!("\n{group}:\n "));
        }
        text.push(' ');
        text.push_str(e.name);
    }
    text
}
