//! `talus run` and `talus resume`: a run set up in its output folder, from the scene or from
//! the folder's checkpoint, then stepped by the [`Runner`] with a progress bar.

use super::{Failure, Terminal, build, prepare_output, read_overridden, use_threads};
use crate::checkpoint::Checkpoint;
use crate::recording::Recorder;
use crate::runner::{CHECKPOINT_FILE, Output, RECORDING_FILE, RunFolder, Runner, SCENE_FILE};
use crate::scene::Scene;
use crate::simulation::Simulation;
use std::path::{Path, PathBuf};

/// The options of `talus run`.
#[derive(Default)]
pub struct RunOptions {
    /// The scene file; `None`: the default scene.
    pub scene: Option<PathBuf>,
    /// The output folder; `None`: out/<scene name>.
    pub out: Option<PathBuf>,
    /// The end time (s), instead of the scene's.
    pub until: Option<f64>,
    pub threads: Option<usize>,
    /// Replace an existing output folder.
    pub force: bool,
    /// End with the table of where the time went.
    pub profile: bool,
    pub checkpoint_every: Option<f64>,
    /// Scene overrides, PATH=VALUE.
    pub set: Vec<String>,
}

/// The options of `talus resume`.
pub struct ResumeOptions {
    /// The output folder of the run.
    pub out: PathBuf,
    /// The end time (s), instead of the run's.
    pub until: Option<f64>,
    pub threads: Option<usize>,
    /// End with the table of where the time went (the resumed part only).
    pub profile: bool,
    /// The checkpoint interval; `None`: the run's.
    pub checkpoint_every: Option<f64>,
}

pub fn run(options: RunOptions) -> Result<(), Failure> {
    let (path, text, mut scene) = read_overridden(options.scene.as_deref(), &options.set)?;
    // The scene as declared: --until sets how far this run goes (kept in its checkpoints),
    // not the scene's end, so that probe times past it still validate when it is read back.
    let resolved = scene.to_ron();
    if let Some(until) = options.until {
        scene.end_time = positive("--until", until)?;
        within_bounds(&scene)?;
    }
    let checkpoint_every = options
        .checkpoint_every
        .map(|t| positive("--checkpoint-every", t))
        .transpose()?;
    use_threads(options.threads)?;
    // Build first: a scene that cannot be built leaves no output folder behind.
    let mut sim = build(&path, &text, &scene)?;
    let out = options.out.unwrap_or_else(|| Path::new("out").join(&scene.name));
    prepare_output(&out, options.force)?;
    let scene_file = out.join(SCENE_FILE);
    std::fs::write(&scene_file, &resolved)
        .map_err(|e| Failure::Other(format!("cannot write {}: {e}", scene_file.display())))?;
    let recorder = Recorder::create(
        &out.join(RECORDING_FILE),
        &scene.name,
        &resolved,
        sim.point_fields(),
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    sim.start_recording(recorder, scene.output_interval);
    let folder = RunFolder {
        path: &out,
        resolved: &resolved,
        checkpoint_every,
        reference_dir: path.parent().unwrap_or(Path::new(".")),
    };
    run_in(folder, &scene, &mut sim, options.profile)
}

pub fn resume(options: ResumeOptions) -> Result<(), Failure> {
    let out = options.out;
    let checkpoint = Checkpoint::read(&out.join(CHECKPOINT_FILE)).map_err(Failure::Other)?;
    let scene_path = out.join(SCENE_FILE);
    let mut scene = Scene::parse(&scene_path, &checkpoint.scene_ron)?;
    scene.end_time = match options.until {
        Some(until) => positive("--until", until)?,
        None => checkpoint.end_time,
    };
    within_bounds(&scene)?;
    if scene.end_time <= checkpoint.time() {
        return Err(Failure::Other(format!(
            "the checkpoint is at t = {} s, at or past the end time {} s: pass --until to go further",
            checkpoint.time(),
            scene.end_time
        )));
    }
    let checkpoint_every = match options.checkpoint_every {
        Some(t) => Some(positive("--checkpoint-every", t)?),
        None => checkpoint.checkpoint_every,
    };
    use_threads(options.threads)?;
    let mut sim = build(&scene_path, &checkpoint.scene_ron, &scene)?;
    checkpoint.restore(&mut sim).map_err(Failure::Other)?;
    let written = checkpoint
        .recorded()
        .ok_or_else(|| Failure::Other("the checkpoint's run was not recorded".into()))?;
    let recorder = Recorder::resume(
        &out.join(RECORDING_FILE),
        &scene.name,
        &checkpoint.scene_ron,
        sim.point_fields(),
        written,
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    sim.resume_recording(recorder).map_err(Failure::Other)?;
    eprintln!(
        "talus: resuming {} at t = {} s (step {})",
        out.display(),
        checkpoint.time(),
        checkpoint.steps()
    );
    let folder = RunFolder {
        path: &out,
        resolved: &checkpoint.scene_ron,
        checkpoint_every,
        reference_dir: &out,
    };
    run_in(folder, &scene, &mut sim, options.profile)
}

/// Runs `sim` to the end time of `scene` in `folder`, with a progress bar.
fn run_in(folder: RunFolder, scene: &Scene, sim: &mut Simulation, profile: bool) -> Result<(), Failure> {
    // The whole run on a worker of the pool, so that each step starts inside it: from this
    // thread every step would hand itself to the pool and wait for it (`Simulation::step`),
    // two context switches a step, which small scenes on one thread feel most.
    rayon::scope(|_| {
        Runner::new(scene)
            .writing(Output::Folder(folder))
            .run(sim, &mut Terminal::new(profile))
    })?;
    Ok(())
}

/// Whether a run to the end `--until` set can finish (the scene's own end was checked with
/// the scene).
fn within_bounds(scene: &Scene) -> Result<(), Failure> {
    scene.check_run_length().map_err(|(field, message)| {
        Failure::Other(format!("--until {:e}: {field}: {message}", scene.end_time))
    })
}

/// A command-line time that must be positive and finite.
fn positive(flag: &str, value: f64) -> Result<f64, Failure> {
    if value.is_finite() && value > 0.0 {
        Ok(value)
    } else {
        Err(Failure::Other(format!("{flag} must be > 0 s, got {value}")))
    }
}
