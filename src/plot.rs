//! PNG plots of profiles: panels side by side sharing a vertical axis, simulated points as
//! markers and exact curves as lines; and of particle fields: particles as discs coloured by a
//! field, at equal scales, with a colour bar or a legend of categories. Text uses the bundled
//! DejaVu Sans (src/fonts/, Bitstream Vera licence), so plots need no system font.
//!
//! The parts: line charts, of profile panels, panels of line series and error against wall
//! time (`charts.rs`); particle field images with their colour bar or legend (`particles.rs`).

mod charts;
mod particles;

pub use charts::{LinePanel, Panel, Series, error_against_time, line_panels, profile_panels};
pub use particles::{
    Colours, ParticleLayout, ParticlePlot, particle_layout, render_particles, render_particles_rgb,
};

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;
use std::sync::Once;

/// A drawing area over an RGB buffer.
type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Draws with `draw` onto a canvas of `size` pixels: its RGB bytes, row by row from the top.
/// `draw`'s errors pass unchanged: each chart names its own file in them.
fn draw_rgb(size: (u32, u32), draw: impl FnOnce(&Area) -> Result<(), String>) -> Result<Vec<u8>, String> {
    let mut rgb = vec![0; 3 * size.0 as usize * size.1 as usize];
    {
        let root = BitMapBackend::with_buffer(&mut rgb, size).into_drawing_area();
        draw(&root)?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(rgb)
}

/// As [`draw_rgb`], written to `path` as an 8-bit RGB PNG. The `png` crate encodes it:
/// plotters' own encoder would build the `image` crate, with its JPEG and BMP codecs, for
/// this one format.
fn draw_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area) -> Result<(), String>,
) -> Result<(), String> {
    let rgb = draw_rgb(size, draw)?;
    let fail = |e: &dyn std::fmt::Display| format!("cannot draw {}: {e}", path.display());
    let file = std::fs::File::create(path).map_err(|e| fail(&e))?;
    let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), size.0, size.1);
    encoder.set_color(png::ColorType::Rgb);
    encoder.set_depth(png::BitDepth::Eight);
    // Flat colours and thin lines: the adaptive filter and the higher level make files
    // several times smaller than the default settings do.
    encoder.set_compression(png::Compression::Best);
    encoder.set_adaptive_filter(png::AdaptiveFilterType::Adaptive);
    let mut writer = encoder.write_header().map_err(|e| fail(&e))?;
    writer.write_image_data(&rgb).map_err(|e| fail(&e))?;
    writer.finish().map_err(|e| fail(&e))
}

fn register_font() {
    static FONT: Once = Once::new();
    FONT.call_once(|| {
        // The font is valid TrueType; registration fails only on invalid data.
        let _ = plotters::style::register_font(
            "sans-serif",
            FontStyle::Normal,
            include_bytes!("fonts/DejaVuSans.ttf"),
        );
    });
}

/// Smallest and largest of the finite values; `None` without any.
fn finite_range(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .filter(|v| v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        });
    lo.is_finite().then_some((lo, hi))
}
