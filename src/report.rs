//! The run's report: `report.md` in the output folder, written after the probes, listing
//! the probes' key numbers (a runout's runout, final height and the time the flow stops, a
//! pressure sensor's peak), the surge front beside a `SurgeFront` reference, each probe's
//! plots and files, and the `Fields` probes' images, time by time.

use crate::probes::{FieldImages, ProbeFiles};
use crate::scene::{Reference, Scene};
use crate::simulation::Simulation;
use crate::systems::output::ProbeRegistry;
use crate::systems::output::runout::Runout;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Writes `<dir>/report.md` for a run of `scene` that ended with `sim`, whose probes wrote
/// `files`, whose `Fields` probes drew `fields` and whose surge front was drawn beside the
/// scene's reference in `surge` (`crate::probes::write_surge_front`); returns its path.
/// "N particles left the domain" once a material particle has left it (and been removed).
pub fn lost_particles(sim: &Simulation) -> Option<String> {
    match sim.lost_particles() {
        0 => None,
        1 => Some("1 particle left the domain".into()),
        n => Some(format!("{n} particles left the domain")),
    }
}

pub fn write(
    scene: &Scene,
    sim: &Simulation,
    files: &[ProbeFiles],
    fields: &[FieldImages],
    surge: Option<&ProbeFiles>,
    dir: &Path,
) -> Result<PathBuf, String> {
    let (material, wall, ghost) = sim.particle_counts();
    let mut out = format!(
        "# {}\n\n{}\n\nRun to t = {:.4} s in {} steps; {material} material, {wall} wall and {ghost} ghost particles, DL = {} m. The resolved scene is `scene.ron`, the particles are in `recording.mcap`.\n",
        scene.name,
        scene.description,
        sim.time(),
        sim.clock().step,
        scene.particle_spacing
    );
    if let Some(lost) = lost_particles(sim) {
        let first = sim.departures().and_then(|d| d.first);
        let _ = writeln!(
            out,
            "\n{lost}{}, and were removed (`domain.leave: Remove`; the recording's `lost_particles`).",
            first.map_or(String::new(), |f| format!(
                " (the first at t = {:.4} s, at ({:.4}, {:.4}) m)",
                f.time, f.position.x, f.position.y
            ))
        );
    }
    let mut heading = None;
    for (section, name, line) in ProbeRegistry::summaries(&sim.world) {
        if heading != Some(section) {
            heading = Some(section);
            let _ = write!(out, "\n## {section}\n\n");
        }
        let _ = writeln!(out, "- `{name}`: {line}");
    }
    if let (
        Some(surge),
        Some(Reference::SurgeFront {
            data, column_width, ..
        }),
    ) = (surge, &scene.reference)
    {
        out.push_str("\n## Surge front\n\n");
        match &surge.written {
            Ok(paths) => {
                let runout = sim.probes::<Runout>().first().map_or("", |r| r.name.as_str());
                let _ = writeln!(
                    out,
                    "The run's surge front Z = x_front / L (the extreme material particle + DL / 2, from the runout probe `{runout}`) against T = t sqrt(2 g / L), L = {column_width} m, beside the reference's measured points (`{data}`). Martin & Moyce's (1952) column was released by a gate that takes time to clear, while this run's column collapses from t = 0: the raw curve runs ahead of theirs. Nothing is shifted or fitted.\n"
                );
                for path in paths {
                    let name = file_name(path);
                    match name.ends_with(".png") {
                        true => writeln!(out, "![surge front against the reference]({name})\n"),
                        false => writeln!(out, "- data: [`{name}`]({name})\n"),
                    }
                    .ok();
                }
            }
            Err(e) => {
                let _ = writeln!(out, "not drawn: {e}");
            }
        }
    }
    if !files.is_empty() {
        out.push_str("\n## Probes\n");
    }
    for probe in files {
        let _ = write!(out, "\n### `{}`\n\n", probe.name);
        match &probe.written {
            Ok(paths) => {
                for path in paths {
                    let name = file_name(path);
                    if name.ends_with(".png") {
                        let _ = writeln!(out, "![{name}]({name})\n");
                    } else {
                        let _ = writeln!(out, "- data: [`{name}`]({name})\n");
                    }
                }
            }
            Err(e) => {
                let _ = writeln!(out, "not written: {e}");
            }
        }
    }
    if !fields.is_empty() {
        out.push_str("\n## Fields\n\nParticles coloured by each field, walls in grey, at the first recorded frame at or after each time.\n");
    }
    for probe in fields {
        let _ = writeln!(out, "\n### `{}`", probe.name);
        let images = match &probe.images {
            Ok(images) => images,
            Err(e) => {
                let _ = writeln!(out, "\nnot written: {e}");
                continue;
            }
        };
        let mut time = None;
        for image in images {
            if time != Some(image.time) {
                time = Some(image.time);
                let _ = write!(out, "\n#### t = {} s\n", image.time);
            }
            let field = image.field.point_field();
            let _ = match &image.frame {
                Some((path, taken)) => write!(out, "\n![{field} at t = {taken:.4} s]({})\n", file_name(path)),
                None => write!(
                    out,
                    "\n{field}: not reached (the run ended at t = {:.4} s)\n",
                    sim.time()
                ),
            };
        }
    }
    let path = dir.join("report.md");
    std::fs::write(&path, out).map_err(|e| format!("cannot write {}: {e}", path.display()))?;
    Ok(path)
}

/// The file name of `path`, as a link beside it.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map_or(String::new(), |n| n.to_string_lossy().into_owned())
}
