//! `talus export`: a recording converted for the tools users already have. ParaView: one VTK
//! XML PolyData file (.vtp) per particle frame, every recorded point field as point data, and a
//! .pvd collection of them with their times. CSV: the scalar time series, and one file per
//! particle frame of the point fields, each with a header naming the quantities and units. PNG:
//! particle frames coloured by a field ([`crate::plot::render_particles`]).
//!
//! The .vtp files are written and read with `vtkio` (XML, inline base64 binary, uncompressed:
//! the `f32` values exactly as recorded); it has no type for the .pvd collection, a short XML
//! index that is written here.

use crate::plot::{Colours, ParticlePlot, render_particles};
use crate::recording::{self, PointFrame, Scalars};
use crate::scene::{Rheology, Scene};
use glam::DVec2;
use std::borrow::Cow;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use vtkio::model::{Attribute, Attributes, ByteOrder, DataSet, PolyDataPiece, Version, VertexNumbers, Vtk};

/// A CSV field as RFC 4180 writes it: quoted, its quotes doubled, where it holds a comma, a
/// quote or a line break (a validation metric's name, a study's scene value).
pub fn csv_field(text: &str) -> Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) {
        Cow::Owned(format!("\"{}\"", text.replace('"', "\"\"")))
    } else {
        Cow::Borrowed(text)
    }
}

/// The unit of each point field in CSV headers (`x_m`) and plot labels (`x (m)`); none for a
/// number without dimension.
const POINT_UNITS: [(&str, Option<(&str, &str)>); 9] = [
    ("x", Some(("m", "m"))),
    ("y", Some(("m", "m"))),
    ("z", Some(("m", "m"))),
    ("speed", Some(("m_per_s", "m/s"))),
    ("pressure", Some(("Pa", "Pa"))),
    ("kind", None),
    ("mu", None),
    ("inertial_number", None),
    ("regime", None),
];
/// The categories of the fields that name one, by their value.
const KINDS: [&str; 2] = ["material", "wall"];
const REGIMES: [&str; 3] = ["quasi-static", "dense", "gaseous"];
/// Frames rendered to PNG when no times are asked for, evenly spaced over the recording.
pub const DEFAULT_PNG_FRAMES: usize = 6;
/// Width of a rendered frame (pixels).
const PNG_WIDTH: u32 = 800;
/// The colour range of the inertial number: I spans decades up to +infinity on the
/// zero-pressure surface, so a fixed range shows the dense regime (I above 1 takes the top).
const INERTIAL_NUMBER_RANGE: (f64, f64) = (0.0, 1.0);

/// The file stem of frame `index`, zero-padded so that the files sort in time order.
fn frame_stem(prefix: &str, index: usize) -> String {
    format!("{prefix}_{index:05}")
}

fn create_dir(out: &Path) -> Result<(), String> {
    std::fs::create_dir_all(out).map_err(|e| format!("cannot create {}: {e}", out.display()))
}

fn write_text(path: &Path, text: &str) -> Result<(), String> {
    std::fs::write(path, text).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Reads every particle frame of `recording` in turn, handing each with its index to `visit`.
fn each_frame(
    recording: &Path,
    mut visit: impl FnMut(usize, PointFrame) -> Result<(), String>,
) -> Result<(), String> {
    let mut index = 0;
    recording::visit_point_frames(recording, |frame| {
        visit(index, frame)?;
        index += 1;
        Ok(())
    })
    .map_err(|e| e.to_string())?
}

/// The CSV header of a point field: its name and unit.
fn point_header(name: &str) -> String {
    match POINT_UNITS.iter().find(|(field, _)| *field == name) {
        Some((_, Some((unit, _)))) => format!("{name}_{unit}"),
        _ => name.to_owned(),
    }
}

/// The plot label of a point field: its name and unit.
fn point_label(name: &str) -> String {
    match POINT_UNITS.iter().find(|(field, _)| *field == name) {
        Some((_, Some((_, unit)))) => format!("{name} ({unit})"),
        _ => name.to_owned(),
    }
}

/// The .vtp of one frame: the points at (x, y, z), one vertex cell each (so that ParaView
/// draws them), every other field as a scalar point array.
fn vtp(frame: &PointFrame) -> Result<Vtk, String> {
    let names = frame.fields.names();
    let column = |name: &str| -> Result<Vec<f32>, String> {
        frame
            .column(name)
            .map(Iterator::collect)
            .ok_or_else(|| format!("the frame at t = {} s has no field `{name}`", frame.time))
    };
    let (x, y, z) = (column("x")?, column("y")?, column("z")?);
    let points: Vec<f32> = (0..frame.len()).flat_map(|i| [x[i], y[i], z[i]]).collect();
    let point = names
        .iter()
        .filter(|name| !["x", "y", "z"].contains(name))
        .map(|&name| Ok(Attribute::scalars(name, 1).with_data(column(name)?)))
        .collect::<Result<_, String>>()?;
    let count = frame.len() as u64;
    Ok(Vtk {
        version: Version::new_xml(1, 0),
        title: String::new(),
        byte_order: ByteOrder::LittleEndian,
        file_path: None,
        data: DataSet::inline(PolyDataPiece {
            points: points.into(),
            verts: Some(VertexNumbers::XML {
                connectivity: (0..count).collect(),
                offsets: (1..=count).collect(),
            }),
            data: Attributes {
                point,
                cell: Vec::new(),
            },
            ..Default::default()
        }),
    })
}

/// Writes `out/particles_NNNNN.vtp` for every particle frame of `recording` and
/// `out/particles.pvd`, the collection that ParaView opens as one time series; returns the
/// paths written, the collection last.
pub fn vtk(recording: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
    create_dir(out)?;
    let mut written = Vec::new();
    let mut collection = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n  <Collection>\n",
    );
    each_frame(recording, |index, frame| {
        let name = format!("{}.vtp", frame_stem("particles", index));
        let path = out.join(&name);
        vtp(&frame)?
            .export(&path)
            .map_err(|e| format!("cannot write {}: {e}", path.display()))?;
        let _ = writeln!(
            collection,
            "    <DataSet timestep=\"{}\" group=\"\" part=\"0\" file=\"{name}\"/>",
            frame.time
        );
        written.push(path);
        Ok(())
    })?;
    collection.push_str("  </Collection>\n</VTKFile>\n");
    let path = out.join("particles.pvd");
    write_text(&path, &collection)?;
    written.push(path);
    Ok(written)
}

/// A .vtp file read back by [`read_vtp`].
#[derive(Clone, Debug, PartialEq)]
pub struct VtpPoints {
    /// (x, y, z) of each point.
    pub points: Vec<[f32; 3]>,
    /// The point arrays by name, in file order.
    pub arrays: Vec<(String, Vec<f32>)>,
}

/// Reads a .vtp file written by [`vtk`] back, with `vtkio`.
pub fn read_vtp(path: &Path) -> Result<VtpPoints, String> {
    let fail = |e: &dyn std::fmt::Display| format!("cannot read {}: {e}", path.display());
    let vtk = Vtk::import(path).map_err(|e| fail(&e))?;
    let piece = PolyDataPiece::try_from(vtk.data).map_err(|e| fail(&e))?;
    let floats = |buffer: vtkio::IOBuffer| -> Result<Vec<f32>, String> {
        buffer
            .cast_into::<f32>()
            .ok_or_else(|| fail(&"an array that is not numeric"))
    };
    let points = floats(piece.points)?
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let arrays = piece
        .data
        .point
        .into_iter()
        .map(|attribute| match attribute {
            Attribute::DataArray(array) => Ok((array.name, floats(array.data)?)),
            Attribute::Field { name, .. } => Err(fail(&format!("a field attribute `{name}`"))),
        })
        .collect::<Result<_, String>>()?;
    Ok(VtpPoints { points, arrays })
}

/// The scalar time series of `recording` as CSV: a header of each quantity with its unit, then
/// one line per message; the implicit solve's columns only where a message has them, and
/// `lost_particles` only where a particle left the domain.
pub fn scalars_csv(recording: &Path) -> Result<String, String> {
    let scalars = recording::read_scalars(recording).map_err(|e| e.to_string())?;
    let implicit = scalars.iter().any(|s| s.viscous_iterations.is_some());
    let mut csv = String::from(
        "time_s,step,dt_s,kinetic_energy_J_per_m,max_speed_m_per_s,max_density_error,material_particles,wall_particles,ghost_particles",
    );
    let lost = scalars.iter().any(|s| s.lost_particles > 0);
    if implicit {
        csv.push_str(",viscous_iterations,viscous_residual");
    }
    if lost {
        csv.push_str(",lost_particles");
    }
    csv.push('\n');
    for s in &scalars {
        let Scalars {
            time,
            step,
            dt,
            kinetic_energy,
            max_speed,
            max_density_error,
            material_particles,
            wall_particles,
            ghost_particles,
            viscous_iterations,
            viscous_residual,
            lost_particles,
        } = s;
        let _ = write!(
            csv,
            "{time},{step},{dt},{kinetic_energy},{max_speed},{max_density_error},{material_particles},{wall_particles},{ghost_particles}"
        );
        if implicit {
            let optional = |value: Option<String>| value.unwrap_or_default();
            let _ = write!(
                csv,
                ",{},{}",
                optional(viscous_iterations.map(|n| n.to_string())),
                optional(viscous_residual.map(|r| r.to_string()))
            );
        }
        if lost {
            let _ = write!(csv, ",{lost_particles}");
        }
        csv.push('\n');
    }
    Ok(csv)
}

/// Writes `out/scalars.csv` ([`scalars_csv`]) and, with `frames`, `out/particles_NNNNN.csv`
/// for every particle frame: a comment line with the frame's time, a header of the point fields
/// with their units, one line per point (the `f32` values as recorded; an infinite inertial
/// number is `inf`). Returns the paths written.
pub fn csv(recording: &Path, out: &Path, frames: bool) -> Result<Vec<PathBuf>, String> {
    let scalars = scalars_csv(recording)?;
    create_dir(out)?;
    let path = out.join("scalars.csv");
    write_text(&path, &scalars)?;
    let mut written = vec![path];
    if frames {
        each_frame(recording, |index, frame| {
            let header: Vec<_> = frame
                .fields
                .names()
                .iter()
                .map(|name| point_header(name))
                .collect();
            let mut csv = format!("# t = {} s\n{}\n", frame.time, header.join(","));
            for point in frame.points() {
                let values: Vec<_> = point.iter().map(f32::to_string).collect();
                csv.push_str(&values.join(","));
                csv.push('\n');
            }
            let path = out.join(format!("{}.csv", frame_stem("particles", index)));
            write_text(&path, &csv)?;
            written.push(path);
            Ok(())
        })?;
    }
    Ok(written)
}

fn no_field(name: &str, names: &[&str]) -> String {
    format!("no point field `{name}`; the frames have {}", names.join(", "))
}

/// The frames to render: the nearest to each of `times` (each once, in time order), or
/// [`DEFAULT_PNG_FRAMES`] evenly spaced from the first to the last (every frame if fewer).
pub fn select_frames(frame_times: &[f64], times: Option<&[f64]>) -> Vec<usize> {
    let count = frame_times.len();
    let mut selected: Vec<usize> = match times {
        Some(times) => times
            .iter()
            .filter_map(|&t| {
                (0..count).min_by(|&a, &b| (frame_times[a] - t).abs().total_cmp(&(frame_times[b] - t).abs()))
            })
            .collect(),
        None if count <= DEFAULT_PNG_FRAMES => (0..count).collect(),
        None => (0..DEFAULT_PNG_FRAMES)
            .map(|k| ((k * (count - 1)) as f64 / (DEFAULT_PNG_FRAMES - 1) as f64).round() as usize)
            .collect(),
    };
    selected.sort_unstable();
    selected.dedup();
    selected
}

/// Renders the particle frames nearest to `times` (default: [`select_frames`]) of `recording`
/// to `out/FIELD_NNNNN.png` (`render_frames`). Returns the paths written with the time of
/// each.
pub fn png(
    recording: &Path,
    out: &Path,
    field: &str,
    times: Option<&[f64]>,
) -> Result<Vec<(PathBuf, f64)>, String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", recording.display());
    let ron = recording::read_scene_ron(recording)
        .map_err(|e| e.to_string())?
        .ok_or_else(|| fail(&"no scene in the recording"))?;
    // Read, not validated again: `talus run --until` records a scene whose end time may come
    // before its probes' times.
    let scene: Scene = ron::from_str(&ron).map_err(|e| fail(&format!("its scene does not parse: {e}")))?;
    render_frames(&scene, recording, out, field, None, |frame_times| {
        select_frames(frame_times, times)
            .into_iter()
            .map(|index| (index, frame_stem(field, index)))
            .collect()
    })
}

/// How far before a requested time a frame may lie and still count as at it: the
/// recording's clock counts whole nanoseconds.
const FRAME_TIME_TOLERANCE: f64 = 1e-9;

/// The images of a `Fields` probe of `scene`: for each of `times` (ascending), the first
/// frame of the run's `recording` at or after it, coloured by `field` and drawn over `view`
/// (default: every particle), to `out/<stem>_<k>.png` (`render_frames`). Returns, per time,
/// the path and the frame's time, or `None` for a time after the last frame (a run that
/// stopped early).
pub fn field_images(
    scene: &Scene,
    recording: &Path,
    out: &Path,
    stem: &str,
    field: &str,
    times: &[f64],
    view: Option<(DVec2, DVec2)>,
) -> Result<Vec<Option<(PathBuf, f64)>>, String> {
    let mut reached = Vec::new();
    let written = render_frames(scene, recording, out, field, view, |frame_times| {
        times
            .iter()
            .enumerate()
            .filter_map(|(k, &t)| {
                let index = frame_times
                    .iter()
                    .position(|&frame| frame >= t - FRAME_TIME_TOLERANCE)?;
                reached.push(k);
                Some((index, format!("{stem}_{k}")))
            })
            .collect()
    })?;
    let mut images = vec![None; times.len()];
    for (k, image) in reached.into_iter().zip(written) {
        images[k] = Some(image);
    }
    Ok(images)
}

/// The regimes' names with their thresholds on the friction factor mu = |tau| / p
/// (docs/physics.md, "mu(I) rheology"; `jop2006_mu_i::MuI::regime`).
fn regime_names(rheology: &Rheology) -> [String; 3] {
    match rheology {
        Rheology::MuI(mu_i) => [
            format!("{}\nmu <= {:.3}", REGIMES[0], mu_i.mu_s),
            format!("{}\n{:.3} < mu < {:.3}", REGIMES[1], mu_i.mu_s, mu_i.mu_2),
            format!("{}\nmu >= {:.3}", REGIMES[2], mu_i.mu_2),
        ],
        _ => REGIMES.map(String::from),
    }
}

/// Renders frames of `recording`, a run of `scene`, to PNG images in `out`: `choose` picks,
/// from the frames' times, the frames to draw and each one's file stem. Particles are discs
/// of the scene's particle spacing coloured by `field` (categories for `kind` and `regime`,
/// the regimes with their thresholds; the inertial number over [`INERTIAL_NUMBER_RANGE`]),
/// walls in grey unless the field is `kind`, over `view` (default: every particle); the title
/// names the scene, the field with its unit and the frame's time. Returns the paths written
/// with the time of each, in the order chosen. A missing field is refused before `out` is
/// made.
fn render_frames(
    scene: &Scene,
    recording: &Path,
    out: &Path,
    field: &str,
    view: Option<(DVec2, DVec2)>,
    choose: impl FnOnce(&[f64]) -> Vec<(usize, String)>,
) -> Result<Vec<(PathBuf, f64)>, String> {
    let fail = |e: &dyn std::fmt::Display| format!("{}: {e}", recording.display());
    let recorded = recording::inspect(recording).map_err(|e| e.to_string())?;
    let names: Vec<&str> = recorded
        .channels
        .iter()
        .flat_map(|channel| channel.point_fields.iter().map(String::as_str))
        .collect();
    if !names.contains(&field) {
        return Err(fail(&no_field(field, &names)));
    }
    let frame_times = recording::frame_times(recording).map_err(|e| e.to_string())?;
    if frame_times.is_empty() {
        return Err(fail(&"no particle frames"));
    }
    let chosen = choose(&frame_times);
    let regimes = regime_names(&scene.material.rheology);
    let regimes: Vec<&str> = regimes.iter().map(String::as_str).collect();
    let (colours, key) = match field {
        "kind" => (Colours::Categories(&KINDS), "kind".to_owned()),
        "regime" => (Colours::Categories(&regimes), "regime\nmu = |tau| / p".to_owned()),
        "inertial_number" => (
            Colours::Continuous {
                range: Some(INERTIAL_NUMBER_RANGE),
            },
            point_label(field),
        ),
        _ => (Colours::Continuous { range: None }, point_label(field)),
    };
    let label = point_label(field);
    create_dir(out)?;
    let mut written = vec![None; chosen.len()];
    each_frame(recording, |index, frame| {
        if chosen.iter().all(|(chosen, _)| *chosen != index) {
            return Ok(());
        }
        let names = frame.fields.names();
        let index_of = |name: &str| {
            names
                .iter()
                .position(|n| *n == name)
                .ok_or_else(|| fail(&no_field(name, names)))
        };
        let (x, y, kind, value) = (
            index_of("x")?,
            index_of("y")?,
            index_of("kind")?,
            index_of(field)?,
        );
        let (mut points, mut values, mut walls) = (Vec::new(), Vec::new(), Vec::new());
        for point in frame.points() {
            let position = DVec2::new(f64::from(point[x]), f64::from(point[y]));
            if point[kind] == 0.0 || field == "kind" {
                points.push(position);
                values.push(f64::from(point[value]));
            } else {
                walls.push(position);
            }
        }
        let title = format!("{}: {label}, t = {:.4} s", scene.name, frame.time);
        for (k, (_, stem)) in chosen.iter().enumerate().filter(|(_, (i, _))| *i == index) {
            let path = out.join(format!("{stem}.png"));
            render_particles(
                &path,
                &points,
                &values,
                &ParticlePlot {
                    title: &title,
                    label: &key,
                    colours,
                    diameter: scene.particle_spacing,
                    view,
                    width: PNG_WIDTH,
                    fixed: &walls,
                },
            )?;
            written[k] = Some((path, frame.time));
        }
        Ok(())
    })?;
    Ok(written.into_iter().flatten().collect())
}

#[cfg(test)]
mod tests {
    use super::csv_field;

    #[test]
    fn csv_fields_are_quoted_only_where_they_must_be() {
        assert_eq!(csv_field("0.0146"), "0.0146");
        assert_eq!(csv_field("layer pressure, worst"), "\"layer pressure, worst\"");
        assert_eq!(csv_field(r#"{"Fixed":1.0}"#), r#""{""Fixed"":1.0}""#);
    }
}
