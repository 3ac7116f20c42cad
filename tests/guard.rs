//! The blow-up guard stops a run whose material leaves the domain (with `domain.leave:
//! Stop`; tests/leave.rs has the default, `Remove`), and says so.

use talus::{Scene, Simulation};

#[test]
fn material_falling_out_of_the_domain_stops_the_run_with_a_diagnostic() {
    // A block with no floor under it falls through the bottom of the domain.
    let scene = Scene::parse(
        "falling.ron".as_ref(),
        r#"Scene(
            name: "falling",
            domain: Domain(min: (0.0, 0.0), max: (0.1, 0.1), leave: Stop),
            material: Material(density: 1000.0, rheology: Inviscid),
            particle_spacing: 0.005,
            blocks: [Rectangle(min: (0.03, 0.05), max: (0.07, 0.09))],
            end_time: 1.0,
        )"#,
    )
    .unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let reason = sim.run_until(scene.end_time).unwrap_err();
    assert!(reason.contains("left the domain"), "{reason}");
    // Free fall from y = 0.05 m reaches the bottom after sqrt(2 h / g) = 0.10 s.
    assert!((sim.time() - 0.101).abs() < 0.01, "stopped at t = {}", sim.time());
}

/// Water on a floor with c0 = 1 m/s: the column's own weight compresses it by about g H / c0^2
/// = 98 %, far beyond what a weakly compressible state may reach.
const SQUASHED: &str = r#"Scene(
    name: "squashed",
    domain: Domain(min: (0.0, 0.0), max: (0.1, 0.15)),
    material: Material(density: 1000.0, rheology: Inviscid),
    particle_spacing: 0.005,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.1))],
    walls: [Tank(min: (0.0, 0.0), max: (0.1, 0.15), open_top: true)],
    solver: Solver(sound_speed: Fixed(1.0)),
    end_time: 1.0,
)"#;

#[test]
fn material_compressed_beyond_the_bound_stops_the_run() {
    let scene = Scene::parse("squashed.ron".as_ref(), SQUASHED).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let reason = sim.run_until(scene.end_time).unwrap_err();
    assert!(
        reason.contains("n/n0 - 1 =") && reason.contains("beyond 0.3"),
        "{reason}"
    );
}

#[test]
fn talus_run_exits_3_with_a_last_frame_and_marks_the_output_incomplete() {
    let dir = std::env::temp_dir().join(format!("talus-guard-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("squashed.ron");
    std::fs::write(
        &scene,
        SQUASHED.replace("end_time: 1.0,", "end_time: 1.0,\n    output_interval: 0.5,"),
    )
    .unwrap();
    let out = dir.join("out");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .arg("run")
        .arg(&scene)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let why = std::fs::read_to_string(out.join("INCOMPLETE")).unwrap();
    assert!(why.contains("blow-up guard"), "INCOMPLETE says: {why}");
    let frames = talus::recording::read_frames(&out.join("recording.mcap")).unwrap();
    // The frame at t = 0 and the last one, at the stop, before the next output time.
    assert_eq!(
        frames.len(),
        2,
        "{:?}",
        frames.iter().map(|f| f.0).collect::<Vec<_>>()
    );
    assert!(
        frames[1].0 > 0.0 && frames[1].0 < 0.5,
        "last frame at t = {}",
        frames[1].0
    );
    assert!(
        talus::recording::inspect(&out.join("recording.mcap"))
            .unwrap()
            .complete
    );
    let _ = std::fs::remove_dir_all(&dir);
}
