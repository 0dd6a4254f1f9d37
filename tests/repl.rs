//! The REPL driven by piped input: state survives from one input to the next, errors end only the
//! input that caused them, open brackets continue an input, and help() prints the reference.

mod cli;

use cli::{dembpm, scratch};

const SESSION: &str = r#"let x = 20;
fn twice(v) { v * 2 }
let m = #{ a: 1,
           b: 2 };
print(`sum ${twice(x) + m.b}`);
this_is_not_defined + 1;
print(`still here ${x + 22}`);
let glass = material("glass", #{ density: 2500.0, youngs: 50.0 * GPa, poisson: 0.2 });
let s = scene();
s.interaction(glass, glass, #{ restitution: 0.9, sliding_friction: 0.3 });
let p = s.particle(s.add_sphere(#{ position: vec3(0, 0, 0), radius: 1.0 * mm, material: glass,
                                   velocity: vec3(1.0, 0.0, 0.0) }));
s.dt = 1.0e-7;
s.step(10);
p.position.x
material("bad", #{ density: -1.0, youngs: 1.0, poisson: 0.2 });
s.steps
rigs::default_contact().restitution
help("step")
exit
print("not reached");
"#;

#[test]
fn a_piped_session_keeps_state_and_survives_errors() {
    let dir = scratch("repl");
    let run = dembpm(&["repl", "--out", "out"], &dir, SESSION);
    assert_eq!(run.code, 0, "{}", run.all());
    let out = &run.stdout;
    assert!(
        out.contains("sum 42"),
        "functions, variables and a multi-line map:\n{out}"
    );
    assert!(
        out.contains("still here 42"),
        "the session went on after an error:\n{out}"
    );
    assert!(
        out.contains("\n1e-6\n"),
        "a handle reads the scene (x = 10 steps of 1e-7 s at 1 m/s):\n{out}"
    );
    assert!(out.contains("\n10\n"), "the scene kept its steps:\n{out}");
    assert!(out.contains("0.5"), "library modules are loaded up front:\n{out}");
    assert!(
        out.contains("advances the scene by `n` time steps"),
        "help prints the reference:\n{out}"
    );
    assert!(!out.contains("not reached"), "exit ends the session:\n{out}");
    let err = &run.stderr;
    assert!(
        err.contains("this_is_not_defined") && err.contains("line 1"),
        "{err}"
    );
    assert!(err.contains("`density`"), "{err}");
    let history = std::fs::read_to_string(dir.join(".dembpm_history")).expect("history is saved in HOME");
    assert!(history.contains("twice"), "{history}");
}

#[test]
fn end_of_input_ends_the_session() {
    let dir = scratch("repl-eof");
    let run = dembpm(&["repl"], &dir, "print(6 * 7);\n");
    assert_eq!(run.code, 0, "{}", run.all());
    assert!(run.stdout.contains("42"));
}
