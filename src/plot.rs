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

use plotters::prelude::*;
use std::sync::Once;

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
