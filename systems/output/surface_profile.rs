//! Free-surface profile probes (scene `probes: [SurfaceProfile(...)]`): at each of a probe's
//! times, the free-surface height h(x) in bins two DL wide across the domain: the highest
//! material particle tagged free surface (n* < beta n0, docs/physics.md eq. 14) in the bin, plus
//! DL / 2, since the surface lies half a spacing above the top row's centres. A bin without
//! free-surface material holds no height (NaN). Bins one DL wide are too narrow: the top row
//! of a sheared, dilated layer leaves some without a surface particle, and they then show the
//! free surface under a layer lifted off the bed. The thesis's dam-break surfaces (figure 15)
//! are these profiles at t = 0.08 .. 0.40 s.

use super::{
    ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, SnapshotTimes, add_probe, material, snapshot_label,
    write_pair,
};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{FreeSurface, Kinds, Positions};
use crate::plot::{LinePanel, Series};
use crate::schedule::Assembly;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Free-surface height h(x) at given times: in bins two DL wide across the domain, the
/// highest free-surface material particle (FreeSurface column, eq. 14) plus DL / 2 (the
/// surface lies half a spacing above the top row's centres). Written as `<name>.csv` and
/// `<name>.png`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceProfileSpec {
    /// File stem of the probe's outputs.
    pub name: String,
    /// Snapshot times (s), as for `VerticalSection`.
    pub times: Vec<f64>,
}

impl ProbeSpec for SurfaceProfileSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_times(&self.times)
    }

    fn install(&self, a: &mut Assembly) {
        let profile = SurfaceProfile::new(&self.name, &self.times, a.params);
        add_probe(a, profile, "surface profiles", sample_surface_profiles);
    }
}

/// Heights of the free surface in bins `SURFACE_BIN` DL wide from `left`, written into
/// `heights` (NaN where no free-surface material particle lies in a bin).
pub fn surface_heights(
    kinds: &Kinds,
    positions: &Positions,
    free_surface: &FreeSurface,
    left: f64,
    dl: f64,
    heights: &mut [f64],
) {
    heights.fill(f64::NAN);
    for i in material(kinds).filter(|&i| free_surface[i] != 0) {
        let r = positions[i];
        let bin = ((r.x - left) / (SURFACE_BIN * dl)).floor();
        if bin < 0.0 || bin >= heights.len() as f64 {
            continue;
        }
        // f64::max of NaN and a number is the number: the first particle of a bin sets it.
        let h = &mut heights[bin as usize];
        *h = h.max(r.y + 0.5 * dl);
    }
}

/// Width of a surface bin in DL.
pub const SURFACE_BIN: f64 = 2.0;

/// Number of surface bins across the domain.
pub fn surface_bins(params: &SolverParameters) -> usize {
    ((params.domain_max.x - params.domain_min.x) / (SURFACE_BIN * params.lattice.dl))
        .ceil()
        .max(1.0) as usize
}

/// One probe: its snapshots of h(x), allocated at set-up. Bin k spans
/// [left + 2 k DL, left + 2 (k + 1) DL).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SurfaceProfile {
    pub name: String,
    pub left: f64,
    pub times: SnapshotTimes,
    pub heights: Vec<Vec<f64>>,
}

impl SurfaceProfile {
    pub fn new(name: &str, times: &[f64], params: &SolverParameters) -> Self {
        Self {
            name: name.into(),
            left: params.domain_min.x,
            times: SnapshotTimes::new(times),
            heights: vec![vec![f64::NAN; surface_bins(params)]; times.len()],
        }
    }
}

pub fn sample_surface_profiles(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    free_surface: Res<FreeSurface>,
    mut probes: ResMut<Probes<SurfaceProfile>>,
) {
    for probe in probes.0.iter_mut() {
        while let Some(k) = probe.times.due(&clock) {
            let left = probe.left;
            surface_heights(
                &kinds,
                &positions,
                &free_surface,
                left,
                params.lattice.dl,
                &mut probe.heights[k],
            );
        }
    }
}

impl ProbeState for SurfaceProfile {
    fn name(&self) -> &str {
        &self.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        write_surface_profile(output.scene_name, self, output.params.lattice.dl, dir)
    }
}

fn write_surface_profile(scene_name: &str, probe: &SurfaceProfile, dl: f64, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let x = |b: usize| probe.left + (b as f64 + 0.5) * SURFACE_BIN * dl;
    let mut out = format!(
        "# surface profile {:?} of {}: h = highest free-surface material particle + DL / 2 in bins 2 DL = {} m wide; x is the bin's centre; bins without free surface left out\n",
        probe.name,
        scene_name,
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
    let title = format!("{}: free surface", scene_name);
    write_pair(dir, &probe.name, &out, &title, &panels)
}
