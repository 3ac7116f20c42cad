//! The command line as a user meets it: `talus run` writes its folder and recording, refuses
//! to overwrite without `--force`, leaves nothing behind for a bad scene; `talus inspect`
//! reads the recording back; `talus check` lists what each system reads and writes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn talus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("talus-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn run_writes_a_recording_and_refuses_to_overwrite_without_force() {
    let out = scratch("run");
    let out_arg = out.to_str().unwrap();
    let first = talus(&[
        "run",
        "scenes/hydrostatic_water.ron",
        "--out",
        out_arg,
        "--until",
        "0.02",
    ]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    assert!(out.join("scene.ron").is_file() && out.join("recording.mcap").is_file());
    // Its stderr is no terminal: progress comes as a line at every tenth of the run.
    let progress: Vec<String> = text(&first.stderr)
        .lines()
        .filter(|line| line.starts_with("talus: t = "))
        .map(String::from)
        .collect();
    assert_eq!(progress.len(), 10, "{progress:?}");
    assert!(progress[9].contains("(100 %)"), "{progress:?}");
    let resolved = std::fs::read_to_string(out.join("scene.ron")).unwrap();
    assert!(
        resolved.contains("free_surface_beta"),
        "the resolved scene writes defaults out"
    );

    let inspect = talus(&["inspect", out.join("recording.mcap").to_str().unwrap()]);
    let report = text(&inspect.stdout);
    assert!(inspect.status.success());
    assert!(report.contains("/particles") && report.contains("/scalars") && report.contains("complete"));

    let again = talus(&[
        "run",
        "scenes/hydrostatic_water.ron",
        "--out",
        out_arg,
        "--until",
        "0.02",
    ]);
    assert_eq!(again.status.code(), Some(1));
    assert!(text(&again.stderr).contains("--force"));
    let forced = talus(&[
        "run",
        "scenes/hydrostatic_water.ron",
        "--out",
        out_arg,
        "--until",
        "0.02",
        "--force",
    ]);
    assert!(forced.status.success(), "{}", text(&forced.stderr));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn a_scene_that_cannot_be_built_leaves_no_output_folder() {
    let out = scratch("bad");
    let bad = Path::new("tests/bad_scenes/block_overlaps_wall.ron");
    let run = talus(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert_eq!(run.status.code(), Some(2));
    assert!(!out.exists(), "no output folder for a scene that was refused");
}

/// `--until` takes a run to another end than the scene's, so it is bounded as `end_time` is:
/// a run to 1e300 s would never finish.
#[test]
fn a_run_until_an_end_it_cannot_reach_is_refused_before_it_starts() {
    let out = scratch("until");
    let started = std::time::Instant::now();
    let run = talus(&[
        "run",
        "scenes/chute_periodic.ron",
        "--until",
        "1e300",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = text(&run.stderr);
    assert_eq!(run.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("--until 1e300: output_interval"), "{stderr}");
    assert!(started.elapsed().as_secs_f64() < 20.0, "refused at once");
    assert!(!out.exists(), "no output folder for a run that was refused");
}

#[test]
fn check_warns_of_a_thin_layer_and_a_slow_speed_of_sound_but_accepts_them() {
    let dir = scratch("suspect");
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("thin.ron");
    // A layer 4 spacings deep (0.04 m: 10 U_max = 8.86 m/s) with c0 = 5 m/s.
    std::fs::write(
        &scene,
        r#"Scene(
    name: "thin",
    domain: Domain(min: (0.0, 0.0), max: (0.5, 0.2)),
    material: Material(density: 1500.0, rheology: MuI()),
    particle_spacing: 0.01,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.3, 0.04))],
    walls: [Tank(min: (0.0, 0.0), max: (0.5, 0.2), open_top: true)],
    solver: Solver(sound_speed: Fixed(5.0)),
    end_time: 0.1,
)"#,
    )
    .unwrap();
    let check = talus(&["check", scene.to_str().unwrap()]);
    assert!(check.status.success(), "{}", text(&check.stderr));
    let report = text(&check.stdout);
    assert!(
        report.contains("WARNING: blocks: the material is 4.0 particle spacings deep"),
        "{report}"
    );
    assert!(
        report.contains("WARNING: solver.sound_speed: c0 = 5.000 m/s is under 10 U_max = 8.859 m/s"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `talus check` lists, under each scheduled system, the resources bevy's access metadata
/// says it reads and writes: the corrector moves the particles, the neighbour grid bins them.
#[test]
fn check_lists_what_each_system_reads_and_writes() {
    let check = talus(&["check", "scenes/column_collapse.ron"]);
    assert!(check.status.success(), "{}", text(&check.stderr));
    let report = text(&check.stdout);
    // The `reads:` or `writes:` list under the system named `system`.
    let listed = |system: &str, what: &str| -> Vec<String> {
        let title = format!(": {system}");
        let mut lines = report
            .lines()
            .skip_while(|line| !(line.starts_with("  ") && line.ends_with(&title)));
        assert!(lines.next().is_some(), "{system} is not listed\n{report}");
        let prefix = format!("    {what}: ");
        let list = lines
            .take(2)
            .find_map(|line| line.strip_prefix(&prefix))
            .unwrap_or_else(|| panic!("no {what} under {system}\n{report}"));
        list.split(", ").map(String::from).collect()
    };
    let has = |list: &[String], name: &str| list.iter().any(|item| item == name);
    assert!(has(&listed("corrector", "writes"), "Positions"), "{report}");
    assert!(
        !has(&listed("corrector", "reads"), "Positions"),
        "writes are not listed as reads too"
    );
    assert!(has(&listed("neighbour grid", "reads"), "Positions"), "{report}");
    assert_eq!(listed("neighbour grid", "writes"), ["NeighbourGrid"], "{report}");
}

#[test]
fn bench_prints_every_system_with_its_pair_rate_and_shares_that_add_up() {
    let bench = talus(&["bench", "--particles", "2000", "--threads", "2", "--steps", "5"]);
    assert!(bench.status.success(), "{}", text(&bench.stderr));
    let report = text(&bench.stdout);
    assert!(report.contains("2 threads, 5 steps"), "{report}");
    let mut shares = 0.0;
    let mut pair_systems = Vec::new();
    for line in report.lines().skip_while(|l| !l.starts_with("system")).skip(1) {
        if line.starts_with("step:") {
            break;
        }
        // system name, ns/particle, pairs/s or "-", share.
        let fields: Vec<&str> = line.split_whitespace().collect();
        let share: f64 = fields[fields.len() - 1].trim_end_matches('%').parse().unwrap();
        let ns: f64 = fields[fields.len() - 3].parse().unwrap();
        assert!(ns >= 0.0 && ns.is_finite(), "{line}");
        shares += share;
        if fields[fields.len() - 2] != "-" {
            let pairs: f64 = fields[fields.len() - 2].parse().unwrap();
            assert!(pairs > 0.0, "{line}");
            pair_systems.push(fields[..fields.len() - 3].join(" "));
        }
    }
    assert!(
        (shares - 100.0).abs() < 0.5,
        "shares add up to {shares} %\n{report}"
    );
    for system in ["strain rate", "predictor", "continuity density", "corrector"] {
        assert!(
            pair_systems.iter().any(|s| s == system),
            "{system} has a pair rate\n{report}"
        );
    }
    assert!(report.contains("particle-steps/s") && report.contains("neighbour pairs/s"));
    let refused = talus(&["bench", "--particles", "10"]);
    assert_eq!(refused.status.code(), Some(1));
}

/// `--until` sets how far a run goes, not the scene's end: the written scene keeps its
/// end_time, so probe times past the cut still validate, and resume goes on from there.
#[test]
fn a_run_cut_short_by_until_writes_the_declared_scene_and_resumes_further() {
    let out = scratch("until_resume");
    let out_arg = out.to_str().unwrap();
    let first = talus(&[
        "run",
        "tests/data/granular_gate.ron",
        "--until",
        "0.02",
        "--checkpoint-every",
        "0.01",
        "--out",
        out_arg,
    ]);
    assert!(first.status.success(), "{}", text(&first.stderr));
    let written = std::fs::read_to_string(out.join("scene.ron")).unwrap();
    assert!(
        written.contains("end_time: 0.07"),
        "the declared end time is written"
    );
    let check = talus(&["check", out.join("scene.ron").to_str().unwrap()]);
    assert!(check.status.success(), "{}", text(&check.stderr));
    let resumed = talus(&["resume", out_arg, "--until", "0.03", "--profile"]);
    assert!(resumed.status.success(), "{}", text(&resumed.stderr));
    // The profile counts the resumed steps; the implicit solves' statistics, checkpointed,
    // count the whole run's.
    let log = text(&resumed.stderr) + &text(&resumed.stdout);
    let number_before = |marker: &str| -> f64 {
        let line = log
            .lines()
            .find(|l| l.contains(marker))
            .unwrap_or_else(|| panic!("no {marker:?} in {log}"));
        let head = &line[..line.find(marker).unwrap()];
        head.split([' ', ':'])
            .rfind(|w| !w.is_empty())
            .unwrap()
            .parse()
            .unwrap()
    };
    let (resumed_steps, solves) = (number_before(" steps to t"), number_before(" solves,"));
    let iterations = number_before(" CG iterations a solve");
    assert!(
        solves > resumed_steps && (1.0..=200.0).contains(&iterations),
        "{solves} solves, {iterations} CG iterations a solve, {resumed_steps} steps resumed"
    );
    let summary = talus::recording::inspect(&out.join("recording.mcap")).unwrap();
    assert!(
        (summary.end_time - 0.03).abs() < 1e-6,
        "the resumed recording ends at {} s",
        summary.end_time
    );
    let _ = std::fs::remove_dir_all(&out);
}
