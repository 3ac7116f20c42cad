//! Runout probes (scene `probes: [Runout(...)]`): every `every` s, and at the run's last step,
//! one row of the spreading's time series:
//!
//! - the fronts: x_right - origin and origin - x_left, the extreme material particles plus
//!   DL / 2 (a particle fills a cell DL wide); 0 on a side without material;
//! - the maximum height above the bed, the top material particle plus DL / 2;
//! - the kinetic energy E_k = sum m |u|^2 / 2 and the potential energy E_p = -sum m g . r of
//!   the material, m = rho DL^2 the mass per metre of depth of a particle (J/m);
//!
//! and the free surface of the latest row (as `surface_profile`) and its depth by volume,
//! which after the run are the final deposit's. The runout (L_inf - L_0) / L_0 (Lube et al.
//! 2005), the final height and the time the flow stops are computed from the rows after the
//! run, and, with `front_depth`, the fronts where the final deposit is at least that deep.
//!
//! A bin's depth by volume is its material particles, DL^2 each, spread over the bin's width:
//! the depth of a continuum of the same mass, as a continuum model's is (a VOF solver's
//! cells more than half full). The surface, the top particle plus DL / 2, counts a bin that
//! holds one particle strayed from the deposit as a whole spacing deep.
//!

use super::surface_profile::{SURFACE_BIN, surface_bins, surface_heights};
use super::{ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, add_probe, material, write_pair};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{FreeSurface, Kinds, Positions, Velocities};
use crate::plot::{LinePanel, Series};
use crate::schedule::Assembly;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Time series every `every` s and at the end of the run: the material's front on each
/// side of `origin` (its extreme particle plus DL / 2), its maximum height above `bed`,
/// kinetic energy and potential energy (J per metre of depth, particle mass rho DL^2).
/// After the run: the final deposit's surface (as `SurfaceProfile`), the runout
/// (L_inf - L_0) / L_0 on each side (L_0 the front at t = 0), the final height, and the
/// time the flow stops: the first sample after the kinetic energy's peak from which on
/// it stays below `stop_fraction` of the peak. Written as `<name>.csv`, `<name>.png`,
/// `<name>_deposit.csv` and `<name>_deposit.png`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunoutSpec {
    /// File stem of the probe's outputs.
    pub name: String,
    /// Time between samples (s). Default: 0.01.
    #[serde(default = "crate::systems::output::default_every")]
    pub every: f64,
    /// x from which the fronts are measured (m): the column's centre, or its back wall.
    /// Default: 0.
    #[serde(default)]
    pub origin: f64,
    /// y of the plate (m), from which heights are measured. Default: 0.
    #[serde(default)]
    pub bed: f64,
    /// Fraction of the peak kinetic energy below which the flow counts as stopped, in
    /// (0, 1). Default: 0.01.
    #[serde(default = "default_stop_fraction")]
    pub stop_fraction: f64,
    /// Depth (m) of the final deposit at its measured fronts: the summary also gives the
    /// fronts where the deposit's depth by volume is at least this (the outer edges of the
    /// outermost bins, 2 DL wide, that deep), a runout that converges with the particle
    /// spacing where the extreme particle's does not. Two grain diameters is a natural
    /// choice. Default: none.
    #[serde(default)]
    pub front_depth: Option<f64>,
}

fn default_stop_fraction() -> f64 {
    0.01
}

impl ProbeSpec for RunoutSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_every(self.every)?;
        bounds.check_x("origin", self.origin)?;
        bounds.check_bed(self.bed)?;
        if !(self.stop_fraction > 0.0 && self.stop_fraction < 1.0) {
            return Err((
                "stop_fraction".into(),
                format!("must lie in (0, 1), got {}", self.stop_fraction),
            ));
        }
        match self.front_depth {
            Some(depth) if !(depth.is_finite() && depth > 0.0) => {
                Err(("front_depth".into(), format!("must be > 0 m, got {depth}")))
            }
            _ => Ok(()),
        }
    }

    fn install(&self, a: &mut Assembly) {
        let end_time = a.world.resource::<SimClock>().stop_at;
        let probe = Runout::new(self, end_time, a.params);
        add_probe(a, probe, "runouts", sample_runouts);
    }
}

/// One sample of the time series.
#[derive(Clone, Copy, Debug, Serialize, Deserialize)]
pub struct RunoutRow {
    /// Time (s).
    pub time: f64,
    /// Front distances from the origin, left and right (m).
    pub left: f64,
    pub right: f64,
    /// Highest material above the bed (m).
    pub height: f64,
    /// Kinetic and potential energy (J/m).
    pub kinetic: f64,
    pub potential: f64,
}

/// One probe: its settings, rows (capacity for the whole run allocated at set-up) and the
/// latest free surface.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Runout {
    pub name: String,
    pub every: f64,
    pub origin: f64,
    pub bed: f64,
    pub stop_fraction: f64,
    /// Depth of the deposit at the fronts of `RunoutSummary::deep_fronts` (m), if asked.
    pub front_depth: Option<f64>,
    pub rows: Vec<RunoutRow>,
    /// Free-surface heights (m) of the latest row, in bins `bin` m wide from `left`.
    pub surface: Vec<f64>,
    /// Depths by volume (m) of the latest row, in the same bins.
    pub depths: Vec<f64>,
    pub left: f64,
    pub bin: f64,
    next: f64,
}

impl Runout {
    /// An empty probe for a run to `end_time` (s).
    pub fn new(spec: &RunoutSpec, end_time: f64, params: &SolverParameters) -> Self {
        Self {
            name: spec.name.clone(),
            every: spec.every,
            origin: spec.origin,
            bed: spec.bed,
            stop_fraction: spec.stop_fraction,
            front_depth: spec.front_depth,
            // The samples, the initial state and the last step's.
            rows: Vec::with_capacity((end_time / spec.every).ceil() as usize + 3),
            surface: vec![f64::NAN; surface_bins(params)],
            depths: vec![0.0; surface_bins(params)],
            left: params.domain_min.x,
            bin: SURFACE_BIN * params.lattice.dl,
            next: 0.0,
        }
    }

    /// The latest fronts where the deposit's depth by volume is at least `depth` (m):
    /// distances from the origin to the outer edges of the outermost bins that deep (left,
    /// right); 0 on a side the deposit does not reach that deep.
    pub fn fronts_deeper_than(&self, depth: f64) -> (f64, f64) {
        let deep = |h: &f64| *h >= depth;
        let edge = |bins: usize| self.left + bins as f64 * self.bin;
        let left = self
            .depths
            .iter()
            .position(deep)
            .map_or(0.0, |b| self.origin - edge(b));
        let right = self
            .depths
            .iter()
            .rposition(deep)
            .map_or(0.0, |b| edge(b + 1) - self.origin);
        (left.max(0.0), right.max(0.0))
    }
}

pub fn sample_runouts(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    free_surface: Res<FreeSurface>,
    mut probes: ResMut<Probes<Runout>>,
) {
    let dl = params.lattice.dl;
    let mass = params.density * dl * dl;
    let tolerance = 1e-9 * clock.time.abs().max(1.0);
    let last_step = clock.time >= clock.stop_at - tolerance;
    for probe in probes.0.iter_mut() {
        if clock.time + tolerance < probe.next && !last_step {
            continue;
        }
        let (mut lo, mut hi, mut top) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let (mut kinetic, mut potential) = (0.0, 0.0);
        probe.depths.fill(0.0);
        for i in material(&kinds) {
            let r = positions[i];
            (lo, hi, top) = (lo.min(r.x), hi.max(r.x), top.max(r.y));
            kinetic += 0.5 * mass * velocities[i].length_squared();
            potential -= mass * params.gravity.dot(r);
            let bin = ((r.x - probe.left) / probe.bin).floor();
            if bin >= 0.0 && bin < probe.depths.len() as f64 {
                probe.depths[bin as usize] += dl * dl / probe.bin;
            }
        }
        let row = RunoutRow {
            time: clock.time,
            left: (probe.origin - (lo - 0.5 * dl)).max(0.0),
            right: ((hi + 0.5 * dl) - probe.origin).max(0.0),
            height: top + 0.5 * dl - probe.bed,
            kinetic,
            potential,
        };
        // The last step of a run may fall on a sample time: one row for it.
        if probe.rows.last().is_none_or(|last| last.time < clock.time) {
            probe.rows.push(row);
        }
        let left = probe.left;
        surface_heights(&kinds, &positions, &free_surface, left, dl, &mut probe.surface);
        while probe.next <= clock.time + tolerance {
            probe.next += probe.every;
        }
    }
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

impl ProbeState for Runout {
    fn name(&self) -> &str {
        &self.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        write_runout(output.scene_name, self, dir)
    }

    fn summary(&self) -> Option<(&'static str, String)> {
        let summary = runout_summary(self)?;
        Some(("Runout", summary.describe(self.stop_fraction)))
    }
}

fn write_runout(scene_name: &str, probe: &Runout, dir: &Path) -> Result<Vec<PathBuf>, String> {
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
        scene_name,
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
    let series = |label: &str, f: &dyn Fn(&RunoutRow) -> f64| Series {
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
    let title = format!("{}: runout, height and energy", scene_name);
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
        "# final deposit of {} at t = {:.4} s in bins 2 DL = {} m wide: h = highest free-surface material particle + DL / 2, depth = the bin's particles, DL^2 each, over its width\nx_m,h_m,depth_m\n",
        scene_name, summary.end_time, probe.bin
    );
    for (b, h) in probe.surface.iter().enumerate().filter(|(_, h)| h.is_finite()) {
        let _ = writeln!(deposit, "{:.6},{h:.6},{:.6}", x(b), probe.depths[b]);
    }
    let panels = [LinePanel {
        horizontal: "x (m)",
        vertical: "h (m)",
        series: vec![Series {
            label: format!("t = {:.3} s", summary.end_time),
            points,
        }],
    }];
    let title = format!("{}: final deposit", scene_name);
    written.extend(write_pair(
        dir,
        &format!("{}_deposit", probe.name),
        &deposit,
        &title,
        &panels,
    )?);
    Ok(written)
}
