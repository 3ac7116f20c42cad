//! Cases against analytic solutions: water at rest in a tank, p = rho g (H - y), and the mu(I)
//! layer on a rough slope, periodic along it, against Bagnold's profile and eq. 21 of the
//! thesis (docs/physics.md, "Analytical solutions").

use crate::Scene;
use crate::particles::{Kind, Kinds, Positions, Pressures, Velocities};
use crate::profiles::{layer_errors, rows, uniform_layer};
use crate::scene::{Block, Probe, Side, Slip, Wall};
use crate::simulation::Simulation;
use crate::systems::output::depth_profile::DepthProfileSamples;
use crate::systems::output::depth_profile::DepthProfileSpec;
use crate::validation::{Band, Case, Context, Curve, Length, Measured, Metric, Panel};

pub const HYDROSTATIC: Case = Case {
    name: "hydrostatic",
    title: "Water at rest in a tank",
    scene: "scenes/hydrostatic_water.ron",
    data: None,
    reference: "p = rho g (H - y), at rest",
    resolution: "H/DL",
    length: 0.1,
    quick: &[10.0],
    full: &[10.0, 20.0],
    length_tier: Length::Full,
    prepare: |_, _| Ok(()),
    measure: hydrostatic,
    panels: |_| {
        Ok(vec![Panel {
            key: "pressure".into(),
            horizontal: "p / (rho g H)".into(),
            vertical: "depth / H".into(),
            label: "rho g (H - y)".into(),
            reference: vec![(0.0, 0.0), (1.0, 1.0)],
        }])
    },
    notes: "The shipped scene: a damped settling from the lattice, then at rest. H is the depth of water from its volume (particles times DL^2 over the tank's width); the pressure is averaged over layers one DL thick below 3 DL from the surface, where the free surface's truncated support no longer reaches.",
};

/// Layer-averaged pressure against rho g (H - y) below 3 DL, and the largest speed at the end
/// against sqrt(g H).
fn hydrostatic(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let scene = context.scene;
    let (rho, g, dl) = (
        scene.material.density,
        scene.gravity.magnitude,
        scene.particle_spacing,
    );
    let kinds = sim.column::<Kinds>().ok_or("no kinds")?;
    let (positions, pressures, velocities) = (
        sim.column::<Positions>().ok_or("no positions")?,
        sim.column::<Pressures>().ok_or("no pressures")?,
        sim.column::<Velocities>().ok_or("no velocities")?,
    );
    let material: Vec<usize> = (0..kinds.len()).filter(|&i| kinds[i] == Kind::Material).collect();
    let width = scene.domain.max.0 - scene.domain.min.0;
    let h = material.len() as f64 * dl * dl / width;
    let layers = (h / dl).floor() as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); layers.max(1)];
    for &i in &material {
        let depth = h - positions[i].y;
        if depth > 3.0 * dl {
            let layer = ((depth / dl) as usize).min(layers - 1);
            sums[layer] = (
                sums[layer].0 + pressures[i],
                sums[layer].1 + depth,
                sums[layer].2 + 1,
            );
        }
    }
    let profile: Vec<(f64, f64)> = (sums.iter().filter(|s| s.2 > 0))
        .map(|&(p, depth, n)| (p / n as f64 / (rho * g * h), depth / n as f64 / h))
        .collect();
    let worst = profile
        .iter()
        .map(|&(p, depth)| (p - depth) / depth)
        .fold(0.0, |w: f64, e| if e.abs() > w.abs() { e } else { w });
    let speed = material
        .iter()
        .map(|&i| velocities[i].length())
        .fold(0.0, f64::max);
    Ok(Measured {
        metrics: vec![
            Metric::relative("layer pressure, worst", worst, 0.05),
            Metric {
                name: "largest speed / sqrt(g H) at the end".into(),
                value: speed / (g * h).sqrt(),
                band: Band::AtMost(1e-3),
                percent: false,
                converges: false,
            },
        ],
        curves: vec![Curve {
            panel: "pressure".into(),
            points: profile,
        }],
    })
}

/// The layer's depth (m), as the shipped scene's.
const CHUTE_DEPTH: f64 = 0.029;

pub const CHUTE: Case = Case {
    name: "chute_periodic",
    title: "Periodic mu(I) layer at 24.5 deg against Bagnold",
    scene: "scenes/chute_periodic.ron",
    data: None,
    reference: "Bagnold's profile and eq. 21 of the thesis (p, tau and mu = tan theta of a uniform layer)",
    resolution: "H/DL",
    length: CHUTE_DEPTH,
    quick: &[],
    full: &[8.0, 15.0, 30.0],
    length_tier: Length::Full,
    prepare: periodic_strip,
    measure: bagnold,
    panels: bagnold_panels,
    notes: "The shipped scene's layer, 16 DL along the slope at every resolution, averaged over the whole period from 2.5 s to 3 s. The bands of p, tau and mu hold below the top two particle layers; the velocity's relative L2 error is over the lower 80 % of the depth.",
};

/// The strip 16 DL long at the case's spacing (a periodic domain is a whole number of
/// spacings), the profile over it from 2.5 s to 3 s.
fn periodic_strip(scene: &mut Scene, _: &Context) -> Result<(), String> {
    let period = 16.0 * scene.particle_spacing;
    scene.domain.max.0 = period;
    scene.blocks = vec![Block::Rectangle {
        min: (0.0, 0.0),
        max: (period, CHUTE_DEPTH),
    }];
    scene.walls = vec![Wall::Polyline {
        points: vec![(0.0, 0.0), (period, 0.0)],
        solid_side: Side::Right,
        slip: Slip::NoSlip,
    }];
    scene.end_time = 3.0;
    scene.probes = vec![Probe::DepthProfile(DepthProfileSpec {
        name: "profile".into(),
        station: 0.5 * period,
        half_width: 0.5 * period,
        bed: 0.0,
        start: 2.5,
        end: 3.0,
        every: 0.01,
    })];
    Ok(())
}

/// Each depth profile's layer against Bagnold's and eq. 21 (metrics named by the probe where
/// the scene has several).
fn bagnold(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let profiles = sim.probes::<DepthProfileSamples>();
    if profiles.is_empty() {
        return Err("the scene has no DepthProfile probe".into());
    }
    let (mut metrics, mut curves) = (Vec::new(), Vec::new());
    for samples in profiles {
        let at = if profiles.len() > 1 {
            format!(", {}", samples.spec.name)
        } else {
            String::new()
        };
        let layer = uniform_layer(context.scene, samples)
            .ok_or_else(|| format!("{}: no uniform layer", samples.spec.name))?;
        let rows = rows(samples);
        let errors = layer_errors(&rows, &layer, context.scene.particle_spacing)
            .ok_or("the slope gives no steady layer")?;
        let surface = layer
            .velocity(layer.depth)
            .ok_or("the slope gives no steady layer")?;
        curves.push(Curve {
            panel: samples.spec.name.clone(),
            points: (rows.iter())
                .filter(|r| r.y <= layer.depth)
                .map(|r| (r.u / surface, r.y / layer.depth))
                .collect(),
        });
        metrics.extend([
            Metric::relative(format!("velocity L2{at}"), errors.velocity_l2, 0.05),
            Metric::relative(format!("p, worst{at}"), errors.pressure_max, 0.05),
            Metric::relative(format!("tau, worst{at}"), errors.shear_stress_max, 0.05),
            Metric::at_most(format!("|mu - tan theta|, worst{at}"), errors.friction_max, 0.03),
        ]);
    }
    Ok(Measured { metrics, curves })
}

/// Bagnold's profile, u / u(H) = 1 - (1 - y / H)^(3/2), beside each depth profile's.
fn bagnold_panels(context: &Context) -> Result<Vec<Panel>, String> {
    let shape: Vec<(f64, f64)> = (0..=50)
        .map(|k| {
            let eta = k as f64 / 50.0;
            (1.0 - (1.0 - eta).powf(1.5), eta)
        })
        .collect();
    Ok((context.scene.probes.iter())
        .filter(|p| matches!(p, Probe::DepthProfile(_)))
        .map(|p| Panel {
            key: p.name().to_string(),
            horizontal: "u / u_Bagnold(H)".into(),
            vertical: "y / H".into(),
            label: "Bagnold".into(),
            reference: shape.clone(),
        })
        .collect())
}

pub const CHUTE_RESERVOIR: Case = Case {
    name: "chute_reservoir",
    title: "The thesis's reservoir draining onto a 24.5 deg chute: the uniform zone against Bagnold",
    scene: "scenes/chute_reservoir.ron",
    data: None,
    reference: "Bagnold's profile and eq. 21 of the thesis at the uniform zone's measured depth",
    resolution: "W/DL",
    // The reservoir's width.
    length: 0.25,
    quick: &[],
    full: &[125.0],
    length_tier: Length::Long,
    prepare: |_, _| Ok(()),
    measure: bagnold,
    panels: bagnold_panels,
    notes: "The longer tier, run by naming it (`talus validate chute_reservoir`): the shipped scene to 5 s, its depth profiles at x = 0.7 m from 3.9 s to 4.1 s and from 4.9 s to 5 s.",
};
