//! Line charts: profile panels sharing a vertical axis (simulated points as markers, exact
//! curves as lines), panels of line series, and a log-log plot of error against wall time.

use super::{Area, draw_png, finite_range, register_font};
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use std::path::Path;

/// One panel: a quantity along the shared vertical axis.
pub struct Panel<'a> {
    pub label: &'a str,
    /// Simulated (value, height) points.
    pub points: Vec<(f64, f64)>,
    /// Exact (value, height) curve, possibly empty.
    pub curve: Vec<(f64, f64)>,
}

/// Range of the finite values, padded by 5 % (and widened if flat).
fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let Some((lo, hi)) = finite_range(values) else {
        return 0.0..1.0;
    };
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-12)
    };
    (lo - pad)..(hi + pad)
}

/// `root` filled white, with `title` above: the area below it.
fn canvas<'a>(root: &Area<'a>, path: &Path, title: &str) -> Result<Area<'a>, String> {
    register_font();
    root.fill(&WHITE).map_err(|e| fail(path, &e))?;
    root.titled(title, ("sans-serif", 18)).map_err(|e| fail(path, &e))
}

/// The size of `panels` panels side by side, each `panel_width` pixels wide.
fn panels_size(panels: usize, panel_width: u32) -> (u32, u32) {
    (panel_width * panels.max(1) as u32, 420)
}

fn fail(path: &Path, e: &dyn std::fmt::Display) -> String {
    format!("cannot draw {}: {e}", path.display())
}

type Chart<'a, 'b> = ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// The legend of `chart`'s labelled series at `position`.
fn legend<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    position: SeriesLabelPosition,
    path: &Path,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 12))
        .draw()
        .map_err(|e| fail(path, &e))
}

/// Draws `panels` into a PNG at `path` with `title` above and `vertical` as the y label.
pub fn profile_panels(path: &Path, title: &str, vertical: &str, panels: &[Panel]) -> Result<(), String> {
    draw_png(path, panels_size(panels.len(), 300), |root| {
        draw_profile_panels(root, path, title, vertical, panels)
    })
}

fn draw_profile_panels(
    root: &Area,
    path: &Path,
    title: &str,
    vertical: &str,
    panels: &[Panel],
) -> Result<(), String> {
    let root = canvas(root, path, title)?;
    let fail = |e: &dyn std::fmt::Display| fail(path, e);
    let heights = range(
        panels
            .iter()
            .flat_map(|p| p.points.iter().chain(&p.curve).map(|&(_, y)| y)),
    );
    for (k, (area, panel)) in root
        .split_evenly((1, panels.len().max(1)))
        .iter()
        .zip(panels)
        .enumerate()
    {
        let values = range(panel.points.iter().chain(&panel.curve).map(|&(v, _)| v));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(48)
            .build_cartesian_2d(values, heights.clone())
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.label)
            .y_desc(vertical)
            .x_labels(4)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| fail(&e))?;
        if !panel.curve.is_empty() {
            chart
                .draw_series(LineSeries::new(panel.curve.iter().copied(), RED.stroke_width(2)))
                .map_err(|e| fail(&e))?
                .label("exact")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], RED.stroke_width(2)));
        }
        chart
            .draw_series(
                panel
                    .points
                    .iter()
                    .filter(|(v, y)| v.is_finite() && y.is_finite())
                    .map(|&p| Circle::new(p, 3, BLUE.filled())),
            )
            .map_err(|e| fail(&e))?
            .label("Talus")
            .legend(|(x, y)| Circle::new((x + 8, y), 3, BLUE.filled()));
        if k > 0 {
            continue;
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, path)?;
    }
    Ok(())
}

/// One curve of a line plot.
pub struct Series {
    pub label: String,
    /// (horizontal, vertical) points; non-finite ones are left out.
    pub points: Vec<(f64, f64)>,
}

/// One panel of line plots, its axes scaled to its own curves.
pub struct LinePanel<'a> {
    pub horizontal: &'a str,
    pub vertical: &'a str,
    pub series: Vec<Series>,
}

/// Draws `panels` side by side into a PNG at `path` with `title` above: each series a line
/// in its own colour, named in the panel's legend.
pub fn line_panels(path: &Path, title: &str, panels: &[LinePanel]) -> Result<(), String> {
    draw_png(path, panels_size(panels.len(), 420), |root| {
        draw_line_panels(root, path, title, panels)
    })
}

fn draw_line_panels(root: &Area, path: &Path, title: &str, panels: &[LinePanel]) -> Result<(), String> {
    let root = canvas(root, path, title)?;
    let fail = |e: &dyn std::fmt::Display| fail(path, e);
    let finite = |&&(x, y): &&(f64, f64)| x.is_finite() && y.is_finite();
    for (area, panel) in root.split_evenly((1, panels.len().max(1))).iter().zip(panels) {
        let points = || panel.series.iter().flat_map(|s| s.points.iter().filter(finite));
        let mut chart = ChartBuilder::on(area)
            .margin(8)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(range(points().map(|p| p.0)), range(points().map(|p| p.1)))
            .map_err(|e| fail(&e))?;
        chart
            .configure_mesh()
            .x_desc(panel.horizontal)
            .y_desc(panel.vertical)
            .x_labels(5)
            .label_style(("sans-serif", 12))
            .draw()
            .map_err(|e| fail(&e))?;
        for (k, series) in panel.series.iter().enumerate() {
            let colour = Palette99::pick(k).to_rgba();
            chart
                .draw_series(LineSeries::new(
                    series.points.iter().filter(finite).copied(),
                    colour.stroke_width(2),
                ))
                .map_err(|e| fail(&e))?
                .label(series.label.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], colour.stroke_width(2)));
        }
        if panel.series.len() > 1 {
            legend(&mut chart, SeriesLabelPosition::UpperRight, path)?;
        }
    }
    Ok(())
}

/// Draws a log-log plot of error against wall time into a PNG at `path`: one labelled marker
/// per run (wall time s, error, label), joined in order.
pub fn error_against_time(
    path: &Path,
    title: &str,
    error: &str,
    runs: &[(f64, f64, String)],
) -> Result<(), String> {
    draw_png(path, (720, 480), |root| {
        draw_error_against_time(root, path, title, error, runs)
    })
}

fn draw_error_against_time(
    root: &Area,
    path: &Path,
    title: &str,
    error: &str,
    runs: &[(f64, f64, String)],
) -> Result<(), String> {
    register_font();
    let fail = |e: &dyn std::fmt::Display| fail(path, e);
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let positive = |v: f64| v.is_finite() && v > 0.0;
    let shown: Vec<&(f64, f64, String)> = runs
        .iter()
        .filter(|(t, e, _)| positive(*t) && positive(*e))
        .collect();
    // Decade-padded log ranges (a factor 1.5 each side).
    let span = |values: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = values.fold((f64::INFINITY, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        if lo.is_finite() {
            (lo / 1.5)..(hi * 1.5)
        } else {
            0.1..1.0
        }
    };
    let times = span(&mut shown.iter().map(|r| r.0));
    let errors = span(&mut shown.iter().map(|r| r.1));
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(64)
        .build_cartesian_2d(
            times.clone().log_scale().with_key_points(log_ticks(&times)),
            errors.clone().log_scale().with_key_points(log_ticks(&errors)),
        )
        .map_err(|e| fail(&e))?;
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc(error)
        .x_labels(8)
        .y_labels(8)
        .x_label_formatter(&|v| significant(*v))
        .y_label_formatter(&|v| significant(*v))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| fail(&e))?;
    chart
        .draw_series(LineSeries::new(
            shown.iter().map(|r| (r.0, r.1)),
            BLUE.stroke_width(1),
        ))
        .map_err(|e| fail(&e))?;
    // A label runs to the right of its point in the left half of the time axis and ends at
    // it in the right half, so that no label leaves the plot.
    let (lo, hi) = (times.start.ln(), times.end.ln());
    chart
        .draw_series(shown.iter().map(|r| {
            let right_half = (r.0.ln() - lo) > 0.5 * (hi - lo);
            let (anchor, dx) = if right_half {
                (HPos::Right, -6)
            } else {
                (HPos::Left, 6)
            };
            let style = ("sans-serif", 12)
                .into_text_style(root)
                .pos(Pos::new(anchor, VPos::Top));
            EmptyElement::at((r.0, r.1))
                + Circle::new((0, 0), 4, BLUE.filled())
                + Text::new(r.2.clone(), (dx, -14), style)
        }))
        .map_err(|e| fail(&e))?;
    Ok(())
}

/// Ticks for a log axis: 1, 2 and 5 times the powers of ten within `range`, or every digit
/// times them where that gives fewer than three (a range within a decade or two).
fn log_ticks(range: &std::ops::Range<f64>) -> Vec<f64> {
    let ticks = |digits: &[f64]| -> Vec<f64> {
        let (first, last) = (
            range.start.log10().floor() as i32,
            range.end.log10().ceil() as i32,
        );
        (first..=last)
            .flat_map(|k| digits.iter().map(move |d| d * 10f64.powi(k)))
            .filter(|v| range.contains(v))
            .collect()
    };
    let coarse = ticks(&[1.0, 2.0, 5.0]);
    if coarse.len() >= 3 {
        coarse
    } else {
        ticks(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// `v` with three significant digits, for log axes that span less than a decade.
fn significant(v: f64) -> String {
    let digits = (2 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.digits$}")
}
