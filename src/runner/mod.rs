//! A run of a simulation to its end time, as `talus run`, `talus resume` and `talus study`
//! make it: the steps (landing on the times a measurement samples), the systems' warnings,
//! the checkpoint cadence, a stop request (Ctrl-C, SIGTERM: `crate::interrupt`), and at the
//! end the closed recording, the probes' files and the report. What it does is told to an
//! [`Observer`]: the command line draws a progress bar (`crate::commands::terminal`), a
//! study or a test passes [`Silent`].

mod folder;

pub use folder::{CHECKPOINT_FILE, INCOMPLETE_FILE, RECORDING_FILE, RunFolder, SCENE_FILE};

use crate::interrupt::Interrupt;
use crate::parameters::SimClock;
use crate::scene::Scene;
use crate::simulation::Simulation;
use std::path::Path;
use std::sync::{Mutex, OnceLock};
use std::time::Instant;

/// Hears how a run goes. Every method does nothing unless implemented.
pub trait Observer {
    /// Stepping begins, at the simulation's time, towards `end_time`.
    fn started(&mut self, _sim: &Simulation, _end_time: f64) {}
    /// A step was taken.
    fn stepped(&mut self, _sim: &Simulation) {}
    /// A system raised a warning.
    fn warning(&mut self, _warning: &str) {}
    /// Stepping is over: the run reached its end, or was halted or interrupted.
    fn stopped(&mut self) {}
    /// A line about the run: where it goes, how far it went, which files it wrote.
    fn note(&mut self, _line: &str) {}
    /// The run is over and its files are written.
    fn finished(&mut self, _sim: &Simulation) {}
}

/// An observer that hears nothing.
pub struct Silent;

impl Observer for Silent {}

/// Why a run ended before its end time, or could not be finished.
#[derive(Clone, Debug, PartialEq)]
pub enum Stop {
    /// A system stopped the run at `time`, e.g. the blow-up guard.
    Halted { time: f64, reason: String },
    /// A stop was requested (Ctrl-C, SIGTERM): where the run is and how to continue it.
    Interrupted(String),
    /// A file of the run could not be written.
    Failed(String),
}

impl std::fmt::Display for Stop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Stop::Halted { time, reason } => write!(f, "the run stopped at t = {time:.4} s: {reason}"),
            Stop::Interrupted(message) | Stop::Failed(message) => f.write_str(message),
        }
    }
}

/// What a finished run took.
#[derive(Clone, Copy, Debug)]
pub struct Summary {
    /// Steps taken by this run (a resumed run's since its checkpoint).
    pub steps: u64,
    /// Particles at the start of the run, of every kind.
    pub particles: usize,
    /// Wall time of the stepping (s), set-up and files excluded.
    pub wall_seconds: f64,
}

/// Where a run writes.
pub enum Output<'a> {
    /// Nowhere.
    Nothing,
    /// The probes' files, into this folder (made if need be); a probe that cannot be written
    /// fails the run.
    Probes(&'a Path),
    /// A run's output folder, as `talus run` makes it ([`RunFolder`]).
    Folder(RunFolder<'a>),
}

/// Runs simulations of one scene to its end time (`Scene::end_time`), writing `output`.
pub struct Runner<'a> {
    scene: &'a Scene,
    output: Output<'a>,
}

impl<'a> Runner<'a> {
    /// A run of `scene` that writes nothing.
    pub fn new(scene: &'a Scene) -> Self {
        Runner {
            scene,
            output: Output::Nothing,
        }
    }

    /// The same run, writing `output`.
    pub fn writing(self, output: Output<'a>) -> Self {
        Runner { output, ..self }
    }

    /// The scene run.
    pub fn scene(&self) -> &'a Scene {
        self.scene
    }

    /// Steps `sim` (built from the scene) to the end time and writes the run's output.
    pub fn run(&self, sim: &mut Simulation, observer: &mut dyn Observer) -> Result<Summary, Stop> {
        self.run_sampled(sim, observer, &[], &mut |_| {})
    }

    /// As [`Runner::run`], and on the way the steps land on each of `times` (s, in order; one
    /// already passed is sampled at once), where `sample` looks at the simulation.
    ///
    /// With a [`RunFolder`], Ctrl-C and SIGTERM stop the run: the first stops it within about
    /// a second (`crate::interrupt`), a second one exits the process with code 130.
    pub fn run_sampled(
        &self,
        sim: &mut Simulation,
        observer: &mut dyn Observer,
        times: &[f64],
        sample: &mut dyn FnMut(&Simulation),
    ) -> Result<Summary, Stop> {
        let end_time = self.scene.end_time;
        let folder = match &self.output {
            Output::Folder(folder) => Some(folder),
            _ => None,
        };
        let (material, wall, ghost) = sim.particle_counts();
        if let Some(folder) = folder {
            folder.mark_running(sim)?;
            stop_on_signals(sim.interrupt())?;
            observer.note(&format!(
                "{} ({material} material, {wall} wall, {ghost} ghost particles) to t = {end_time} s -> {}",
                self.scene.name,
                folder.path.display()
            ));
        }
        observer.started(sim, end_time);
        let started = Instant::now();
        let mut stepping = Stepping {
            folder,
            end_time,
            checkpoint_due: folder
                .and_then(|f| f.checkpoint_every)
                .map(|every| next_checkpoint(sim.time(), every)),
            saved_at: None,
            steps: 0,
        };
        let outcome = times
            .iter()
            .try_for_each(|&time| {
                stepping.step_to(time, sim, observer)?;
                sample(sim);
                Ok(())
            })
            .and_then(|()| stepping.step_to(end_time, sim, observer));
        if let Err(failed @ Stop::Failed(_)) = outcome {
            return Err(failed);
        }
        observer.stopped();
        // A checkpoint at the end lets `talus resume --until` extend a finished run.
        if let Some(folder) = folder
            && outcome.is_ok()
            && folder.checkpoint_every.is_some()
            && stepping.saved_at != Some(sim.time())
        {
            folder.save(sim, end_time)?;
        }
        sim.finish_recording().map_err(|e| Stop::Failed(e.to_string()))?;
        let summary = Summary {
            steps: stepping.steps,
            particles: material + wall + ghost,
            wall_seconds: started.elapsed().as_secs_f64(),
        };
        match &self.output {
            Output::Nothing => {}
            Output::Probes(dir) => {
                if outcome.is_ok() {
                    std::fs::create_dir_all(dir)
                        .map_err(|e| Stop::Failed(format!("cannot create {}: {e}", dir.display())))?;
                    for probe in crate::probes::write_all(self.scene, sim, dir) {
                        probe
                            .written
                            .map_err(|e| Stop::Failed(format!("probe {}: {e}", probe.name)))?;
                    }
                }
            }
            Output::Folder(folder) => {
                folder.note_summary(sim, &summary, observer);
                // The probes' files and the report are left to the run that finishes this
                // one (`talus resume`): drawn from a long recording, they take far longer
                // than the second in which a stop request ends a run.
                if !matches!(outcome, Err(Stop::Interrupted(_))) {
                    folder.write_files(self.scene, sim, observer);
                }
            }
        }
        observer.finished(sim);
        if let Output::Folder(folder) = &self.output {
            match &outcome {
                Ok(()) => folder.mark_complete()?,
                Err(stop) => folder.mark_stopped(stop)?,
            }
        }
        outcome.map(|()| summary)
    }
}

/// The state of a run's stepping.
struct Stepping<'f, 'a> {
    folder: Option<&'f RunFolder<'a>>,
    /// The run's end time (s), saved in its checkpoints.
    end_time: f64,
    /// When the next checkpoint is due (s of simulated time), with a checkpoint interval.
    checkpoint_due: Option<f64>,
    /// When the last checkpoint was written.
    saved_at: Option<f64>,
    steps: u64,
}

impl Stepping<'_, '_> {
    /// Steps `sim` until its time reaches `time`, the last step landing on it; on the way
    /// passes on the warnings and writes the checkpoints due.
    fn step_to(&mut self, time: f64, sim: &mut Simulation, observer: &mut dyn Observer) -> Result<(), Stop> {
        sim.world.resource_mut::<SimClock>().stop_at = time;
        while sim.time() < time * (1.0 - 1e-12) {
            if let Err(reason) = sim.step() {
                if sim.interrupt().requested() {
                    return Err(Stop::Interrupted(self.interrupted(sim)?));
                }
                sim.record_final_frame();
                return Err(Stop::Halted {
                    time: sim.time(),
                    reason,
                });
            }
            self.steps += 1;
            for warning in sim.take_warnings() {
                observer.warning(&warning);
            }
            if let (Some(folder), Some(due)) = (self.folder, self.checkpoint_due)
                && sim.time() >= due * (1.0 - 1e-12)
            {
                folder.save(sim, self.end_time)?;
                self.saved_at = Some(sim.time());
                self.checkpoint_due = folder
                    .checkpoint_every
                    .map(|every| next_checkpoint(sim.time(), every));
            }
            observer.stepped(sim);
        }
        Ok(())
    }

    /// Ends a run stopped on request: in a folder, a checkpoint of the last complete step
    /// unless the step under way was abandoned (its half-updated state is not saved, and the
    /// last checkpoint written stays the one to resume from). Returns what INCOMPLETE says.
    fn interrupted(&self, sim: &mut Simulation) -> Result<String, Stop> {
        let Some(folder) = self.folder else {
            return Ok(match sim.abandoned_step() {
                Some(t) => format!("interrupted at t = {t:.6} s, in a step abandoned half way"),
                None => format!("interrupted at t = {:.6} s", sim.time()),
            });
        };
        if sim.abandoned_step().is_none() && self.saved_at != Some(sim.time()) {
            folder.save(sim, self.end_time)?;
        }
        Ok(folder.interrupted(sim, self.saved_at))
    }
}

/// When the first checkpoint after `t` is due, every `every` seconds of simulated time.
fn next_checkpoint(t: f64, every: f64) -> f64 {
    every * ((t / every + 1e-9).floor() + 1.0)
}

/// Lets Ctrl-C and SIGTERM request `interrupt` to stop, from now on (the handler is installed
/// once per process, for the run under way): a second request exits at once with code 130.
fn stop_on_signals(interrupt: Interrupt) -> Result<(), Stop> {
    static UNDER_WAY: Mutex<Option<Interrupt>> = Mutex::new(None);
    static HANDLER: OnceLock<Result<(), String>> = OnceLock::new();
    *UNDER_WAY.lock().unwrap_or_else(|e| e.into_inner()) = Some(interrupt);
    HANDLER
        .get_or_init(|| {
            ctrlc::set_handler(|| {
                let under_way = UNDER_WAY.lock().unwrap_or_else(|e| e.into_inner());
                if under_way.as_ref().is_some_and(Interrupt::request) {
                    std::process::exit(130);
                }
            })
            .map_err(|e| format!("cannot handle Ctrl-C: {e}"))
        })
        .clone()
        .map_err(Stop::Failed)
}
