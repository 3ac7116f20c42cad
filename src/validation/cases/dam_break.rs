//! The water dam break: against a converged peer, TrixiParticles' WCSPH at H/400 in Marrone
//! et al.'s geometry (front and wall pressures), and against the experiment of Martin & Moyce
//! (1952), reported only: the experiment's gate takes time to clear, which the model does not
//! have, so its front is shown both raw and shifted by 0.175 in T = t sqrt(2 g / L), the shift
//! Lethe's published dam-break example applies (never fitted here).

use crate::Scene;
use crate::scene::Probe;
use crate::simulation::Simulation;
use crate::systems::output::pressure_sensor::PressureSensor;
use crate::systems::output::runout::Runout;
use crate::systems::output::runout::RunoutSpec;
use crate::validation::data::Table;
use crate::validation::{Case, Context, Curve, Length, Measured, Metric, Panel};

/// The column's height H (m) and the time scale sqrt(H / g) (s) of Marrone's geometry.
const H: f64 = 0.6;
const SENSORS: [&str; 4] = ["P1", "P2", "P3", "P4"];
/// Windows of 0.1 t sqrt(g/H) from t* = 2 over which both pressures are averaged; the
/// mean difference is over 2.5 <= t* <= 7, the first impact's peak within t* <= 3.5.
const WINDOW: f64 = 0.1;
const FIRST_WINDOW: f64 = 2.0;
const COMPARED_FROM: f64 = 2.5;
const FIRST_IMPACT_UNTIL: f64 = 3.5;
const FRONT_UNTIL: f64 = 2.0;
/// The run-up's end: the gap to the right wall is averaged over COMPARED_FROM <= t* <= this.
const GAP_UNTIL: f64 = 7.0;

pub const TRIXI: Case = Case {
    name: "dam_break_trixi",
    title: "Water dam break against TrixiParticles' WCSPH at H/400",
    scene: "scenes/validation/dam_break_marrone.ron",
    data: Some("scenes/validation/data/trixiparticles_dam_break_2d_wcsph_h400.csv"),
    reference: "TrixiParticles.jl v0.4.1 validation reference, WCSPH at H/400, Marrone et al. 2011's geometry",
    resolution: "H/DL",
    length: H,
    quick: &[],
    full: &[40.0, 80.0],
    length_tier: Length::Full,
    prepare: |_, _| Ok(()),
    measure: trixi,
    panels: trixi_panels,
    notes: "The front is the largest x of a water particle's centre, as the reference's, compared at the reference's times to t sqrt(g/H) = 2. The sensors read the Shepard-normalised kernel mean of the water's pressure over 8.4 mm of the right wall's line (the PressureSensor probe); both pressures are averaged over windows of 0.1 t sqrt(g/H). Pressures are in units of rho g H.",
};

/// t* = t sqrt(g / H).
fn t_star(t: f64) -> f64 {
    t * (9.81 / H).sqrt()
}

/// Linear interpolation of sorted (x, y) points at x (clamped to the ends).
fn interpolate(points: &[(f64, f64)], x: f64) -> f64 {
    let k = points.partition_point(|p| p.0 <= x);
    match k {
        0 => points.first().map_or(f64::NAN, |p| p.1),
        k if k == points.len() => points[k - 1].1,
        k => {
            let (a, b) = (points[k - 1], points[k]);
            a.1 + (x - a.0) / (b.0 - a.0) * (b.1 - a.1)
        }
    }
}

/// Means of (t*, value) samples over windows of `WINDOW` from `FIRST_WINDOW` to the last
/// sample: (window centre, mean), windows without a sample left out.
fn window_means(samples: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let last = samples.last().map_or(0.0, |s| s.0);
    let count = ((last - FIRST_WINDOW) / WINDOW + 1e-9).floor().max(0.0) as usize;
    (0..count)
        .filter_map(|k| {
            let lo = FIRST_WINDOW + k as f64 * WINDOW;
            let inside: Vec<f64> = (samples.iter())
                .filter(|s| s.0 >= lo && s.0 < lo + WINDOW)
                .map(|s| s.1)
                .collect();
            (!inside.is_empty()).then(|| {
                (
                    lo + 0.5 * WINDOW,
                    inside.iter().sum::<f64>() / inside.len() as f64,
                )
            })
        })
        .collect()
}

/// The run's front probe.
fn front_probe(sim: &Simulation) -> Result<&Runout, String> {
    sim.probes::<Runout>()
        .first()
        .ok_or_else(|| "the scene has no Runout probe".to_string())
}

/// The reference's (t*, column) samples.
fn reference(table: &Table, column: &str) -> Result<Vec<(f64, f64)>, String> {
    table.pairs("t_star", column)
}

fn trixi(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let table = context.table()?;
    let scene = context.scene;
    let dl = scene.particle_spacing;
    let rho_g_h = scene.material.density * scene.gravity.magnitude * H;
    let probe = front_probe(sim)?;
    // The probe's front is the extreme particle plus DL / 2; the reference's its centre.
    let front: Vec<(f64, f64)> = (probe.rows.iter())
        .map(|r| (t_star(r.time), probe.origin + r.right - 0.5 * dl))
        .collect();
    let worst_front = reference(table, "front_m")?
        .into_iter()
        .filter(|&(t, _)| t <= FRONT_UNTIL)
        .map(|(t, x)| (interpolate(&front, t) - x) / x)
        .fold(0.0, |w: f64, e| if e.abs() > w.abs() { e } else { w });
    let mut measured = Measured {
        metrics: vec![Metric::relative("front to t* = 2, worst", worst_front, 0.03)],
        curves: vec![Curve {
            panel: "front".into(),
            points: front.iter().map(|&(t, x)| (t, x / H)).collect(),
        }],
    };
    let sensors = sim.probes::<PressureSensor>();
    // The sensors lie on the right wall's line.
    if let Some(wall) = sensors.first().map(|s| s.from.x) {
        let gaps: Vec<f64> = (front.iter())
            .filter(|&&(t, _)| (COMPARED_FROM..=GAP_UNTIL).contains(&t))
            .map(|&(_, x)| (wall - x) / dl)
            .collect();
        measured.metrics.push(Metric::at_most(
            "gap of the water to the right wall's line after the impact, mean / DL",
            gaps.iter().sum::<f64>() / gaps.len().max(1) as f64,
            0.75,
        ));
    }
    for name in SENSORS {
        let sensor = (sensors.iter())
            .find(|s| s.name == name)
            .ok_or_else(|| format!("the scene has no PressureSensor {name:?}"))?;
        let run: Vec<(f64, f64)> = (sensor.rows.iter())
            .map(|r| (t_star(r.time), r.pressure / rho_g_h))
            .collect();
        let reference: Vec<(f64, f64)> = reference(table, &format!("{name}_Pa"))?
            .into_iter()
            .map(|(t, p)| (t, p / rho_g_h))
            .collect();
        let (run_means, reference_means) = (window_means(&run), window_means(&reference));
        let paired: Vec<(f64, f64, f64)> = (run_means.iter())
            .filter_map(|&(t, p)| {
                let r = reference_means.iter().find(|m| (m.0 - t).abs() < 1e-9)?;
                Some((t, p, r.1))
            })
            .collect();
        let compared: Vec<&(f64, f64, f64)> = paired.iter().filter(|w| w.0 >= COMPARED_FROM).collect();
        let mean_reference = compared.iter().map(|w| w.2).sum::<f64>() / compared.len() as f64;
        let mean_difference = compared.iter().map(|w| (w.1 - w.2).abs()).sum::<f64>() / compared.len() as f64;
        let peak = |pick: fn(&(f64, f64, f64)) -> f64| {
            (paired.iter())
                .filter(|w| w.0 <= FIRST_IMPACT_UNTIL)
                .map(pick)
                .fold(f64::NEG_INFINITY, f64::max)
        };
        let (run_peak, reference_peak) = (peak(|w| w.1), peak(|w| w.2));
        measured.metrics.push(Metric::relative(
            format!("{name} mean |difference| / mean"),
            mean_difference / mean_reference,
            0.15,
        ));
        measured.metrics.push(Metric::relative(
            format!("{name} first impact peak"),
            (run_peak - reference_peak) / reference_peak,
            0.25,
        ));
        measured.metrics.push(Metric::reported(
            format!("{name} largest reading / rho g H"),
            run.iter().map(|s| s.1).fold(0.0, f64::max),
            false,
        ));
        measured.curves.push(Curve {
            panel: name.into(),
            points: run_means,
        });
    }
    Ok(measured)
}

fn trixi_panels(context: &Context) -> Result<Vec<Panel>, String> {
    let table = context.table()?;
    let rho_g_h = context.scene.material.density * context.scene.gravity.magnitude * H;
    let mut panels = vec![Panel {
        key: "front".into(),
        horizontal: "t sqrt(g/H)".into(),
        vertical: "front x / H".into(),
        label: "TrixiParticles H/400".into(),
        reference: (reference(table, "front_m")?.into_iter())
            .filter(|p| p.0 <= 3.0)
            .map(|(t, x)| (t, x / H))
            .collect(),
    }];
    for name in SENSORS {
        let samples: Vec<(f64, f64)> = (reference(table, &format!("{name}_Pa"))?.into_iter())
            .map(|(t, p)| (t, p / rho_g_h))
            .collect();
        panels.push(Panel {
            key: name.into(),
            horizontal: "t sqrt(g/H)".into(),
            vertical: format!("{name} / (rho g H), means over 0.1"),
            label: "TrixiParticles H/400".into(),
            reference: window_means(&samples),
        });
    }
    Ok(panels)
}

/// The shift of Lethe's dam-break example, in T = t sqrt(2 g / L).
const GATE_SHIFT: f64 = 0.175;

pub const MARTIN_MOYCE: Case = Case {
    name: "dam_break_experiment",
    title: "Water dam break against Martin & Moyce's experiment (reported)",
    scene: "scenes/dam_break_water.ron",
    data: Some("scenes/data/martin_moyce_1952.csv"),
    reference: "Martin & Moyce 1952, Phil. Trans. R. Soc. A 244, Fig. 3 (n^2 = 2), surge front read off the figure",
    resolution: "L/DL",
    length: 0.146,
    quick: &[],
    full: &[40.0],
    length_tier: Length::Full,
    prepare: front_probe_every_step,
    measure: martin_moyce,
    panels: martin_moyce_panels,
    notes: "Reported, not a pass criterion: the experiment's gate takes time to clear, which the model does not have. The front Z = x / L against T = t sqrt(2 g / L), raw and shifted later by 0.175 (the shift of Lethe's published dam-break example, not fitted). Koshizuka & Oka's (1996) measured front is not shipped as data. The shipped scene, its probes replaced by a front probe.",
};

fn front_probe_every_step(scene: &mut Scene, _: &Context) -> Result<(), String> {
    scene.probes = vec![Probe::Runout(RunoutSpec {
        name: "front".into(),
        every: 0.002,
        origin: 0.0,
        bed: 0.0,
        stop_fraction: 0.01,
        front_depth: None,
    })];
    Ok(())
}

/// Z(T) of the run, the front (its extreme particle plus DL / 2) over L.
fn surge(context: &Context, sim: &Simulation) -> Result<Vec<(f64, f64)>, String> {
    let l = context.length;
    let scale = (2.0 * context.scene.gravity.magnitude / l).sqrt();
    Ok((front_probe(sim)?.rows.iter())
        .map(|r| (r.time * scale, r.right / l))
        .collect())
}

/// The experiment's points on the floor (Z below 3.9: the far wall is at Z = 4).
fn experiment(context: &Context) -> Result<Vec<(f64, f64)>, String> {
    Ok((context.table()?.pairs("T", "Z")?.into_iter())
        .filter(|p| p.1 < 3.9)
        .collect())
}

fn martin_moyce(context: &Context, sim: &Simulation) -> Result<Measured, String> {
    let run = surge(context, sim)?;
    let points = experiment(context)?;
    let last = run.last().map_or(0.0, |p| p.0);
    let mut measured = Measured::default();
    for (shift, label) in [(0.0, "raw"), (GATE_SHIFT, "shifted by 0.175")] {
        let errors: Vec<f64> = (points.iter())
            .filter(|p| p.0 - shift <= last)
            .map(|&(t, z)| (interpolate(&run, t - shift) - z) / z)
            .collect();
        let mean = errors.iter().map(|e| e.abs()).sum::<f64>() / errors.len().max(1) as f64;
        measured.metrics.push(Metric::reported(
            format!("front, mean |error|, {label}"),
            mean,
            true,
        ));
        measured.curves.push(Curve {
            panel: label.into(),
            points: run.iter().map(|&(t, z)| (t + shift, z)).collect(),
        });
    }
    Ok(measured)
}

fn martin_moyce_panels(context: &Context) -> Result<Vec<Panel>, String> {
    let points = experiment(context)?;
    Ok(["raw", "shifted by 0.175"]
        .into_iter()
        .map(|key| Panel {
            key: key.into(),
            horizontal: "T = t sqrt(2 g / L)".into(),
            vertical: "Z = x / L".into(),
            label: "Martin & Moyce 1952".into(),
            reference: points.clone(),
        })
        .collect())
}
