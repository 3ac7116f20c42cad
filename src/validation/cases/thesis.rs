//! The thesis's column collapse and granular dam break (Ke 2017, sections 3.2 and 3.3), run as
//! shipped, against the same columns computed with the same mu(I) constants in Gerris's
//! incompressible solver (VOF, cells of L0/32), in the set-up of Lagree, Staron & Popinet 2011:
//! the free surface at the thesis's times and at rest. Xu et al.'s experiments, which the
//! thesis compares with, are not available as data.
//!
//! At each time: the surface's RMS difference over the reference's extent, relative to the
//! column's initial height H_0, and the front where the surface is 2 d deep (the outer edge of
//! the outermost bin that deep, on both), relative to the reference's. The run's surface is
//! its SurfaceProfile's (bins 2 DL wide); the column, which spreads both ways, is folded onto
//! x >= 0 as the mean of its two sides, as the reference is half a column.

use crate::Scene;
use crate::scene::{Probe, Rheology};
use crate::simulation::Simulation;
use crate::systems::output::surface_profile::SurfaceProfile;
use crate::systems::output::surface_profile::SurfaceProfileSpec;
use crate::validation::data::Profile;
use crate::validation::{Case, Context, Curve, Length, Measured, Metric, Panel};

/// Bands: the surface within 5 % of H_0 RMS, the fronts within 10 %.
const SURFACE_BAND: f64 = 0.05;
const FRONT_BAND: f64 = 0.10;
/// The probe the case adds.
const PROBE: &str = "validation_surface";

pub const COLUMN: Case = Case {
    name: "thesis_column",
    title: "The thesis's column collapse (a = 1.25) against Gerris's mu(I) solver",
    scene: "scenes/column_collapse.ron",
    data: Some("scenes/validation/data/gerris_mu_i_thesis_column_collapse_surfaces.csv"),
    reference: "Gerris 1.3.2 incompressible mu(I), the thesis's glass beads, half column against its symmetry plane, L0/32 cells",
    resolution: "L0/DL",
    // The half-width, L0 of the reference.
    length: 0.06,
    quick: &[12.0],
    full: &[24.0],
    length_tier: Length::Full,
    prepare,
    measure,
    panels,
    notes: "The shipped scene at its spacing (L0/DL = 24, DL = 2.5 mm) with its probes replaced by a surface profile at the reference's times, run to the last of them. H_0 = 0.15 m; d = 2 mm.",
};

pub const DAM_BREAK: Case = Case {
    name: "thesis_dam_break",
    title: "The thesis's granular dam break against Gerris's mu(I) solver",
    scene: "scenes/dam_break.ron",
    data: Some("scenes/validation/data/gerris_mu_i_thesis_granular_dam_break_surfaces.csv"),
    reference: "Gerris 1.3.2 incompressible mu(I), the thesis's constants, no-slip back wall, L0/32 cells",
    resolution: "L/DL",
    length: 0.1,
    quick: &[],
    full: &[50.0],
    length_tier: Length::Full,
    prepare,
    measure,
    panels,
    notes: "The shipped scene at its spacing (L/DL = 50, DL = 2 mm) with its probes replaced by a surface profile at the reference's times. H_0 = 0.18 m; d = 5 mm. A sliver of grains one particle wide stands against the back wall, so the deposit's height is not compared: its profile is.",
};

/// The reference's times, ascending.
fn times(context: &Context) -> Result<Vec<f64>, String> {
    let mut times = context.table()?.column("t_s")?;
    times.dedup();
    Ok(times)
}

/// A surface profile at the reference's times, run to the last.
fn prepare(scene: &mut Scene, context: &Context) -> Result<(), String> {
    let times = times(context)?;
    scene.end_time = *times.last().ok_or("the reference has no row")?;
    scene.probes = vec![Probe::SurfaceProfile(SurfaceProfileSpec {
        name: PROBE.into(),
        times,
    })];
    Ok(())
}

/// Whether the scene's column spreads both ways (its domain reaches left of x = 0).
fn two_sided(scene: &Scene) -> bool {
    scene.domain.min.0 < 0.0
}

/// The run's surface at snapshot `k`, on x >= 0 (folded for a two-sided column).
fn surface(scene: &Scene, sim: &Simulation, k: usize) -> Result<Profile, String> {
    let probe = (sim.probes::<SurfaceProfile>().iter())
        .find(|p| p.name == PROBE)
        .ok_or("the case's surface probe is missing")?;
    let whole = Profile::from_surface_bins(probe.left, 2.0 * scene.particle_spacing, &probe.heights[k]);
    let n = whole.heights.len();
    let points: Vec<(f64, f64)> = (0..n)
        .filter(|&b| whole.centres[b] > 0.0)
        .map(|b| {
            let h = whole.heights[b];
            if !two_sided(scene) {
                return (whole.centres[b], h);
            }
            // Bin b's mirror about x = 0 (the bins are symmetric about it).
            let mirror = (-whole.centres[b] - probe.left) / whole.bin - 0.5;
            let m = mirror.round();
            let folded = if m >= 0.0 && (m as usize) < n && (mirror - m).abs() < 1e-6 {
                0.5 * (h + whole.heights[m as usize])
            } else {
                h
            };
            (whole.centres[b], folded)
        })
        .collect();
    Ok(Profile::new(&points, whole.bin))
}

/// The column's initial height H_0 (m) and grain diameter d (m).
fn scales(scene: &Scene) -> Result<(f64, f64), String> {
    let height = match scene.blocks.first() {
        Some(crate::scene::Block::Rectangle { max, .. }) => max.1,
        _ => return Err("the column is the scene's first block, a Rectangle".into()),
    };
    match &scene.material.rheology {
        Rheology::MuI(mu_i) => Ok((height, mu_i.grain_diameter)),
        _ => Err("the case's material is mu(I)".into()),
    }
}

fn reference_at(context: &Context, t: f64) -> Result<Profile, String> {
    Ok(Profile::from_points(
        &context.table()?.pairs_where("t_s", t, "x_m", "h_m")?,
    ))
}

fn key(t: f64) -> String {
    format!("t = {t} s")
}

fn measure(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let (h0, d) = scales(context.scene)?;
    let mut measured = Measured::default();
    for (k, t) in times(context)?.into_iter().enumerate() {
        let reference = reference_at(context, t)?;
        let run = surface(context.scene, sim, k)?;
        measured.metrics.push(Metric::relative(
            format!("surface RMS / H_0 at {t} s"),
            run.rms_from(&reference) / h0,
            SURFACE_BAND,
        ));
        let (f, r) = (run.front(2.0 * d), reference.front(2.0 * d));
        measured.metrics.push(Metric::relative(
            format!("front where 2 d deep at {t} s"),
            (f - r) / r,
            FRONT_BAND,
        ));
        measured.curves.push(Curve {
            panel: key(t),
            points: run.points(),
        });
    }
    Ok(measured)
}

fn panels(context: &Context) -> Result<Vec<Panel>, String> {
    times(context)?
        .into_iter()
        .map(|t| {
            Ok(Panel {
                key: key(t),
                horizontal: "x (m)".into(),
                vertical: "h (m)".into(),
                label: "Gerris".into(),
                reference: reference_at(context, t)?.points(),
            })
        })
        .collect()
}
