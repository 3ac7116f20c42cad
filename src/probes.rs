//! The probes' outputs after a run: every probe's files through the probe registry
//! (`systems/output/mod.rs`), the `Fields` probes' images, drawn from the run's recording, and
//! the surge front beside a `SurgeFront` reference.

use crate::export;
use crate::plot::{LinePanel, Series};
use crate::profiles::uniform_layer_of_depth;
use crate::scene::{ParticleField, Probe, Reference, Scene};
use crate::simulation::Simulation;
pub use crate::systems::output::ProbeFiles;
use crate::systems::output::runout::Runout;
use crate::systems::output::{ProbeOutput, ProbeRegistry, write_pair};
use glam::DVec2;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One image of a `Fields` probe.
pub struct FieldImage {
    pub field: ParticleField,
    /// The requested time (s).
    pub time: f64,
    /// The image and the time of the frame it shows (s); `None` if the run ended before.
    pub frame: Option<(PathBuf, f64)>,
}

/// What drawing one `Fields` probe gave: its images, time by time and field by field within
/// a time, or why they could not be drawn.
pub struct FieldImages {
    pub name: String,
    pub images: Result<Vec<FieldImage>, String>,
}

/// Draws every `Fields` probe of `scene` from the run's `recording` into `dir`
/// ([`crate::export::field_images`]).
pub fn write_fields(scene: &Scene, recording: &Path, dir: &Path) -> Vec<FieldImages> {
    let draw =
        |name: &str, times: &[f64], fields: &[ParticleField], view: Option<((f64, f64), (f64, f64))>| {
            let view = view.map(|(lo, hi)| (DVec2::from(lo), DVec2::from(hi)));
            let frames = fields
                .iter()
                .map(|field| {
                    let stem = format!("{name}_{}", field.point_field());
                    export::field_images(scene, recording, dir, &stem, field.point_field(), times, view)
                })
                .collect::<Result<Vec<_>, String>>()?;
            Ok((0..times.len())
                .flat_map(|k| {
                    fields
                        .iter()
                        .zip(&frames)
                        .map(move |(&field, frames)| FieldImage {
                            field,
                            time: times[k],
                            frame: frames[k].clone(),
                        })
                })
                .collect())
        };
    scene
        .probes
        .iter()
        .filter_map(|probe| match probe {
            Probe::Fields(spec) => Some(FieldImages {
                name: spec.name.clone(),
                images: draw(&spec.name, &spec.times, &spec.fields, spec.view),
            }),
            _ => None,
        })
        .collect()
}

/// Writes every probe of `sim` into `dir`, kind by kind.
pub fn write_all(scene: &Scene, sim: &Simulation, dir: &Path) -> Vec<ProbeFiles> {
    let output = ProbeOutput {
        scene_name: &scene.name,
        params: sim.parameters(),
        gravity: scene.gravity.magnitude,
        uniform_layer: &|depth| uniform_layer_of_depth(scene, depth),
    };
    ProbeRegistry::write_all(&sim.world, &output, dir)
}

/// The surge-front plot of a scene with a `SurgeFront` reference and a `Runout` probe: the
/// run's front Z = (x_front - origin) / L against T = t sqrt(2 g / L) (x_front from the first
/// runout probe's right front, L the reference's column width) beside the reference's points,
/// read from its `data` file relative to `reference_dir` (the scene file's folder), as
/// `<runout>_surge_front.csv` and `.png`. `None` where the scene has no such pair.
pub fn write_surge_front(
    scene: &Scene,
    sim: &Simulation,
    reference_dir: &Path,
    dir: &Path,
) -> Option<ProbeFiles> {
    let Some(Reference::SurgeFront {
        data,
        column_width,
        origin,
        ..
    }) = &scene.reference
    else {
        return None;
    };
    let probe = sim.probes::<Runout>().first()?;
    let stem = format!("{}_surge_front", probe.name);
    let draw = || -> Result<Vec<PathBuf>, String> {
        let path = reference_dir.join(data);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| format!("cannot read the reference {}: {e}", path.display()))?;
        let measured =
            crate::reference::surge_front_points(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        let time_scale = (2.0 * scene.gravity.magnitude / column_width).sqrt();
        let run: Vec<(f64, f64)> = probe
            .rows
            .iter()
            .map(|r| {
                (
                    r.time * time_scale,
                    (probe.origin + r.right - origin) / column_width,
                )
            })
            .collect();
        let mut out = format!(
            "# surge front of {} (runout probe {:?}): Z = (x_front - {origin}) / L against T = t sqrt(2 g / L), L = {column_width} m, x_front the extreme material particle + DL / 2; the reference's points are in {data}\nT,Z\n",
            scene.name, probe.name
        );
        for (t, z) in &run {
            let _ = writeln!(out, "{t:.6},{z:.6}");
        }
        let panels = [LinePanel {
            horizontal: "T = t sqrt(2 g / L)",
            vertical: "Z = x_front / L",
            series: vec![
                Series {
                    label: "this run".into(),
                    points: run,
                },
                Series {
                    label: format!("measured ({data})"),
                    points: measured,
                },
            ],
        }];
        let title = format!("{}: surge front", scene.name);
        write_pair(dir, &stem, &out, &title, &panels)
    };
    Some(ProbeFiles {
        name: stem.clone(),
        written: draw(),
    })
}
