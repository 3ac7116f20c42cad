//! Vertical-section probes (scene `probes: [VerticalSection(...)]`): at each of a probe's
//! times, the material particles with |x - station| <= half_width are binned by height y,
//! one bin per DL from the domain's bottom, and their speed |u|, pressure p, shear stress
//! tau_xy = eta eps_xy and its norm |tau| = eta |eps| (docs/physics.md, eq. 18-19), friction factor
//! mu and inertial number I are averaged per bin. Non-finite values (I where p = 0) are left
//! out of a bin's mean and counted apart. The thesis's column-collapse profiles (figures 9 to
//! 14) are these sections at x = +-0.01 .. +-0.04 m.

use super::{
    BinnedMeans, ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, SnapshotTimes, StressColumns,
    add_probe, material, snapshot_label, unit_suffix, write_pair,
};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{Kinds, Positions, Pressures, Velocities};
use crate::plot::{LinePanel, Series};
use crate::schedule::Assembly;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Snapshots along y at a station x, at given times: speed |u|, pressure p, shear stress
/// tau_xy and |tau| = eta |eps| (eq. 19), mu and I, each the mean over the material
/// particles with |x - station| <= half_width in bins one DL high from the domain's
/// bottom. Written as `<name>.csv` and `<name>.png`, one curve per time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VerticalSectionSpec {
    /// File stem of the probe's outputs.
    pub name: String,
    /// x of the section (m).
    pub x: f64,
    /// Half-width of the strip along x (m), at least DL / 2.
    pub half_width: f64,
    /// Snapshot times (s), ascending, in [0, end_time]; each is taken at the first step
    /// at or after it (t = 0: the initial state).
    pub times: Vec<f64>,
}

impl ProbeSpec for VerticalSectionSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_x("x", self.x)?;
        bounds.check_half_width(self.half_width)?;
        bounds.check_times(&self.times)
    }

    fn install(&self, a: &mut Assembly) {
        let (params, dl) = (a.params, a.params.lattice.dl);
        let span = (params.domain_min.y, params.domain_max.y);
        let section = VerticalSection::new(&self.name, self.x, self.half_width, &self.times, span, dl);
        add_probe(a, section, "vertical sections", sample_vertical_sections);
    }
}

/// Quantities averaged per bin, in this order, with their units.
pub const QUANTITIES: [(&str, &str); 7] = [
    ("y", "m"),
    ("speed", "m/s"),
    ("p", "Pa"),
    ("tau_xy", "Pa"),
    ("tau", "Pa"),
    ("mu", "1"),
    ("I", "1"),
];

/// One probe: where it looks, and a snapshot per time, allocated at set-up.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VerticalSection {
    pub name: String,
    pub x: f64,
    pub half_width: f64,
    /// Bottom of the first bin (m): the domain's.
    pub bottom: f64,
    pub times: SnapshotTimes,
    pub snapshots: Vec<BinnedMeans>,
}

impl VerticalSection {
    /// A probe with bins one `dl` high from `bottom` to `top`.
    pub fn new(
        name: &str,
        x: f64,
        half_width: f64,
        times: &[f64],
        (bottom, top): (f64, f64),
        dl: f64,
    ) -> Self {
        let bins = ((top - bottom) / dl).ceil().max(1.0) as usize;
        Self {
            name: name.into(),
            x,
            half_width,
            bottom,
            times: SnapshotTimes::new(times),
            snapshots: vec![BinnedMeans::new(bins, QUANTITIES.len()); times.len()],
        }
    }
}

pub fn sample_vertical_sections(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    pressures: Res<Pressures>,
    stresses: StressColumns,
    mut probes: ResMut<Probes<VerticalSection>>,
) {
    let dl = params.lattice.dl;
    for probe in probes.0.iter_mut() {
        while let Some(k) = probe.times.due(&clock) {
            let snapshot = &mut probe.snapshots[k];
            for i in material(&kinds) {
                let r = positions[i];
                let bin = ((r.y - probe.bottom) / dl).floor();
                if (r.x - probe.x).abs() > probe.half_width || bin < 0.0 || bin >= snapshot.bins() as f64 {
                    continue;
                }
                let [tau_xy, tau, mu, inertial] = stresses.values(i);
                let values = [
                    r.y,
                    velocities[i].length(),
                    pressures[i],
                    tau_xy,
                    tau,
                    mu,
                    inertial,
                ];
                for (q, value) in values.into_iter().enumerate() {
                    snapshot.add(bin as usize, q, value);
                }
            }
        }
    }
}

impl ProbeState for VerticalSection {
    fn name(&self) -> &str {
        &self.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        write_vertical_section(output.scene_name, self, dir)
    }
}

fn write_vertical_section(scene_name: &str, probe: &VerticalSection, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let mut out = format!(
        "# vertical section {:?} of {}: material within {} m of x = {} m, bin means one DL high; y is the bin's mean height; NaN where no finite value (I where p = 0)\n",
        probe.name, scene_name, probe.half_width, probe.x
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
    let title = format!("{}: vertical section at x = {} m", scene_name, probe.x);
    write_pair(dir, &probe.name, &out, &title, &panels)
}
