//! A scene's reference (`Scene::reference`) and the errors of a run against it: Bagnold's
//! uniform layer at a depth probe, or measured surge-front points. [`run_and_measure`] runs a
//! simulation to its end with a [`Runner`] and returns the errors, the primary measure first.

use crate::particles::{Kind, Kinds, Positions};
use crate::profiles::{layer_errors, rows, uniform_layer};
use crate::runner::{Runner, Silent, Stop, Summary};
use crate::scene::Reference;
use crate::simulation::Simulation;
use crate::systems::output::depth_profile::DepthProfileSamples;
use std::path::Path;

/// One error measure of a run: what it is and its value.
#[derive(Clone, Debug, PartialEq)]
pub struct Measure {
    pub name: &'static str,
    pub value: f64,
}

/// (T, Z) points of a surge-front CSV: lines `T,Z`; `#` comments and a `T,Z` header skipped.
pub fn surge_front_points(text: &str) -> Result<Vec<(f64, f64)>, String> {
    text.lines()
        .enumerate()
        .filter(|(_, line)| !line.trim().is_empty() && !line.starts_with('#') && !line.starts_with('T'))
        .map(|(k, line)| {
            let parsed = line
                .split_once(',')
                .and_then(|(t, z)| Some((t.trim().parse().ok()?, z.trim().parse().ok()?)));
            parsed.ok_or_else(|| format!("line {}: expected `T,Z`, got {line:?}", k + 1))
        })
        .collect()
}

/// The front of the material: the largest x of a material particle plus half a spacing (m).
pub fn front_position(sim: &Simulation) -> f64 {
    let dl = sim.parameters().lattice.dl;
    let (kinds, positions) = (
        sim.column::<Kinds>().expect("every scene has kinds"),
        sim.column::<Positions>().expect("every scene has positions"),
    );
    (0..kinds.len())
        .filter(|&i| kinds[i] == Kind::Material)
        .map(|i| positions[i].x + 0.5 * dl)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// Runs `sim` with `runner` (built from its scene, read from `scene_path`) to the scene's end
/// time, sampling it where the reference is measured, and measures it against the scene's
/// reference. An error says why it cannot be measured.
pub fn run_and_measure(
    runner: &Runner,
    scene_path: &Path,
    sim: &mut Simulation,
) -> Result<(Summary, Vec<Measure>), String> {
    let scene = runner.scene();
    let Some(reference) = &scene.reference else {
        return Err(format!(
            "{}: the scene has no `reference` to measure against",
            scene_path.display()
        ));
    };
    let stopped = |stop: Stop| match stop {
        Stop::Halted { reason, .. } => format!("the run stopped: {reason}"),
        stop => stop.to_string(),
    };
    match reference {
        Reference::Bagnold { probe } => {
            let summary = runner.run(sim, &mut Silent).map_err(stopped)?;
            let samples = sim
                .probes::<DepthProfileSamples>()
                .iter()
                .find(|samples| &samples.spec.name == probe)
                .ok_or_else(|| format!("reference.probe: no probe named {probe:?}"))?;
            let layer = uniform_layer(scene, samples).ok_or_else(|| {
                format!("reference: probe {probe:?} took no sample, or the scene is not mu(I)")
            })?;
            let errors = layer_errors(&rows(samples), &layer, scene.particle_spacing)
                .ok_or_else(|| "reference: the slope gives no steady uniform layer".to_string())?;
            let measures = vec![
                Measure {
                    name: "velocity L2 error",
                    value: errors.velocity_l2,
                },
                Measure {
                    name: "p error max",
                    value: errors.pressure_max,
                },
                Measure {
                    name: "tau error max",
                    value: errors.shear_stress_max,
                },
                Measure {
                    name: "mu deviation max",
                    value: errors.friction_max,
                },
            ];
            Ok((summary, measures))
        }
        Reference::SurgeFront {
            data,
            column_width,
            origin,
            until_z,
        } => {
            let path = scene_path.parent().unwrap_or(Path::new(".")).join(data);
            let text = std::fs::read_to_string(&path)
                .map_err(|e| format!("reference.data: cannot read {}: {e}", path.display()))?;
            let points = surge_front_points(&text).map_err(|e| format!("{}: {e}", path.display()))?;
            let time_scale = (2.0 * scene.gravity.magnitude / column_width).sqrt();
            let (times, fronts): (Vec<f64>, Vec<f64>) = points
                .into_iter()
                .map(|(t, z)| (t / time_scale, z))
                .filter(|&(time, z)| !(z >= *until_z || time > scene.end_time))
                .unzip();
            if times.is_empty() {
                return Err(format!(
                    "reference: no point of {} lies before the end time and below Z = {until_z}",
                    path.display()
                ));
            }
            let mut measured = Vec::with_capacity(times.len());
            let summary = runner
                .run_sampled(sim, &mut Silent, &times, &mut |sim| {
                    measured.push((front_position(sim) - origin) / column_width)
                })
                .map_err(stopped)?;
            let errors: Vec<f64> = measured.iter().zip(&fronts).map(|(m, z)| (m - z) / z).collect();
            let measures = vec![
                Measure {
                    name: "front error max",
                    value: errors.iter().fold(0.0, |worst: f64, e| worst.max(e.abs())),
                },
                Measure {
                    name: "front error mean",
                    value: errors.iter().sum::<f64>() / errors.len() as f64,
                },
            ];
            Ok((summary, measures))
        }
    }
}
