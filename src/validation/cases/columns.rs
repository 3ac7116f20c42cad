//! Granular columns' final deposits against Staron's contact-dynamics grains (Staron & Hinch
//! 2005, as compared in Lagree, Staron & Popinet 2011, J. Fluid Mech. 686) and against Gerris's
//! mu(I) solver in the set-up of Lagree et al. Both references are half a column against its
//! symmetry plane, as the scenes are. The measures are taken the same way on the reference's
//! profile h(x) and on the run's final surface (the Runout probe's, bins 2 DL wide): the
//! tallest height H_inf, the RMS difference over the reference's extent, and the runout
//! (x_f - L0) / L0 to the front where the deposit is 1 d and 2 d deep (the outer edge of the
//! outermost bin that deep).
//!
//! The run's depth at the fronts is the probe's depth by volume (`systems/output/runout.rs`
//! says why); the fronts of the surface's envelope are reported beside.

use crate::Scene;
use crate::scene::{Block, Rheology};
use crate::simulation::Simulation;
use crate::systems::output::runout::Runout;
use crate::validation::data::Profile;
use crate::validation::{Case, Context, Curve, Length, Measured, Metric, Panel};

/// Bands of the deposits: H_inf within 3 %, the profile within 4 % RMS of H_inf, the
/// runouts within 10 %.
const HEIGHT_BAND: f64 = 0.03;
const PROFILE_BAND: f64 = 0.04;
const RUNOUT_BAND: f64 = 0.10;

const STARON: &str = "The deposit measured the same way on the grains' profile and on the run's final surface. The column's top is the lattice row nearest to H0.";

pub const STARON_A05: Case = Case {
    name: "staron_a0.5",
    title: "Column a = 0.508 against contact dynamics",
    scene: "scenes/validation/staron_column_a0.5.ron",
    data: Some("scenes/validation/data/staron_cd_column_a0.5_final_deposit.csv"),
    reference: "Staron & Hinch 2005 contact-dynamics grains, final deposit, as in Lagree, Staron & Popinet 2011",
    resolution: "L0/DL",
    length: 0.06,
    quick: &[16.0],
    full: &[16.0, 32.0, 64.0],
    length_tier: Length::Full,
    prepare: nearest_row,
    measure,
    panels,
    notes: STARON,
};

pub const STARON_A63: Case = Case {
    name: "staron_a6.3",
    title: "Column a = 6.29 against contact dynamics",
    scene: "scenes/validation/staron_column_a6.3.ron",
    data: Some("scenes/validation/data/staron_cd_column_a6.3_final_deposit.csv"),
    reference: "Staron & Hinch 2005 contact-dynamics grains, final deposit, as in Lagree, Staron & Popinet 2011",
    resolution: "L0/DL",
    length: 0.0435,
    quick: &[],
    full: &[16.0, 32.0],
    length_tier: Length::Full,
    prepare: nearest_row,
    measure,
    panels,
    notes: STARON,
};

pub const GERRIS_A2: Case = Case {
    name: "gerris_a2",
    title: "Glass-bead column a = 2 against Gerris's mu(I) solver",
    scene: "scenes/validation/gerris_column_a2.ron",
    data: Some("scenes/validation/data/gerris_mu_i_glass_beads_a2_final_deposit.csv"),
    reference: "Gerris 1.3.2 incompressible mu(I) (Jop et al. 2006 constants), VOF, L0/32 cells, set-up of Lagree et al. 2011",
    resolution: "L0/DL",
    length: 0.04,
    quick: &[16.0],
    full: &[16.0, 32.0],
    length_tier: Length::Full,
    prepare: nearest_row,
    measure,
    panels,
    notes: "The same mu(I) law and constants in an independent, incompressible solver: where Talus meets it, a gap to experiments is the model's, not the numerics'. Gerris's heights are quantised to its L0/32 cells.",
};

/// The column's top on the lattice row nearest to its height in the scene (the lattice
/// fills rows whose centres lie inside the block).
fn nearest_row(scene: &mut Scene, _: &Context) -> Result<(), String> {
    let dl = scene.particle_spacing;
    let Some(Block::Rectangle { max, .. }) = scene.blocks.first_mut() else {
        return Err("the column is the scene's first block, a Rectangle".into());
    };
    max.1 = (max.1 / dl).round() * dl;
    Ok(())
}

/// The run's final surface and its deposit's depth by volume (m), from its Runout probe.
fn final_deposit(sim: &Simulation) -> Result<(Profile, Profile), String> {
    let probe = sim
        .probes::<Runout>()
        .first()
        .ok_or("the scene has no Runout probe")?;
    let heights: Vec<f64> = probe.surface.iter().map(|h| h - probe.bed).collect();
    Ok((
        Profile::from_surface_bins(probe.left, probe.bin, &heights),
        Profile::from_surface_bins(probe.left, probe.bin, &probe.depths),
    ))
}

fn grain_diameter(scene: &Scene) -> Result<f64, String> {
    match &scene.material.rheology {
        Rheology::MuI(mu_i) => Ok(mu_i.grain_diameter),
        _ => Err("the case's material is mu(I)".into()),
    }
}

/// The reference deposit, in units of L0.
fn reference(context: &Context) -> Result<Profile, String> {
    Ok(Profile::from_points(
        &context.table()?.pairs("x_over_L0", "h_over_L0")?,
    ))
}

fn measure(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let l0 = context.length;
    let d = grain_diameter(context.scene)? / l0;
    let reference = reference(context)?;
    let (surface, depths) = final_deposit(sim)?;
    let (run, deposit) = (
        surface.scaled(1.0 / l0, 1.0 / l0),
        depths.scaled(1.0 / l0, 1.0 / l0),
    );
    let relative = |run: f64, reference: f64| (run - reference) / reference;
    let mut metrics = vec![
        Metric::relative("H_inf", relative(run.height(), reference.height()), HEIGHT_BAND),
        Metric::relative(
            "profile RMS / H_inf",
            run.rms_from(&reference) / reference.height(),
            PROFILE_BAND,
        ),
    ];
    for (k, depth) in [(1, d), (2, 2.0 * d)] {
        let r = reference.front(depth) - 1.0;
        metrics.push(Metric::relative(
            format!("runout where {k} d deep"),
            relative(deposit.front(depth) - 1.0, r),
            RUNOUT_BAND,
        ));
        metrics.push(Metric::reported(
            format!("runout where the surface's envelope is {k} d deep"),
            relative(run.front(depth) - 1.0, r),
            true,
        ));
    }
    Ok(Measured {
        metrics,
        curves: vec![Curve {
            panel: "deposit".into(),
            points: run.points(),
        }],
    })
}

fn panels(context: &Context) -> Result<Vec<Panel>, String> {
    Ok(vec![Panel {
        key: "deposit".into(),
        horizontal: "x / L0".into(),
        vertical: "h / L0".into(),
        label: "reference".into(),
        reference: reference(context)?.points(),
    }])
}
