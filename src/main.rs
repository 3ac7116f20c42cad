//! The `talus` command line: run, resume, check and inspect scenes and recordings, and export
//! recordings for ParaView, CSV readers and as PNG images.

use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::{Duration, Instant};
use talus::checkpoint::Checkpoint;
use talus::export;
use talus::recording::{self, Recorder};
use talus::scene::SceneError;
use talus::{Scene, Simulation};

/// The scene run when no scene is named: the classic 2D water dam break.
const DEFAULT_SCENE: &str = "scenes/dam_break_water.ron";
const DEFAULT_SCENE_TEXT: &str = include_str!("../scenes/dam_break_water.ron");
/// The files of an output folder.
const SCENE_FILE: &str = "scene.ron";
const RECORDING_FILE: &str = "recording.mcap";
const CHECKPOINT_FILE: &str = "checkpoint.talus";
/// Present while a run is not complete (running, interrupted, killed or stopped), with why.
const INCOMPLETE_FILE: &str = "INCOMPLETE";

#[derive(Parser)]
#[command(
    name = "talus",
    version,
    about = "Dense granular flows with WC-MPS and mu(I), in 2D"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Runs a scene and records it to OUT/recording.mcap.
    Run(RunArgs),
    /// Continues a run from the checkpoint in its output folder (written by
    /// `--checkpoint-every`, or by Ctrl-C), as if it had never stopped.
    Resume(ResumeArgs),
    /// Parses and validates a scene; prints particle counts, n0, lambda, dt, the schedule and
    /// an estimate of the run time.
    Check {
        /// The scene file (RON).
        scene: PathBuf,
        /// Override a scene value, PATH=VALUE (as for `run`).
        #[arg(long = "set", value_name = "PATH=VALUE")]
        set: Vec<String>,
    },
    /// Runs a scene once per value of the varied parameters and writes the table and plot of
    /// its error against the scene's `reference` versus wall time.
    Study(StudyArgs),
    /// Runs the validation cases (scenes/validation/) against their references and writes
    /// the report: per case, the runs against the reference, every metric against its band,
    /// and the error against wall time.
    Validate(ValidateArgs),
    /// Prints what a recording holds: channels, frames, time span.
    Inspect {
        /// The .mcap file.
        recording: PathBuf,
    },
    /// Times every system of a granular column collapse (mu(I), explicit) of about N
    /// particles after a warm-up; prints ns per particle, pairs per second and shares.
    Bench {
        /// About how many particles (material, wall and ghost).
        #[arg(long, default_value_t = 40_000)]
        particles: usize,
        /// Worker threads. Default: all cores.
        #[arg(long)]
        threads: Option<usize>,
        /// Steps timed.
        #[arg(long, default_value_t = 100)]
        steps: usize,
    },
    /// Converts a recording: for ParaView (a .vtp file per particle frame and a .pvd
    /// collection), to CSV (the scalar time series; with --frames the point fields of every
    /// frame), or to PNG images of particle frames coloured by a field.
    Export(ExportArgs),
}

#[derive(clap::Args)]
struct ExportArgs {
    /// The .mcap file.
    recording: PathBuf,
    /// What to write.
    #[arg(long, value_enum)]
    to: ExportFormat,
    /// Output folder. Default: vtk/, csv/ or png/ beside the recording.
    #[arg(long)]
    out: Option<PathBuf>,
    /// CSV: also one file of the point fields per particle frame.
    #[arg(long)]
    frames: bool,
    /// PNG: the point field that colours the particles: speed, pressure, kind, and for mu(I)
    /// recordings mu, inertial_number, regime.
    #[arg(long)]
    field: Option<String>,
    /// PNG: times (s), comma-separated; the frame nearest to each is rendered. Default: 6
    /// frames evenly spaced from the first to the last.
    #[arg(long, value_delimiter = ',', value_name = "T1,T2,...")]
    times: Option<Vec<f64>>,
}

#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
enum ExportFormat {
    Vtk,
    Csv,
    Png,
}

#[derive(clap::Args, Default)]
struct RunArgs {
    /// The scene file (RON). Default: scenes/dam_break_water.ron.
    scene: Option<PathBuf>,
    /// Output folder. Default: out/<scene name>.
    #[arg(long)]
    out: Option<PathBuf>,
    /// End time (s), instead of the scene's end_time.
    #[arg(long)]
    until: Option<f64>,
    /// Worker threads. Default: all cores.
    #[arg(long)]
    threads: Option<usize>,
    /// Replace an existing output folder.
    #[arg(long)]
    force: bool,
    /// End with a table of where the time went, system by system.
    #[arg(long)]
    profile: bool,
    /// Write OUT/checkpoint.talus every T seconds of simulated time (Ctrl-C writes one too,
    /// unless it abandons a long step).
    #[arg(long, value_name = "T")]
    checkpoint_every: Option<f64>,
    /// Override a scene value, e.g. `--set particle_spacing=0.002 --set
    /// material.rheology.mu_s=0.4` (dotted field names; array indices; JSON values or bare
    /// words for variants). Repeatable.
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
}

#[derive(clap::Args)]
struct StudyArgs {
    /// The scene file (RON), with a `reference`.
    scene: PathBuf,
    /// A parameter and its values, PATH=v1,v2,... (paths as for --set). Several --vary of
    /// one length vary together: run k takes value k of each.
    #[arg(long, value_name = "PATH=V1,V2,...", required = true)]
    vary: Vec<String>,
    /// Override a scene value in every run, PATH=VALUE (as for `run`).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
    /// Output folder. Default: out/<scene name>-study.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Replace an existing output folder.
    #[arg(long)]
    force: bool,
    /// Worker threads. Default: all cores.
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(clap::Args)]
struct ValidateArgs {
    /// Cases to run (default: every case of the full run; `--list` names them).
    cases: Vec<String>,
    /// The coarse tier: a few minutes; the test suite runs it.
    #[arg(long)]
    quick: bool,
    /// List the cases, their references and resolutions, and exit.
    #[arg(long)]
    list: bool,
    /// The report's path; its images go to the folder of the same name without `.md`.
    #[arg(long, default_value = "out/validation/report.md")]
    report: PathBuf,
    /// Runs at once, each on its own threads. Default: one per core.
    #[arg(long)]
    workers: Option<usize>,
    /// Threads of each run.
    #[arg(long, default_value_t = 1)]
    threads: usize,
    /// Override a value of every case's scene, PATH=VALUE (as for `run`).
    #[arg(long = "set", value_name = "PATH=VALUE")]
    set: Vec<String>,
}

#[derive(clap::Args)]
struct ResumeArgs {
    /// The output folder of the run (holding checkpoint.talus and recording.mcap).
    out: PathBuf,
    /// End time (s), instead of the run's.
    #[arg(long)]
    until: Option<f64>,
    /// Worker threads. Default: all cores.
    #[arg(long)]
    threads: Option<usize>,
    /// End with a table of where the time went, system by system (the resumed part only).
    #[arg(long)]
    profile: bool,
    /// Checkpoint interval (s of simulated time). Default: the run's.
    #[arg(long, value_name = "T")]
    checkpoint_every: Option<f64>,
}

/// Why a command failed, with the exit code it maps to.
enum Failure {
    /// A scene that cannot be used (exit 2).
    Scene(Box<SceneError>),
    /// Anything else (exit 1).
    Other(String),
    /// A system stopped the run, e.g. the blow-up guard (exit 3).
    Halted(String),
    /// Ctrl-C or SIGTERM (exit 130).
    Interrupted(String),
}

impl From<SceneError> for Failure {
    fn from(e: SceneError) -> Self {
        Failure::Scene(Box::new(e))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => run(RunArgs::default()),
        Some(Command::Run(args)) => run(args),
        Some(Command::Resume(args)) => resume(args),
        Some(Command::Study(args)) => study(args),
        Some(Command::Validate(args)) => validate(args),
        Some(Command::Check { scene, set }) => check(&scene, &set),
        Some(Command::Inspect { recording }) => inspect(&recording),
        Some(Command::Bench {
            particles,
            threads,
            steps,
        }) => bench(particles, threads, steps),
        Some(Command::Export(args)) => export(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Scene(e)) => {
            eprintln!("{:?}", miette::Report::new(*e));
            ExitCode::from(2)
        }
        Err(Failure::Other(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(1)
        }
        Err(Failure::Halted(message)) => {
            eprintln!("error: {message}");
            ExitCode::from(3)
        }
        Err(Failure::Interrupted(message)) => {
            eprintln!("talus: {message}");
            ExitCode::from(130)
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

fn run(args: RunArgs) -> Result<(), Failure> {
    let (path, text, mut scene) = read_overridden(args.scene.as_deref(), &args.set)?;
    // The scene as declared: --until sets how far this run goes (kept in its checkpoints),
    // not the scene's end, so that probe times past it still validate when it is read back.
    let resolved = scene.to_ron();
    if let Some(until) = args.until {
        scene.end_time = positive("--until", until)?;
        within_bounds(&scene)?;
    }
    let checkpoint_every = args
        .checkpoint_every
        .map(|t| positive("--checkpoint-every", t))
        .transpose()?;
    use_threads(args.threads)?;
    // Build first: a scene that cannot be built leaves no output folder behind.
    let mut sim = build(&path, &text, &scene)?;
    let out = args.out.unwrap_or_else(|| Path::new("out").join(&scene.name));
    prepare_output(&out, args.force)?;
    write_file(&out.join(SCENE_FILE), &resolved)?;
    let recorder = Recorder::create(
        &out.join(RECORDING_FILE),
        &scene.name,
        &resolved,
        sim.point_fields(),
    )
    .map_err(|e| Failure::Other(e.to_string()))?;
    sim.start_recording(recorder, scene.output_interval);
    drive(
        &mut sim,
        &RunPlan {
            scene,
            resolved,
            out,
            checkpoint_every,
            profile: args.profile,
            reference_dir: path.parent().unwrap_or(Path::new(".")).to_path_buf(),
        },
    )
}

fn resume(args: ResumeArgs) -> Result<(), Failure> {
    let out = args.out;
    let checkpoint = Checkpoint::read(&out.join(CHECKPOINT_FILE)).map_err(Failure::Other)?;
    let scene_path = out.join(SCENE_FILE);
    let mut scene = Scene::parse(&scene_path, &checkpoint.scene_ron)?;
    scene.end_time = match args.until {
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
    let checkpoint_every = match args.checkpoint_every {
        Some(t) => Some(positive("--checkpoint-every", t)?),
        None => checkpoint.checkpoint_every,
    };
    use_threads(args.threads)?;
    let mut sim = build(&scene_path, &checkpoint.scene_ron, &scene)?;
    checkpoint.restore(&mut sim).map_err(Failure::Other)?;
    let resolved = checkpoint.scene_ron.clone();
    let written = checkpoint
        .recorded()
        .ok_or_else(|| Failure::Other("the checkpoint's run was not recorded".into()))?;
    let recorder = Recorder::resume(
        &out.join(RECORDING_FILE),
        &scene.name,
        &resolved,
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
    drive(
        &mut sim,
        &RunPlan {
            scene,
            resolved,
            reference_dir: out.clone(),
            out,
            checkpoint_every,
            profile: args.profile,
        },
    )
}

fn study(args: StudyArgs) -> Result<(), Failure> {
    let (path, _, scene) = read_overridden(Some(&args.scene), &args.set)?;
    if scene.reference.is_none() {
        return Err(Failure::Other(format!(
            "{}: a study measures against the scene's `reference`, and this scene has none",
            path.display()
        )));
    }
    let variations = args
        .vary
        .iter()
        .map(|v| talus::study::Variation::parse(v))
        .collect::<Result<Vec<_>, _>>()
        .map_err(Failure::Other)?;
    use_threads(args.threads)?;
    let out = args
        .out
        .unwrap_or_else(|| Path::new("out").join(format!("{}-study", scene.name)));
    prepare_output(&out, args.force)?;
    // The base scene has its overrides already; the runs add the varied values.
    let runs = talus::study::run_study(&scene, &path, &[], &variations, Some(&out), |line| {
        eprintln!("talus: {line}")
    })
    .map_err(Failure::Other)?;
    let paths = talus::study::write(&scene.name, &runs, &out).map_err(Failure::Other)?;
    emit(&talus::study::markdown(&scene.name, &runs));
    let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
    eprintln!("talus: study written to {}", names.join(", "));
    Ok(())
}

fn validate(args: ValidateArgs) -> Result<(), Failure> {
    use talus::validation::{self, Tier, report};
    let cases = validation::select(&args.cases).map_err(Failure::Other)?;
    let tier = if args.quick { Tier::Quick } else { Tier::Full };
    if args.list {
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
    let options = validation::Options {
        overrides: args.set.clone(),
        workers: args.workers.unwrap_or(cores / args.threads.max(1)).max(1),
        threads: args.threads.max(1),
    };
    let started = Instant::now();
    let runs = validation::run(&cases, tier, &options, &|line| {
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
        workers: options.workers,
        threads: options.threads,
    };
    if let Some(parent) = args.report.parent() {
        std::fs::create_dir_all(parent)
            .map_err(|e| Failure::Other(format!("cannot create {}: {e}", parent.display())))?;
    }
    report::write(&args.report, &cases, &runs, &header).map_err(Failure::Other)?;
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
        args.report.display()
    );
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

fn use_threads(threads: Option<usize>) -> Result<(), Failure> {
    if let Some(threads) = threads {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .build_global()
            .map_err(|e| Failure::Other(format!("cannot start {threads} threads: {e}")))?;
    }
    Ok(())
}

fn write_file(path: &Path, text: &str) -> Result<(), Failure> {
    std::fs::write(path, text).map_err(|e| Failure::Other(format!("cannot write {}: {e}", path.display())))
}

/// A run about to be driven: its scene and where it writes.
struct RunPlan {
    scene: Scene,
    /// The resolved scene, as written to scene.ron and into checkpoints.
    resolved: String,
    out: PathBuf,
    checkpoint_every: Option<f64>,
    profile: bool,
    /// The folder a reference's data file is named from: the scene file's (the output folder
    /// on resume, where scene.ron is).
    reference_dir: PathBuf,
}

/// Steps `sim` to the scene's end time with a progress bar, checkpoints and Ctrl-C handling,
/// then finishes the recording and writes the probes. While the run is not complete, the
/// output folder holds an INCOMPLETE file that says why.
fn drive(sim: &mut Simulation, plan: &RunPlan) -> Result<(), Failure> {
    let (scene, out) = (&plan.scene, &plan.out);
    let incomplete = out.join(INCOMPLETE_FILE);
    write_file(
        &incomplete,
        &format!(
            "running since t = {} s (process {})\n",
            sim.time(),
            std::process::id()
        ),
    )?;
    // The first Ctrl-C or SIGTERM stops the run within about a second: the step under way
    // ends if it can within half a second and is abandoned otherwise (`talus::interrupt`).
    // A second one exits at once.
    let interrupt = sim.interrupt();
    ctrlc::set_handler(move || {
        if interrupt.request() {
            std::process::exit(130);
        }
    })
    .map_err(|e| Failure::Other(format!("cannot handle Ctrl-C: {e}")))?;

    let (material, wall, ghost) = sim.particle_counts();
    eprintln!(
        "talus: {} ({material} material, {wall} wall, {ghost} ghost particles) to t = {} s -> {}",
        scene.name,
        scene.end_time,
        out.display()
    );
    let bar = ProgressBar::new((scene.end_time * 1e3).ceil() as u64);
    bar.set_style(
        ProgressStyle::with_template("{bar:40} t = {msg} [{elapsed_precise} < {eta_precise}]")
            .expect("valid template"),
    );
    let checkpoint_path = out.join(CHECKPOINT_FILE);
    let next_checkpoint = |t: f64, every: f64| every * ((t / every + 1e-9).floor() + 1.0);
    let mut checkpoint_at = plan
        .checkpoint_every
        .map(|every| next_checkpoint(sim.time(), every));
    let mut saved_at = None;
    let save = |sim: &mut Simulation| {
        Checkpoint::capture(sim, &plan.resolved, scene.end_time, plan.checkpoint_every)
            .and_then(|checkpoint| checkpoint.write(&checkpoint_path))
            .map_err(Failure::Other)
    };
    let started = Instant::now();
    let mut last_draw = Instant::now();
    // Without a terminal (a batch job, a log file) the bar is hidden: a line at every tenth
    // of the remaining span tells the log how far the run is instead.
    let (start_time, tenth) = (sim.time(), 0.1 * (scene.end_time - sim.time()));
    let mut next_line = 1;
    let mut outcome = Ok(());
    let (interrupt, mut steps) = (sim.interrupt(), 0_u64);
    while sim.time() < scene.end_time * (1.0 - 1e-12) {
        if let Err(reason) = sim.step() {
            if interrupt.requested() {
                outcome = Err(Failure::Interrupted(interrupted(
                    sim,
                    saved_at,
                    &checkpoint_path,
                    out,
                    &save,
                )?));
            } else {
                outcome = Err(Failure::Halted(format!(
                    "the run stopped at t = {:.4} s: {reason}",
                    sim.time()
                )));
                sim.record_final_frame();
            }
            break;
        }
        steps += 1;
        for warning in sim.take_warnings() {
            // A hidden bar (no terminal) drops what it is given to print.
            if bar.is_hidden() {
                eprintln!("{warning}");
            } else {
                bar.println(warning);
            }
        }
        if let (Some(at), Some(every)) = (checkpoint_at, plan.checkpoint_every)
            && sim.time() >= at * (1.0 - 1e-12)
        {
            save(sim)?;
            saved_at = Some(sim.time());
            checkpoint_at = Some(next_checkpoint(sim.time(), every));
        }
        if bar.is_hidden() && sim.time() >= start_time + next_line as f64 * tenth * (1.0 - 1e-12) {
            let elapsed = started.elapsed().as_secs_f64();
            let left = elapsed * (scene.end_time - sim.time()) / (sim.time() - start_time).max(1e-300);
            eprintln!(
                "talus: t = {:.4} / {} s ({}0 %), step {}, {:.0} s elapsed, about {left:.0} s left",
                sim.time(),
                scene.end_time,
                next_line,
                sim.clock().step,
                elapsed
            );
            next_line += 1;
        }
        if last_draw.elapsed() > Duration::from_millis(100) {
            last_draw = Instant::now();
            let steps_per_second = steps as f64 / started.elapsed().as_secs_f64();
            bar.set_position((sim.time() * 1e3) as u64);
            bar.set_message(format!(
                "{:.4} / {} s, dt {:.2e} s, {steps_per_second:.0} steps/s",
                sim.time(),
                scene.end_time,
                sim.clock().dt
            ));
        }
    }
    bar.finish_and_clear();
    // A checkpoint at the end lets `talus resume --until` extend a finished run.
    if outcome.is_ok() && plan.checkpoint_every.is_some() && saved_at != Some(sim.time()) {
        save(sim)?;
    }
    sim.finish_recording()
        .map_err(|e| Failure::Other(e.to_string()))?;
    let wall_time = started.elapsed().as_secs_f64();
    // An abandoned step is not one of the run's.
    let reached = sim.abandoned_step().unwrap_or(sim.time());
    let particles = material + wall + ghost;
    eprintln!(
        "talus: {steps} steps to t = {reached:.4} s in {wall_time:.1} s ({:.2e} particle-steps/s); {}recording {}",
        steps as f64 * particles as f64 / wall_time.max(1e-9),
        talus::report::lost_particles(sim).map_or(String::new(), |lost| format!("{lost}; ")),
        out.join(RECORDING_FILE).display()
    );
    if let Err(Failure::Interrupted(reason)) = &outcome {
        // The probes' files and the report are left to the run that finishes this one
        // (`talus resume`): drawn from a long recording, they take far longer than the
        // second in which a stop request ends a run.
        if plan.profile {
            emit(&profile_table(sim));
        }
        write_file(&incomplete, &format!("{reason}\n"))?;
        return outcome;
    }
    let files = talus::probes::write_all(scene, sim, out);
    for probe in &files {
        match &probe.written {
            Ok(paths) => {
                let names: Vec<String> = paths.iter().map(|p| p.display().to_string()).collect();
                eprintln!("talus: probe {}: {}", probe.name, names.join(", "));
            }
            Err(e) => eprintln!("talus: probe {}: {e}", probe.name),
        }
    }
    let fields = talus::probes::write_fields(scene, &out.join(RECORDING_FILE), out);
    for probe in &fields {
        match &probe.images {
            Ok(images) => {
                let drawn = images.iter().filter(|image| image.frame.is_some()).count();
                eprintln!(
                    "talus: fields {}: {drawn} of {} images in {}",
                    probe.name,
                    images.len(),
                    out.display()
                );
            }
            Err(e) => eprintln!("talus: fields {}: {e}", probe.name),
        }
    }
    let surge = talus::probes::write_surge_front(scene, sim, &plan.reference_dir, out);
    match &surge {
        Some(talus::probes::ProbeFiles { name, written: Ok(_) }) => {
            eprintln!("talus: surge front: {name} in {}", out.display())
        }
        Some(talus::probes::ProbeFiles { written: Err(e), .. }) => eprintln!("talus: surge front: {e}"),
        None => {}
    }
    match talus::report::write(scene, sim, &files, &fields, surge.as_ref(), out) {
        Ok(path) => eprintln!("talus: report {}", path.display()),
        Err(e) => eprintln!("talus: report: {e}"),
    }
    if plan.profile {
        emit(&profile_table(sim));
    }
    match &outcome {
        Ok(()) => std::fs::remove_file(&incomplete)
            .map_err(|e| Failure::Other(format!("cannot remove {}: {e}", incomplete.display())))?,
        Err(Failure::Halted(reason)) => write_file(&incomplete, &format!("{reason}\n"))?,
        Err(_) => {}
    }
    outcome
}

/// Ends a run stopped on request: a checkpoint of the last complete step, unless the step
/// under way was abandoned (its half-updated state is not saved, and the last checkpoint
/// written stays the one to resume from). Returns what INCOMPLETE says.
fn interrupted(
    sim: &mut Simulation,
    saved_at: Option<f64>,
    checkpoint_path: &Path,
    out: &Path,
    save: &dyn Fn(&mut Simulation) -> Result<(), Failure>,
) -> Result<String, Failure> {
    let Some(t) = sim.abandoned_step() else {
        if saved_at != Some(sim.time()) {
            save(sim)?;
        }
        return Ok(format!(
            "interrupted at t = {:.6} s; the checkpoint {} continues it: talus resume {}",
            sim.time(),
            checkpoint_path.display(),
            out.display()
        ));
    };
    let resume = if checkpoint_path.exists() {
        let when = saved_at.map_or(String::new(), |at| format!(" (t = {at:.6} s)"));
        format!(
            "the last checkpoint, {}{when}, continues it: talus resume {}",
            checkpoint_path.display(),
            out.display()
        )
    } else {
        "no checkpoint was written (--checkpoint-every T writes them)".to_string()
    };
    Ok(format!(
        "interrupted at t = {t:.6} s, in a step abandoned half way (not saved); {resume}"
    ))
}

fn bench(particles: usize, threads: Option<usize>, steps: usize) -> Result<(), Failure> {
    if particles < 100 || steps == 0 {
        return Err(Failure::Other(format!(
            "--particles must be >= 100 and --steps >= 1, got {particles} and {steps}"
        )));
    }
    use_threads(threads)?;
    let report = talus::bench::run(particles, steps).map_err(Failure::Other)?;
    emit(&report.to_string());
    Ok(())
}

/// The per-system profile of a run, as an aligned table.
fn profile_table(sim: &Simulation) -> String {
    let mut table = format!(
        "{:<12} {:<28} {:>8} {:>10} {:>7} {:>12}\n",
        "stage", "system", "steps", "total s", "share", "ns/particle"
    );
    for row in sim.profile() {
        table += &format!(
            "{:<12} {:<28} {:>8} {:>10.3} {:>6.1}% {:>12.1}\n",
            format!("{:?}", row.stage),
            row.system,
            row.steps,
            row.seconds,
            100.0 * row.share,
            row.ns_per_particle_step
        );
    }
    table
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

fn check(path: &Path, set: &[String]) -> Result<(), Failure> {
    let (path, text, scene) = read_overridden(Some(path), set)?;
    let mut out = Vec::new();
    let mut sim = build(&path, &text, &scene)?;
    let (material, wall, ghost) = sim.particle_counts();
    let p = sim.parameters().clone();
    out.push(format!("scene {}: {}", scene.name, path.display()));
    out.push(format!(
        "particles: {material} material, {wall} wall, {ghost} ghost"
    ));
    out.push(format!(
        "DL = {} m, r_e = {} m, n0 = {:.6}, lambda = {:.6e} m^2 ({:.4} DL^2)",
        p.lattice.dl,
        p.lattice.re,
        p.lattice.n0,
        p.lattice.lambda,
        p.lattice.lambda / (p.lattice.dl * p.lattice.dl)
    ));
    out.push(format!(
        "c0 = {:.3} m/s, rho = {} kg/m^3",
        p.sound_speed, p.density
    ));
    out.extend(sim.take_warnings());
    out.push("schedule:".to_string());
    for line in sim.schedule() {
        out.push(format!("  {line}"));
    }
    // Time a few steps to estimate the run.
    let started = Instant::now();
    let probe_steps = 20;
    for _ in 0..probe_steps {
        sim.step().map_err(Failure::Other)?;
    }
    let per_step = started.elapsed().as_secs_f64() / probe_steps as f64;
    let clock = sim.clock();
    out.push(format!("dt = {:.3e} s, limited by {}", clock.dt, clock.limit));
    let steps = scene.steps_at(clock.dt);
    out.push(format!(
        "estimate: about {steps:.0} steps, {:.0} s of wall time at {:.2} ms a step (on this machine, now)",
        steps * per_step,
        per_step * 1e3
    ));
    emit(&(out.join("\n") + "\n"));
    Ok(())
}

fn inspect(path: &Path) -> Result<(), Failure> {
    let summary = recording::inspect(path).map_err(|e| Failure::Other(e.to_string()))?;
    emit(&format!("{summary}\n"));
    Ok(())
}

fn export(args: ExportArgs) -> Result<(), Failure> {
    let ExportArgs {
        recording,
        to,
        out,
        frames,
        field,
        times,
    } = args;
    if frames && to != ExportFormat::Csv {
        return Err(Failure::Other("--frames is an option of --to csv".into()));
    }
    if (field.is_some() || times.is_some()) && to != ExportFormat::Png {
        return Err(Failure::Other(
            "--field and --times are options of --to png".into(),
        ));
    }
    if let Some(t) = times.iter().flatten().find(|t| !t.is_finite()) {
        return Err(Failure::Other(format!("--times must be finite, got {t}")));
    }
    // A file that is not a recording is refused before any output folder is made.
    recording::inspect(&recording).map_err(|e| Failure::Other(e.to_string()))?;
    let folder = match to {
        ExportFormat::Vtk => "vtk",
        ExportFormat::Csv => "csv",
        ExportFormat::Png => "png",
    };
    let out = out.unwrap_or_else(|| recording.parent().unwrap_or(Path::new(".")).join(folder));
    let report = match to {
        ExportFormat::Vtk => {
            let written = export::vtk(&recording, &out).map_err(Failure::Other)?;
            format!(
                "wrote {} .vtp frames and {} (open it in ParaView)\n",
                written.len() - 1,
                written.last().map_or(String::new(), |p| p.display().to_string())
            )
        }
        ExportFormat::Csv => {
            let written = export::csv(&recording, &out, frames).map_err(Failure::Other)?;
            format!(
                "wrote {} and {} frame files to {}\n",
                written[0].display(),
                written.len() - 1,
                out.display()
            )
        }
        ExportFormat::Png => {
            let field = field.as_deref().unwrap_or("speed");
            let written = export::png(&recording, &out, field, times.as_deref()).map_err(Failure::Other)?;
            written
                .iter()
                .map(|(path, time)| format!("t = {time} s: {}\n", path.display()))
                .collect()
        }
    };
    emit(&report);
    Ok(())
}

/// Writes a report to standard output; a closed pipe (`talus check SCENE | head`) is not an
/// error worth a panic.
fn emit(report: &str) {
    let _ = std::io::stdout().write_all(report.as_bytes());
}
