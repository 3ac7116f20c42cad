//! Pressure sensors (scene `probes: [PressureSensor(...)]`): a wall pressure gauge, a point or
//! a segment from `from` to `to`, read at t = 0 and at the first step at or after each multiple
//! of `every`.
//!
//! The segment is sampled at points x_k: a point gauge (`from` = `to`) at that one point;
//! otherwise at the midpoints of n = ceil(|to - from| / (DL / 2)) equal sub-segments. At each
//! point the pressure is the Shepard-normalised kernel mean of the material particles'
//! pressures (docs/physics.md, eq. 12),
//!
//!   p(x_k) = sum_j w(|x_k - r_j|) p_j / sum_j w(|x_k - r_j|),
//!
//! w the MPS weight of `src/kernel.rs` (eq. 7) with the scene's r_e, j over the material
//! particles alone (not the wall or ghost particles, whose pressure is the boundary model's);
//! a point with no material particle within r_e reads 0 (dry). The sensor reads the mean of
//! p(x_k) over its points. This is the interpolation TrixiParticles.jl uses for the wall
//! sensors P1-P3 of its dam-break validation (`validation/dam_break_2d/`, the setup of
//! Marrone et al. 2011, CMAME 200: 1526-1542): a Shepard-normalised SPH interpolation of
//! the fluid particles alone at points along the sensor (`interpolate_line`, there 10 points
//! and a kernel twice the run's smoothing length), averaged over the points. Along a periodic
//! x the distance is the minimum image.
//!
//! The sample is taken at the end of the step, at its pressures and the corrector's positions.
//! The sum runs over the material particles in column order (a fixed order: the reading does
//! not depend on the thread count), without the neighbour grid, which was built at the
//! positions before the corrector moved them: a sensor has few points.

use super::{ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, add_probe, material, write_pair};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{Kinds, Positions, Pressures};
use crate::plot::{LinePanel, Series};
use crate::schedule::Assembly;
use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// A wall pressure gauge, a point or a segment: at t = 0 and at the first step at or after
/// each multiple of `every`, the Shepard-normalised kernel mean of the material particles'
/// pressures, p(x) = sum_j w(|x - r_j|) p_j / sum_j w(|x - r_j|) (w with the scene's r_e;
/// 0 where no material particle lies within r_e), averaged over the sensor's points: the
/// point of a point gauge, else the midpoints of ceil(length / (DL / 2)) equal
/// sub-segments (TrixiParticles.jl's dam-break sensors). Written as `<name>.csv` and
/// `<name>.png`; the report gives the peak.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureSensorSpec {
    /// File stem of the probe's outputs.
    pub name: String,
    /// One end of the sensor segment (m), inside the domain.
    pub from: (f64, f64),
    /// The other end (m), inside the domain; equal to `from` for a point gauge.
    pub to: (f64, f64),
    /// Time between readings (s). Default: 0.01.
    #[serde(default = "crate::systems::output::default_every")]
    pub every: f64,
}

impl ProbeSpec for PressureSensorSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        let (min, max) = (bounds.min, bounds.max);
        for (end, at) in [("from", self.from), ("to", self.to)] {
            let inside = at.0.is_finite()
                && at.1.is_finite()
                && (min.0..=max.0).contains(&at.0)
                && (min.1..=max.1).contains(&at.1);
            if !inside {
                return Err((
                    end.into(),
                    format!("must be a finite point inside the domain, got {at:?}"),
                ));
            }
        }
        bounds.check_every(self.every)
    }

    fn install(&self, a: &mut Assembly) {
        let end_time = a.world.resource::<SimClock>().stop_at;
        let ends = (DVec2::from(self.from), DVec2::from(self.to));
        let sensor = PressureSensor::new(&self.name, ends, self.every, end_time, a.params.lattice.dl);
        add_probe(a, sensor, "pressure sensors", sample_pressure_sensors);
    }
}

/// One reading.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PressureSample {
    /// Time (s).
    pub time: f64,
    /// The sensor's pressure: the mean over its points (Pa).
    pub pressure: f64,
}

/// One sensor: its points and readings (capacity for the whole run allocated at set-up).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PressureSensor {
    pub name: String,
    /// The segment's ends (m).
    pub from: DVec2,
    pub to: DVec2,
    /// Time between readings (s).
    pub every: f64,
    /// The points x_k where the pressure is interpolated (m).
    pub points: Vec<DVec2>,
    pub rows: Vec<PressureSample>,
    /// Index of the next multiple of `every` to read at.
    next: u64,
}

impl PressureSensor {
    pub fn new(name: &str, (from, to): (DVec2, DVec2), every: f64, end_time: f64, dl: f64) -> Self {
        Self {
            name: name.into(),
            from,
            to,
            every,
            points: sensor_points(from, to, dl),
            // The readings at 0, every, 2 every, ... up to end_time, and one for rounding.
            rows: Vec::with_capacity((end_time / every).ceil() as usize + 2),
            next: 0,
        }
    }
}

/// The points of a sensor from `from` to `to` (m): the one point of a point gauge, else the
/// midpoints of ceil(length / (DL / 2)) equal sub-segments (the ratio taken 1e-9 lower).
pub fn sensor_points(from: DVec2, to: DVec2, dl: f64) -> Vec<DVec2> {
    let length = from.distance(to);
    if length == 0.0 {
        return vec![from];
    }
    // A length that is a multiple of DL / 2 up to rounding (0.07 - 0.03 = 0.04000000000000001)
    // gets that many sub-segments, not one more.
    let n = ((length / (0.5 * dl) - 1e-9).ceil() as usize).max(1);
    (0..n)
        .map(|k| from + (to - from) * ((k as f64 + 0.5) / n as f64))
        .collect()
}

pub fn sample_pressure_sensors(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    pressures: Res<Pressures>,
    mut sensors: ResMut<Probes<PressureSensor>>,
) {
    let tolerance = 1e-9 * clock.time.abs().max(1.0);
    let kernel = params.lattice.kernel();
    let (re, period) = (params.lattice.re, params.period_x);
    for sensor in sensors.0.iter_mut() {
        if clock.time + tolerance < sensor.next as f64 * sensor.every {
            continue;
        }
        let mut sum = 0.0;
        for &x in &sensor.points {
            let (mut weights, mut weighted) = (0.0, 0.0);
            for j in material(&kinds) {
                let mut d = positions[j] - x;
                if let Some(period) = period {
                    d.x -= period * (d.x / period).round();
                }
                let r = d.length();
                if r < re {
                    let w = kernel.weight(r);
                    weights += w;
                    weighted += w * pressures[j];
                }
            }
            if weights > 0.0 {
                sum += weighted / weights;
            }
        }
        sensor.rows.push(PressureSample {
            time: clock.time,
            pressure: sum / sensor.points.len() as f64,
        });
        // The next multiple of `every` after this time (several may fall in one step).
        while sensor.next as f64 * sensor.every <= clock.time + tolerance {
            sensor.next += 1;
        }
    }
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

impl ProbeState for PressureSensor {
    fn name(&self) -> &str {
        &self.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        write_pressure_sensor(output.scene_name, self, dir)
    }

    fn summary(&self) -> Option<(&'static str, String)> {
        let (time, peak) = pressure_peak(self)?;
        let line = format!("peak {peak:.1} Pa at t = {time:.4} s ({} readings)", self.rows.len());
        Some(("Pressure sensors", line))
    }
}

fn write_pressure_sensor(scene_name: &str, probe: &PressureSensor, dir: &Path) -> Result<Vec<PathBuf>, String> {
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
        probe.name, scene_name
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
    let title = format!("{}: pressure sensor {}", scene_name, probe.name);
    write_pair(dir, &probe.name, &out, &title, &panels)
}
