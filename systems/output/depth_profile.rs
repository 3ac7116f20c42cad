//! Depth-profile probes (scene `probes: [DepthProfile(...)]`): at each sample time in a
//! probe's window, material particles in its strip are binned by height above the bed, one
//! bin per DL, and their velocity along x, speed, pressure, shear stress tau_xy = eta eps_xy
//! (docs/physics.md, eq. 18), friction factor mu and inertial number I are summed per bin. Means
//! over all samples give the profile; the flow depth H is measured from the particles as the
//! volume they fill over the strip's width. Non-finite values (I where p = 0) are left out
//! of a bin's mean and counted.

use super::{ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, StressColumns, add_probe, material};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{Kinds, Positions, Pressures, Velocities};
use crate::schedule::Assembly;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Profiles along the bed normal at a station: velocity, U_d = |u| / sqrt(g H), pressure,
/// shear stress, mu and I. Material particles with |x - station| <= half_width (minimum
/// image along a periodic x) are binned by height above the bed in bins one DL high,
/// and each bin's mean is taken over all samples from `start` to `end`. The flow depth
/// H is measured from the particles, as the volume they fill over the strip's width
/// (particles times DL^2 over 2 half_width).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DepthProfileSpec {
    /// File stem of the probe's outputs, `<name>.csv` and `<name>.png`.
    pub name: String,
    /// x of the strip's centre (m).
    pub station: f64,
    /// Half-width of the strip along x (m).
    pub half_width: f64,
    /// y of the bed (m). Default: 0.
    #[serde(default)]
    pub bed: f64,
    /// First sample time (s).
    pub start: f64,
    /// Last sample time (s); equal to `start` for a single snapshot.
    pub end: f64,
    /// Time between samples (s): a sample is taken at the first step at or after each
    /// sample time. Default: 0.01.
    #[serde(default = "crate::systems::output::default_every")]
    pub every: f64,
}

impl ProbeSpec for DepthProfileSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_x("station", self.station)?;
        bounds.check_bed(self.bed)?;
        bounds.check_half_width(self.half_width)?;
        let (start, end) = (self.start, self.end);
        if !(start.is_finite() && start >= 0.0 && end >= start && end <= bounds.end_time) {
            return Err((
                "start".into(),
                "the window must satisfy 0 <= start <= end <= end_time".into(),
            ));
        }
        bounds.check_every(self.every)
    }

    fn install(&self, a: &mut Assembly) {
        let above_bed = a.params.domain_max.y - self.bed;
        let samples = DepthProfileSamples::new(self.clone(), above_bed, a.params.lattice.dl);
        add_probe(a, samples, "depth profiles", sample_depth_profiles);
    }
}

impl ProbeState for DepthProfileSamples {
    /// Its window opens at `start`.
    const SAMPLES_INITIAL_STATE: bool = false;

    fn name(&self) -> &str {
        &self.spec.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        crate::profiles::write(output, self, dir)
    }
}

/// Quantities summed per bin, in this order.
pub const QUANTITIES: [&str; 7] = ["y", "u", "speed", "p", "tau", "mu", "I"];

/// Sums of one bin over all samples.
#[derive(Clone, Copy, Debug, Default, Serialize, Deserialize)]
pub struct BinSums {
    /// Sum of each quantity, and how many finite values went into it.
    pub sums: [f64; QUANTITIES.len()],
    pub counts: [u64; QUANTITIES.len()],
}

/// One probe's accumulated samples.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct DepthProfileSamples {
    pub spec: DepthProfileSpec,
    pub bins: Vec<BinSums>,
    /// Samples taken, and the sum of the measured depths H (m).
    pub samples: u64,
    pub depth_sum: f64,
    /// Time of the next sample (s).
    next: f64,
}

impl DepthProfileSamples {
    /// An empty probe with bins up to `height` above its bed.
    pub fn new(spec: DepthProfileSpec, height: f64, dl: f64) -> Self {
        let bins = (height / dl).ceil().max(1.0) as usize;
        Self {
            next: spec.start,
            spec,
            bins: vec![BinSums::default(); bins],
            samples: 0,
            depth_sum: 0.0,
        }
    }

    /// Mean measured depth H (m), if sampled.
    pub fn depth(&self) -> Option<f64> {
        (self.samples > 0).then(|| self.depth_sum / self.samples as f64)
    }

    /// Mean of quantity `q` (index into [`QUANTITIES`]) in bin `b`, if any value went in.
    pub fn mean(&self, b: usize, q: usize) -> Option<f64> {
        let bin = &self.bins[b];
        (bin.counts[q] > 0).then(|| bin.sums[q] / bin.counts[q] as f64)
    }
}

pub fn sample_depth_profiles(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    pressures: Res<Pressures>,
    stresses: StressColumns,
    mut probes: ResMut<Probes<DepthProfileSamples>>,
) {
    let dl = params.lattice.dl;
    let tolerance = 1e-9 * clock.time.abs().max(1.0);
    for probe in probes.0.iter_mut() {
        let spec = &probe.spec;
        if clock.time + tolerance < probe.next || probe.next > spec.end + tolerance {
            continue;
        }
        let mut particles = 0usize;
        for i in material(&kinds) {
            let r = positions[i];
            let mut dx = r.x - spec.station;
            if let Some(period) = params.period_x {
                dx -= period * (dx / period).round();
            }
            let height = r.y - spec.bed;
            if dx.abs() > spec.half_width || height < 0.0 {
                continue;
            }
            particles += 1;
            let Some(bin) = probe.bins.get_mut((height / dl) as usize) else {
                continue;
            };
            let u = velocities[i];
            let [tau_xy, _, mu, inertial] = stresses.values(i);
            let values = [
                r.y - spec.bed,
                u.x,
                u.length(),
                pressures[i],
                tau_xy,
                mu,
                inertial,
            ];
            for (q, value) in values.into_iter().enumerate() {
                if value.is_finite() {
                    bin.sums[q] += value;
                    bin.counts[q] += 1;
                }
            }
        }
        probe.samples += 1;
        let width = match params.period_x {
            Some(period) => (2.0 * spec.half_width).min(period),
            None => 2.0 * spec.half_width,
        };
        probe.depth_sum += particles as f64 * dl * dl / width;
        while probe.next <= clock.time + tolerance {
            probe.next += spec.every;
        }
    }
}
