//! A run stopped by Ctrl-C or killed outright loses nothing: Ctrl-C (SIGINT) ends it after the
//! current step with a checkpoint and a closed recording (exit 130); after `kill -9` the
//! recording reads up to its last complete chunk; and `talus resume` finishes either run with
//! a recording identical, frame for frame, to that of a run never stopped. SIGTERM ends a run
//! within a second or two even in a step that does not end (a CG solve that never converges),
//! and a run killed a few seconds after its start leaves its first frame readable.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output};
use std::time::{Duration, Instant};
use talus::recording;

const SCENE: &str = "tests/data/granular_gate.ron";
/// Later than the scene's end, so that the run is long enough to stop mid-way.
const UNTIL: &str = "0.12";

fn talus() -> Command {
    let mut command = Command::new(env!("CARGO_BIN_EXE_talus"));
    command.current_dir(env!("CARGO_MANIFEST_DIR"));
    command
}

fn finish(command: &mut Command) -> Output {
    command.output().expect("the binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("talus-interrupt-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn start(out: &Path) -> Child {
    talus()
        .args([
            "run",
            SCENE,
            "--until",
            UNTIL,
            "--checkpoint-every",
            "0.01",
            "--out",
        ])
        .arg(out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the binary starts")
}

/// Waits until the run has written a checkpoint (and so recorded some frames).
fn wait_for_checkpoint(run: &mut Child, out: &Path) {
    let started = Instant::now();
    while !out.join("checkpoint.talus").exists() {
        assert!(
            run.try_wait().unwrap().is_none(),
            "the run ended before its first checkpoint"
        );
        assert!(
            started.elapsed() < Duration::from_secs(300),
            "no checkpoint after 300 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn signal(run: &Child, name: &str) {
    let sent = Command::new("kill")
        .args([name, &run.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}

fn frames(out: &Path) -> Vec<(f64, Vec<recording::Point>)> {
    recording::read_frames(&out.join("recording.mcap")).unwrap()
}

fn resume(out: &Path) {
    let resumed = finish(talus().arg("resume").arg(out));
    assert!(
        resumed.status.success(),
        "talus resume failed: {}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert!(
        !out.join("INCOMPLETE").exists(),
        "a finished run is not marked incomplete"
    );
}

/// One uninterrupted run, the reference of both tests.
fn reference() -> Vec<(f64, Vec<recording::Point>)> {
    static FRAMES: std::sync::OnceLock<Vec<(f64, Vec<recording::Point>)>> = std::sync::OnceLock::new();
    FRAMES
        .get_or_init(|| {
            let out = scratch("whole");
            let whole = finish(talus().args(["run", SCENE, "--until", UNTIL, "--out"]).arg(&out));
            assert!(
                whole.status.success(),
                "{}",
                String::from_utf8_lossy(&whole.stderr)
            );
            assert!(!out.join("INCOMPLETE").exists());
            let frames = frames(&out);
            assert_eq!(
                frames.len(),
                27,
                "frames every 5 ms from 0 to 120 ms and at the fields probe's 12.3 and 45.6 ms"
            );
            frames
        })
        .clone()
}

#[test]
fn ctrl_c_checkpoints_and_closes_the_run_and_resume_finishes_it() {
    let reference = reference();
    let out = scratch("sigint");
    let mut run = start(&out);
    wait_for_checkpoint(&mut run, &out);
    signal(&run, "-INT");
    let status = run.wait().unwrap();
    assert_eq!(status.code(), Some(130), "an interrupted run exits with 130");
    let why = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(why.starts_with("interrupted at t ="), "INCOMPLETE says: {why}");
    let summary = recording::inspect(&out.join("recording.mcap")).unwrap();
    assert!(summary.complete, "Ctrl-C closes the recording properly");
    let cut = frames(&out);
    assert!(
        !cut.is_empty() && cut.len() < reference.len(),
        "{} frames before the interruption",
        cut.len()
    );
    assert!(cut[..] == reference[..cut.len()]);

    resume(&out);
    assert!(
        frames(&out) == reference,
        "the resumed recording differs from the uninterrupted one"
    );
}

#[test]
fn a_killed_run_keeps_its_recording_and_resumes_from_its_last_checkpoint() {
    let reference = reference();
    let out = scratch("kill");
    let mut run = start(&out);
    wait_for_checkpoint(&mut run, &out);
    // Past the first checkpoint, then killed without a chance to write anything.
    std::thread::sleep(Duration::from_millis(300));
    signal(&run, "-KILL");
    run.wait().unwrap();
    let why = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(why.starts_with("running since"), "INCOMPLETE says: {why}");
    let cut = frames(&out);
    assert!(!cut.is_empty(), "the killed run's recording reads");
    assert!(cut[..] == reference[..cut.len()]);

    resume(&out);
    assert!(
        frames(&out) == reference,
        "the resumed recording differs from the uninterrupted one"
    );
}

/// Waits until the run has written its INCOMPLETE file: it is stepping, and its signal handler
/// is installed.
fn wait_for_start(run: &mut Child, out: &Path) {
    let started = Instant::now();
    while !out.join("INCOMPLETE").exists() {
        assert!(
            run.try_wait().unwrap().is_none(),
            "the run ended before it started"
        );
        assert!(
            started.elapsed() < Duration::from_secs(120),
            "not started after 120 s"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// Waits at most `limit` for the run to end; kills it if it has not (and returns `None`).
fn wait_at_most(run: &mut Child, limit: Duration) -> Option<std::process::ExitStatus> {
    let since = Instant::now();
    while since.elapsed() < limit {
        if let Some(status) = run.try_wait().unwrap() {
            return Some(status);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    let _ = run.kill();
    run.wait().unwrap();
    None
}

#[test]
fn sigterm_ends_a_run_inside_a_solve_that_never_converges() {
    let out = scratch("sigterm");
    // A tolerance that round-off never reaches and no limit on the iterations: once the
    // material moves (a few dozen steps at rest solve exactly), a CG solve goes on for ever.
    let mut run = talus()
        .args([
            "run",
            SCENE,
            "--checkpoint-every",
            "0.01",
            "--set",
            "solver.viscous_term.tolerance=1e-300",
            "--set",
            "solver.viscous_term.max_iterations=4294967295",
            "--out",
        ])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the binary starts");
    wait_for_start(&mut run, &out);
    std::thread::sleep(Duration::from_secs(1));
    signal(&run, "-TERM");
    let sent = Instant::now();
    let status = wait_at_most(&mut run, Duration::from_secs(5));
    let took = sent.elapsed();
    eprintln!(
        "SIGTERM inside the solve: the run ended {:.3} s after it",
        took.as_secs_f64()
    );
    let status = status.expect("the run still ran 5 s after SIGTERM");
    assert_eq!(status.code(), Some(130), "an interrupted run exits with 130");
    assert!(took < Duration::from_secs(2), "{took:?} after SIGTERM");
    let why = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(
        why.starts_with("interrupted at t = 0") && why.contains("abandoned"),
        "INCOMPLETE says: {why}"
    );
    assert!(
        !out.join("checkpoint.talus").exists(),
        "none due before t = 0.01 s, and the half step is not saved"
    );
    let summary = recording::inspect(&out.join("recording.mcap")).unwrap();
    assert!(summary.complete, "the recording is closed properly");
    let frames = frames(&out);
    assert_eq!(
        frames.len(),
        1,
        "the frame at t = 0, and none of the abandoned step"
    );
    assert_eq!(frames[0].0, 0.0);
}

#[test]
fn a_run_killed_seconds_after_its_start_leaves_its_first_frame_readable() {
    let out = scratch("early-kill");
    let started = Instant::now();
    let mut run = talus()
        .args(["run", "scenes/dam_break.ron", "--out"])
        .arg(&out)
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("the binary starts");
    wait_for_start(&mut run, &out);
    std::thread::sleep(Duration::from_secs(3).saturating_sub(started.elapsed()));
    signal(&run, "-KILL");
    run.wait().unwrap();
    let killed = started.elapsed();
    let frames = frames(&out);
    eprintln!(
        "killed {:.1} s after its start: {} frames readable",
        killed.as_secs_f64(),
        frames.len()
    );
    assert!(!frames.is_empty(), "no readable frame {killed:?} after the start");
    assert_eq!(frames[0].0, 0.0, "the first frame is the initial state");
}
