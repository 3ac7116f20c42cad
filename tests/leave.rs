//! Material that leaves the domain through a side with no wall is removed and counted
//! (`domain.leave: Remove`, the default), and the run goes on; `leave: Stop` keeps the
//! blow-up guard's stop; a particle that crossed a wall stops the run either way.

use glam::DVec2;
use talus::particles::{Kind, Kinds, Positions, Velocities};
use talus::{Scene, Simulation};

/// A water column 5 cm square (DL = 5 mm, 100 particles) in a tank 10 cm wide with an open
/// top, the domain's top 1 cm above the water.
fn tank(leave: &str) -> Scene {
    let text = format!(
        r#"Scene(
            name: "jolted",
            domain: Domain(min: (0.0, 0.0), max: (0.1, 0.06){leave}),
            material: Material(density: 1000.0, rheology: Newtonian(viscosity: 1.0e-3)),
            particle_spacing: 0.005,
            blocks: [Rectangle(min: (0.0, 0.0), max: (0.05, 0.05))],
            walls: [Tank(min: (0.0, 0.0), max: (0.1, 0.06), open_top: true)],
            end_time: 0.15,
        )"#
    );
    Scene::parse("jolted.ron".as_ref(), &text).unwrap()
}

/// The column thrown up at 0.7 m/s: it rises u^2 / 2 g = 2.5 cm, its top rows past the
/// domain's top at 6 cm (+ DL / 2).
fn jolted(scene: &Scene) -> Simulation {
    let mut sim = Simulation::new(scene).unwrap();
    let kinds = sim.column::<Kinds>().unwrap().to_vec();
    let mut velocities = sim.world.resource_mut::<Velocities>();
    for (u, kind) in velocities.0.iter_mut().zip(kinds) {
        if kind == Kind::Material {
            *u = DVec2::new(0.0, 0.7);
        }
    }
    sim
}

fn material(sim: &Simulation) -> usize {
    sim.particle_counts().0
}

#[test]
fn a_splash_over_an_open_top_is_removed_and_counted_and_the_run_goes_on() {
    let scene = tank("");
    let mut sim = jolted(&scene);
    let before = material(&sim);
    let walls = sim.particle_counts().1 + sim.particle_counts().2;
    let started = std::time::Instant::now();
    sim.run_until(scene.end_time).unwrap();
    let lost = sim.lost_particles();
    eprintln!(
        "{before} material particles, {lost} left the domain, t = {} s after {} steps, in {:.2} s",
        sim.time(),
        sim.clock().step,
        started.elapsed().as_secs_f64()
    );
    assert!((sim.time() - scene.end_time).abs() < 1e-12);
    assert!(lost > 0 && lost < before as u64, "{lost} of {before} left");
    assert_eq!(material(&sim) as u64, before as u64 - lost);
    assert_eq!(
        sim.particle_counts().1 + sim.particle_counts().2,
        walls,
        "walls stay"
    );
    let first = sim.departures().unwrap().first.unwrap();
    assert!(
        first.position.y > 0.06 + 0.0025 && first.time > 0.0 && first.time < 0.1,
        "{first:?}"
    );
    // Every material particle left lies in the domain's box widened by DL / 2.
    let positions = sim.column::<Positions>().unwrap();
    let kinds = sim.column::<Kinds>().unwrap();
    assert!((0..kinds.len()).all(|i| kinds[i] != Kind::Material || positions[i].y <= 0.0625));
    let warnings: Vec<String> = sim
        .take_warnings()
        .into_iter()
        .filter(|w| w.contains("left the domain"))
        .collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(
        warnings[0].contains(&format!("t = {:.4} s", first.time))
            && warnings[0].contains(&format!("({:.4}, {:.4}) m", first.position.x, first.position.y)),
        "{}",
        warnings[0]
    );
}

#[test]
fn with_leave_stop_the_guard_stops_the_run_as_before() {
    let scene = tank(", leave: Stop");
    let mut sim = jolted(&scene);
    let reason = sim.run_until(scene.end_time).unwrap_err();
    assert!(
        reason.contains("blow-up guard") && reason.contains("left the domain"),
        "{reason}"
    );
    assert!(sim.time() < 0.1, "stopped at t = {}", sim.time());
    assert_eq!(sim.lost_particles(), 0);
}

#[test]
fn a_particle_through_a_wall_still_stops_the_run() {
    // Particle 0 moved 3 DL below the floor: outside the domain, on the floor's solid side
    // and too deep for the wall guard to put back.
    let scene = tank("");
    let mut sim = Simulation::new(&scene).unwrap();
    let kinds = sim.column::<Kinds>().unwrap();
    let i = kinds.iter().position(|&k| k == Kind::Material).unwrap();
    sim.world.resource_mut::<Positions>().0[i] = DVec2::new(0.03, -0.015);
    let reason = sim.step().unwrap_err();
    assert!(
        reason.contains("blow-up guard") && reason.contains("through a wall"),
        "{reason}"
    );
    assert_eq!(sim.lost_particles(), 0);
}

#[test]
fn in_a_periodic_domain_only_the_top_and_bottom_are_left() {
    // A periodic channel with a bed and an open top; the material thrown up and along x at
    // 1 m/s: it wraps in x, and its top rows leave over the top.
    let text = r#"Scene(
        name: "periodic",
        domain: Domain(min: (0.0, 0.0), max: (0.1, 0.06)),
        material: Material(density: 1000.0, rheology: Newtonian(viscosity: 1.0e-3)),
        particle_spacing: 0.005,
        blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.05))],
        walls: [Polyline(points: [(0.0, 0.0), (0.1, 0.0)], solid_side: Right)],
        periodic_x: true,
        end_time: 0.1,
    )"#;
    let scene = Scene::parse("periodic.ron".as_ref(), text).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let kinds = sim.column::<Kinds>().unwrap().to_vec();
    for (u, kind) in sim.world.resource_mut::<Velocities>().0.iter_mut().zip(kinds) {
        if kind == Kind::Material {
            *u = DVec2::new(1.0, 1.0);
        }
    }
    let before = material(&sim);
    sim.run_until(scene.end_time).unwrap();
    let lost = sim.lost_particles();
    eprintln!("periodic: {lost} of {before} left");
    assert!(lost > 0 && lost < before as u64, "{lost} of {before} left");
    assert_eq!(material(&sim) as u64, before as u64 - lost);
    assert!(sim.departures().unwrap().first.unwrap().position.y > 0.0625);
}

/// A block with no floor under it falls out through the bottom of the domain: every one of
/// its 64 particles leaves by t = 0.14 s.
const FALLING: &str = r#"Scene(
    name: "falling",
    domain: Domain(min: (0.0, 0.0), max: (0.1, 0.1)),
    material: Material(density: 1000.0, rheology: Inviscid),
    particle_spacing: 0.005,
    blocks: [Rectangle(min: (0.03, 0.05), max: (0.07, 0.09))],
    end_time: 0.2,
    output_interval: 0.05,
)"#;

#[test]
fn talus_run_counts_the_lost_particles_in_its_last_line_report_and_recording() {
    let dir = std::env::temp_dir().join(format!("talus-leave-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let scene = dir.join("falling.ron");
    std::fs::write(&scene, FALLING).unwrap();
    let talus = |out: &str, set: &[&str]| {
        let mut command = std::process::Command::new(env!("CARGO_BIN_EXE_talus"));
        command.arg("run").arg(&scene).arg("--out").arg(dir.join(out));
        for s in set {
            command.args(["--set", s]);
        }
        command.output().unwrap()
    };

    let run = talus("remove", &[]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert_eq!(stderr.matches("left the domain at (").count(), 1, "{stderr}");
    let last = stderr.lines().find(|l| l.contains(" steps to t = ")).unwrap();
    assert!(
        last.contains("t = 0.2000 s") && last.contains("64 particles left the domain"),
        "{last}"
    );
    let out = dir.join("remove");
    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(
        report.contains("64 particles left the domain (the first at t = "),
        "{report}"
    );
    assert!(!out.join("INCOMPLETE").exists());
    let scalars = talus::recording::read_scalars(&out.join("recording.mcap")).unwrap();
    let lost: Vec<u64> = scalars.iter().map(|s| s.lost_particles).collect();
    let material: Vec<u64> = scalars.iter().map(|s| s.material_particles).collect();
    // Frames at 0, 0.05 and 0.1 s before the block reaches the bottom, 0.15 and 0.2 after.
    assert_eq!(lost, [0, 0, 0, 64, 64], "{material:?}");
    assert!(material.iter().zip(&lost).all(|(m, l)| m + l == 64));

    let run = talus("stop", &["domain.leave=Stop"]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("blow-up guard") && stderr.contains("left the domain"),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
