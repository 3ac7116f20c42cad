//! The probes' outputs after a run: a CSV file (a header naming each quantity and its unit)
//! and a PNG plot for every probe a scene declares, the runout's key numbers, and the
//! `Fields` probes' images, drawn from the run's recording.

use crate::export;
use crate::plot::{LinePanel, Series, line_panels};
use crate::scene::{ParticleField, Point, Probe, Reference, Scene};
use crate::simulation::Simulation;
use crate::systems::output::SnapshotTimes;
use crate::systems::output::bottom_pressure::{BottomPressure, MATERIAL, SHEAR, SPEED, WALL};
use crate::systems::output::pressure_sensor::PressureSensor;
use crate::systems::output::runout::Runout;
use crate::systems::output::surface_profile::{SURFACE_BIN, SurfaceProfile};
use crate::systems::output::vertical_section::{QUANTITIES, VerticalSection};
use glam::DVec2;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// What writing one probe's files gave: their paths, or why they could not be written.
pub struct ProbeFiles {
    pub name: String,
    pub written: Result<Vec<PathBuf>, String>,
}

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
    let draw = |name: &str, times: &[f64], fields: &[ParticleField], view: Option<(Point, Point)>| {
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
            Probe::Fields {
                name,
                times,
                fields,
                view,
            } => Some(FieldImages {
                name: name.clone(),
                images: draw(name, times, fields, *view),
            }),
            _ => None,
        })
        .collect()
}

/// Writes every probe of `sim` into `dir`: depth profiles, vertical sections, surface
/// profiles, bottom pressures, runouts, pressure sensors.
pub fn write_all(scene: &Scene, sim: &Simulation, dir: &Path) -> Vec<ProbeFiles> {
    let dl = sim.parameters().lattice.dl;
    let mut files = Vec::new();
    let mut add = |name: &str, written: Result<Vec<PathBuf>, String>| {
        files.push(ProbeFiles {
            name: name.into(),
            written,
        })
    };
    for samples in sim.depth_profiles() {
        add(&samples.spec.name, crate::profiles::write(scene, samples, dir));
    }
    for probe in sim.vertical_sections() {
        add(&probe.name, write_vertical_section(scene, probe, dir));
    }
    for probe in sim.surface_profiles() {
        add(&probe.name, write_surface_profile(scene, probe, dl, dir));
    }
    for probe in sim.bottom_pressures() {
        add(&probe.name, write_bottom_pressure(scene, probe, dir));
    }
    for probe in sim.runouts() {
        add(&probe.name, write_runout(scene, probe, dir));
    }
    for probe in sim.pressure_sensors() {
        add(&probe.name, write_pressure_sensor(scene, probe, dir));
    }
    files
}

/// Writes `text` to `<dir>/<stem>.csv` and draws `panels` to `<dir>/<stem>.png`.
fn write_pair(
    dir: &Path,
    stem: &str,
    text: &str,
    title: &str,
    panels: &[LinePanel],
) -> Result<Vec<PathBuf>, String> {
    let csv = dir.join(format!("{stem}.csv"));
    std::fs::write(&csv, text).map_err(|e| format!("cannot write {}: {e}", csv.display()))?;
    let png = dir.join(format!("{stem}.png"));
    line_panels(&png, title, panels)?;
    Ok(vec![csv, png])
}

/// A snapshot's legend entry; a time the run did not reach says so.
fn snapshot_label(times: &SnapshotTimes, k: usize) -> String {
    match times.taken[k].is_nan() {
        true => format!("t = {} s (not reached)", times.times[k]),
        false => format!("t = {} s", times.times[k]),
    }
}

fn write_vertical_section(
    scene: &Scene,
    probe: &VerticalSection,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let mut out = format!(
        "# vertical section {:?} of {}: material within {} m of x = {} m, bin means one DL high; y is the bin's mean height; NaN where no finite value (I where p = 0)\n",
        probe.name, scene.name, probe.half_width, probe.x
    );
    out.push_str("t_requested_s,t_s");
    for (name, unit) in QUANTITIES {
        let _ = write!(out, ",{name}_{}", unit_suffix(unit));
    }
    out.push_str(",particles\n");
    for (k, snapshot) in probe.snapshots.iter().enumerate() {
        for b in (0..snapshot.bins()).filter(|&b| snapshot.count(b, 0) > 0) {
            let _ = write!(out, "{},{:.6}", probe.times.times[k], probe.times.taken[k]);
            for q in 0..QUANTITIES.len() {
                let _ = write!(out, ",{:.6}", snapshot.mean(b, q).unwrap_or(f64::NAN));
            }
            let _ = writeln!(out, ",{}", snapshot.count(b, 0));
        }
    }
    // One curve per snapshot: the mean of quantity q against the bin's mean height.
    let panel = |label: &'static str, q: usize| LinePanel {
        horizontal: label,
        vertical: "y (m)",
        series: probe
            .snapshots
            .iter()
            .enumerate()
            .map(|(k, snapshot)| Series {
                label: snapshot_label(&probe.times, k),
                points: (0..snapshot.bins())
                    .filter_map(|b| Some((snapshot.mean(b, q).unwrap_or(f64::NAN), snapshot.mean(b, 0)?)))
                    .collect(),
            })
            .collect(),
    };
    let panels = [
        panel("|u| (m/s)", 1),
        panel("p (Pa)", 2),
        panel("|tau| (Pa)", 4),
        panel("mu = |tau| / p", 5),
        panel("I", 6),
    ];
    let title = format!("{}: vertical section at x = {} m", scene.name, probe.x);
    write_pair(dir, &probe.name, &out, &title, &panels)
}

/// A unit as a CSV column suffix: "m/s" -> "mps", "1" -> nothing.
fn unit_suffix(unit: &str) -> String {
    match unit {
        "1" => "1".into(),
        "m/s" => "mps".into(),
        other => other.into(),
    }
}

fn write_surface_profile(
    scene: &Scene,
    probe: &SurfaceProfile,
    dl: f64,
    dir: &Path,
) -> Result<Vec<PathBuf>, String> {
    let x = |b: usize| probe.left + (b as f64 + 0.5) * SURFACE_BIN * dl;
    let mut out = format!(
        "# surface profile {:?} of {}: h = highest free-surface material particle + DL / 2 in bins 2 DL = {} m wide; x is the bin's centre; bins without free surface left out\n",
        probe.name,
        scene.name,
        SURFACE_BIN * dl
    );
    out.push_str("t_requested_s,t_s,x_m,h_m\n");
    let mut series = Vec::new();
    for (k, heights) in probe.heights.iter().enumerate() {
        let points: Vec<(f64, f64)> = heights
            .iter()
            .enumerate()
            .filter(|(_, h)| h.is_finite())
            .map(|(b, &h)| (x(b), h))
            .collect();
        for (at, h) in &points {
            let _ = writeln!(
                out,
                "{},{:.6},{at:.6},{h:.6}",
                probe.times.times[k], probe.times.taken[k]
            );
        }
        series.push(Series {
            label: snapshot_label(&probe.times, k),
            points,
        });
    }
    let panels = [LinePanel {
        horizontal: "x (m)",
        vertical: "h (m)",
        series,
    }];
    let title = format!("{}: free surface", scene.name);
    write_pair(dir, &probe.name, &out, &title, &panels)
}

fn write_bottom_pressure(scene: &Scene, probe: &BottomPressure, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let x = |b: usize| probe.left + (b as f64 + 0.5) * probe.width;
    let mut out = format!(
        "# bottom pressure {:?} of {}: over windows {} m wide, the mean p and speed of the material in the first row above y = {} m, the mean p of the plate's wall particles below it, and the normal and shear stresses sigma_b, tau_b (along x) the material exerts on the plate (the plate particles' pressure and viscous forces on the window's material, per metre); friction = tau_b / sigma_b, the bed's apparent friction; x is the window's centre; p = 0 on a window nothing lies on, friction NaN where sigma_b <= 0\n",
        probe.name, scene.name, probe.width, probe.bed
    );
    out.push_str(
        "t_requested_s,t_s,x_m,p_material_Pa,material_particles,speed_material_m_s,p_wall_Pa,wall_particles,sigma_b_Pa,tau_b_Pa,loaded_particles,friction\n",
    );
    let (mut material, mut wall, mut shear) = (Vec::new(), Vec::new(), Vec::new());
    for (k, snapshot) in probe.snapshots.iter().enumerate() {
        let p = |b: usize, q: usize| snapshot.mean(b, q).unwrap_or(0.0);
        for b in 0..snapshot.bins() {
            let (sigma, tau) = probe.stresses(k, b);
            let friction = if sigma > 0.0 { tau / sigma } else { f64::NAN };
            let _ = writeln!(
                out,
                "{},{:.6},{:.6},{:.4},{},{:.5},{:.4},{},{:.4},{:.4},{},{:.4}",
                probe.times.times[k],
                probe.times.taken[k],
                x(b),
                p(b, MATERIAL),
                snapshot.count(b, MATERIAL),
                p(b, SPEED),
                p(b, WALL),
                snapshot.count(b, WALL),
                sigma,
                tau,
                snapshot.count(b, SHEAR),
                friction
            );
        }
        // Each plot spans the windows its pressure loads, with one more on each side: the
        // first material row's, and the plate's under the material, which may float above it.
        // The shear stress is drawn over the plate's loaded windows.
        let span = |q: usize| {
            let loaded: Vec<usize> = (0..snapshot.bins()).filter(|&b| p(b, q) > 0.0).collect();
            match (loaded.first(), loaded.last()) {
                (Some(&a), Some(&b)) => a.saturating_sub(1)..(b + 2).min(snapshot.bins()),
                _ => 0..0,
            }
        };
        let series = |q: usize, value: &dyn Fn(usize) -> f64| Series {
            label: snapshot_label(&probe.times, k),
            points: span(q).map(|b| (x(b), value(b))).collect(),
        };
        material.push(series(MATERIAL, &|b| p(b, MATERIAL)));
        wall.push(series(WALL, &|b| p(b, WALL)));
        shear.push(series(WALL, &|b| probe.stresses(k, b).1));
    }
    let panels = [
        LinePanel {
            horizontal: "x (m)",
            vertical: "p of the first material row (Pa)",
            series: material,
        },
        LinePanel {
            horizontal: "x (m)",
            vertical: "p of the plate's wall particles (Pa)",
            series: wall,
        },
        LinePanel {
            horizontal: "x (m)",
            vertical: "shear stress on the plate along x (Pa)",
            series: shear,
        },
    ];
    let title = format!("{}: load on the plate over {} m windows", scene.name, probe.width);
    write_pair(dir, &probe.name, &out, &title, &panels)
}

/// The key numbers of a runout probe.
#[derive(Clone, Copy, Debug)]
pub struct RunoutSummary {
    /// Front distances from the origin at t = 0 (L_0) and at the end (L_inf), (left, right), m.
    pub initial_fronts: (f64, f64),
    pub final_fronts: (f64, f64),
    /// (L_inf - L_0) / L_0 on each side; `None` on a side with no material at t = 0.
    pub runout: (Option<f64>, Option<f64>),
    /// The probe's `front_depth` (m) and, with it, the final fronts where the deposit is at
    /// least that deep, from the origin (left, right, m; 0 on a side the deposit does not
    /// reach that deep), and their (L - L_0) / L_0 against the same L_0.
    pub front_depth: Option<f64>,
    pub deep_fronts: Option<(f64, f64)>,
    pub deep_runout: (Option<f64>, Option<f64>),
    /// Heights above the bed at t = 0 and at the end (m).
    pub initial_height: f64,
    pub final_height: f64,
    /// The kinetic energy's peak (J/m) and when (s).
    pub peak_kinetic: f64,
    pub peak_time: f64,
    /// The first sample after the peak from which the kinetic energy stays below
    /// `stop_fraction` of the peak; `None` if it has not by the end.
    pub stop_time: Option<f64>,
    /// Energy dissipated by the end: E_k + E_p at t = 0 minus E_k + E_p at the end (J/m).
    pub dissipated: f64,
    /// Time of the last sample (s).
    pub end_time: f64,
}

impl RunoutSummary {
    /// The key numbers in one line of text.
    pub fn describe(&self, stop_fraction: f64) -> String {
        let runout = |r: Option<f64>| r.map_or("n/a".into(), |r| format!("{r:.3}"));
        let stop = match self.stop_time {
            Some(t) => format!("stops (E_k below {stop_fraction} of its peak) at t = {t:.3} s"),
            None => format!(
                "has not stopped by t = {:.3} s (E_k above {stop_fraction} of its peak)",
                self.end_time
            ),
        };
        let deep = match (self.front_depth, self.deep_fronts) {
            (Some(depth), Some((left, right))) => format!(
                "; where the deposit is at least {depth:.4} m deep: L = {left:.4}, {right:.4} m, runout {}, {}",
                runout(self.deep_runout.0),
                runout(self.deep_runout.1)
            ),
            _ => String::new(),
        };
        format!(
            "L_0 = {:.4}, {:.4} m and L_inf = {:.4}, {:.4} m (left, right): runout (L_inf - L_0) / L_0 = {}, {}{deep}; H_0 = {:.4} m, H_inf = {:.4} m ({:.3} H_0); kinetic energy peak {:.3e} J/m at t = {:.3} s; dissipated {:.3e} J/m; {stop}",
            self.initial_fronts.0,
            self.initial_fronts.1,
            self.final_fronts.0,
            self.final_fronts.1,
            runout(self.runout.0),
            runout(self.runout.1),
            self.initial_height,
            self.final_height,
            self.final_height / self.initial_height,
            self.peak_kinetic,
            self.peak_time,
            self.dissipated,
        )
    }
}

/// The key numbers of `probe`; `None` before its first sample.
pub fn runout_summary(probe: &Runout) -> Option<RunoutSummary> {
    let (first, last) = (probe.rows.first()?, probe.rows.last()?);
    let (peak_index, peak) = probe.rows.iter().enumerate().fold((0, first), |best, (k, row)| {
        if row.kinetic > best.1.kinetic {
            (k, row)
        } else {
            best
        }
    });
    let threshold = probe.stop_fraction * peak.kinetic;
    let stop_time = match probe.rows[peak_index..]
        .iter()
        .rposition(|row| row.kinetic >= threshold)
    {
        Some(k) => probe.rows.get(peak_index + k + 1).map(|row| row.time),
        None => None,
    };
    let relative = |initial: f64, end: f64| (initial > 0.0).then(|| (end - initial) / initial);
    let deep_fronts = probe.front_depth.map(|depth| probe.fronts_deeper_than(depth));
    Some(RunoutSummary {
        initial_fronts: (first.left, first.right),
        final_fronts: (last.left, last.right),
        runout: (relative(first.left, last.left), relative(first.right, last.right)),
        front_depth: probe.front_depth,
        deep_fronts,
        deep_runout: deep_fronts.map_or((None, None), |(left, right)| {
            (relative(first.left, left), relative(first.right, right))
        }),
        initial_height: first.height,
        final_height: last.height,
        peak_kinetic: peak.kinetic,
        peak_time: peak.time,
        stop_time,
        dissipated: first.kinetic + first.potential - last.kinetic - last.potential,
        end_time: last.time,
    })
}

fn write_runout(scene: &Scene, probe: &Runout, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let Some(summary) = runout_summary(probe) else {
        return Err("no sample taken".into());
    };
    let (e0, p0) = (
        probe.rows[0].kinetic + probe.rows[0].potential,
        probe.rows[0].potential,
    );
    let mut out = format!(
        "# runout {:?} of {}: fronts from x = {} m (extreme material particle + DL / 2), height above y = {} m, energies per metre of depth (particle mass rho DL^2)\n# {}\n",
        probe.name,
        scene.name,
        probe.origin,
        probe.bed,
        summary.describe(probe.stop_fraction)
    );
    out.push_str(
        "t_s,left_front_m,right_front_m,max_height_m,kinetic_J_per_m,potential_J_per_m,dissipated_J_per_m\n",
    );
    for row in &probe.rows {
        let _ = writeln!(
            out,
            "{:.6},{:.6},{:.6},{:.6},{:.6e},{:.6e},{:.6e}",
            row.time,
            row.left,
            row.right,
            row.height,
            row.kinetic,
            row.potential,
            e0 - row.kinetic - row.potential
        );
    }
    let series = |label: &str, f: &dyn Fn(&crate::systems::output::runout::RunoutRow) -> f64| Series {
        label: label.into(),
        points: probe.rows.iter().map(|r| (r.time, f(r))).collect(),
    };
    let panels = [
        LinePanel {
            horizontal: "t (s)",
            vertical: "front from the origin (m)",
            series: vec![series("left", &|r| r.left), series("right", &|r| r.right)],
        },
        LinePanel {
            horizontal: "t (s)",
            vertical: "maximum height (m)",
            series: vec![series("height", &|r| r.height)],
        },
        LinePanel {
            horizontal: "t (s)",
            vertical: "energy (J/m)",
            series: vec![
                series("kinetic", &|r| r.kinetic),
                series("potential - initial", &|r| r.potential - p0),
                series("dissipated", &|r| e0 - r.kinetic - r.potential),
            ],
        },
    ];
    let title = format!("{}: runout, height and energy", scene.name);
    let mut written = write_pair(dir, &probe.name, &out, &title, &panels)?;

    let x = |b: usize| probe.left + (b as f64 + 0.5) * probe.bin;
    let points: Vec<(f64, f64)> = probe
        .surface
        .iter()
        .enumerate()
        .filter(|(_, h)| h.is_finite())
        .map(|(b, &h)| (x(b), h))
        .collect();
    let mut deposit = format!(
        "# final deposit of {} at t = {:.4} s: h = highest free-surface material particle + DL / 2 in bins 2 DL = {} m wide\nx_m,h_m\n",
        scene.name, summary.end_time, probe.bin
    );
    for (at, h) in &points {
        let _ = writeln!(deposit, "{at:.6},{h:.6}");
    }
    let panels = [LinePanel {
        horizontal: "x (m)",
        vertical: "h (m)",
        series: vec![Series {
            label: format!("t = {:.3} s", summary.end_time),
            points,
        }],
    }];
    let title = format!("{}: final deposit", scene.name);
    written.extend(write_pair(
        dir,
        &format!("{}_deposit", probe.name),
        &deposit,
        &title,
        &panels,
    )?);
    Ok(written)
}

/// A pressure sensor's peak reading: (time (s), pressure (Pa)), the first of equal peaks;
/// `None` before any reading.
pub fn pressure_peak(sensor: &PressureSensor) -> Option<(f64, f64)> {
    sensor
        .rows
        .iter()
        .fold(None, |peak: Option<(f64, f64)>, r| match peak {
            Some((_, p)) if p >= r.pressure => peak,
            _ => Some((r.time, r.pressure)),
        })
}

fn write_pressure_sensor(scene: &Scene, probe: &PressureSensor, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let Some((peak_time, peak)) = pressure_peak(probe) else {
        return Err("no reading taken".into());
    };
    let gauge = match probe.from == probe.to {
        true => format!("at ({}, {}) m", probe.from.x, probe.from.y),
        false => format!(
            "from ({}, {}) to ({}, {}) m, the mean of {} points",
            probe.from.x,
            probe.from.y,
            probe.to.x,
            probe.to.y,
            probe.points.len()
        ),
    };
    let mut out = format!(
        "# pressure sensor {:?} of {} {gauge}: the Shepard-normalised kernel mean of the material particles' pressures (0 where none lies within r_e); peak {peak:.6e} Pa at t = {peak_time:.6} s\n",
        probe.name, scene.name
    );
    out.push_str("time_s,pressure_Pa\n");
    for row in &probe.rows {
        let _ = writeln!(out, "{:.6},{:.6e}", row.time, row.pressure);
    }
    let panels = [LinePanel {
        horizontal: "t (s)",
        vertical: "p (Pa)",
        series: vec![Series {
            label: probe.name.clone(),
            points: probe.rows.iter().map(|r| (r.time, r.pressure)).collect(),
        }],
    }];
    let title = format!("{}: pressure sensor {}", scene.name, probe.name);
    write_pair(dir, &probe.name, &out, &title, &panels)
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
    let probe = sim.runouts().first()?;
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
