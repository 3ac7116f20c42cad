//! A run's output folder, as `talus run` and `talus resume` write it: the resolved scene,
//! the recording, the checkpoint, the probes' files and the report, and while the run is not
//! complete an INCOMPLETE file that says why (running, interrupted, killed or stopped).

use super::{Observer, Stop, Summary};
use crate::checkpoint::Checkpoint;
use crate::probes::{self, ProbeFiles};
use crate::scene::Scene;
use crate::simulation::Simulation;
use std::path::{Path, PathBuf};

/// The resolved scene: every default written out, every override applied.
pub const SCENE_FILE: &str = "scene.ron";
pub const RECORDING_FILE: &str = "recording.mcap";
pub const CHECKPOINT_FILE: &str = "checkpoint.talus";
/// Present while a run is not complete (running, interrupted, killed or stopped), with why.
pub const INCOMPLETE_FILE: &str = "INCOMPLETE";

/// An output folder and what a run keeps in it.
pub struct RunFolder<'a> {
    pub path: &'a Path,
    /// The resolved scene, as written to scene.ron and into checkpoints.
    pub resolved: &'a str,
    /// Write a checkpoint every so many seconds of simulated time, and at the end.
    pub checkpoint_every: Option<f64>,
    /// The folder a reference's data file is named from: the scene file's (the output folder
    /// on resume, where scene.ron is).
    pub reference_dir: &'a Path,
}

impl RunFolder<'_> {
    fn file(&self, name: &str) -> PathBuf {
        self.path.join(name)
    }

    /// Marks the run incomplete, running since the simulation's time.
    pub(super) fn mark_running(&self, sim: &Simulation) -> Result<(), Stop> {
        self.write_incomplete(&format!(
            "running since t = {} s (process {})",
            sim.time(),
            std::process::id()
        ))
    }

    /// Marks the run complete.
    pub(super) fn mark_complete(&self) -> Result<(), Stop> {
        let incomplete = self.file(INCOMPLETE_FILE);
        std::fs::remove_file(&incomplete)
            .map_err(|e| Stop::Failed(format!("cannot remove {}: {e}", incomplete.display())))
    }

    /// Marks the run stopped, saying why.
    pub(super) fn mark_stopped(&self, stop: &Stop) -> Result<(), Stop> {
        self.write_incomplete(&stop.to_string())
    }

    fn write_incomplete(&self, why: &str) -> Result<(), Stop> {
        let path = self.file(INCOMPLETE_FILE);
        std::fs::write(&path, format!("{why}\n"))
            .map_err(|e| Stop::Failed(format!("cannot write {}: {e}", path.display())))
    }

    /// Writes the checkpoint of `sim`, a run to `end_time`.
    pub(super) fn save(&self, sim: &mut Simulation, end_time: f64) -> Result<(), Stop> {
        Checkpoint::capture(sim, self.resolved, end_time, self.checkpoint_every)
            .and_then(|checkpoint| checkpoint.write(&self.file(CHECKPOINT_FILE)))
            .map_err(Stop::Failed)
    }

    /// What INCOMPLETE says of a run stopped on request, its last checkpoint written at
    /// `saved_at` (after the last complete step, unless that step was abandoned).
    pub(super) fn interrupted(&self, sim: &Simulation, saved_at: Option<f64>) -> String {
        let checkpoint = self.file(CHECKPOINT_FILE);
        let Some(t) = sim.abandoned_step() else {
            return format!(
                "interrupted at t = {:.6} s; the checkpoint {} continues it: talus resume {}",
                sim.time(),
                checkpoint.display(),
                self.path.display()
            );
        };
        let resume = if checkpoint.exists() {
            let when = saved_at.map_or(String::new(), |at| format!(" (t = {at:.6} s)"));
            format!(
                "the last checkpoint, {}{when}, continues it: talus resume {}",
                checkpoint.display(),
                self.path.display()
            )
        } else {
            "no checkpoint was written (--checkpoint-every T writes them)".to_string()
        };
        format!("interrupted at t = {t:.6} s, in a step abandoned half way (not saved); {resume}")
    }

    /// Tells `observer` how far the run went, how fast, and where its recording is.
    pub(super) fn note_summary(&self, sim: &Simulation, summary: &Summary, observer: &mut dyn Observer) {
        // An abandoned step is not one of the run's.
        let reached = sim.abandoned_step().unwrap_or(sim.time());
        observer.note(&format!(
            "{} steps to t = {reached:.4} s in {:.1} s ({:.2e} particle-steps/s); {}recording {}",
            summary.steps,
            summary.wall_seconds,
            summary.steps as f64 * summary.particles as f64 / summary.wall_seconds.max(1e-9),
            crate::report::lost_particles(sim).map_or(String::new(), |lost| format!("{lost}; ")),
            self.file(RECORDING_FILE).display()
        ));
    }

    /// Writes the probes' files, the `Fields` probes' images, the surge front and the report,
    /// telling `observer` of each (a file that cannot be written is told, and the rest go on).
    pub(super) fn write_files(&self, scene: &Scene, sim: &Simulation, observer: &mut dyn Observer) {
        let files = probes::write_all(scene, sim, self.path);
        for probe in &files {
            match &probe.written {
                Ok(paths) => {
                    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
                    observer.note(&format!("probe {}: {}", probe.name, names.join(", ")));
                }
                Err(e) => observer.note(&format!("probe {}: {e}", probe.name)),
            }
        }
        let fields = probes::write_fields(scene, &self.file(RECORDING_FILE), self.path);
        for probe in &fields {
            match &probe.images {
                Ok(images) => {
                    let drawn = images.iter().filter(|image| image.frame.is_some()).count();
                    observer.note(&format!(
                        "fields {}: {drawn} of {} images in {}",
                        probe.name,
                        images.len(),
                        self.path.display()
                    ));
                }
                Err(e) => observer.note(&format!("fields {}: {e}", probe.name)),
            }
        }
        let surge = probes::write_surge_front(scene, sim, self.reference_dir, self.path);
        match &surge {
            Some(ProbeFiles { name, written: Ok(_) }) => {
                observer.note(&format!("surge front: {name} in {}", self.path.display()))
            }
            Some(ProbeFiles { written: Err(e), .. }) => observer.note(&format!("surge front: {e}")),
            None => {}
        }
        match crate::report::write(scene, sim, &files, &fields, surge.as_ref(), self.path) {
            Ok(path) => observer.note(&format!("report {}", path.display())),
            Err(e) => observer.note(&format!("report: {e}")),
        }
    }
}
