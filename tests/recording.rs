//! Round trip of a recording through the MCAP file, finished or cut short by a killed run;
//! the point fields of a water scene and of a mu(I) scene recorded through a simulation.

use std::path::PathBuf;

use glam::DVec2;
use talus::particles::{FlowRegimes, FrictionFactors, InertialNumbers, Kind, Kinds, Regime};
use talus::recording::*;
use talus::systems::stress::jop2006_mu_i::MuIRheology;
use talus::{Scene, Simulation};

/// A path in the temporary directory, unique to this test process and `name`.
fn temp_path(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("talus-{name}-{}.mcap", std::process::id()))
}

/// Columns of a frame of `count` particles: the first is a ghost, the second a wall particle,
/// the others material.
struct Columns {
    positions: Vec<DVec2>,
    velocities: Vec<DVec2>,
    pressures: Vec<f64>,
    kinds: Vec<Kind>,
}

impl Columns {
    fn new(count: usize, frame: usize) -> Columns {
        let s = frame as f64;
        Columns {
            positions: (0..count)
                .map(|i| DVec2::new(0.01 * i as f64 + s, 0.5 - 0.001 * i as f64))
                .collect(),
            velocities: (0..count)
                .map(|i| DVec2::new(0.3 * s, -0.4 * s - 1e-3 * i as f64))
                .collect(),
            pressures: (0..count).map(|i| 1000.0 * s + i as f64).collect(),
            kinds: (0..count)
                .map(|i| match i {
                    0 => Kind::Ghost,
                    1 => Kind::Wall,
                    _ => Kind::Material,
                })
                .collect(),
        }
    }

    fn frame(&self, time: f64) -> Frame<'_> {
        Frame {
            time,
            positions: &self.positions,
            velocities: &self.velocities,
            pressures: &self.pressures,
            kinds: &self.kinds,
            granular: None,
        }
    }

    /// The points that the recording holds for these columns: ghosts left out.
    fn points(&self) -> Vec<[f32; 6]> {
        (0..self.kinds.len())
            .filter(|&i| self.kinds[i] != Kind::Ghost)
            .map(|i| {
                [
                    self.positions[i].x as f32,
                    self.positions[i].y as f32,
                    0.0,
                    self.velocities[i].length() as f32,
                    self.pressures[i] as f32,
                    f32::from(self.kinds[i] as u8),
                ]
            })
            .collect()
    }
}

fn scalars(frame: usize) -> Scalars {
    Scalars {
        time: 0.25 * frame as f64,
        step: 100 * frame as u64,
        dt: 2.5e-3,
        kinetic_energy: 1.5 * frame as f64,
        max_speed: 0.5 * frame as f64,
        max_density_error: 0.01,
        material_particles: 2,
        wall_particles: 1,
        ghost_particles: 1,
        viscous_iterations: (frame > 0).then_some(frame as u32),
        viscous_residual: (frame > 0).then_some(1e-9),
        lost_particles: frame as u64 / 2,
    }
}

/// What a recording says wrote it: this version and, in a git checkout, the commit built.
fn written_by() -> String {
    let commit = env!("TALUS_GIT_COMMIT");
    let head = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .ok()
        .filter(|output| output.status.success())
        .map(|output| String::from_utf8_lossy(&output.stdout).trim().to_string());
    match head {
        Some(head) => assert!(commit.starts_with(&head), "built from {commit}, HEAD is {head}"),
        None => assert_eq!(commit, "unknown"),
    }
    format!("talus {}, commit {commit}", env!("CARGO_PKG_VERSION"))
}

#[test]
fn finished_recording_round_trips() {
    let path = temp_path("finished");
    let mut recorder =
        Recorder::create(&path, "dam break", "(name: \"dam break\")", PointFields::Base).unwrap();
    let columns: Vec<_> = (0..3).map(|frame| Columns::new(4, frame)).collect();
    for (frame, columns) in columns.iter().enumerate() {
        recorder.write_frame(&columns.frame(0.25 * frame as f64)).unwrap();
        recorder.write_scalars(&scalars(frame)).unwrap();
    }
    recorder.finish().unwrap();

    let summary = inspect(&path).unwrap();
    println!("{summary}");
    assert!(summary.complete);
    assert_eq!(summary.channels.len(), 2);
    let channel = |topic: &str| {
        summary
            .channels
            .iter()
            .find(|channel| channel.topic == topic)
            .unwrap()
    };
    assert_eq!(channel("/particles").messages, 3);
    assert_eq!(channel("/particles").schema, "foxglove.PointCloud");
    assert_eq!(channel("/particles").message_encoding, "protobuf");
    assert_eq!(channel("/scalars").messages, 3);
    assert_eq!(channel("/scalars").schema, "talus.Scalars");
    assert_eq!(channel("/scalars").message_encoding, "json");
    assert_eq!((summary.start_time, summary.end_time), (0.0, 0.5));
    assert_eq!(summary.scene_name.as_deref(), Some("dam break"));
    assert_eq!(summary.written_by, Some(written_by()));
    assert_eq!(summary.metadata_names, ["scene"]);
    assert_eq!(summary.attachment_names, ["scene.ron"]);

    let expected: Vec<_> = (0..3).map(scalars).collect();
    assert_eq!(read_scalars(&path).unwrap(), expected);

    let frames = read_frames(&path).unwrap();
    assert_eq!(frames.len(), 3);
    for (frame, ((time, points), columns)) in frames.iter().zip(&columns).enumerate() {
        assert_eq!(*time, 0.25 * frame as f64);
        assert_eq!(points.len(), 3, "the ghost is not written");
        assert_eq!(*points, columns.points());
    }
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn killed_run_reads_up_to_its_last_complete_chunk() {
    let path = temp_path("killed");
    let mut recorder = Recorder::create(&path, "killed", "()", PointFields::Base).unwrap();
    // 20 frames of 480 kB each: chunks of about 1 MiB close every few frames.
    let columns: Vec<_> = (0..20).map(|frame| Columns::new(20_000, frame)).collect();
    for (frame, columns) in columns.iter().enumerate() {
        recorder.write_frame(&columns.frame(0.25 * frame as f64)).unwrap();
        recorder.write_scalars(&scalars(frame)).unwrap();
    }
    // As kill -9: neither the open chunk nor the write buffer reaches the file.
    std::mem::forget(recorder);

    let summary = inspect(&path).unwrap();
    println!("{summary}");
    assert!(!summary.complete);
    assert_eq!(summary.scene_name.as_deref(), Some("killed"));
    assert_eq!(summary.channels.len(), 2);
    let messages: u64 = summary.channels.iter().map(|channel| channel.messages).sum();
    assert!(messages >= 1);

    let frames = read_frames(&path).unwrap();
    assert!(!frames.is_empty() && frames.len() < 20, "{} frames", frames.len());
    for (frame, ((time, points), columns)) in frames.iter().zip(&columns).enumerate() {
        assert_eq!(*time, 0.25 * frame as f64);
        assert_eq!(*points, columns.points());
    }
    let scalars_read = read_scalars(&path).unwrap();
    assert!(!scalars_read.is_empty());
    assert!(
        scalars_read
            .iter()
            .enumerate()
            .all(|(frame, s)| *s == scalars(frame))
    );
    std::fs::remove_file(&path).unwrap();
}

/// Small frames that would fill a 1 MiB chunk only after thousands: the first reaches the file
/// at once, and later ones once the flush interval has passed, while the recorder is still
/// open (as a killed run leaves it).
#[test]
fn the_first_frame_and_then_one_an_interval_reach_the_file_before_a_chunk_fills() {
    let path = temp_path("early");
    let mut recorder = Recorder::create(&path, "early", "()", PointFields::Base).unwrap();
    let columns = Columns::new(50, 0);
    let write = |recorder: &mut Recorder, frame: usize| {
        recorder.write_frame(&columns.frame(0.25 * frame as f64)).unwrap();
        recorder.write_scalars(&scalars(frame)).unwrap();
        recorder.flush_when_due().unwrap();
    };
    write(&mut recorder, 0);
    assert_eq!(read_frames(&path).unwrap().len(), 1, "the first frame is flushed");
    write(&mut recorder, 1);
    assert_eq!(
        read_frames(&path).unwrap().len(),
        1,
        "the second is not, 10 s not having passed"
    );
    recorder.set_flush_every(std::time::Duration::from_millis(50));
    std::thread::sleep(std::time::Duration::from_millis(60));
    write(&mut recorder, 2);
    assert_eq!(read_frames(&path).unwrap().len(), 3, "the interval passed");
    assert_eq!(read_scalars(&path).unwrap().len(), 3);
    std::mem::forget(recorder);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn every_prefix_of_a_recording_reads_without_error() {
    let path = temp_path("whole");
    let mut recorder = Recorder::create(&path, "prefix", "()", PointFields::Base).unwrap();
    let columns: Vec<_> = (0..5).map(|frame| Columns::new(50, frame)).collect();
    for (frame, columns) in columns.iter().enumerate() {
        recorder.write_frame(&columns.frame(0.25 * frame as f64)).unwrap();
        recorder.write_scalars(&scalars(frame)).unwrap();
    }
    recorder.finish().unwrap();
    let whole = inspect(&path).unwrap();
    let bytes = std::fs::read(&path).unwrap();
    std::fs::remove_file(&path).unwrap();

    let prefix = temp_path("prefix");
    let mut frames_before = 0;
    for length in (0..bytes.len()).step_by(37).chain([bytes.len() - 1]) {
        std::fs::write(&prefix, &bytes[..length]).unwrap();
        let summary = inspect(&prefix).unwrap();
        assert!(!summary.complete, "a prefix of {length} bytes is not complete");
        let frames = read_frames(&prefix).unwrap();
        assert!(frames.len() >= frames_before, "a longer prefix reads more");
        frames_before = frames.len();
        for ((_, points), columns) in frames.iter().zip(&columns) {
            assert_eq!(*points, columns.points());
        }
    }
    assert_eq!(frames_before, 5, "the data section is whole before the summary");
    // The last prefix lacks only the end magic: read from its records, it has the same summary.
    let expected = Summary {
        complete: false,
        ..whole
    };
    assert_eq!(inspect(&prefix).unwrap(), expected);
    std::fs::remove_file(&prefix).unwrap();
}

#[test]
fn granular_fields_round_trip_with_infinite_inertial_numbers() {
    let path = temp_path("granular");
    let mut recorder = Recorder::create(&path, "granular", "()", PointFields::Granular).unwrap();
    let columns = Columns::new(5, 1);
    // Ghost, wall, then a quasi-static, a dense and an unconfined (p = 0, sheared) particle.
    let friction_factors = [0.0, 0.0, 0.2, 0.5, 0.64];
    let inertial_numbers = [0.0, 0.0, 1e-4, 0.3, f64::INFINITY];
    let regimes = [
        Regime::QuasiStatic,
        Regime::QuasiStatic,
        Regime::QuasiStatic,
        Regime::Dense,
        Regime::Gaseous,
    ];
    for frame in 0..2 {
        let frame = Frame {
            granular: Some(GranularColumns {
                friction_factors: &friction_factors,
                inertial_numbers: &inertial_numbers,
                regimes: &regimes,
            }),
            ..columns.frame(0.25 * frame as f64)
        };
        recorder.write_frame(&frame).unwrap();
    }
    recorder.finish().unwrap();

    let summary = inspect(&path).unwrap();
    let report = summary.to_string();
    println!("{report}");
    assert_eq!(summary.channels[0].point_fields, PointFields::Granular.names());
    assert!(report.contains("point fields: x, y, z, speed, pressure, kind, mu, inertial_number, regime"));
    let frames = read_frames(&path).unwrap();
    assert_eq!(frames.len(), 2);
    assert!(frames.iter().all(|(_, points)| *points == columns.points()));
    let recorded = |name| -> Vec<f32> { read_field(&path, name).unwrap()[1].1.clone() };
    assert_eq!(recorded("mu"), [0.0, 0.2, 0.5, 0.64]);
    assert_eq!(recorded("inertial_number"), [0.0, 1e-4, 0.3, f32::INFINITY]);
    assert_eq!(recorded("regime"), [0.0, 0.0, 1.0, 2.0]);
    assert_eq!(
        recorded("pressure"),
        columns.points().iter().map(|p| p[4]).collect::<Vec<_>>()
    );
    let error = read_field(&path, "density").unwrap_err().to_string();
    assert!(error.contains("no point field `density`"), "{error}");
    std::fs::remove_file(&path).unwrap();
}

/// Material and solver options of a block of 2 mm glass beads (the mu(I) rheology).
const GLASS_BEADS: (&str, &str) = ("density: 1500.0, rheology: MuI()", "viscous_term: Implicit()");
/// Material and solver options of a block of water.
const WATER: (&str, &str) = ("density: 1000.0, rheology: Newtonian(viscosity: 1.0e-3)", "");

/// A 10 x 10 block of `material` (material and solver options) against the left wall of a
/// tank 30 spacings wide (DL = 5 mm), recorded every 0.01 s to 0.05 s through the public API;
/// returns the simulation at the end.
fn record_block(path: &std::path::Path, (material, solver): (&str, &str)) -> Simulation {
    let text = format!(
        r#"Scene(
            name: "block",
            domain: Domain(min: (0.0, 0.0), max: (0.15, 0.1)),
            material: Material({material}),
            particle_spacing: 0.005,
            blocks: [Rectangle(min: (0.0, 0.0), max: (0.05, 0.05))],
            walls: [Tank(min: (0.0, 0.0), max: (0.15, 0.1), open_top: true)],
            solver: Solver({solver}),
            end_time: 0.05,
            output_interval: 0.01,
        )"#
    );
    let scene = Scene::parse("block.ron".as_ref(), &text).unwrap();
    let mut sim = Simulation::new(&scene).unwrap();
    let recorder = Recorder::create(path, &scene.name, &scene.to_ron(), sim.point_fields()).unwrap();
    sim.start_recording(recorder, scene.output_interval);
    sim.run_until(scene.end_time).unwrap();
    sim.finish_recording().unwrap();
    sim
}

/// The values of a column at the particles a frame holds (ghosts left out), as written.
fn recorded_column(sim: &Simulation, column: &[f64]) -> Vec<f32> {
    let kinds = sim.column::<Kinds>().unwrap();
    (0..kinds.len())
        .filter(|&i| kinds[i] != Kind::Ghost)
        .map(|i| column[i] as f32)
        .collect()
}

#[test]
fn a_mu_i_scene_records_friction_inertial_number_and_regime() {
    let path = temp_path("mu-i-block");
    let sim = record_block(&path, GLASS_BEADS);
    let rheology = sim.world.resource::<MuIRheology>().clone();
    let (material, wall, _) = sim.particle_counts();

    let summary = inspect(&path).unwrap();
    println!("{summary}");
    let particles = &summary.channels[0];
    assert_eq!(particles.topic, "/particles");
    assert_eq!(
        particles.point_fields.join(","),
        "x,y,z,speed,pressure,kind,mu,inertial_number,regime"
    );
    let frames = read_frames(&path).unwrap();
    let times: Vec<f64> = frames.iter().map(|(t, _)| *t).collect();
    assert_eq!(times, [0.0, 0.01, 0.02, 0.03, 0.04, 0.05]);
    let kinds: Vec<Vec<f32>> = frames
        .iter()
        .map(|(_, points)| points.iter().map(|p| p[5]).collect())
        .collect();
    let mu = read_field(&path, "mu").unwrap();
    let inertial = read_field(&path, "inertial_number").unwrap();
    let regime = read_field(&path, "regime").unwrap();
    let (mu_s, mu_2) = (rheology.mu_s as f32, rheology.mu_2 as f32);
    let mut dense = 0;
    for frame in 0..frames.len() {
        assert_eq!(kinds[frame].len(), material + wall);
        for (point, &kind) in kinds[frame].iter().enumerate() {
            let (mu, inertial, regime) = (
                mu[frame].1[point],
                inertial[frame].1[point],
                regime[frame].1[point],
            );
            assert!((0.0..=mu_2).contains(&mu), "mu = {mu}");
            assert!(inertial >= 0.0, "I = {inertial}");
            assert!([0.0, 1.0, 2.0].contains(&regime), "regime {regime}");
            // The regime is that of mu (f32 rounding keeps the order, not the strict one).
            match regime as u8 {
                0 => assert!(mu <= mu_s, "quasi-static at mu = {mu}"),
                1 => assert!(mu_s <= mu && mu <= mu_2, "dense at mu = {mu}"),
                _ => assert!(mu >= mu_2, "gaseous at mu = {mu}"),
            }
            if inertial.is_infinite() {
                assert_eq!(regime, 2.0, "an unconfined particle that shears is gaseous");
            }
            if kind == 1.0 {
                assert_eq!((mu, inertial, regime), (0.0, 0.0, 0.0), "walls carry no rheology");
            }
            dense += usize::from(regime == 1.0);
        }
    }
    println!("{dense} dense points over {} frames", frames.len());
    assert!(dense > 0, "the collapsing block flows: some particles are dense");

    // The last frame is the simulation's state at the end, column by column.
    let last = frames.len() - 1;
    assert_eq!(
        mu[last].1,
        recorded_column(&sim, sim.column::<FrictionFactors>().unwrap())
    );
    assert_eq!(
        inertial[last].1,
        recorded_column(&sim, sim.column::<InertialNumbers>().unwrap())
    );
    let regimes = sim.column::<FlowRegimes>().unwrap();
    let regimes: Vec<f64> = regimes.iter().map(|&r| f64::from(r as u8)).collect();
    assert_eq!(regime[last].1, recorded_column(&sim, &regimes));
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_water_scene_records_the_six_base_fields() {
    let path = temp_path("water-block");
    let sim = record_block(&path, WATER);
    assert_eq!(sim.point_fields(), PointFields::Base);
    let (material, wall, _) = sim.particle_counts();
    let summary = inspect(&path).unwrap();
    assert_eq!(
        summary.channels[0].point_fields.join(","),
        "x,y,z,speed,pressure,kind"
    );
    let frames = read_frames(&path).unwrap();
    assert_eq!(frames.len(), 6);
    assert!(frames.iter().all(|(_, points)| points.len() == material + wall));
    let pressures = read_field(&path, "pressure").unwrap();
    for ((_, points), (_, pressures)) in frames.iter().zip(&pressures) {
        assert_eq!(*pressures, points.iter().map(|p| p[4]).collect::<Vec<_>>());
    }
    assert!(
        read_field(&path, "mu").is_err(),
        "a water frame has no friction factor"
    );
    std::fs::remove_file(&path).unwrap();
}

/// The Python snippets of docs/running.md, in order.
fn python_snippets() -> Vec<String> {
    let docs = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/docs/running.md")).unwrap();
    docs.split("```python\n")
        .skip(1)
        .map(|block| block.split("```").next().unwrap().to_owned())
        .collect()
}

/// Runs `script` with python3, which must have the packages docs/running.md names.
fn python(script: &str) -> String {
    let run = |args: &[&str]| {
        std::process::Command::new("python3")
            .args(args)
            .output()
            .expect("python3 runs")
    };
    let modules = run(&["-c", "import mcap, mcap_protobuf, numpy"]);
    assert!(
        modules.status.success(),
        "this test needs python3 with mcap, mcap-protobuf-support and numpy"
    );
    let output = run(&["-c", script]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "the Python of docs/running.md fails:\n{script}\n{stderr}"
    );
    String::from_utf8(output.stdout).unwrap()
}

#[test]
#[ignore = "needs python3 with mcap, mcap-protobuf-support and numpy (pip install ...): cargo test --release --test recording -- --ignored"]
fn the_documented_python_reads_water_and_mu_i_recordings() {
    let snippets = python_snippets();
    assert_eq!(snippets.len(), 2, "the reader and its mu(I) example");
    let (water, granular) = (temp_path("python-water"), temp_path("python-mu-i"));
    record_block(&water, WATER);
    record_block(&granular, GLASS_BEADS);
    let reader = |path: &std::path::Path| {
        snippets[0].replace("out/dam_break_water/recording.mcap", path.to_str().unwrap())
    };
    let layout = "\nprint(len(frames), len(scalars), ','.join(frames[-1][1].dtype.names))\n";

    let printed = python(&(reader(&water) + layout));
    assert_eq!(printed.trim(), "6 6 x,y,z,speed,pressure,kind");
    let printed = python(&(reader(&granular) + layout + &snippets[1]));
    println!("{printed}");
    let mut lines = printed.lines();
    assert_eq!(
        lines.next().unwrap(),
        "6 6 x,y,z,speed,pressure,kind,mu,inertial_number,regime"
    );
    // The regime counts of the last frame's material particles, as read here.
    let frames = read_frames(&granular).unwrap();
    let regimes = read_field(&granular, "regime").unwrap();
    let (points, regimes) = (&frames[5].1, &regimes[5].1);
    let count = |regime| {
        (0..points.len())
            .filter(|&i| points[i][5] == 0.0 && regimes[i] == regime)
            .count()
    };
    let expected = format!(
        "t = 0.05 s: regimes [{}, {}, {}]",
        count(0.0),
        count(1.0),
        count(2.0)
    );
    let summary = lines.next().unwrap();
    assert!(summary.starts_with(&expected), "{summary}, expected {expected}");
    std::fs::remove_file(&water).unwrap();
    std::fs::remove_file(&granular).unwrap();
}
