//! `talus study`: one run per varied value, each measured against the scene's reference, and
//! the table written; `--vary` lists split at top-level commas only.

use std::path::Path;
use talus::reference::run_and_measure;
use talus::runner::Runner;
use talus::study::{Variation, csv, markdown, run_study};
use talus::{Scene, Simulation};

#[test]
fn vary_lists_split_at_top_level_commas() {
    let v = Variation::parse("blocks.0.max=[0.1, 0.2],[0.2, 0.2]").unwrap();
    assert_eq!(v.path, "blocks.0.max");
    assert_eq!(v.values, ["[0.1, 0.2]", "[0.2, 0.2]"]);
    let v = Variation::parse("solver.viscous_term=Explicit,{\"Implicit\": {}}").unwrap();
    assert_eq!(v.values, ["Explicit", "{\"Implicit\": {}}"]);
    for bad in [
        "particle_spacing",
        "particle_spacing=",
        "particle_spacing=0.1,,0.2",
        "=1,2",
    ] {
        assert!(Variation::parse(bad).is_err(), "{bad}");
    }
}

#[test]
fn a_dam_break_study_measures_each_run_against_martin_and_moyce() {
    let path = Path::new("scenes/dam_break_water.ron");
    // To the first measured point only (T = 0.832, t = 0.072 s), at L/DL = 10 and 12.5,
    // without the scene's probes (its images' times lie past that end).
    let scene = Scene::load(path)
        .unwrap()
        .with_overrides(&["end_time=0.075".into(), "probes=[]".into()])
        .unwrap();
    let vary = [Variation::parse("particle_spacing=0.0146,0.01168").unwrap()];
    let mut heard = Vec::new();
    // With a surface probe at the measured point, which each run writes into its folder.
    let probed = scene
        .with_overrides(&[r#"probes=[{"SurfaceProfile": {"name": "surface", "times": [0.072]}}]"#.into()])
        .unwrap();
    let dir = std::env::temp_dir().join(format!("talus-study-runs-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let runs = run_study(&probed, path, &[], &vary, Some(&dir), |line| {
        heard.push(line.to_string())
    })
    .unwrap();
    for k in [1, 2] {
        let surface = dir.join(format!("run_{k}")).join("surface.csv");
        let text = std::fs::read_to_string(&surface).unwrap_or_default();
        assert!(text.lines().count() > 2, "{}: {text:?}", surface.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert_eq!(runs.len(), 2);
    assert_eq!(
        heard.len(),
        4,
        "a line at the start and end of each run: {heard:?}"
    );
    for (run, dl) in runs.iter().zip([0.0146, 0.01168]) {
        assert_eq!(run.overrides, [format!("particle_spacing={dl}")]);
        assert!(run.steps > 50 && run.wall_seconds > 0.0);
        // The study's measure is the reference's, of the same run.
        let single = scene.with_overrides(&[format!("particle_spacing={dl}")]).unwrap();
        let mut sim = Simulation::new(&single).unwrap();
        let (_, measures) = run_and_measure(&Runner::new(&single), path, &mut sim).unwrap();
        assert_eq!(run.measures, measures);
        assert_eq!(measures[0].name, "front error max");
        // One point: the largest error is the mean's magnitude; the coarse front leads.
        assert_eq!(measures[0].value, measures[1].value.abs());
        assert!(measures[1].value > 0.0 && measures[1].value < 0.5, "{measures:?}");
    }
    let table = csv(&runs);
    let lines: Vec<&str> = table.lines().collect();
    assert_eq!(
        lines[0],
        "particle_spacing,particles,steps,wall_time_s,front_error_max,front_error_mean"
    );
    assert_eq!(lines.len(), 3);
    // A plain value is written unquoted (`export::csv_field`).
    assert!(lines[1].starts_with("0.0146,"), "{}", lines[1]);
    let report = markdown(&scene.name, &runs);
    assert!(report.contains("| particle_spacing=0.01168 |"), "{report}");
}

#[test]
fn a_study_of_a_scene_without_reference_is_refused() {
    let out = std::env::temp_dir().join(format!("talus-study-{}", std::process::id()));
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_talus"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .args([
            "study",
            "scenes/hydrostatic_water.ron",
            "--vary",
            "particle_spacing=0.01,0.02",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    assert_eq!(run.status.code(), Some(1));
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(stderr.contains("has none"), "{stderr}");
    assert!(!out.exists(), "no output folder for a refused study");
}
