//! `vec3`: 3-vectors with arithmetic, for positions, velocities, forces and directions.

use crate::errors::{script_error, ScriptResult};
use crate::options::{as_number, shown};
use dembpm_solver::DVec3;
use rhai::plugin::*;
use rhai::{CustomType, TypeBuilder};

#[derive(Copy, Clone, Debug, PartialEq)]
pub struct Vec3(pub DVec3);

fn text(v: &mut Vec3) -> String {
    format!("vec3({}, {}, {})", v.0.x, v.0.y, v.0.z)
}

impl CustomType for Vec3 {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("vec3")
            .on_print(text)
            .on_debug(text)
            .with_get("x", |v: &mut Vec3| v.0.x)
            .with_get("y", |v: &mut Vec3| v.0.y)
            .with_get("z", |v: &mut Vec3| v.0.z)
            .with_fn("dot", |a: &mut Vec3, b: Vec3| a.0.dot(b.0))
            .with_fn("cross", |a: &mut Vec3, b: Vec3| Vec3(a.0.cross(b.0)))
            .with_fn("length", |a: &mut Vec3| a.0.length())
            .with_fn("normalized", |a: &mut Vec3| -> ScriptResult<Vec3> {
                let l = a.0.length();
                if l > 0.0 {
                    Ok(Vec3(a.0 / l))
                } else {
                    Err(script_error("normalized: the zero vector has no direction"))
                }
            })
            .with_fn("+", |a: Vec3, b: Vec3| Vec3(a.0 + b.0))
            .with_fn("-", |a: Vec3, b: Vec3| Vec3(a.0 - b.0))
            .with_fn("-", |a: Vec3| Vec3(-a.0))
            .with_fn("*", |a: Vec3, k: f64| Vec3(a.0 * k))
            .with_fn("*", |k: f64, a: Vec3| Vec3(a.0 * k))
            .with_fn("*", |a: Vec3, k: rhai::INT| Vec3(a.0 * k as f64))
            .with_fn("*", |k: rhai::INT, a: Vec3| Vec3(a.0 * k as f64))
            .with_fn("/", |a: Vec3, k: f64| Vec3(a.0 / k))
            .with_fn("/", |a: Vec3, k: rhai::INT| Vec3(a.0 / k as f64))
            .with_fn("==", |a: Vec3, b: Vec3| a == b)
            .with_fn("!=", |a: Vec3, b: Vec3| a != b);
    }
}

#[export_module]
pub mod functions {
    use super::*;

    /// Takes any numbers, integers included, so that `vec3(0, 0, 1)` works.
    #[rhai_fn(return_raw)]
    pub fn vec3(ctx: NativeCallContext, x: Dynamic, y: Dynamic, z: Dynamic) -> ScriptResult<Vec3> {
        let component = |name: &str, v: &Dynamic| {
            as_number(v).ok_or_else(|| {
                script_error(format!(
                    "vec3: `{name}` must be a number, got {}",
                    shown(ctx.engine(), v)
                ))
            })
        };
        Ok(Vec3(DVec3::new(
            component("x", &x)?,
            component("y", &y)?,
            component("z", &z)?,
        )))
    }
}
