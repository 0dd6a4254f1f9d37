//! Charts as PNG or SVG (by the file extension): `plot(#{ file, curves, ... })` draws curves,
//! `bar_plot(#{ file, categories, values, ... })` groups of bars (e.g. sensitivities).

use crate::context::RunContext;
use crate::curve::Curve;
use crate::errors::{script_error, OrScript, ScriptResult};
use crate::options::{numbers, shown, OptionMap};
use crate::plot::{plot, PlotKind, PlotSpec, Series};
use rhai::plugin::*;
use rhai::{Array, Map};

fn curves(o: &OptionMap) -> ScriptResult<Vec<Curve>> {
    let list = o.object::<Array>("curves", "an array of curves")?;
    list.iter()
        .enumerate()
        .map(|(k, v)| {
            v.clone().try_cast::<Curve>().ok_or_else(|| {
                script_error(format!(
                    "plot: curves[{k}] must be a curve, got {}",
                    shown(o.engine(), v)
                ))
            })
        })
        .collect()
}

/// The series' labels: one per entry of the option `series` (`curves`, `values`), which has
/// `count` of them.
fn labels(o: &OptionMap, series: &str, count: usize) -> ScriptResult<Vec<String>> {
    if !o.has("labels") {
        return Ok(vec![String::new(); count]);
    }
    let list = texts(o, "labels")?;
    if list.len() != count {
        return Err(script_error(format!(
            "{}: `labels` has {} entries for the {count} series of `{series}`",
            o.what(),
            list.len()
        )));
    }
    Ok(list)
}

fn texts(o: &OptionMap, key: &str) -> ScriptResult<Vec<String>> {
    let list = o.object::<Array>(key, "an array of strings")?;
    list.iter()
        .enumerate()
        .map(|(k, v)| {
            v.clone().into_string().map_err(|_| {
                script_error(format!(
                    "plot: {key}[{k}] must be a string, got {}",
                    shown(o.engine(), v)
                ))
            })
        })
        .collect()
}

/// The keys both kinds of chart share, applied to `spec`; then the chart is drawn and recorded.
fn draw(ctx: &NativeCallContext, o: &OptionMap, mut spec: PlotSpec) -> ScriptResult<()> {
    spec.title = o.text_opt("title")?;
    spec.x_label = o.text_opt("x_label")?.unwrap_or_default();
    spec.y_label = o.text_opt("y_label")?.unwrap_or_default();
    spec.x_scale = o.positive_or("x_scale", 1.0)?;
    spec.y_scale = o.positive_or("y_scale", 1.0)?;
    let run = RunContext::of(ctx);
    spec.file = run.write_path("plot", &spec.file.to_string_lossy())?;
    // The drawing's errors name the key; the function goes in front, as for the option checks.
    plot(&spec)
        .map_err(|e| format!("{}: {e}", o.what()))
        .or_script()?;
    run.wrote(&spec.file);
    Ok(())
}

const SHARED: [&str; 7] = [
    "file", "labels", "x_label", "y_label", "title", "x_scale", "y_scale",
];

fn keys(extra: &[&'static str]) -> Vec<&'static str> {
    SHARED.iter().chain(extra).copied().collect()
}

#[export_module]
pub mod functions {
    use super::*;

    #[rhai_fn(name = "plot", return_raw)]
    pub fn line_plot(ctx: NativeCallContext, opts: Map) -> ScriptResult<()> {
        let o = OptionMap::new(ctx.engine(), "plot", &opts, &keys(&["curves"]))?;
        let curves = curves(&o)?;
        let series = labels(&o, "curves", curves.len())?
            .into_iter()
            .zip(curves)
            .map(|(label, c)| Series::new(label, c.x, c.y))
            .collect();
        draw(&ctx, &o, PlotSpec::lines(o.text("file")?, "", "", series))
    }

    /// One group of bars per category; `values` holds one array per series.
    #[rhai_fn(return_raw)]
    pub fn bar_plot(ctx: NativeCallContext, opts: Map) -> ScriptResult<()> {
        let o = OptionMap::new(ctx.engine(), "bar_plot", &opts, &keys(&["categories", "values"]))?;
        let categories = texts(&o, "categories")?;
        let values = o.object::<Array>("values", "an array of arrays of numbers")?;
        let rows = values
            .iter()
            .enumerate()
            .map(|(k, v)| match v.clone().try_cast::<Array>() {
                Some(row) => numbers(ctx.engine(), &format!("bar_plot values[{k}]"), &row),
                None => Err(script_error(format!(
                    "bar_plot: values[{k}] must be an array of numbers, got {}",
                    shown(ctx.engine(), v)
                ))),
            })
            .collect::<ScriptResult<Vec<_>>>()?;
        let series = labels(&o, "values", rows.len())?
            .into_iter()
            .zip(rows)
            .map(|(label, y)| Series::new(label, Vec::new(), y))
            .collect();
        let mut spec = PlotSpec::lines(o.text("file")?, "", "", series);
        spec.kind = PlotKind::Bars { categories };
        draw(&ctx, &o, spec)
    }
}
