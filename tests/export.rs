//! `talus export` of a short recorded run of glass beads (mu(I), so every point field): the
//! .vtp files read back with vtkio hold the recorded values, the .pvd lists them with the
//! frames' times, the CSV files name each quantity with its unit and hold the recorded values,
//! PNG frames are those nearest the times asked for; a `Fields` probe's images are drawn at
//! its times and linked from the report; the particle renderer colours each particle by its
//! value at equal scales; a bad recording is an error, not a panic.

use glam::DVec2;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;
use talus::export::{VtpPoints, read_vtp};
use talus::plot::{Colours, ParticlePlot, particle_layout, render_particles_rgb};
use talus::recording::{self, PointFrame};

fn talus(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("talus-export-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// A 10 x 10 block of glass beads released against the left wall of a tank (DL = 5 mm),
/// recorded every 0.01 s to 0.05 s.
const BEADS: &str = r#"Scene(
    name: "beads",
    domain: Domain(min: (0.0, 0.0), max: (0.15, 0.1)),
    material: Material(density: 1500.0, rheology: MuI()),
    particle_spacing: 0.005,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.05, 0.05))],
    walls: [Tank(min: (0.0, 0.0), max: (0.15, 0.1), open_top: true)],
    solver: Solver(viscous_term: Implicit()),
    end_time: 0.05,
    output_interval: 0.01,
)"#;

/// Writes `scene` into a fresh folder and runs `talus run SCENE --out OUT ARGS...`, checked
/// to succeed; returns OUT.
fn run_scene(name: &str, scene: &str, args: &[&str]) -> PathBuf {
    let dir = scratch(name);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("scene.ron");
    std::fs::write(&path, scene).unwrap();
    let out = dir.join("out");
    let mut command = vec!["run", path.to_str().unwrap(), "--out", out.to_str().unwrap()];
    command.extend(args);
    let run = talus(&command);
    assert!(run.status.success(), "{}", text(&run.stderr));
    out
}

/// The beads run by `talus run`, once for all the tests.
fn recording() -> &'static Path {
    static RECORDING: OnceLock<PathBuf> = OnceLock::new();
    RECORDING.get_or_init(|| run_scene("run", BEADS, &[]).join("recording.mcap"))
}

/// `talus export RECORDING --to TO --out OUT OPTIONS...` of the shared recording, checked to
/// succeed.
fn export(to: &str, out: &Path, options: &[&str]) {
    let mut args = vec![
        "export",
        recording().to_str().unwrap(),
        "--to",
        to,
        "--out",
        out.to_str().unwrap(),
    ];
    args.extend(options);
    let export = talus(&args);
    assert!(export.status.success(), "{}", text(&export.stderr));
}

/// Every particle frame of the recording, all its fields.
fn frames() -> Vec<PointFrame> {
    let mut frames = Vec::new();
    recording::visit_point_frames(recording(), |frame| {
        frames.push(frame);
        Ok::<(), ()>(())
    })
    .unwrap()
    .unwrap();
    frames
}

fn files(dir: &Path, extension: &str) -> Vec<PathBuf> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|e| e == extension))
        .collect();
    files.sort();
    files
}

#[test]
fn vtk_frames_read_back_with_the_recorded_values() {
    let out = scratch("vtk");
    export("vtk", &out, &[]);
    let frames = frames();
    assert_eq!(frames.len(), 6, "frames at 0, 0.01, ..., 0.05 s");
    let vtp = files(&out, "vtp");
    assert_eq!(vtp.len(), frames.len());

    let pvd = std::fs::read_to_string(out.join("particles.pvd")).unwrap();
    let listed: Vec<(f64, &str)> = pvd
        .lines()
        .filter_map(|line| {
            let time = line.split("timestep=\"").nth(1)?.split('"').next()?;
            let file = line.split("file=\"").nth(1)?.split('"').next()?;
            Some((time.parse().unwrap(), file))
        })
        .collect();
    assert_eq!(listed.len(), frames.len());
    let mut infinite = 0;
    for ((frame, path), (time, file)) in frames.iter().zip(&vtp).zip(&listed) {
        assert_eq!(*time, frame.time);
        assert_eq!(path.file_name().unwrap().to_str().unwrap(), *file);
        let VtpPoints { points, arrays } = read_vtp(path).unwrap();
        let column = |name| frame.column(name).unwrap().collect::<Vec<f32>>();
        let expected: Vec<[f32; 3]> = (0..frame.len())
            .map(|i| [column("x")[i], column("y")[i], column("z")[i]])
            .collect();
        assert_eq!(points, expected, "positions at t = {time} s");
        let names: Vec<&str> = arrays.iter().map(|(name, _)| name.as_str()).collect();
        assert_eq!(
            names,
            ["speed", "pressure", "kind", "mu", "inertial_number", "regime"]
        );
        for (name, values) in &arrays {
            // Bit for bit, +infinity included (no NaN is recorded).
            assert_eq!(*values, column(name.as_str()), "{name} at t = {time} s");
        }
        infinite += column("inertial_number")
            .iter()
            .filter(|i| i.is_infinite())
            .count();
    }
    assert!(infinite > 0, "the free surface carries infinite inertial numbers");
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn csv_headers_name_units_and_rows_hold_the_recorded_values() {
    let out = scratch("csv");
    export("csv", &out, &["--frames"]);

    let scalars = recording::read_scalars(recording()).unwrap();
    let csv = std::fs::read_to_string(out.join("scalars.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time_s,step,dt_s,kinetic_energy_J_per_m,max_speed_m_per_s,max_density_error,\
         material_particles,wall_particles,ghost_particles,viscous_iterations,viscous_residual"
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|line| line.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), scalars.len());
    for (row, s) in rows.iter().zip(&scalars) {
        let expected = [
            s.time,
            s.step as f64,
            s.dt,
            s.kinetic_energy,
            s.max_speed,
            s.max_density_error,
            s.material_particles as f64,
            s.wall_particles as f64,
            s.ghost_particles as f64,
            f64::from(s.viscous_iterations.unwrap()),
            s.viscous_residual.unwrap(),
        ];
        assert_eq!(*row, expected);
    }
    assert!(rows.last().unwrap()[3] > 0.0, "the block is moving");

    let frames = frames();
    let csv_frames = files(&out, "csv")
        .into_iter()
        .filter(|p| p.file_name().unwrap() != "scalars.csv")
        .collect::<Vec<_>>();
    assert_eq!(csv_frames.len(), frames.len());
    for (frame, path) in frames.iter().zip(&csv_frames) {
        let csv = std::fs::read_to_string(path).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next().unwrap(), format!("# t = {} s", frame.time));
        assert_eq!(
            lines.next().unwrap(),
            "x_m,y_m,z_m,speed_m_per_s,pressure_Pa,kind,mu,inertial_number,regime"
        );
        let values: Vec<f32> = lines
            .flat_map(|line| line.split(',').map(|v| v.parse::<f32>().unwrap()))
            .collect();
        assert_eq!(values, frame.values, "t = {} s", frame.time);
    }
    let _ = std::fs::remove_dir_all(&out);
}

/// Width and height of a PNG file, from its IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{} is a PNG", path.display());
    assert_eq!(&bytes[12..16], b"IHDR");
    let word = |at: usize| u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap());
    (word(16), word(20))
}

#[test]
fn png_renders_the_frames_nearest_the_times_asked_for() {
    let out = scratch("png");
    export("png", &out, &["--field", "regime", "--times", "0.031,0,7"]);
    let written = files(&out, "png");
    let names: Vec<_> = written
        .iter()
        .map(|p| p.file_name().unwrap().to_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["regime_00000.png", "regime_00003.png", "regime_00005.png"]
    );
    for path in &written {
        let (width, height) = png_size(path);
        assert_eq!(width, 800);
        assert!(height > 200 && height < 1200, "{height}");
    }

    let default = scratch("png-default");
    export("png", &default, &[]);
    assert_eq!(
        files(&default, "png").len(),
        6,
        "all six frames, speed by default"
    );

    let nothing = scratch("png-missing");
    let missing = talus(&[
        "export",
        recording().to_str().unwrap(),
        "--to",
        "png",
        "--field",
        "density",
        "--out",
        nothing.to_str().unwrap(),
    ]);
    assert_eq!(missing.status.code(), Some(1));
    assert!(text(&missing.stderr).contains("no point field `density`"));
    assert!(!nothing.exists(), "no output folder for a missing field");
    let _ = std::fs::remove_dir_all(&out);
    let _ = std::fs::remove_dir_all(&default);
}

/// A PNG file decoded with the `png` crate: width, height and RGB bytes, row by row.
fn decode_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::fs::File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut reader = png::Decoder::new(std::io::BufReader::new(file))
        .read_info()
        .unwrap();
    let mut rgb = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut rgb).unwrap();
    assert_eq!(
        (info.color_type, info.bit_depth),
        (png::ColorType::Rgb, png::BitDepth::Eight),
        "{}",
        path.display()
    );
    rgb.truncate(info.buffer_size());
    (info.width, info.height, rgb)
}

/// The beads with a `Fields` probe of speed, pressure and regime at three times, one of them
/// between the frames of the interval.
fn beads_with_fields() -> String {
    BEADS.replace(
        "output_interval: 0.01,",
        r#"output_interval: 0.01,
        probes: [Fields(
            name: "fields",
            times: [0.0, 0.0123, 0.05],
            fields: [Speed, Pressure, Regime],
            view: Some(((-0.01, -0.01), (0.12, 0.07))),
        )],"#,
    )
}

const FIELD_TIMES: [f64; 3] = [0.0, 0.0123, 0.05];

#[test]
fn a_fields_probe_draws_each_field_at_each_time_into_the_report() {
    let out = run_scene("fields", &beads_with_fields(), &[]);
    // The recording holds a frame at each of the probe's times, besides the interval's.
    let frame_times = recording::frame_times(&out.join("recording.mcap")).unwrap();
    for t in FIELD_TIMES {
        assert!(
            frame_times.iter().any(|f| (f - t).abs() < 1e-9),
            "no frame at t = {t} s: {frame_times:?}"
        );
    }
    assert_eq!(
        frame_times.len(),
        7,
        "every 0.01 s and at 0.0123 s: {frame_times:?}"
    );

    let report = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(report.contains("\n## Fields\n"), "{report}");
    let view = (DVec2::new(-0.01, -0.01), DVec2::new(0.12, 0.07));
    let regimes = ["quasi-static", "dense", "gaseous"];
    // Okabe & Ito's blue, bluish green and vermillion; the walls' grey.
    let (dense, grey) = ((0, 158, 115), (200, 200, 200));
    for field in ["speed", "pressure", "regime"] {
        let colours = match field {
            "regime" => Colours::Categories(&regimes),
            _ => Colours::Continuous { range: None },
        };
        let layout = particle_layout(
            &[],
            &ParticlePlot {
                title: "",
                label: "",
                colours,
                diameter: 0.005,
                view: Some(view),
                width: 800,
                fixed: &[],
            },
        )
        .unwrap();
        for k in 0..FIELD_TIMES.len() {
            let name = format!("fields_{field}_{k}.png");
            assert!(
                report.contains(&format!("]({name})")),
                "report.md links {name}\n{report}"
            );
            let (width, height, rgb) = decode_png(&out.join(&name));
            assert_eq!((width, height), (layout.width, layout.height), "{name}");
            // Colours inside the plotting area: white, the walls' grey and the particles'.
            let (left, top) = layout.pixel(DVec2::new(view.0.x, view.1.y));
            let (right, bottom) = layout.pixel(DVec2::new(view.1.x, view.0.y));
            let mut seen = std::collections::HashSet::new();
            for row in top.max(0)..bottom.min(height as i32) {
                for column in left.max(0)..right.min(width as i32) {
                    let at = 3 * (row as usize * width as usize + column as usize);
                    seen.insert((rgb[at], rgb[at + 1], rgb[at + 2]));
                }
            }
            assert!(seen.contains(&grey), "{name}: walls in grey");
            assert!(
                seen.iter().any(|&c| c != grey && c != (255, 255, 255)),
                "{name}: particles in colour, {seen:?}"
            );
            if field == "regime" && k == 2 {
                assert!(
                    seen.contains(&dense),
                    "{name}: the collapsing block flows densely"
                );
            }
        }
    }

    // A run that ends before a time says so instead of drawing another frame.
    let short = run_scene("fields-short", &beads_with_fields(), &["--until", "0.03"]);
    let report = std::fs::read_to_string(short.join("report.md")).unwrap();
    assert!(report.contains("](fields_regime_1.png)"), "{report}");
    assert!(!short.join("fields_regime_2.png").exists());
    assert!(
        report.contains("regime: not reached (the run ended at t = 0.0300 s)"),
        "{report}"
    );
    let _ = std::fs::remove_dir_all(out.parent().unwrap());
    let _ = std::fs::remove_dir_all(short.parent().unwrap());
}

#[test]
fn the_renderer_colours_each_particle_by_its_value_at_equal_scales() {
    // A lattice twice as wide as tall, values rising along x and y; a NaN in a corner.
    let spacing = 0.01;
    let points: Vec<DVec2> = (0..40)
        .flat_map(|i| (0..20).map(move |j| DVec2::new(i as f64, j as f64) * spacing))
        .collect();
    let mut values: Vec<f64> = points.iter().map(|p| p.x + 2.0 * p.y).collect();
    values[0] = f64::NAN;
    let plot = ParticlePlot {
        title: "lattice",
        label: "x + 2 y (m)",
        colours: Colours::Continuous { range: None },
        diameter: spacing,
        view: None,
        width: 800,
        fixed: &[],
    };
    let (layout, rgb) = render_particles_rgb(&points, &values, &plot).unwrap();
    let at = |p: DVec2| {
        let (column, row) = layout.pixel(p);
        let k = 3 * (row as usize * layout.width as usize + column as usize);
        (rgb[k], rgb[k + 1], rgb[k + 2])
    };
    // Equal scales: a 2:1 lattice fills a 2:1 plotting area, to a pixel of rounding.
    let (left, top) = layout.pixel(DVec2::new(-0.5 * spacing, 19.5 * spacing));
    let (right, bottom) = layout.pixel(DVec2::new(39.5 * spacing, -0.5 * spacing));
    assert!(
        ((right - left) - 2 * (bottom - top)).abs() <= 2,
        "{left} {right} {top} {bottom}"
    );
    // Viridis' ends at the smallest and largest finite values, grey for none.
    assert_eq!(at(DVec2::new(spacing, 0.0)), (68, 1, 84), "smallest finite value");
    assert_eq!(at(*points.last().unwrap()), (254, 232, 37), "largest value");
    assert_eq!(at(points[0]), (150, 150, 150), "NaN");
    // Colours rise monotonically in the green channel along the lattice's diagonal.
    let greens: Vec<u8> = (1..20).map(|k| at(DVec2::splat(k as f64 * spacing)).1).collect();
    assert!(greens.windows(2).all(|w| w[0] <= w[1]), "{greens:?}");
}

#[test]
fn a_bad_recording_is_an_error_not_a_panic() {
    let out = scratch("bad");
    for (recording, why) in [
        ("no/such/recording.mcap", "No such file"),
        ("scenes/dam_break_water.ron", "MCAP"),
    ] {
        for to in ["vtk", "csv", "png"] {
            let export = talus(&["export", recording, "--to", to, "--out", out.to_str().unwrap()]);
            let stderr = text(&export.stderr);
            assert_eq!(export.status.code(), Some(1), "{stderr}");
            assert!(stderr.contains(recording) && stderr.contains(why), "{stderr}");
            assert!(!stderr.contains("panicked"), "{stderr}");
            assert!(!out.exists(), "no output folder for a bad recording");
        }
    }
    let misplaced = talus(&["export", "x.mcap", "--to", "vtk", "--frames"]);
    assert_eq!(misplaced.status.code(), Some(1));
    assert!(text(&misplaced.stderr).contains("--frames is an option of --to csv"));
}
