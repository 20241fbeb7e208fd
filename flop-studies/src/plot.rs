//! Line charts as SVG with plotters (its SVG backend writes text as `<text>` elements,
//! so no font files are needed).

use std::path::Path;

use plotters::prelude::*;

/// One line of a chart.
pub struct Series<'a> {
    /// The legend's label.
    pub label: &'a str,
    /// The points, in order of x.
    pub points: Vec<(f64, f64)>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// Writes a chart of `series` to `path` (SVG, 800 × 450), through a temporary file
/// renamed into place ([`crate::files::write_atomic`]).
pub fn line_chart(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<(), String> {
    let svg = line_chart_svg(title, x_label, y_label, series).map_err(|e| in_file(path, e))?;
    crate::files::write_atomic(path, svg.as_bytes())
}

/// The chart [`line_chart`] writes, as SVG text.
pub fn line_chart_svg(
    title: &str,
    x_label: &str,
    y_label: &str,
    series: &[Series],
) -> Result<String, String> {
    let (x0, x1, y0, y1) = bounds(series);
    let pad = 0.05 * (y1 - y0);
    draw(
        title,
        (x_label, y_label),
        series,
        (x0, x1, y0 - pad, y1 + pad),
    )
}

/// A drawing error, named by the file it was for.
fn in_file(path: &Path, e: String) -> String {
    format!("{}: {e}", path.display())
}

/// Writes paths in a plane (y against x, both in metres) to `path`, with one scale on
/// both axes so that circles look round.
pub fn path_chart(path: &Path, title: &str, series: &[Series]) -> Result<(), String> {
    let svg = path_chart_svg(title, series).map_err(|e| in_file(path, e))?;
    crate::files::write_atomic(path, svg.as_bytes())
}

/// The chart [`path_chart`] writes, as SVG text.
pub fn path_chart_svg(title: &str, series: &[Series]) -> Result<String, String> {
    let (x0, x1, y0, y1) = bounds(series);
    // The plotting area of an 800 × 450 chart with these margins is about 716 × 374.
    let aspect = 716.0 / 374.0;
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    let half_y = (0.5 * (y1 - y0)).max(0.5 * (x1 - x0) / aspect) * 1.05;
    let half_x = half_y * aspect;
    draw(
        title,
        ("X [m]", "Y [m]"),
        series,
        (cx - half_x, cx + half_x, cy - half_y, cy + half_y),
    )
}

/// The finite bounds of the series' points, widened to a non-empty box.
fn bounds(series: &[Series]) -> (f64, f64, f64, f64) {
    let finite = series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for &(x, y) in finite {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    // No finite point at all: a unit box (plotters finds no axis ticks on an infinite
    // range: it would search for them forever).
    if !(x0.is_finite() && y0.is_finite()) {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if !(x0 < x1) {
        x1 = x0 + 1.0;
    }
    if !(y0 < y1) {
        (y0, y1) = (y0 - 1.0, y0 + 1.0);
    }
    (x0, x1, y0, y1)
}

/// Draws `series` on the box (x0, x1, y0, y1), as SVG text.
fn draw(
    title: &str,
    (x_label, y_label): (&str, &str),
    series: &[Series],
    (x0, x1, y0, y1): (f64, f64, f64, f64),
) -> Result<String, String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 450)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()
            .map_err(|e| err(&e))?;
        for (k, s) in series.iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            // At most about 1,000 points a line: enough for the eye, and a small file.
            let every = s.points.len().div_ceil(1000).max(1);
            let last = s.points.last().copied();
            let points = s.points.iter().copied().step_by(every).chain(last);
            chart
                .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(s.label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

/// Writes a histogram of `values` in `bins` equal bins to `path` (SVG), through a
/// temporary file renamed into place ([`crate::files::write_atomic`]).
pub fn histogram(
    path: &Path,
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<(), String> {
    let svg = histogram_svg(title, x_label, values, bins).map_err(|e| in_file(path, e))?;
    crate::files::write_atomic(path, svg.as_bytes())
}

/// The histogram [`histogram`] writes, as SVG text.
pub fn histogram_svg(
    title: &str,
    x_label: &str,
    values: &[f64],
    bins: usize,
) -> Result<String, String> {
    let finite: Vec<f64> = values.iter().copied().filter(|v| v.is_finite()).collect();
    let (lo, hi) = finite
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    // An empty histogram (no run measured the metric) gets a unit axis, as a chart
    // with no finite point does ([`bounds`]).
    let (lo, hi) = if lo < hi {
        (lo, hi)
    } else if lo.is_finite() {
        (lo - 0.5, lo + 0.5)
    } else {
        (0.0, 1.0)
    };
    let bins = bins.max(1);
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for v in &finite {
        let k = (((v - lo) / width) as usize).min(bins - 1);
        counts[k] += 1;
    }
    let top = counts.iter().copied().max().unwrap_or(1).max(1) as f64;
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 450)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..top * 1.05)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc("runs")
            .draw()
            .map_err(|e| err(&e))?;
        chart
            .draw_series(counts.iter().enumerate().map(|(k, &c)| {
                let x0 = lo + k as f64 * width;
                Rectangle::new(
                    [(x0, 0.0), (x0 + width, c as f64)],
                    COLOURS[0].mix(0.7).filled(),
                )
            }))
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn charts_without_a_finite_point_are_drawn_on_a_unit_box() {
        for points in [vec![], vec![(f64::NAN, 1.0)], vec![(1.0, f64::INFINITY)]] {
            let s = [Series {
                label: "none",
                points,
            }];
            assert_eq!(bounds(&s), (0.0, 1.0, 0.0, 1.0));
            assert!(line_chart_svg("t", "x", "y", &s).is_ok());
            assert!(path_chart_svg("t", &s).is_ok());
        }
        assert!(line_chart_svg("t", "x", "y", &[]).is_ok());
        assert!(histogram_svg("t", "x", &[], 10).is_ok());
        assert!(histogram_svg("t", "x", &[f64::NAN, 5.0, 5.0], 10).is_ok());
    }
}
