//! The `talus` command line: run, resume, check and inspect scenes and recordings, and export
//! recordings for ParaView, CSV readers and as PNG images. This file holds the arguments and
//! their help, and hands each command to its body in `talus::commands`.

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;
use talus::commands::{self, ExportFormat};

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
    /// Parses and validates a scene; prints particle counts, n0, lambda, dt, the schedule
    /// with what each system reads and writes, and an estimate of the run time.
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
    to: Format,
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

#[derive(Clone, Copy, clap::ValueEnum)]
enum Format {
    Vtk,
    Csv,
    Png,
}

#[derive(clap::Args)]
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

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        None => commands::run(commands::RunOptions::default()),
        Some(Command::Run(args)) => commands::run(commands::RunOptions {
            scene: args.scene,
            out: args.out,
            until: args.until,
            threads: args.threads,
            force: args.force,
            profile: args.profile,
            checkpoint_every: args.checkpoint_every,
            set: args.set,
        }),
        Some(Command::Resume(args)) => commands::resume(commands::ResumeOptions {
            out: args.out,
            until: args.until,
            threads: args.threads,
            profile: args.profile,
            checkpoint_every: args.checkpoint_every,
        }),
        Some(Command::Study(args)) => commands::study(commands::StudyOptions {
            scene: args.scene,
            vary: args.vary,
            set: args.set,
            out: args.out,
            force: args.force,
            threads: args.threads,
        }),
        Some(Command::Validate(args)) => commands::validate(commands::ValidateOptions {
            cases: args.cases,
            quick: args.quick,
            list: args.list,
            report: args.report,
            workers: args.workers,
            threads: args.threads,
            set: args.set,
        }),
        Some(Command::Check { scene, set }) => commands::check(&scene, &set),
        Some(Command::Inspect { recording }) => commands::inspect(&recording),
        Some(Command::Bench {
            particles,
            threads,
            steps,
        }) => commands::bench(particles, threads, steps),
        Some(Command::Export(args)) => commands::export(commands::ExportOptions {
            recording: args.recording,
            to: match args.to {
                Format::Vtk => ExportFormat::Vtk,
                Format::Csv => ExportFormat::Csv,
                Format::Png => ExportFormat::Png,
            },
            out: args.out,
            frames: args.frames,
            field: args.field,
            times: args.times,
        }),
    };
    result.map_or_else(commands::Failure::report, |()| ExitCode::SUCCESS)
}
