//! Line and bar charts written headlessly as PNG or SVG, chosen by the file
//! extension.
//!
//! The font is compiled into the program and registered with the plotting
//! library, so charts come out identical on machines that have no system
//! fonts at all (containers, CI runners, compute nodes).

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::register_font;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// Family name under which the bundled font is registered; it is the name
/// the plotting library asks for when a text style says "sans-serif".
const FONT: &str = "sans-serif";
const FONT_DATA: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// Canvas size in pixels (PNG) or user units (SVG).
const SIZE: (u32, u32) = (1000, 640);

/// Colour-blind-safe colours (Okabe–Ito set, without the yellow that is too
/// pale on white); series beyond the last one reuse them in order.
const COLOURS: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(213, 94, 0),
    RGBColor(0, 158, 115),
    RGBColor(204, 121, 167),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(0, 0, 0),
];

/// One curve, or for bar charts one group of bars (one bar per category).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Series {
    /// Legend entry; an empty label leaves the series out of the legend.
    pub label: String,
    /// Abscissae; not used by bar charts.
    pub x: Vec<f64>,
    pub y: Vec<f64>,
}

impl Series {
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
        }
    }
}

/// What to draw.
#[derive(Debug, Clone, PartialEq)]
pub enum PlotKind {
    /// Each series is a polyline through its (x, y) points. Non-finite
    /// points break the line instead of failing the plot, so a curve with a
    /// few failed samples is still shown.
    Lines,
    /// Bars over named categories, e.g. parameters ranked by sensitivity.
    /// Each series holds one value per category; several series are drawn
    /// side by side within each category.
    Bars { categories: Vec<String> },
}

/// A complete chart description.
#[derive(Debug, Clone, PartialEq)]
pub struct PlotSpec {
    /// Output file; `.png` or `.svg` (any letter case).
    pub file: PathBuf,
    pub title: Option<String>,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
    /// Factors applied to the data for display only, e.g. 1e3 to show metres
    /// as millimetres, so results can stay in SI units everywhere else.
    pub x_scale: f64,
    pub y_scale: f64,
    pub kind: PlotKind,
}

impl PlotSpec {
    /// A line chart without title and with unit scales.
    pub fn lines(
        file: impl Into<PathBuf>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
        series: Vec<Series>,
    ) -> Self {
        PlotSpec {
            file: file.into(),
            title: None,
            x_label: x_label.into(),
            y_label: y_label.into(),
            series,
            x_scale: 1.0,
            y_scale: 1.0,
            kind: PlotKind::Lines,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Format {
    Png,
    Svg,
}

/// Draws the chart described by `spec` into `spec.file`, creating missing
/// parent folders. Problems with the data or the file are reported as a
/// message; nothing is written when the data are unusable.
pub fn plot(spec: &PlotSpec) -> Result<(), String> {
    let format = format_of(&spec.file)?;
    validate(spec)?;
    register_bundled_font()?;
    prepare_target(&spec.file)?;
    // The drawing library is not expected to panic on validated input; the
    // guard only makes sure a plotting problem can never end a long run.
    let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| render(spec, format)))
        .unwrap_or_else(|_| Err("the plotting library failed unexpectedly".into()));
    if let Err(e) = outcome {
        // Leave no blank or half-drawn picture behind to be mistaken for a result.
        let _ = std::fs::remove_file(&spec.file);
        return Err(format!("{}: {e}", spec.file.display()));
    }
    Ok(())
}

fn format_of(path: &Path) -> Result<Format, String> {
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match extension.as_deref() {
        Some("png") => Ok(Format::Png),
        Some("svg") => Ok(Format::Svg),
        _ => Err(format!(
            "`file` {}: plots can be written as .png or .svg",
            path.display()
        )),
    }
}

fn validate(spec: &PlotSpec) -> Result<(), String> {
    for (name, scale) in [("x_scale", spec.x_scale), ("y_scale", spec.y_scale)] {
        if !scale.is_finite() || scale == 0.0 {
            return Err(format!("{name} must be a finite, non-zero factor, not {scale}"));
        }
    }
    if spec.series.is_empty() {
        return Err("nothing to plot: no series given".into());
    }
    match &spec.kind {
        PlotKind::Lines => validate_lines(&spec.series),
        PlotKind::Bars { categories } => validate_bars(&spec.series, categories),
    }
}

fn validate_lines(series: &[Series]) -> Result<(), String> {
    for s in series {
        if s.x.len() != s.y.len() {
            return Err(format!(
                "series {:?} has {} x values but {} y values",
                s.label,
                s.x.len(),
                s.y.len()
            ));
        }
        if s.x.is_empty() {
            return Err(format!("series {:?} has no points", s.label));
        }
    }
    let any_finite = series
        .iter()
        .any(|s| s.x.iter().zip(&s.y).any(|(x, y)| x.is_finite() && y.is_finite()));
    if any_finite {
        Ok(())
    } else {
        Err("nothing to plot: no series has a finite point".into())
    }
}

fn validate_bars(series: &[Series], categories: &[String]) -> Result<(), String> {
    if categories.is_empty() {
        return Err("`categories` is empty: a bar chart needs at least one category".into());
    }
    for s in series {
        if s.y.len() != categories.len() {
            return Err(format!(
                "series {:?} has {} values for {} categories",
                s.label,
                s.y.len(),
                categories.len()
            ));
        }
    }
    if series.iter().any(|s| s.y.iter().any(|v| v.is_finite())) {
        Ok(())
    } else {
        Err("nothing to plot: no bar has a finite value".into())
    }
}

fn register_bundled_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            register_font(FONT, FontStyle::Normal, FONT_DATA)
                .map_err(|_| "the bundled font could not be loaded".to_string())
        })
        .clone()
}

/// Creates the parent folder and checks that the file can be created, so an
/// unwritable path is reported clearly before any drawing is done.
fn prepare_target(path: &Path) -> Result<(), String> {
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        std::fs::create_dir_all(parent)
            .map_err(|e| format!("{}: cannot create folder: {e}", parent.display()))?;
    }
    std::fs::File::create(path)
        .map(drop)
        .map_err(|e| format!("{}: cannot write: {e}", path.display()))
}

fn render(spec: &PlotSpec, format: Format) -> Result<(), String> {
    match format {
        Format::Png => {
            let root = BitMapBackend::new(&spec.file, SIZE).into_drawing_area();
            draw(&root, spec)?;
            root.present().map_err(|e| e.to_string())
        }
        Format::Svg => {
            let root = SVGBackend::new(&spec.file, SIZE).into_drawing_area();
            draw(&root, spec)?;
            root.present().map_err(|e| e.to_string())
        }
    }
}

fn draw<DB: DrawingBackend>(root: &DrawingArea<DB, Shift>, spec: &PlotSpec) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut builder = ChartBuilder::on(root);
    builder.margin(24).x_label_area_size(64).y_label_area_size(96);
    if let Some(title) = &spec.title {
        builder.caption(title, (FONT, 26));
    }
    match &spec.kind {
        PlotKind::Lines => draw_lines(&mut builder, spec),
        PlotKind::Bars { categories } => draw_bars(&mut builder, spec, categories),
    }
}

fn draw_lines<DB: DrawingBackend>(builder: &mut ChartBuilder<DB>, spec: &PlotSpec) -> Result<(), String> {
    let curves: Vec<Vec<Vec<(f64, f64)>>> = spec
        .series
        .iter()
        .map(|s| finite_runs(s, spec.x_scale, spec.y_scale))
        .collect();
    let points = || curves.iter().flatten().flatten();
    let x_range = span(points().map(|p| p.0), 0.0)?;
    let y_range = span(points().map(|p| p.1), 0.05)?;
    let mut chart = builder
        .build_cartesian_2d(x_range, y_range)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(spec.x_label.as_str())
        .y_desc(spec.y_label.as_str())
        .label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(4)
        .draw()
        .map_err(|e| e.to_string())?;
    for (index, (series, runs)) in spec.series.iter().zip(&curves).enumerate() {
        let style = colour(index).stroke_width(2);
        for (run_index, run) in runs.iter().enumerate() {
            // A lone point between gaps would be invisible as a line.
            let annotation = if run.len() == 1 {
                chart.draw_series(std::iter::once(Circle::new(run[0], 3, style.filled())))
            } else {
                chart.draw_series(LineSeries::new(run.iter().copied(), style))
            }
            .map_err(|e| e.to_string())?;
            if run_index == 0 && !series.label.is_empty() {
                annotation
                    .label(series.label.as_str())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], style));
            }
        }
    }
    draw_legend(&mut chart, &spec.series, SeriesLabelPosition::UpperLeft)
}

fn draw_bars<DB: DrawingBackend>(
    builder: &mut ChartBuilder<DB>,
    spec: &PlotSpec,
    categories: &[String],
) -> Result<(), String> {
    let count = categories.len();
    let values: Vec<Vec<f64>> = spec
        .series
        .iter()
        .map(|s| s.y.iter().map(|v| v * spec.y_scale).collect())
        .collect();
    // Bars grow from zero, so zero is always inside the value axis.
    let finite = values.iter().flatten().copied().filter(|v| v.is_finite());
    let y_range = span(finite.chain([0.0]), 0.05)?;
    let x_range = CategoryAxis { count };
    let mut chart = builder
        .build_cartesian_2d(x_range, y_range.clone())
        .map_err(|e| e.to_string())?;
    let name_of = |x: &f64| category_at(categories, *x);
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_label_formatter(&name_of)
        .x_desc(spec.x_label.as_str())
        .y_desc(spec.y_label.as_str())
        .x_label_style((FONT, category_font_size(categories)))
        .y_label_style((FONT, 16))
        .axis_desc_style((FONT, 18))
        .light_line_style(RGBColor(238, 238, 238))
        .max_light_lines(4)
        .draw()
        .map_err(|e| e.to_string())?;
    if y_range.start < 0.0 {
        let axis = [(-0.5, 0.0), (count as f64 - 0.5, 0.0)];
        chart
            .draw_series(LineSeries::new(axis, BLACK.stroke_width(1)))
            .map_err(|e| e.to_string())?;
    }
    let width = 0.8 / spec.series.len() as f64;
    for (group, (series, heights)) in spec.series.iter().zip(&values).enumerate() {
        let fill = colour(group).filled();
        let bars = heights
            .iter()
            .enumerate()
            .filter(|(_, v)| v.is_finite())
            .map(|(k, &v)| {
                let left = k as f64 - 0.4 + group as f64 * width;
                Rectangle::new([(left, 0.0), (left + width, v)], fill)
            });
        let annotation = chart.draw_series(bars).map_err(|e| e.to_string())?;
        if !series.label.is_empty() {
            annotation
                .label(series.label.as_str())
                .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 16, y + 6)], fill));
        }
    }
    draw_legend(&mut chart, &spec.series, SeriesLabelPosition::UpperRight)
}

fn draw_legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    series: &[Series],
    position: SeriesLabelPosition,
) -> Result<(), String> {
    if series.iter().all(|s| s.label.is_empty()) {
        return Ok(());
    }
    chart
        .configure_series_labels()
        .position(position)
        .margin(12)
        .label_font((FONT, 16))
        .background_style(WHITE.mix(0.9))
        .border_style(RGBColor(170, 170, 170))
        .draw()
        .map_err(|e| e.to_string())
}

/// Horizontal axis of a bar chart: category `i` is centred at `i`, and only
/// the centres get ticks, which is where the category names are printed.
struct CategoryAxis {
    count: usize,
}

impl Ranged for CategoryAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let range = self.range();
        let t = (value - range.start) / (range.end - range.start);
        (limit.0 as f64 + t * (limit.1 - limit.0) as f64).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, hint: Hint) -> Vec<f64> {
        if hint.weight().allow_light_points() {
            Vec::new()
        } else {
            (0..self.count).map(|i| i as f64).collect()
        }
    }

    fn range(&self) -> Range<f64> {
        -0.5..self.count as f64 - 0.5
    }
}

/// The name of the category whose bar is centred at `x`; tick positions are
/// exactly the category indices, anything else gets no label.
fn category_at(categories: &[String], x: f64) -> String {
    let index = x.round();
    if (x - index).abs() < 1e-9 && index >= 0.0 && (index as usize) < categories.len() {
        categories[index as usize].clone()
    } else {
        String::new()
    }
}

/// Shrinks category labels when there are many or long ones, so that
/// neighbouring names do not run into each other.
fn category_font_size(categories: &[String]) -> u32 {
    let longest = categories
        .iter()
        .map(|c| c.chars().count())
        .max()
        .unwrap_or(1)
        .max(1);
    let room_per_label = 860.0 / categories.len() as f64;
    // DejaVu Sans averages a little over half an em per character.
    let fitting = room_per_label / (0.6 * longest as f64);
    fitting.clamp(10.0, 16.0) as u32
}

/// Splits a series at non-finite points into runs of plottable points.
fn finite_runs(series: &Series, x_scale: f64, y_scale: f64) -> Vec<Vec<(f64, f64)>> {
    let mut runs = vec![Vec::new()];
    for (&x, &y) in series.x.iter().zip(&series.y) {
        let point = (x * x_scale, y * y_scale);
        if point.0.is_finite() && point.1.is_finite() {
            runs.last_mut().unwrap().push(point);
        } else if !runs.last().unwrap().is_empty() {
            runs.push(Vec::new());
        }
    }
    runs.retain(|r| !r.is_empty());
    runs
}

/// The range covered by `values`, widened by `fraction` of its length on
/// each side. A range of (nearly) zero length is opened up around its value
/// so that axes still get sensible ticks.
fn span(values: impl Iterator<Item = f64>, fraction: f64) -> Result<Range<f64>, String> {
    let (lo, hi) = values.fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
        (lo.min(v), hi.max(v))
    });
    if lo > hi {
        return Err("nothing to plot: no finite values".into());
    }
    let length = hi - lo;
    let range = if length > 1e-12 * lo.abs().max(hi.abs()) {
        let pad = length * fraction;
        lo - pad..hi + pad
    } else {
        let pad = if lo == 0.0 { 1.0 } else { 0.05 * lo.abs() };
        lo - pad..hi + pad
    };
    if range.start.is_finite() && range.end.is_finite() {
        Ok(range)
    } else {
        Err("the data span too large a range to plot".into())
    }
}

fn colour(index: usize) -> RGBColor {
    COLOURS[index % COLOURS.len()]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("dembpm-plot-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn curves() -> Vec<Series> {
        let x: Vec<f64> = (0..=50).map(|i| i as f64 * 2e-5).collect();
        let stiff = x.iter().map(|d| 4e6 * d * (-d / 4e-4f64).exp()).collect();
        let soft = x.iter().map(|d| 2.5e6 * d).collect();
        vec![
            Series::new("simulation", x.clone(), stiff),
            Series::new("experiment (µ ± σ)", x, soft),
        ]
    }

    fn spec(file: PathBuf) -> PlotSpec {
        PlotSpec {
            title: Some("Three-point bending".into()),
            x_scale: 1e3,
            ..PlotSpec::lines(file, "deflection (mm)", "force (N)", curves())
        }
    }

    const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a];

    #[test]
    fn writes_png() {
        let file = scratch("png").join("sub/force.png");
        plot(&spec(file.clone())).unwrap();
        let bytes = std::fs::read(&file).unwrap();
        assert_eq!(bytes[..8], PNG_SIGNATURE);
        assert!(bytes.len() > 10_000);
    }

    #[test]
    fn writes_svg_with_text() {
        let file = scratch("svg").join("force.SVG");
        plot(&spec(file.clone())).unwrap();
        let text = std::fs::read_to_string(&file).unwrap();
        assert!(text.contains("<svg"));
        assert!(text.contains("simulation") && text.contains("deflection (mm)"));
    }

    #[test]
    fn writes_bar_charts() {
        let dir = scratch("bars");
        let categories: Vec<String> = ["E_bond", "sigma_t", "tau_s", "mu", "e_restitution", "r_bond"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let spec = PlotSpec {
            file: dir.join("rank.png"),
            title: Some("Sensitivity of peak force".into()),
            x_label: "parameter".into(),
            y_label: "normalised sensitivity".into(),
            series: vec![
                Series::new("peak force", vec![], vec![0.9, 0.6, -0.3, 0.1, f64::NAN, 0.02]),
                Series::new("stiffness", vec![], vec![1.0, 0.05, 0.1, 0.0, 0.01, 0.3]),
            ],
            x_scale: 1.0,
            y_scale: 1.0,
            kind: PlotKind::Bars { categories },
        };
        plot(&spec).unwrap();
        assert_eq!(std::fs::read(&spec.file).unwrap()[..8], PNG_SIGNATURE);
        let svg = PlotSpec {
            file: dir.join("rank.svg"),
            ..spec
        };
        plot(&svg).unwrap();
        assert!(std::fs::read_to_string(&svg.file).unwrap().contains("sigma_t"));
    }

    #[test]
    fn tolerates_gaps_single_points_and_flat_data() {
        let dir = scratch("gaps");
        let series = vec![
            Series::new(
                "gappy",
                vec![0.0, 1.0, 2.0, 3.0, 4.0],
                vec![1.0, f64::NAN, 2.0, f64::INFINITY, 3.0],
            ),
            Series::new("", vec![1.0, 2.0], vec![5.0, 5.0]),
        ];
        plot(&PlotSpec::lines(dir.join("gaps.png"), "x", "y", series)).unwrap();
        let single = vec![Series::new("one", vec![0.0], vec![0.0])];
        plot(&PlotSpec::lines(dir.join("one.svg"), "x", "y", single)).unwrap();
    }

    #[test]
    fn reports_bad_requests() {
        let dir = scratch("errors");
        let ok = || curves();
        let cases: Vec<(PlotSpec, &str)> = vec![
            (PlotSpec::lines(dir.join("a.jpg"), "x", "y", ok()), ".png or .svg"),
            (PlotSpec::lines(dir.join("noext"), "x", "y", ok()), ".png or .svg"),
            (PlotSpec::lines(dir.join("a.png"), "x", "y", vec![]), "no series"),
            (
                PlotSpec::lines(
                    dir.join("a.png"),
                    "x",
                    "y",
                    vec![Series::new("e", vec![], vec![])],
                ),
                "no points",
            ),
            (
                PlotSpec::lines(
                    dir.join("a.png"),
                    "x",
                    "y",
                    vec![Series::new("m", vec![1.0, 2.0], vec![1.0])],
                ),
                "2 x values but 1 y values",
            ),
            (
                PlotSpec::lines(
                    dir.join("a.png"),
                    "x",
                    "y",
                    vec![Series::new("n", vec![1.0, f64::NAN], vec![f64::NAN, 1.0])],
                ),
                "no series has a finite point",
            ),
            (
                PlotSpec {
                    y_scale: f64::NAN,
                    ..PlotSpec::lines(dir.join("a.png"), "x", "y", ok())
                },
                "y_scale",
            ),
            (
                PlotSpec {
                    kind: PlotKind::Bars {
                        categories: vec!["a".into()],
                    },
                    ..PlotSpec::lines(dir.join("a.png"), "x", "y", ok())
                },
                "values for 1 categories",
            ),
            (
                PlotSpec::lines(
                    dir.join("a.png"),
                    "x",
                    "y",
                    vec![Series::new("big", vec![-f64::MAX, f64::MAX], vec![0.0, 1.0])],
                ),
                "too large",
            ),
        ];
        for (spec, expected) in cases {
            let message = plot(&spec).unwrap_err();
            assert!(message.contains(expected), "{message:?} lacks {expected:?}");
            assert!(!spec.file.exists(), "{} left behind", spec.file.display());
        }
        // A regular file where a folder is needed makes the path unwritable.
        std::fs::write(dir.join("blocker"), b"").unwrap();
        let message = plot(&PlotSpec::lines(dir.join("blocker/a.png"), "x", "y", ok())).unwrap_err();
        assert!(message.contains("blocker"), "{message}");
    }

    #[test]
    fn category_labels_sit_on_bar_centres_only() {
        let names = vec!["a".to_string(), "b".to_string()];
        assert_eq!(category_at(&names, 1.0), "b");
        assert_eq!(category_at(&names, 0.5), "");
        assert_eq!(category_at(&names, 2.0), "");
        assert_eq!(category_at(&names, -1.0), "");
    }
}
