//! Scripts write only under their output folder: relative paths are taken there, anything else
//! (an absolute path elsewhere, `..` out of the folder) is refused with the function, the path and
//! the line, unless `--allow-write` names the folder. The manifest lists every file read and
//! written with its SHA-256.

mod cli;

use cli::{manifest, scratch, script};
use std::path::Path;
use std::process::Command;

fn sha256(path: &Path) -> String {
    let out = Command::new("sha256sum")
        .arg(path)
        .output()
        .expect("sha256sum runs");
    String::from_utf8_lossy(&out.stdout)
        .split_whitespace()
        .next()
        .expect("a digest")
        .to_string()
}

#[test]
fn writes_outside_the_output_folder_are_refused() {
    let dir = scratch("writes-refused");
    let outside = dir.join("elsewhere");
    std::fs::create_dir_all(&outside).unwrap();
    let keep = outside.join("keep.csv");
    std::fs::write(&keep, "a\n1\n").unwrap();
    let o = outside.display();
    let cases = [
        (
            "write_csv",
            format!("write_csv(\"{o}/x.csv\", [\"a\"], [[1.0]]);"),
        ),
        ("write_json", format!("write_json(\"{o}/x.json\", #{{ a: 1 }});")),
        ("write_text", format!("write_text(\"{o}/x.txt\", \"hello\");")),
        (
            "csv_appender",
            format!("csv_appender(\"{o}/rows.csv\", [\"a\"]);"),
        ),
        ("remove_file", format!("remove_file(\"{o}/keep.csv\");")),
        ("create_dir", format!("create_dir(\"{o}/sub\");")),
        (
            "write_csv",
            "write_csv(\"../x.csv\", [\"a\"], [[1.0]]);".to_string(),
        ),
        (
            "plot",
            format!("plot(#{{ file: \"{o}/p.png\", curves: [curve([0.0, 1.0], [0.0, 1.0])] }});"),
        ),
    ];
    for (function, line) in cases {
        let source = format!("let a = 1;\n{line}\n");
        let run = script(&dir, "bad.rhai", &source, &[]);
        assert_eq!(run.code, 1, "{line}: {}", run.all());
        for part in [function, "outside the output folder", "--allow-write", "line 2"] {
            assert!(
                run.stderr.contains(part),
                "{line}: `{part}` missing: {}",
                run.stderr
            );
        }
    }
    let left: Vec<String> = std::fs::read_dir(&outside)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert_eq!(left, ["keep.csv"], "nothing was written or removed outside");
    assert!(!dir.join("x.csv").exists());
}

#[test]
fn relative_paths_go_to_the_output_folder_and_allowed_folders_take_writes() {
    let dir = scratch("writes-allowed");
    let allowed = dir.join("shared-results");
    let source = format!(
        "write_csv(\"here.csv\", [\"a\"], [[1.0]]);\nwrite_csv(out(\"there.csv\"), [\"a\"], [[2.0]]);\n\
         write_csv(\"{}/x.csv\", [\"a\"], [[3.0]]);\n",
        allowed.display()
    );
    let refused = script(&dir, "w.rhai", &source, &[]);
    assert_eq!(refused.code, 1, "{}", refused.all());
    assert!(refused.stderr.contains("line 3"), "{}", refused.stderr);
    std::fs::create_dir_all(&allowed).unwrap();
    let allow = format!("--allow-write={}", allowed.display());
    let run = script(&dir, "w.rhai", &source, &[&allow]);
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(
        dir.join("out/here.csv").is_file(),
        "a relative path is taken under --out"
    );
    assert!(!dir.join("here.csv").exists());
    assert!(dir.join("out/there.csv").is_file());
    assert!(allowed.join("x.csv").is_file());
}

#[test]
fn the_manifest_lists_every_file_read_and_written_with_its_sha256() {
    let dir = scratch("writes-manifest");
    std::fs::write(dir.join("input.csv"), "displacement_m,force_N\n0,0\n1e-6,1\n").unwrap();
    let source = "let c = read_curve(\"input.csv\");\nc.save_csv(out(\"copy.csv\"));\n\
                  write_json(out(\"peak.json\"), #{ y: c.peak().y });\n";
    let run = script(&dir, "m.rhai", source, &[]);
    assert_eq!(run.code, 0, "{}", run.all());
    let m = manifest(&dir.join("out"));
    let files = m["extra"]["files"].as_array().expect("a files list");
    let entry = |name: &str| {
        files
            .iter()
            .find(|f| f["path"].as_str().is_some_and(|p| p.ends_with(name)))
            .unwrap_or_else(|| panic!("{name} is not listed: {files:?}"))
    };
    for (name, role, path) in [
        ("m.rhai", "read", dir.join("m.rhai")),
        ("input.csv", "read", dir.join("input.csv")),
        ("copy.csv", "written", dir.join("out/copy.csv")),
        ("peak.json", "written", dir.join("out/peak.json")),
    ] {
        let f = entry(name);
        assert_eq!(f["role"], role, "{f}");
        assert_eq!(f["sha256"], sha256(&path).as_str(), "{f}");
    }
}
