//! The bodies of the `talus` commands, which `src/main.rs` parses and dispatches: each
//! takes its options and returns a [`Failure`] that says what went wrong and which exit code
//! it maps to. What they share: reading a scene with its overrides, building it, the worker
//! threads, the output folder and the reports written to standard output.

mod check;
mod recordings;
mod run;
mod studies;
mod terminal;

pub use check::{bench, check};
pub use recordings::{ExportFormat, ExportOptions, export, inspect};
pub use run::{ResumeOptions, RunOptions, resume, run};
pub use studies::{StudyOptions, ValidateOptions, study, validate};
pub use terminal::Terminal;

use crate::runner::Stop;
use crate::scene::{Scene, SceneError};
use crate::simulation::Simulation;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// The scene run when no scene is named: the classic 2D water dam break.
const DEFAULT_SCENE: &str = "scenes/dam_break_water.ron";
const DEFAULT_SCENE_TEXT: &str = include_str!("../../scenes/dam_break_water.ron");

/// Why a command failed, with the exit code it maps to.
pub enum Failure {
    /// A scene that cannot be used (exit 2).
    Scene(Box<SceneError>),
    /// Anything else (exit 1).
    Other(String),
    /// A system stopped the run, e.g. the blow-up guard (exit 3).
    Halted(String),
    /// Ctrl-C or SIGTERM (exit 130).
    Interrupted(String),
}

impl Failure {
    /// Prints the failure to standard error; returns its exit code.
    pub fn report(self) -> ExitCode {
        match self {
            Failure::Scene(e) => {
                eprintln!("{:?}", miette::Report::new(*e));
                ExitCode::from(2)
            }
            Failure::Other(message) => {
                eprintln!("error: {message}");
                ExitCode::from(1)
            }
            Failure::Halted(message) => {
                eprintln!("error: {message}");
                ExitCode::from(3)
            }
            Failure::Interrupted(message) => {
                eprintln!("talus: {message}");
                ExitCode::from(130)
            }
        }
    }
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Self {
        Failure::Scene(Box::new(e))
    }
}

impl From<Stop> for Failure {
    fn from(stop: Stop) -> Self {
        match stop {
            Stop::Halted { .. } => Failure::Halted(stop.to_string()),
            Stop::Interrupted(message) => Failure::Interrupted(message),
            Stop::Failed(message) => Failure::Other(message),
        }
    }
}

/// Reads a scene, or the built-in default when `path` is `None` and the file is absent.
fn read_scene(path: Option<&Path>) -> Result<(PathBuf, String, Scene), Failure> {
    let path = path.map_or_else(|| PathBuf::from(DEFAULT_SCENE), Path::to_path_buf);
    let text = match std::fs::read_to_string(&path) {
        Ok(text) => text,
        Err(_) if path == Path::new(DEFAULT_SCENE) => DEFAULT_SCENE_TEXT.to_string(),
        Err(e) => return Err(SceneError::unreadable(&path, &e).into()),
    };
    let scene = Scene::parse(&path, &text)?;
    Ok((path, text, scene))
}

/// Reads a scene and applies `--set` overrides; a bad override is a scene error.
fn read_overridden(path: Option<&Path>, set: &[String]) -> Result<(PathBuf, String, Scene), Failure> {
    let (path, text, scene) = read_scene(path)?;
    let scene = scene.with_overrides(set).map_err(|message| SceneError {
        file: path.clone(),
        source: String::new(),
        span: None,
        field: None,
        message,
    })?;
    Ok((path, text, scene))
}

/// Builds the simulation; setup errors are reported at their field in the scene text.
fn build(path: &Path, text: &str, scene: &Scene) -> Result<Simulation, Failure> {
    Simulation::new(scene).map_err(|e| Scene::field_error(path, text, &e.field, e.message).into())
}

fn use_threads(threads: Option<usize>) -> Result<(), Failure> {
    if let Some(threads) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build_global()
            .map_err(|e| Failure::Other(format!("cannot start {threads} threads: {e}")))?;
    }
    Ok(())
}

/// Creates the output folder; an existing non-empty one needs `force`.
fn prepare_output(out: &Path, force: bool) -> Result<(), Failure> {
    let occupied = std::fs::read_dir(out).is_ok_and(|mut entries| entries.next().is_some());
    if occupied {
        if !force {
            return Err(Failure::Other(format!(
                "the output folder {} exists and is not empty; pass --force to replace it, or --out to choose another",
                out.display()
            )));
        }
        std::fs::remove_dir_all(out)
            .map_err(|e| Failure::Other(format!("cannot clear {}: {e}", out.display())))?;
    }
    std::fs::create_dir_all(out).map_err(|e| Failure::Other(format!("cannot create {}: {e}", out.display())))
}

/// Writes a report to standard output; a closed pipe (`talus check SCENE | head`) is not an
/// error worth a panic.
fn emit(report: &str) {
    let _ = std::io::stdout().write_all(report.as_bytes());
}
