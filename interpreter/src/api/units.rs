//! Unit constants: scripts compute in SI and write `0.25 * mm` for readability.
//!
//! They are variables of a global module rather than of the script's scope, so that functions
//! (which cannot see the caller's variables) and library modules see them too.

use rhai::Module;

pub const UNITS: [(&str, f64); 8] = [
    ("mm", 1.0e-3),
    ("um", 1.0e-6),
    ("kPa", 1.0e3),
    ("MPa", 1.0e6),
    ("GPa", 1.0e9),
    ("deg", std::f64::consts::PI / 180.0),
    ("ms", 1.0e-3),
    ("us", 1.0e-6),
];

pub fn module() -> Module {
    let mut m = Module::new();
    for (name, value) in UNITS {
        m.set_var(name, value);
    }
    m
}
