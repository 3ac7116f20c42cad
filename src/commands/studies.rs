//! `talus study` and `talus validate`: runs measured against references, and the tables,
//! plots and reports written of them.

use super::{Failure, emit, prepare_output, read_overridden, use_threads};
use crate::study::{self, Variation};
use crate::validation::{self, Tier, report};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options of `talus study`.
pub struct StudyOptions {
    /// The scene file, with a `reference`.
    pub scene: PathBuf,
    /// The varied parameters, PATH=v1,v2,...
    pub vary: Vec<String>,
    /// Overrides of every run, PATH=VALUE.
    pub set: Vec<String>,
    /// The output folder; `None`: out/<scene name>-study.
    pub out: Option<PathBuf>,
    /// Replace an existing output folder.
    pub force: bool,
    pub threads: Option<usize>,
}

/// The options of `talus validate`.
pub struct ValidateOptions {
    /// The cases to run; none: every case.
    pub cases: Vec<String>,
    /// The coarse tier.
    pub quick: bool,
    /// List the cases and exit.
    pub list: bool,
    /// The report's path.
    pub report: PathBuf,
    /// Runs at once; `None`: one per core.
    pub workers: Option<usize>,
    /// Threads of each run.
    pub threads: usize,
    /// Overrides of every case's scene, PATH=VALUE.
    pub set: Vec<String>,
}

pub fn study(options: StudyOptions) -> Result<(), Failure> {
    let (path, _, scene) = read_overridden(Some(&options.scene), &options.set)?;
    if scene.reference.is_none() {
        return Err(Failure::Other(format!(
            "{}: a study measures against the scene's `reference`, and this scene has none",
            path.display()
        )));
    }
    let variations = options
        .vary
        .iter()
        .map(|v| Variation::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Other)?;
    use_threads(options.threads)?;
    let out = options
        .out
        .unwrap_or_else(|| Path::new("out").join(format!("{}-study", scene.name)));
    prepare_output(&out, options.force)?;
    // The base scene has its overrides already; the runs add the varied values.
    let runs = study::run_study(&scene, &path, &[], &variations, Some(&out), |line| {
        eprintln!("talus: {line}")
    })
    .map_err(Failure::Other)?;
    let paths = study::write(&scene.name, &runs, &out).map_err(Failure::Other)?;
    emit(&study::markdown(&scene.name, &runs));
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    eprintln!("talus: study written to {}", names.join(", "));
    Ok(())
}

pub fn validate(options: ValidateOptions) -> Result<(), Failure> {
    let cases = validation::select(&options.cases).map_err(Failure::Other)?;
    let tier = if options.quick { Tier::Quick } else { Tier::Full };
    if options.list {
        for case in &cases {
            let list = |r: &[f64]| r.iter().map(|v| v.to_string()).collect::<Vec<_>>().join(", ");
            emit(&format!(
                "{}: {} ({}); {} = quick [{}], full [{}]\n",
                case.name,
                case.title,
                case.reference,
                case.resolution,
                list(case.quick),
                list(case.full)
            ));
        }
        return Ok(());
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let run_options = validation::Options {
        overrides: options.set.clone(),
        workers: options.workers.unwrap_or(cores / options.threads.max(1)).max(1),
        threads: options.threads.max(1),
    };
    let started = Instant::now();
    let runs = validation::run(&cases, tier, &run_options, &|line| {
        eprintln!("talus validate: {line}")
    });
    let command: Vec<String> = std::env::args()
        .skip(1)
        .map(|a| if a.contains(' ') { format!("'{a}'") } else { a })
        .collect();
    let header = report::Header {
        command: format!("talus {}", command.join(" ")),
        tier,
        wall_time: started.elapsed().as_secs_f64(),
        workers: run_options.workers,
        threads: run_options.threads,
    };
    if let Some(parent) = options.report.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::Other(format!("cannot create {}: {e}", parent.display())))?;
    }
    report::write(&options.report, &cases, &runs, &header).map_err(Failure::Other)?;
    let failing = validation::failing(&runs);
    eprintln!(
        "talus validate: {} runs in {:.0} s; {}; report {}",
        runs.len(),
        header.wall_time,
        if failing.is_empty() {
            "every band met".to_string()
        } else {
            format!("{} bands not met", failing.len())
        },
        options.report.display()
    );
    Ok(())
}
