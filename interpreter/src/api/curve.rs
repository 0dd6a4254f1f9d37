//! Curves: `curve(xs, ys)`, `read_curve(path)`, `c.resample(grid)`, `c.peak()`, `c.save_csv(path)`,
//! `l2_distance(a, b, grid)` and `linspace(a, b, n)`.

use crate::context::RunContext;
use crate::curve::{l2_distance, linspace, Curve};
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::{numbers, shown};
use dembpm_solver::output::csv::{read_two_columns, Table};
use rhai::plugin::*;
use rhai::{Array, CustomType, Map, TypeBuilder, INT};
use std::path::Path;

fn to_array(values: &[f64]) -> Array {
    values.iter().map(|&v| v.into()).collect()
}

fn text(c: &mut Curve) -> String {
    format!("curve({} points, {} vs {})", c.x.len(), c.names[1], c.names[0])
}

fn resample(ctx: NativeCallContext, c: &mut Curve, grid: Array) -> ScriptResult<Curve> {
    c.resample(&numbers(ctx.engine(), "resample", &grid)?).or_script()
}

fn peak(c: &mut Curve) -> Map {
    let (k, x, y) = c.peak();
    let mut m = Map::new();
    m.insert("index".into(), (k as INT).into());
    m.insert("x".into(), x.into());
    m.insert("y".into(), y.into());
    m
}

fn write_csv(ctx: &NativeCallContext, c: &Curve, path: &str, names: &[String; 2]) -> ScriptResult<()> {
    let mut table = Table::new(names);
    for (x, y) in c.x.iter().zip(&c.y) {
        table.push(&[*x, *y]).or_script()?;
    }
    let run = RunContext::of(ctx);
    let file = run.write_path("save_csv", path)?;
    table
        .write(&file)
        .map_err(|e| script_error(format!("save_csv: {e}")))?;
    run.wrote(&file);
    Ok(())
}

fn save_csv(ctx: NativeCallContext, c: &mut Curve, path: &str) -> ScriptResult<()> {
    write_csv(&ctx, c, path, &c.names)
}

/// With the column names for the header, e.g. `["displacement_m", "force_N"]`.
fn save_csv_named(ctx: NativeCallContext, c: &mut Curve, path: &str, names: Array) -> ScriptResult<()> {
    let texts: Vec<String> = names
        .iter()
        .filter_map(|n| n.clone().into_string().ok())
        .collect();
    match <[String; 2]>::try_from(texts) {
        Ok(pair) if names.len() == 2 => write_csv(&ctx, c, path, &pair),
        _ => Err(script_error(format!(
            "save_csv: the column names must be an array of two strings, got {}",
            shown(ctx.engine(), &Dynamic::from_array(names))
        ))),
    }
}

impl CustomType for Curve {
    fn build(mut b: TypeBuilder<Self>) {
        b.with_name("curve")
            .on_print(text)
            .on_debug(text)
            .with_get("x", |c: &mut Curve| to_array(&c.x))
            .with_get("y", |c: &mut Curve| to_array(&c.y))
            .with_get("len", |c: &mut Curve| c.x.len() as INT)
            .with_fn("resample", resample)
            .with_fn("peak", peak)
            .with_fn("save_csv", save_csv)
            .with_fn("save_csv", save_csv_named);
    }
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(return_raw)]
    pub fn curve(ctx: NativeCallContext, xs: Array, ys: Array) -> ScriptResult<Curve> {
        let (x, y) = (
            numbers(ctx.engine(), "curve xs", &xs)?,
            numbers(ctx.engine(), "curve ys", &ys)?,
        );
        Curve::new(x, y).map_err(|e| script_error(format!("curve: {e}")))
    }

    #[rhai_fn(return_raw)]
    pub fn read_curve(ctx: NativeCallContext, path: &str) -> ScriptResult<Curve> {
        let (x, y) = read_two_columns(path).map_err(|e| script_error(format!("read_curve: {e}")))?;
        RunContext::of(&ctx).read(Path::new(path));
        Curve::new(x, y).map_err(|e| script_error(format!("read_curve: {path}: {e}")))
    }

    #[rhai_fn(name = "l2_distance", return_raw)]
    pub fn l2(ctx: NativeCallContext, a: Curve, b: Curve, grid: Array) -> ScriptResult<f64> {
        l2_distance(&a, &b, &numbers(ctx.engine(), "l2_distance grid", &grid)?)
            .map_err(|e| script_error(format!("l2_distance: {e}")))
    }

    /// The ends may be integers, as in `linspace(0, 0.3 * mm, 61)`.
    #[rhai_fn(name = "linspace", return_raw)]
    pub fn evenly_spaced(ctx: NativeCallContext, a: Dynamic, b: Dynamic, n: INT) -> ScriptResult<Array> {
        let ends = numbers(ctx.engine(), "linspace ends", &vec![a, b])?;
        let count = usize::try_from(n)
            .map_err(|_| script_error(format!("linspace needs at least 2 points, got {n}")))?;
        linspace(ends[0], ends[1], count)
            .map(|v| to_array(&v))
            .or_script()
    }
}
