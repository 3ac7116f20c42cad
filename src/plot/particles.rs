//! Particle field images: particles as discs coloured by a field at equal scales on both
//! axes, with a viridis colour bar or a legend of categories, to a PNG or into memory.

use super::{Area, draw_png, draw_rgb, finite_range, register_font};
use glam::DVec2;
use plotters::prelude::*;
use std::path::Path;

/// How the values of a particle plot map to colours.
#[derive(Clone, Copy, Debug)]
pub enum Colours<'a> {
    /// Viridis over `range` (lo, hi); values beyond it take the end colours (+infinity the top
    /// one). `None`: the range of the finite values.
    Continuous { range: Option<(f64, f64)> },
    /// Value k (a whole number) is the category `names[k]` (lines split at '\n'), in a
    /// colour-blind-safe palette (Okabe & Ito 2008) of seven colours; other values, and
    /// categories past the seventh, take the colour of no value.
    Categories(&'a [&'a str]),
}

impl Colours<'_> {
    /// Width of the strip right of the plot (pixels): the colour bar's or the legend's.
    fn key_width(&self) -> u32 {
        match self {
            Colours::Continuous { .. } => BAR_WIDTH,
            Colours::Categories(_) => LEGEND_WIDTH,
        }
    }
}

/// What a particle plot shows and how.
#[derive(Clone, Copy, Debug)]
pub struct ParticlePlot<'a> {
    /// Above the plot, e.g. the scene, the field and the time.
    pub title: &'a str,
    /// The field and its unit, beside the colour bar, e.g. "speed (m/s)".
    pub label: &'a str,
    pub colours: Colours<'a>,
    /// Drawn diameter of a particle (m): the particle spacing draws a lattice as touching discs.
    pub diameter: f64,
    /// The region shown, lower-left and upper-right corners (m), widened to the image's aspect
    /// ratio (particles outside it are left out, and their values out of the colour range);
    /// `None`: the box around all the particles, fixed ones included.
    pub view: Option<(DVec2, DVec2)>,
    /// Width of the image (pixels); the height follows from the view at equal scales.
    pub width: u32,
    /// Particles drawn in grey beneath the others, without a value (walls).
    pub fixed: &'a [DVec2],
}

/// Viridis (van der Walt & Smith, matplotlib's default), sampled at eight even stops.
const VIRIDIS: [(u8, u8, u8); 8] = [
    (68, 1, 84),
    (70, 50, 127),
    (54, 92, 141),
    (39, 127, 143),
    (31, 162, 136),
    (74, 194, 110),
    (160, 219, 57),
    (254, 232, 37),
];
/// Okabe & Ito's colour-blind-safe palette: blue, bluish green, vermillion, then the rest.
const CATEGORIES: [RGBColor; 7] = [
    RGBColor(0, 114, 178),
    RGBColor(0, 158, 115),
    RGBColor(213, 94, 0),
    RGBColor(230, 159, 0),
    RGBColor(86, 180, 233),
    RGBColor(204, 121, 167),
    RGBColor(240, 228, 66),
];
/// Particles without a value (NaN, or no such category), and fixed particles.
const NO_VALUE: RGBColor = RGBColor(150, 150, 150);
const FIXED: RGBColor = RGBColor(200, 200, 200);
/// Pixels of the title strip, of the colour-bar strip (or the legend's, wider for names
/// with their thresholds), of the axis label areas and margins.
const TITLE_HEIGHT: u32 = 32;
const BAR_WIDTH: u32 = BAR_LABELS + 24 + BAR_MARGIN;
const LEGEND_WIDTH: u32 = 180;
/// The colour bar's tick labels and field label (left of it), and the room right of it.
const BAR_LABELS: u32 = 84;
const BAR_MARGIN: u32 = 16;
const X_LABELS: u32 = 40;
const Y_LABELS: u32 = 56;
const MARGIN: u32 = 10;
/// Bounds of the plotting area's height (pixels): a very flat or tall view is widened.
const MIN_HEIGHT: u32 = 120;
const MAX_HEIGHT: u32 = 1600;

/// Viridis at s in [0, 1].
fn viridis(s: f64) -> RGBColor {
    let t = s.clamp(0.0, 1.0) * (VIRIDIS.len() - 1) as f64;
    let k = (t.floor() as usize).min(VIRIDIS.len() - 2);
    let f = t - k as f64;
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    let (a, b) = (VIRIDIS[k], VIRIDIS[k + 1]);
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Tick labels of a colour bar: fixed-point for moderate magnitudes, otherwise scientific.
fn tick_label(value: f64) -> String {
    let magnitude = value.abs();
    if magnitude == 0.0 || (1e-2..1e4).contains(&magnitude) {
        format!("{value:.3}")
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_owned()
    } else {
        format!("{value:.2e}")
    }
}

/// Where a particle plot's view lies in its image.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleLayout {
    /// Image size (pixels).
    pub width: u32,
    pub height: u32,
    /// The view shown, lower-left and upper-right corners (m), widened to the plotting area.
    pub lo: DVec2,
    pub hi: DVec2,
    /// Pixels per metre, the same on both axes.
    pub scale: f64,
}

impl ParticleLayout {
    /// The pixel (column, row from the top) of the point `p` (m).
    pub fn pixel(&self, p: DVec2) -> (i32, i32) {
        let column = f64::from(MARGIN + Y_LABELS) + (p.x - self.lo.x) * self.scale;
        let row = f64::from(TITLE_HEIGHT + MARGIN) + (self.hi.y - p.y) * self.scale;
        (column.round() as i32, row.round() as i32)
    }

    /// Size of the plotting area (pixels).
    fn plot_size(&self) -> DVec2 {
        (self.hi - self.lo) * self.scale
    }
}

/// The layout of a particle plot of `points` (and the plot's fixed particles).
pub fn particle_layout(points: &[DVec2], plot: &ParticlePlot) -> Result<ParticleLayout, String> {
    let (lo, hi) = plot.view.unwrap_or_else(|| {
        points
            .iter()
            .chain(plot.fixed)
            .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &p| {
                (lo.min(p), hi.max(p))
            })
    });
    if !(lo.is_finite() && hi.is_finite() && plot.diameter.is_finite()) {
        return Err("no particles with a finite position, or no finite diameter".into());
    }
    // Half a particle of room around the view, and a square of one diameter at least.
    let pad = DVec2::splat(0.5 * plot.diameter.max(0.0));
    let (lo, hi) = (lo - pad, hi + pad);
    let size = (hi - lo).max(DVec2::splat(plot.diameter.max(f64::MIN_POSITIVE)));
    let key = plot.colours.key_width();
    let plot_width = plot
        .width
        .saturating_sub(key + Y_LABELS + 2 * MARGIN)
        .max(MIN_HEIGHT);
    let plot_height =
        ((f64::from(plot_width) * size.y / size.x).round() as u32).clamp(MIN_HEIGHT, MAX_HEIGHT);
    // Equal scales: widen the view along the axis that the clamped height leaves short.
    let scale = (f64::from(plot_width) / size.x).min(f64::from(plot_height) / size.y);
    let centre = 0.5 * (lo + hi);
    let half = 0.5 * DVec2::new(f64::from(plot_width), f64::from(plot_height)) / scale;
    Ok(ParticleLayout {
        width: plot_width + key + Y_LABELS + 2 * MARGIN,
        height: plot_height + TITLE_HEIGHT + X_LABELS + 2 * MARGIN,
        lo: centre - half,
        hi: centre + half,
        scale,
    })
}

/// Draws particles as discs coloured by `values` (one per point of `points`, NaN for none),
/// with a colour bar (or a legend of the categories), at equal scales on both axes, into a PNG
/// at `path`.
pub fn render_particles(
    path: &Path,
    points: &[DVec2],
    values: &[f64],
    plot: &ParticlePlot,
) -> Result<(), String> {
    let fail = |e: String| format!("cannot draw {}: {e}", path.display());
    let layout = particle_layout(points, plot).map_err(fail)?;
    draw_png(path, (layout.width, layout.height), |root| {
        draw_particles(root, &layout, points, values, plot).map_err(fail)
    })
}

/// As [`render_particles`], into memory: the layout and the image's RGB bytes, row by row
/// from the top.
pub fn render_particles_rgb(
    points: &[DVec2],
    values: &[f64],
    plot: &ParticlePlot,
) -> Result<(ParticleLayout, Vec<u8>), String> {
    let layout = particle_layout(points, plot)?;
    let rgb = draw_rgb((layout.width, layout.height), |root| {
        draw_particles(root, &layout, points, values, plot)
    })?;
    Ok((layout, rgb))
}

fn draw_particles(
    root: &Area,
    layout: &ParticleLayout,
    points: &[DVec2],
    values: &[f64],
    plot: &ParticlePlot,
) -> Result<(), String> {
    if points.len() != values.len() {
        return Err(format!(
            "{} points but {} values to plot",
            points.len(),
            values.len()
        ));
    }
    register_font();
    let fail = |e: &dyn std::fmt::Display| e.to_string();
    let (lo, hi, scale) = (layout.lo, layout.hi, layout.scale);
    root.fill(&WHITE).map_err(|e| fail(&e))?;
    let (title, body) = root.split_vertically(TITLE_HEIGHT);
    title
        .draw_text(
            plot.title,
            &("sans-serif", 18).into_text_style(&title),
            (MARGIN as i32, 8),
        )
        .map_err(|e| fail(&e))?;
    let (area, bar) = body.split_horizontally(layout.width - plot.colours.key_width());
    let mut chart = ChartBuilder::on(&area)
        .margin(MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(Y_LABELS)
        .build_cartesian_2d(lo.x..hi.x, lo.y..hi.y)
        .map_err(|e| fail(&e))?;
    debug_assert_eq!(
        chart.plotting_area().dim_in_pixel(),
        (
            layout.plot_size().x.round() as u32,
            layout.plot_size().y.round() as u32
        )
    );
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x (m)")
        .y_desc("y (m)")
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| fail(&e))?;
    let radius = ((0.5 * plot.diameter * scale).round() as i32).max(1);
    // Particles outside the view are left out: plotters would draw them over the axes.
    let shown = |p: &DVec2| p.cmpge(lo).all() && p.cmple(hi).all();
    chart
        .draw_series(
            plot.fixed
                .iter()
                .filter(|p| shown(p))
                .map(|p| Circle::new((p.x, p.y), radius, FIXED.filled())),
        )
        .map_err(|e| fail(&e))?;
    let shown_values = || points.iter().zip(values).filter(|(p, _)| shown(p));
    let colour: Box<dyn Fn(f64) -> RGBColor> = match plot.colours {
        Colours::Continuous { range } => {
            let (low, high) = range
                .or_else(|| finite_range(shown_values().map(|(_, &v)| v)))
                .unwrap_or((0.0, 1.0));
            draw_colour_bar(&bar, plot.label, low, high).map_err(|e| fail(&e))?;
            Box::new(move |v: f64| {
                if v.is_nan() {
                    NO_VALUE
                } else if high > low {
                    viridis((v - low) / (high - low))
                } else {
                    viridis(0.5)
                }
            })
        }
        Colours::Categories(names) => {
            draw_legend(&bar, plot.label, names).map_err(|e| fail(&e))?;
            let count = names.len().min(CATEGORIES.len());
            Box::new(move |v: f64| {
                if v >= 0.0 && v.fract() == 0.0 && (v as usize) < count {
                    CATEGORIES[v as usize]
                } else {
                    NO_VALUE
                }
            })
        }
    };
    chart
        .draw_series(shown_values().map(|(p, &v)| Circle::new((p.x, p.y), radius, colour(v).filled())))
        .map_err(|e| fail(&e))?;
    Ok(())
}

/// A vertical viridis bar from `low` to `high`, labelled.
fn draw_colour_bar(area: &Area, label: &str, low: f64, high: f64) -> Result<(), String> {
    let high_shown = if high > low { high } else { low + 1.0 };
    // Level with the plotting area beside it: the same top margin and bottom label area.
    let mut chart = ChartBuilder::on(area)
        .margin(MARGIN)
        .margin_left(0)
        .margin_right(BAR_MARGIN)
        .x_label_area_size(X_LABELS)
        .y_label_area_size(BAR_LABELS)
        .build_cartesian_2d(0.0..1.0, low..high_shown)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(label)
        .y_labels(6)
        .y_label_formatter(&|v| tick_label(*v))
        .label_style(("sans-serif", 12))
        .draw()
        .map_err(|e| e.to_string())?;
    let steps = 128;
    let step = (high_shown - low) / f64::from(steps);
    chart
        .draw_series((0..steps).map(|k| {
            let y = low + step * f64::from(k);
            Rectangle::new(
                [(0.0, y), (1.0, y + step)],
                viridis((f64::from(k) + 0.5) / f64::from(steps)).filled(),
            )
        }))
        .map_err(|e| e.to_string())?;
    Ok(())
}

/// A legend of the categories' colours under `label`; '\n' breaks a label or a name.
fn draw_legend(area: &Area, label: &str, names: &[&str]) -> Result<(), String> {
    const LINE: i32 = 16;
    let style = ("sans-serif", 13).into_text_style(area);
    let x = MARGIN as i32;
    let mut y = MARGIN as i32;
    let lines = |text: &str, x: i32, y: &mut i32| -> Result<(), String> {
        for line in text.lines() {
            area.draw_text(line, &style, (x, *y)).map_err(|e| e.to_string())?;
            *y += LINE;
        }
        Ok(())
    };
    lines(label, x, &mut y)?;
    y += 8;
    for (name, colour) in names.iter().zip(CATEGORIES) {
        area.draw(&Rectangle::new([(x, y), (x + 14, y + 14)], colour.filled()))
            .map_err(|e| e.to_string())?;
        lines(name, x + 20, &mut y)?;
        y += 6;
    }
    Ok(())
}
