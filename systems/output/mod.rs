//! Checks and recording at the end of a step, and the probes that sample the flow.
//!
//! A probe is one file here: its parameters (the scene's `probes` entry, with their defaults
//! and range checks, through [`ProbeSpec`]), the state it accumulates, the system that samples
//! it, and the files and report lines it gives after the run (through [`ProbeState`]); and one
//! line in [`Probe`]'s list below. Its state is inserted through the state registry, so a
//! checkpoint carries it, and the probe registry here lets the run write every probe's
//! files with no list of kinds. `docs/extending.md` walks through adding one.

crate::struct_variants! {
    /// A measurement taken during a run: an entry of a scene's `probes`.
    pub enum Probe: dyn ProbeSpec [] {
        DepthProfile(depth_profile::DepthProfileSpec),
        VerticalSection(vertical_section::VerticalSectionSpec),
        SurfaceProfile(surface_profile::SurfaceProfileSpec),
        BottomPressure(bottom_pressure::BottomPressureSpec),
        Runout(runout::RunoutSpec),
        PressureSensor(pressure_sensor::PressureSensorSpec),
        Fields(fields::FieldsSpec),
    }
}

pub mod guard;
pub mod record;

use crate::analytical::UniformLayer;
use crate::parameters::SimClock;
use crate::parameters::SolverParameters;
use crate::particles::{FrictionFactors, InertialNumbers, Kind, Kinds, StrainRates, Viscosities};
use crate::plot::{LinePanel, line_panels};
use crate::schedule::{Assembly, Stage};
use crate::state::StateRegistry;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::IntoScheduleConfigs;
use bevy_ecs::system::{RunSystemOnce, ScheduleSystem, SystemParam};
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// What a probe's parameters provide.
pub trait ProbeSpec {
    /// The probe's name, the stem of its files.
    fn name(&self) -> &str;
    /// Range checks against the scene's domain and run: the offending field, relative to the
    /// probe, and why.
    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)>;
    /// Inserts the probe's state and, with the first probe of its kind, schedules the
    /// kind's sampling system ([`add_probe`]). A probe drawn after the run from the
    /// recording (`Fields`) installs nothing.
    fn install(&self, a: &mut Assembly);
    /// Times (s) at which the recording must hold a frame for the probe.
    fn frame_times(&self) -> &[f64] {
        &[]
    }
}

/// What a probe's state provides after the run.
pub trait ProbeState: Serialize + DeserializeOwned + Send + Sync + 'static {
    /// Whether the kind's sampling system takes the initial state as a sample (t = 0).
    const SAMPLES_INITIAL_STATE: bool = true;
    /// The probe's name, the stem of its files.
    fn name(&self) -> &str;
    /// Writes the probe's files into `dir`; returns their paths.
    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String>;
    /// The report's line on the probe's key numbers, under the heading of the kind's
    /// section: (heading, line); `None` for a probe the report only lists the files of.
    fn summary(&self) -> Option<(&'static str, String)> {
        None
    }
}

/// The states of a scene's probes of one kind, in the scene's order.
#[derive(Resource, Clone, Debug, Serialize, Deserialize)]
#[serde(bound = "T: ProbeState")]
pub struct Probes<T>(pub Vec<T>);

/// What the probes' range checks need to know of the scene.
pub struct ProbeBounds {
    /// The domain's corners (m).
    pub min: (f64, f64),
    pub max: (f64, f64),
    /// DL (m).
    pub dl: f64,
    pub end_time: f64,
    /// Whether the rheology is mu(I), which gives a flow regime.
    pub has_regime: bool,
}

/// A sampling interval's default (s).
pub fn default_every() -> f64 {
    0.01
}

/// The most samples a probe may take over a run (its `every` against `end_time`).
const MAX_PROBE_SAMPLES: f64 = 1e6;

impl ProbeBounds {
    /// The x of `field` inside the domain.
    pub fn check_x(&self, field: &str, x: f64) -> Result<(), (String, String)> {
        match x.is_finite() && x >= self.min.0 && x <= self.max.0 {
            true => Ok(()),
            false => Err((field.into(), format!("must lie inside the domain, got {x}"))),
        }
    }

    /// A bed's y inside the domain.
    pub fn check_bed(&self, bed: f64) -> Result<(), (String, String)> {
        match bed.is_finite() && bed >= self.min.1 && bed < self.max.1 {
            true => Ok(()),
            false => Err(("bed".into(), format!("must lie inside the domain, got {bed}"))),
        }
    }

    /// A strip's half-width of at least DL / 2.
    pub fn check_half_width(&self, half_width: f64) -> Result<(), (String, String)> {
        match half_width.is_finite() && half_width >= 0.5 * self.dl {
            true => Ok(()),
            false => Err((
                "half_width".into(),
                format!("must be at least DL / 2 = {} m, got {half_width}", 0.5 * self.dl),
            )),
        }
    }

    /// A sampling interval: positive, leaving at most `MAX_PROBE_SAMPLES` samples over the
    /// run (an interval below the clock's resolution would never advance).
    pub fn check_every(&self, every: f64) -> Result<(), (String, String)> {
        match every.is_finite() && every > 0.0 && self.end_time / every <= MAX_PROBE_SAMPLES {
            true => Ok(()),
            false => Err((
                "every".into(),
                format!(
                    "must be > 0 s and leave at most {MAX_PROBE_SAMPLES:e} samples over end_time = {} s, got {every:e}",
                    self.end_time
                ),
            )),
        }
    }

    /// Snapshot times: one or more, ascending, within [0, end_time].
    pub fn check_times(&self, times: &[f64]) -> Result<(), (String, String)> {
        let ordered = times.windows(2).all(|w| w[0] <= w[1]);
        let within = (times.iter()).all(|t| t.is_finite() && *t >= 0.0 && *t <= self.end_time);
        match !times.is_empty() && ordered && within {
            true => Ok(()),
            false => Err((
                "times".into(),
                format!(
                    "must be one or more times in ascending order within [0, end_time = {}] s",
                    self.end_time
                ),
            )),
        }
    }
}

/// What a probe's files are written with after the run, besides its own state.
pub struct ProbeOutput<'a> {
    /// The scene's name, in the files' headers and the plots' titles.
    pub scene_name: &'a str,
    pub params: &'a SolverParameters,
    /// g (m/s^2).
    pub gravity: f64,
    /// The uniform mu(I) layer of a depth (m) on the scene's slope, which a depth profile's
    /// flow approaches; `None` without a mu(I) rheology.
    pub uniform_layer: &'a dyn Fn(f64) -> Option<UniformLayer>,
}

/// What writing one probe's files gave: their paths, or why they could not be written.
pub struct ProbeFiles {
    pub name: String,
    pub written: Result<Vec<PathBuf>, String>,
}

/// Takes the current state as a sample.
type Sample = Arc<dyn Fn(&mut World) + Send + Sync>;

/// What generic code does with one kind of probe, whose states are a `Probes<T>`.
#[derive(Clone)]
struct ProbeKind {
    /// The kind's sampling system, where the kind samples the initial state.
    sample_initial: Option<Sample>,
    write: fn(&World, &ProbeOutput, &Path) -> Vec<ProbeFiles>,
    summaries: fn(&World) -> Vec<(&'static str, String, String)>,
}

/// The probe kinds of a world, in the order their first probe was installed.
#[derive(Resource, Default)]
pub struct ProbeRegistry {
    kinds: Vec<ProbeKind>,
}

impl ProbeRegistry {
    /// Samples the initial state (t = 0) into every probe that takes it.
    pub fn sample_initial_state(world: &mut World) {
        let kinds = world
            .get_resource::<ProbeRegistry>()
            .map_or(Vec::new(), |r| r.kinds.clone());
        for sample in kinds.iter().filter_map(|kind| kind.sample_initial.as_ref()) {
            sample(world);
        }
    }

    /// Writes every probe's files into `dir`, kind by kind.
    pub fn write_all(world: &World, output: &ProbeOutput, dir: &Path) -> Vec<ProbeFiles> {
        let kinds = world
            .get_resource::<ProbeRegistry>()
            .map_or(&[][..], |r| &r.kinds);
        kinds
            .iter()
            .flat_map(|kind| (kind.write)(world, output, dir))
            .collect()
    }

    /// The report's summaries as (heading, probe name, line), kind by kind.
    pub fn summaries(world: &World) -> Vec<(&'static str, String, String)> {
        let kinds = world
            .get_resource::<ProbeRegistry>()
            .map_or(&[][..], |r| &r.kinds);
        kinds.iter().flat_map(|kind| (kind.summaries)(world)).collect()
    }
}

/// Adds the probe `state` to its kind's `Probes<T>`; with the kind's first probe, inserts it
/// through the state registry (so that checkpoints carry it), registers the kind, and
/// schedules `sample` in the output stage as `name`.
pub fn add_probe<T, S, M, N>(a: &mut Assembly, state: T, name: &'static str, sample: S)
where
    T: ProbeState,
    S: IntoSystem<(), (), M> + IntoScheduleConfigs<ScheduleSystem, N> + Copy + Send + Sync + 'static,
{
    if let Some(mut probes) = a.world.get_resource_mut::<Probes<T>>() {
        probes.0.push(state);
        return;
    }
    StateRegistry::insert(a.world, Probes(vec![state]));
    let kind = ProbeKind {
        sample_initial: T::SAMPLES_INITIAL_STATE.then(|| {
            Arc::new(move |world: &mut World| {
                world
                    .run_system_once(sample)
                    .expect("a probe's system has its resources")
            }) as Sample
        }),
        write: |world, output, dir| {
            let probes = &world.resource::<Probes<T>>().0;
            (probes.iter())
                .map(|probe| ProbeFiles {
                    name: probe.name().to_string(),
                    written: probe.write(output, dir),
                })
                .collect()
        },
        summaries: |world| {
            let probes = &world.resource::<Probes<T>>().0;
            (probes.iter())
                .filter_map(|probe| {
                    let (heading, line) = probe.summary()?;
                    Some((heading, probe.name().to_string(), line))
                })
                .collect()
        },
    };
    a.world.get_resource_or_init::<ProbeRegistry>().kinds.push(kind);
    a.schedule.add(Stage::Output, name, sample);
}

/// Installs the `Output` stage: the blow-up guard, then the scene's probes.
pub fn install(a: &mut Assembly, probes: &[Probe]) {
    a.schedule
        .add(Stage::Output, "blow-up guard", guard::guard_blow_up);
    for probe in probes {
        probe.spec().install(a);
    }
}

impl Probe {
    /// The probe's parameters, through the trait they all implement.
    pub fn spec(&self) -> &dyn ProbeSpec {
        self.params().expect("every probe has parameters")
    }

    /// The probe's name, the stem of its files.
    pub fn name(&self) -> &str {
        self.spec().name()
    }
}

/// Writes `text` to `<dir>/<stem>.csv` and draws `panels` to `<dir>/<stem>.png`.
pub fn write_pair(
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
pub fn snapshot_label(times: &SnapshotTimes, k: usize) -> String {
    match times.taken[k].is_nan() {
        true => format!("t = {} s (not reached)", times.times[k]),
        false => format!("t = {} s", times.times[k]),
    }
}

/// A unit as a CSV column suffix: "m/s" -> "mps".
pub fn unit_suffix(unit: &str) -> String {
    match unit {
        "m/s" => "mps".into(),
        other => other.into(),
    }
}

/// Indices of the material particles, in column order (a fixed order: sums over them do not
/// depend on the thread count).
pub fn material(kinds: &Kinds) -> impl Iterator<Item = usize> + '_ {
    (0..kinds.len()).filter(|&i| kinds[i] == Kind::Material)
}

/// The columns of the stress slot a probe reads, where the scene's rheology writes them.
#[derive(SystemParam)]
pub struct StressColumns<'w> {
    viscosities: Option<Res<'w, Viscosities>>,
    strain_rates: Option<Res<'w, StrainRates>>,
    frictions: Option<Res<'w, FrictionFactors>>,
    inertial_numbers: Option<Res<'w, InertialNumbers>>,
}

impl StressColumns<'_> {
    /// Shear stress tau_xy = eta eps_xy and |tau| = eta |eps| (eq. 18-19), friction factor mu
    /// and inertial number I of particle `i`; NaN for what the rheology does not provide.
    pub fn values(&self, i: usize) -> [f64; 4] {
        let (tau_xy, tau) = match (&self.viscosities, &self.strain_rates) {
            (Some(eta), Some(eps)) => (eta[i] * eps[i].xy, eta[i] * eps[i].norm()),
            _ => (f64::NAN, f64::NAN),
        };
        [
            tau_xy,
            tau,
            self.frictions.as_ref().map_or(f64::NAN, |m| m[i]),
            self.inertial_numbers.as_ref().map_or(f64::NAN, |n| n[i]),
        ]
    }
}

/// The listed times of a snapshot probe, and the times its snapshots were taken.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SnapshotTimes {
    /// Requested times (s), ascending.
    pub times: Vec<f64>,
    /// Time each snapshot was taken (s): the first step at or after its requested time; NaN
    /// until taken.
    pub taken: Vec<f64>,
    next: usize,
}

impl SnapshotTimes {
    pub fn new(times: &[f64]) -> Self {
        Self {
            times: times.to_vec(),
            taken: vec![f64::NAN; times.len()],
            next: 0,
        }
    }

    /// The next snapshot due at the clock's time, marked as taken now; call until `None`
    /// (several listed times may fall in one step).
    pub fn due(&mut self, clock: &SimClock) -> Option<usize> {
        let tolerance = 1e-9 * clock.time.abs().max(1.0);
        let k = self.next;
        (k < self.times.len() && self.times[k] <= clock.time + tolerance).then(|| {
            self.taken[k] = clock.time;
            self.next += 1;
            k
        })
    }
}

/// Per-bin sums of a few quantities over the particles of one snapshot, and how many finite
/// values went into each (bins times quantities, flat).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BinnedMeans {
    quantities: usize,
    sums: Vec<f64>,
    counts: Vec<u64>,
}

impl BinnedMeans {
    pub fn new(bins: usize, quantities: usize) -> Self {
        Self {
            quantities,
            sums: vec![0.0; bins * quantities],
            counts: vec![0; bins * quantities],
        }
    }

    pub fn quantities(&self) -> usize {
        self.quantities
    }

    pub fn bins(&self) -> usize {
        self.sums.len() / self.quantities
    }

    /// Adds `value` to quantity `q` of `bin` if it is finite (I is infinite where p = 0).
    pub fn add(&mut self, bin: usize, q: usize, value: f64) {
        if value.is_finite() {
            self.sums[bin * self.quantities + q] += value;
            self.counts[bin * self.quantities + q] += 1;
        }
    }

    /// How many finite values of quantity `q` went into `bin`.
    pub fn count(&self, bin: usize, q: usize) -> u64 {
        self.counts[bin * self.quantities + q]
    }

    /// Sum of quantity `q` in `bin` (0 if no value went in).
    pub fn sum(&self, bin: usize, q: usize) -> f64 {
        self.sums[bin * self.quantities + q]
    }

    /// Mean of quantity `q` in `bin`, if any value went in.
    pub fn mean(&self, bin: usize, q: usize) -> Option<f64> {
        let k = bin * self.quantities + q;
        (self.counts[k] > 0).then(|| self.sums[k] / self.counts[k] as f64)
    }
}
