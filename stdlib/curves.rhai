// Helpers for sampled curves (force–displacement, stress–strain) on top of curve(), resample(),
// peak() and plot().
//
//   import "curves" as curves;
//   let g = curves::overlap_grid(measured, simulated, 100);

// The first and last x of a curve.
fn x_range(c) {
    expect("curves::x_range", "c", c, "curve");
    let x = c.x;
    [x[0], x[x.len() - 1]]
}

// `n` evenly spaced points over the x range both curves cover.
fn overlap_grid(a, b, n) {
    expect("curves::overlap_grid", "a", a, "curve");
    expect("curves::overlap_grid", "b", b, "curve");
    expect("curves::overlap_grid", "n", n, "integer");
    let ra = x_range(a);
    let rb = x_range(b);
    let lo = if ra[0] > rb[0] { ra[0] } else { rb[0] };
    let hi = if ra[1] < rb[1] { ra[1] } else { rb[1] };
    if hi <= lo {
        throw `curves::overlap_grid: the curves do not overlap: [${ra[0]}, ${ra[1]}] and [${rb[0]}, ${rb[1]}]`;
    }
    linspace(lo, hi, n)
}

// Force–displacement curves (SI) as `stem`.png and `stem`.svg, displacement shown in mm.
fn force_displacement_plot(stem, list, labels, title) {
    expect("curves::force_displacement_plot", "stem", stem, "string");
    expect("curves::force_displacement_plot", "list", list, "array of curves");
    expect("curves::force_displacement_plot", "labels", labels, "array of strings");
    expect("curves::force_displacement_plot", "title", title, "string");
    for ext in ["png", "svg"] {
        plot(#{ file: `${stem}.${ext}`, curves: list, labels: labels, title: title,
                x_label: "displacement [mm]", y_label: "force [N]", x_scale: 1000.0 });
    }
}
