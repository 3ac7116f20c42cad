//! Validation against references computed or measured by others: each [`Case`] runs a scene of
//! `scenes/validation/` (or a shipped scene) at a series of resolutions, measures each run
//! against its reference (a data file of `scenes/validation/data/`, whose header names its
//! source and set-up, or an analytic solution) and checks each metric against its band.
//! `talus validate` runs the cases and writes the report ([`report`]).
//!
//! The runs are independent: [`run`] shares them among workers, each a single-threaded run at
//! a time (results do not depend on the thread count), longest first.

pub mod cases;
pub mod data;
pub mod report;

use crate::Scene;
use crate::simulation::Simulation;
use data::Table;
use std::collections::VecDeque;
use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

/// Which runs a validation takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Tier {
    /// The coarse resolutions: minutes; the test suite runs it.
    Quick,
    /// Every resolution of the cases of the full run.
    Full,
}

/// Whether a case belongs to the full run, or to a longer tier run only when named.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Length {
    Full,
    Long,
}

/// A pass criterion of a metric.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Band {
    /// |value| at most this.
    AtMost(f64),
    /// No criterion: the value is reported.
    Reported,
}

/// One measured quantity of a run.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    pub name: String,
    pub value: f64,
    pub band: Band,
    /// Whether the value is a fraction, shown as a percentage.
    pub percent: bool,
    /// Whether its magnitude must not grow as the spacing shrinks (checked across runs).
    pub converges: bool,
}

impl Metric {
    /// A relative error (a fraction) within `band`, expected not to grow with resolution.
    pub fn relative(name: impl Into<String>, value: f64, band: f64) -> Metric {
        Metric {
            name: name.into(),
            value,
            band: Band::AtMost(band),
            percent: true,
            converges: true,
        }
    }

    /// A value (not a fraction) of magnitude at most `band`, expected not to grow with
    /// resolution.
    pub fn at_most(name: impl Into<String>, value: f64, band: f64) -> Metric {
        Metric {
            percent: false,
            ..Metric::relative(name, value, band)
        }
    }

    /// A value with no criterion.
    pub fn reported(name: impl Into<String>, value: f64, percent: bool) -> Metric {
        Metric {
            name: name.into(),
            value,
            band: Band::Reported,
            percent,
            converges: false,
        }
    }

    /// Whether it is within its band; `None` for a reported value.
    pub fn passes(&self) -> Option<bool> {
        match self.band {
            Band::AtMost(limit) => Some(self.value.abs() <= limit),
            Band::Reported => None,
        }
    }
}

/// One curve of a run, drawn on the case's panel `panel` beside the reference.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    pub panel: String,
    pub points: Vec<(f64, f64)>,
}

/// What a run measured.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Measured {
    pub metrics: Vec<Metric>,
    pub curves: Vec<Curve>,
}

/// One panel of a case's overlay plot: the reference's curve, which the runs' curves of the
/// same `key` join.
#[derive(Clone, Debug, PartialEq)]
pub struct Panel {
    pub key: String,
    pub horizontal: String,
    pub vertical: String,
    pub label: String,
    pub reference: Vec<(f64, f64)>,
}

/// What a case's functions see: the scene of a run, its resolution and the reference data.
pub struct Context<'a> {
    pub scene: &'a Scene,
    pub resolution: f64,
    /// The case's length (m), of which DL is the resolution's fraction.
    pub length: f64,
    /// The case's reference data file, if it has one.
    pub data: Option<&'a Table>,
}

impl Context<'_> {
    /// The reference data; an error for a case without.
    pub fn table(&self) -> Result<&Table, String> {
        self.data
            .ok_or_else(|| "the case has no reference data file".to_string())
    }
}

/// A validation case.
pub struct Case {
    /// Its name on the command line and in the report.
    pub name: &'static str,
    pub title: &'static str,
    /// The scene file, relative to the repository's root.
    pub scene: &'static str,
    /// The reference data file, relative to the repository's root; none for an analytic
    /// reference.
    pub data: Option<&'static str>,
    /// The reference, in one line.
    pub reference: &'static str,
    /// What the resolution is the ratio of, e.g. "L0/DL".
    pub resolution: &'static str,
    /// The length of that ratio (m): a run at resolution n has DL = length / n.
    pub length: f64,
    /// Resolutions of the quick tier (none: not in it) and of the full run.
    pub quick: &'static [f64],
    pub full: &'static [f64],
    pub length_tier: Length,
    /// Changes the scene for a run at its spacing (probes, end time, the references' times).
    pub prepare: fn(&mut Scene, &Context) -> Result<(), String>,
    /// Measures a finished run.
    pub measure: fn(&Context, &Simulation) -> Result<Measured, String>,
    /// The panels of the overlay plot, with the reference's curves.
    pub panels: fn(&Context) -> Result<Vec<Panel>, String>,
    /// What the report says of the case besides its metrics.
    pub notes: &'static str,
}

impl Case {
    /// The resolutions a tier runs.
    pub fn resolutions(&self, tier: Tier) -> &'static [f64] {
        match tier {
            Tier::Quick => self.quick,
            Tier::Full => self.full,
        }
    }
}

/// One run of a case at one resolution.
#[derive(Clone, Debug)]
pub struct Run {
    pub case: &'static str,
    pub resolution: f64,
    /// DL (m).
    pub spacing: f64,
    /// Material, wall and ghost particles.
    pub particles: (usize, usize, usize),
    pub steps: u64,
    /// Wall time of the run's steps (s).
    pub wall_time: f64,
    pub threads: usize,
    pub measured: Result<Measured, String>,
}

/// How runs are shared out.
#[derive(Clone, Debug)]
pub struct Options {
    /// `--set PATH=VALUE` overrides applied to every case's scene.
    pub overrides: Vec<String>,
    /// Runs at once.
    pub workers: usize,
    /// Threads of each run.
    pub threads: usize,
}

/// The repository's root, where the cases' files are: the working directory if it holds
/// them, else the crate's source folder.
pub fn root() -> PathBuf {
    let here = PathBuf::from(".");
    if here.join("scenes/validation").is_dir() {
        here
    } else {
        PathBuf::from(env!("CARGO_MANIFEST_DIR"))
    }
}

/// A prepared run: its case, scene, reference data, simulation and estimated cost.
struct Job {
    index: usize,
    case: &'static Case,
    resolution: f64,
    scene: Scene,
    data: Option<Table>,
    sim: Simulation,
    cost: f64,
}

/// About how long a run takes, in particle-steps: its particles times the steps of its
/// initial time step (the acoustic limit, or a fixed step), a mu(I) step counted thrice.
fn cost(scene: &Scene, sim: &Simulation) -> f64 {
    let (m, w, g) = sim.particle_counts();
    let params = sim.parameters();
    let dt = match scene.solver.time_step {
        crate::scene::TimeStep::Fixed(dt) => dt,
        crate::scene::TimeStep::Adaptive => params.courant * params.lattice.dl / params.sound_speed,
    };
    let granular = matches!(scene.material.rheology, crate::scene::Rheology::MuI(_));
    (m + w + g) as f64 * scene.end_time / dt * if granular { 3.0 } else { 1.0 }
}

/// The scene of `case` at `resolution`, with the overrides and the case's changes, and its
/// reference data.
fn prepare(
    case: &'static Case,
    resolution: f64,
    overrides: &[String],
) -> Result<(Scene, Option<Table>), String> {
    let root = root();
    let path = root.join(case.scene);
    let scene = Scene::load(&path).map_err(|e| format!("{}: {}", path.display(), e.message))?;
    let mut scene = scene
        .with_overrides(overrides)
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let data = case.data.map(|d| Table::read(&root.join(d))).transpose()?;
    scene.particle_spacing = case.length / resolution;
    let context = Context {
        scene: &scene.clone(),
        resolution,
        length: case.length,
        data: data.as_ref(),
    };
    (case.prepare)(&mut scene, &context).map_err(|e| format!("{}: {e}", case.name))?;
    Ok((scene, data))
}

/// Runs `cases` at the resolutions of `tier`; `progress` hears of each run's start and end.
/// The runs come back in the order of the cases and their resolutions.
pub fn run(
    cases: &[&'static Case],
    tier: Tier,
    options: &Options,
    progress: &(dyn Fn(&str) + Sync),
) -> Vec<Run> {
    let mut jobs = Vec::new();
    let mut runs: Vec<Option<Run>> = Vec::new();
    for case in cases {
        for &resolution in case.resolutions(tier) {
            let index = runs.len();
            runs.push(None);
            let failed = |message: String| Run {
                case: case.name,
                resolution,
                spacing: case.length / resolution,
                particles: (0, 0, 0),
                steps: 0,
                wall_time: 0.0,
                threads: options.threads,
                measured: Err(message),
            };
            let prepared = prepare(case, resolution, &options.overrides).and_then(|(scene, data)| {
                let sim = Simulation::new(&scene).map_err(|e| format!("{}: {}", e.field, e.message))?;
                Ok((scene, data, sim))
            });
            match prepared {
                Ok((scene, data, sim)) => jobs.push(Job {
                    index,
                    case,
                    resolution,
                    cost: cost(&scene, &sim),
                    scene,
                    data,
                    sim,
                }),
                Err(e) => runs[index] = Some(failed(format!("{}: {e}", case.name))),
            }
        }
    }
    jobs.sort_by(|a, b| b.cost.total_cmp(&a.cost));
    let queue = Mutex::new(VecDeque::from(jobs));
    let done = Mutex::new(runs);
    std::thread::scope(|s| {
        for _ in 0..options.workers.max(1) {
            s.spawn(|| {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(options.threads.max(1))
                    .build()
                    .expect("a thread pool");
                loop {
                    let job = queue.lock().expect("queue").pop_front();
                    let Some(job) = job else { break };
                    let index = job.index;
                    let run = pool.install(|| run_job(job, options.threads, progress));
                    done.lock().expect("runs")[index] = Some(run);
                }
            });
        }
    });
    done.into_inner()
        .expect("runs")
        .into_iter()
        .map(|run| run.expect("every run is done"))
        .collect()
}

/// Runs one job to its scene's end time and measures it.
fn run_job(job: Job, threads: usize, progress: &(dyn Fn(&str) + Sync)) -> Run {
    let Job {
        case,
        resolution,
        scene,
        data,
        mut sim,
        cost,
        ..
    } = job;
    let label = format!("{} at {} = {resolution}", case.name, case.resolution);
    let mut run = Run {
        case: case.name,
        resolution,
        spacing: scene.particle_spacing,
        particles: (0, 0, 0),
        steps: 0,
        wall_time: 0.0,
        threads,
        measured: Err(String::new()),
    };
    run.particles = sim.particle_counts();
    let (m, w, g) = run.particles;
    progress(&format!(
        "{label}: {} particles ({m} material) to t = {} s, about {cost:.1e} particle-steps",
        m + w + g,
        scene.end_time
    ));
    let started = Instant::now();
    let mut next_report = 0.1;
    let mut outcome = Ok(());
    while sim.time() < scene.end_time * (1.0 - 1e-12) {
        if let Err(reason) = sim.step() {
            outcome = Err(format!("the run stopped at t = {:.4} s: {reason}", sim.time()));
            break;
        }
        if sim.time() >= next_report * scene.end_time {
            let elapsed = started.elapsed().as_secs_f64();
            // Past a minute, a line at every tenth of the run.
            if elapsed > 60.0 {
                progress(&format!(
                    "{label}: t = {:.4} s ({:.0} %), {elapsed:.0} s",
                    sim.time(),
                    100.0 * sim.time() / scene.end_time
                ));
            }
            next_report += 0.1;
        }
    }
    run.wall_time = started.elapsed().as_secs_f64();
    run.steps = sim.clock().step;
    let context = Context {
        scene: &scene,
        resolution,
        length: case.length,
        data: data.as_ref(),
    };
    run.measured = outcome.and_then(|()| (case.measure)(&context, &sim));
    let verdict = match &run.measured {
        Ok(measured) => {
            let checked: Vec<bool> = measured.metrics.iter().filter_map(Metric::passes).collect();
            let passed = checked.iter().filter(|&&p| p).count();
            format!("{passed} of {} bands pass", checked.len())
        }
        Err(e) => format!("failed: {e}"),
    };
    progress(&format!(
        "{label}: {} steps in {:.1} s, {verdict}",
        run.steps, run.wall_time
    ));
    run
}

/// A cross-resolution check: whether a metric's magnitude does not grow from each resolution
/// of a case to the next finer one.
#[derive(Clone, Debug, PartialEq)]
pub struct Convergence {
    pub case: &'static str,
    pub metric: String,
    /// The resolutions, coarse to fine, and the metric's magnitude at each.
    pub resolutions: Vec<f64>,
    pub magnitudes: Vec<f64>,
    pub holds: bool,
}

impl Convergence {
    /// "H_inf does not grow with L0/DL (16, 32, 64: 1.20 %, 0.80 %, 0.90 %): fails".
    pub fn describe(&self, resolution: &str) -> String {
        let values: Vec<String> = self.magnitudes.iter().map(|m| format!("{m:.4}")).collect();
        let resolutions: Vec<String> = self.resolutions.iter().map(|r| r.to_string()).collect();
        format!(
            "|{}| does not grow with {resolution} ({}: {}): {}",
            self.metric,
            resolutions.join(", "),
            values.join(", "),
            if self.holds { "holds" } else { "**fails**" }
        )
    }
}

/// The convergence checks of every metric that must converge, for each case run at two
/// resolutions or more.
pub fn convergence_checks(runs: &[Run]) -> Vec<Convergence> {
    let mut checks = Vec::new();
    let mut cases: Vec<&'static str> = runs.iter().map(|r| r.case).collect();
    cases.dedup();
    for case in cases {
        let mut ordered: Vec<&Run> = runs.iter().filter(|r| r.case == case).collect();
        ordered.sort_by(|a, b| a.resolution.total_cmp(&b.resolution));
        let Some(Ok(first)) = ordered.first().map(|r| &r.measured) else {
            continue;
        };
        if ordered.len() < 2 {
            continue;
        }
        for metric in first.metrics.iter().filter(|m| m.converges) {
            let magnitudes: Vec<f64> = ordered
                .iter()
                .map(|r| match &r.measured {
                    Ok(m) => m
                        .metrics
                        .iter()
                        .find(|x| x.name == metric.name)
                        .map_or(f64::NAN, |x| x.value.abs()),
                    Err(_) => f64::NAN,
                })
                .collect();
            checks.push(Convergence {
                case,
                metric: metric.name.clone(),
                resolutions: ordered.iter().map(|r| r.resolution).collect(),
                holds: magnitudes.windows(2).all(|w| w[1] <= w[0]),
                magnitudes,
            });
        }
    }
    checks
}

/// The cases named, or every case of the full run when none is; an error names an unknown
/// one and lists the known.
pub fn select(names: &[String]) -> Result<Vec<&'static Case>, String> {
    if names.is_empty() {
        return Ok(cases::ALL
            .iter()
            .filter(|c| c.length_tier == Length::Full)
            .collect());
    }
    names
        .iter()
        .map(|name| {
            cases::ALL.iter().find(|c| c.name == name).ok_or_else(|| {
                let known: Vec<&str> = cases::ALL.iter().map(|c| c.name).collect();
                format!("no validation case {name:?}; the cases: {}", known.join(", "))
            })
        })
        .collect()
}

/// Every band not met: each run's failing metrics and failed runs, and each failing
/// convergence check, in words.
pub fn failing(runs: &[Run]) -> Vec<String> {
    let mut failing = Vec::new();
    for run in runs {
        match &run.measured {
            Ok(measured) => failing.extend(
                measured
                    .metrics
                    .iter()
                    .filter(|m| m.passes() == Some(false))
                    .map(|m| format!("{} at {}: {} = {}", run.case, run.resolution, m.name, m.value)),
            ),
            Err(e) => failing.push(format!("{} at {}: {e}", run.case, run.resolution)),
        }
    }
    failing.extend(
        convergence_checks(runs)
            .iter()
            .filter(|c| !c.holds)
            .map(|c| format!("{}: {} grows with resolution", c.case, c.metric)),
    );
    failing
}
