//! `talus check` on broken scenes: each file in `tests/bad_scenes/` is a small valid scene
//! with one defect (named in its first line). The command must exit with the scene-error
//! code, name the file, the line and column and the field at fault, say what is wrong, and
//! never panic. The shipped scenes must all pass the same check.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// One broken scene and what `talus check` must say about it.
struct Case {
    /// File name in `tests/bad_scenes/`.
    file: &'static str,
    /// Expected exit status: 2 for a scene error.
    code: i32,
    /// Expected `LINE:COL` of the report's first line, where the error has a location.
    at: Option<(usize, usize)>,
    /// Expected field path (reported as ``field `PATH`:``), for semantic errors.
    field: Option<&'static str>,
    /// Fragments the report's first line must contain (compared ignoring whitespace, as the
    /// report is wrapped to the terminal width).
    fragments: &'static [&'static str],
}

const CASES: &[Case] = &[
    Case {
        file: "syntax_missing_comma.ron",
        code: 2,
        // The comma is missing at the end of line 6; the parser stops at the next key.
        at: Some((7, 9)),
        field: None,
        fragments: &["Expected comma"],
    },
    Case {
        file: "syntax_unclosed_paren.ron",
        code: 2,
        at: Some((17, 19)),
        field: None,
        fragments: &["Unexpected end of RON"],
    },
    Case {
        file: "unknown_field.ron",
        code: 2,
        at: Some((9, 5)),
        field: None,
        fragments: &[
            "Unexpected field named `particle_spacng` in `Scene`",
            "`particle_spacing`",
        ],
    },
    Case {
        file: "misspelt_variant.ron",
        code: 2,
        at: Some((7, 19)),
        field: None,
        fragments: &[
            "Unexpected variant named `Newtonan` in enum `Rheology`",
            "expected one of `Inviscid`, `Newtonian`, `MuI`, `Bingham`, `HerschelBulkley`, or `PowerLaw`",
        ],
    },
    Case {
        file: "wrong_type.ron",
        code: 2,
        at: Some((6, 17)),
        field: None,
        fragments: &["Expected float"],
    },
    Case {
        file: "missing_end_time.ron",
        code: 2,
        // Reported at the closing parenthesis of `Scene(`, where the field was expected.
        at: Some((17, 1)),
        field: None,
        fragments: &["Unexpected missing field named `end_time` in `Scene`"],
    },
    Case {
        file: "negative_density.ron",
        code: 2,
        at: Some((6, 9)),
        field: Some("material.density"),
        fragments: &["must be > 0 kg/m^3, got -1000"],
    },
    Case {
        file: "zero_spacing.ron",
        code: 2,
        // Line 1's comment also says `particle_spacing:`; the error must point at the key.
        at: Some((9, 5)),
        field: Some("particle_spacing"),
        fragments: &["must be > 0 m, got 0"],
    },
    Case {
        file: "support_ratio_low.ron",
        code: 2,
        at: Some((10, 5)),
        field: Some("support_ratio"),
        fragments: &["r_e / DL must lie in [2, 8], got 1.5"],
    },
    Case {
        file: "courant_one.ron",
        code: 2,
        at: Some((14, 9)),
        field: Some("solver.courant"),
        fragments: &["must lie in (0, 1), got 1"],
    },
    Case {
        file: "tank_inverted.ron",
        code: 2,
        at: Some((11, 13)),
        field: Some("walls[0]"),
        fragments: &["a tank's max must lie above and to the right of its min"],
    },
    Case {
        file: "beta_outside.ron",
        code: 2,
        at: Some((15, 9)),
        field: Some("solver.free_surface_beta"),
        fragments: &["beta must lie in (0, 1), got 1.2"],
    },
    Case {
        file: "continuity_diffusion_outside.ron",
        code: 2,
        // The field path passes `material.density` (line 6) to reach `solver.density`.
        at: Some((15, 29)),
        field: Some("solver.density.diffusion"),
        fragments: &["delta must lie in [0, 1], got 1.5"],
    },
    Case {
        file: "block_outside_domain.ron",
        code: 2,
        at: Some((10, 14)),
        field: Some("blocks[0]"),
        fragments: &["the block lies (partly) outside the domain"],
    },
    Case {
        file: "block_located_past_comments.ron",
        code: 2,
        // A string and comments before and inside the list mention `blocks:`, commas and
        // brackets; the error must point at the second element itself.
        at: Some((15, 9)),
        field: Some("blocks[1]"),
        fragments: &["the block lies (partly) outside the domain"],
    },
    Case {
        file: "block_overlaps_wall.ron",
        code: 2,
        // Caught when the particles are built, not by `Scene::validate`.
        at: Some((10, 14)),
        field: Some("blocks[0]"),
        fragments: &["the block overlaps a wall at", "walls must not cross material"],
    },
    Case {
        file: "fixed_time_step_too_large.ron",
        code: 2,
        at: Some((16, 9)),
        field: Some("solver.time_step"),
        fragments: &[
            "the fixed time step 1.000e-2 s breaks the acoustic",
            "use a smaller step or `Adaptive`",
        ],
    },
    Case {
        file: "fixed_time_step_breaks_viscous_limit.ron",
        code: 2,
        at: Some((16, 9)),
        field: Some("solver.time_step"),
        fragments: &[
            "the fixed time step 1.000e-4 s breaks the viscous, C_v rho DL^2 / eta_max limit of 1.250e-5 s",
            "use a smaller step or `Adaptive`",
        ],
    },
    Case {
        file: "too_many_particles.ron",
        code: 2,
        at: Some((9, 5)),
        field: Some("particle_spacing"),
        fragments: &[
            "the scene needs about 1.000e12 particles",
            "this machine's memory holds at most",
        ],
    },
    Case {
        file: "domain_too_large.ron",
        code: 2,
        // Few particles, but the neighbour grid over the domain cannot be allocated (this
        // used to abort with `memory allocation of ... bytes failed`).
        at: Some((4, 5)),
        field: Some("domain"),
        fragments: &["the neighbour grid over the domain needs about 6.250e12 cells"],
    },
    Case {
        file: "non_ascii_column.ron",
        code: 2,
        // Column 49 in characters (52 in bytes: `ä`, `ρ` and `³` take two bytes each).
        at: Some((10, 49)),
        field: Some("support_ratio"),
        fragments: &["r_e / DL must lie in [2, 8], got 1.5"],
    },
    Case {
        file: "viscous_tolerance_outside.ron",
        code: 2,
        at: Some((15, 13)),
        field: Some("solver.viscous_term.tolerance"),
        fragments: &["must lie in (0, 1), got 1.5"],
    },
    Case {
        file: "viscous_max_iterations_zero.ron",
        code: 2,
        at: Some((14, 32)),
        field: Some("solver.viscous_term.max_iterations"),
        fragments: &["must be at least 1 iteration"],
    },
    Case {
        file: "viscous_unknown_field.ron",
        code: 2,
        at: Some((14, 32)),
        field: None,
        fragments: &[
            "Unexpected field named `max_iteration` in `Implicit`",
            "`tolerance` or `max_iterations`",
        ],
    },
    Case {
        file: "empty.ron",
        code: 2,
        at: Some((1, 1)),
        field: None,
        fragments: &["Expected opening `(` for struct `Scene`"],
    },
    Case {
        file: "mu_2_below_mu_s.ron",
        code: 2,
        at: Some((7, 34)),
        field: Some("material.rheology.mu_2"),
        fragments: &["must exceed mu_s = 0.5, got 0.4"],
    },
    Case {
        file: "bingham_negative_yield_stress.ron",
        code: 2,
        at: Some((7, 52)),
        field: Some("material.rheology.yield_stress"),
        fragments: &["must be >= 0 Pa, got -5"],
    },
    Case {
        file: "bingham_negative_plastic_viscosity.ron",
        code: 2,
        at: Some((7, 27)),
        field: Some("material.rheology.plastic_viscosity"),
        fragments: &["must be >= 0 Pa s, got -1"],
    },
    Case {
        file: "bingham_regularisation_zero.ron",
        code: 2,
        at: Some((7, 71)),
        field: Some("material.rheology.regularisation"),
        fragments: &["m must be > 0 s, got 0"],
    },
    Case {
        file: "herschel_bulkley_flow_index_zero.ron",
        code: 2,
        at: Some((7, 53)),
        field: Some("material.rheology.flow_index"),
        fragments: &["must be > 0, got 0"],
    },
    Case {
        file: "herschel_bulkley_consistency_negative.ron",
        code: 2,
        at: Some((7, 35)),
        field: Some("material.rheology.consistency"),
        fragments: &["must be > 0 Pa s^n, got -2"],
    },
    Case {
        file: "herschel_bulkley_cap_zero.ron",
        code: 2,
        at: Some((7, 112)),
        field: Some("material.rheology.viscosity_cap"),
        fragments: &["must be > 0 Pa s, got 0"],
    },
    Case {
        file: "herschel_bulkley_negative_yield_stress.ron",
        code: 2,
        at: Some((7, 70)),
        field: Some("material.rheology.yield_stress"),
        fragments: &["must be >= 0 Pa, got -1"],
    },
    Case {
        file: "barker_gray_alpha_outside.ron",
        code: 2,
        at: Some((7, 54)),
        field: Some("material.rheology.regularisation.alpha"),
        fragments: &["must lie in (0, 2), got 2.5"],
    },
    Case {
        file: "barker_gray_nowhere_well_posed.ron",
        code: 2,
        at: Some((7, 47)),
        field: Some("material.rheology.regularisation"),
        fragments: &["is nowhere well-posed"],
    },
    Case {
        file: "mu_i_unknown_field.ron",
        code: 2,
        at: Some((7, 23)),
        field: None,
        fragments: &["Unexpected field named `mu_static` in `MuI`", "`mu_s`"],
    },
    Case {
        file: "probe_outside_domain.ron",
        code: 2,
        at: Some((13, 40)),
        field: Some("probes[0].station"),
        fragments: &["must lie inside the domain, got 0.5"],
    },
    Case {
        file: "probe_name_taken.ron",
        code: 2,
        at: Some((13, 52)),
        field: Some("probes[1].name"),
        fragments: &["is taken by an earlier probe"],
    },
    Case {
        file: "section_outside_domain.ron",
        code: 2,
        at: Some((13, 43)),
        field: Some("probes[0].x"),
        fragments: &["must lie inside the domain, got 0.3"],
    },
    Case {
        file: "section_half_width_small.ron",
        code: 2,
        at: Some((13, 51)),
        field: Some("probes[0].half_width"),
        fragments: &["must be at least DL / 2 = 0.005 m, got 0.001"],
    },
    Case {
        file: "surface_times_unordered.ron",
        code: 2,
        at: Some((13, 46)),
        field: Some("probes[0].times"),
        fragments: &["ascending order within [0, end_time = 1] s"],
    },
    Case {
        file: "bottom_pressure_width_small.ron",
        code: 2,
        at: Some((13, 58)),
        field: Some("probes[0].width"),
        fragments: &["between DL = 0.01 m and the domain's width, got 0.002"],
    },
    Case {
        file: "runout_stop_fraction_outside.ron",
        code: 2,
        at: Some((13, 36)),
        field: Some("probes[0].stop_fraction"),
        fragments: &["must lie in (0, 1), got 1.5"],
    },
    Case {
        file: "wall_friction_negative.ron",
        code: 2,
        at: Some((11, 82)),
        field: Some("walls[0].slip.friction"),
        fragments: &["must be finite and at least 0, got -0.2"],
    },
    Case {
        file: "runout_front_depth_zero.ron",
        code: 2,
        at: Some((13, 36)),
        field: Some("probes[0].front_depth"),
        fragments: &["must be > 0 m, got 0"],
    },
    Case {
        file: "runout_origin_outside.ron",
        code: 2,
        at: Some((13, 36)),
        field: Some("probes[0].origin"),
        fragments: &["must lie inside the domain, got -1"],
    },
    Case {
        file: "pressure_sensor_outside.ron",
        code: 2,
        at: Some((13, 60)),
        field: Some("probes[0].to"),
        fragments: &["must be a finite point inside the domain, got (0.25, 0.05)"],
    },
    Case {
        file: "runout_every_zero.ron",
        code: 2,
        at: Some((13, 36)),
        field: Some("probes[0].every"),
        fragments: &["must be > 0 s and leave at most 1e6 samples", "got 0e0"],
    },
    Case {
        file: "fields_none.ron",
        code: 2,
        at: Some((13, 51)),
        field: Some("probes[0].fields"),
        fragments: &["must name one field or more"],
    },
    Case {
        file: "fields_regime_without_mu_i.ron",
        code: 2,
        at: Some((13, 67)),
        field: Some("probes[0].fields[1]"),
        fragments: &["the scene has no flow regime: Regime needs the MuI rheology"],
    },
    Case {
        file: "fields_listed_twice.ron",
        code: 2,
        at: Some((13, 77)),
        field: Some("probes[0].fields[2]"),
        fragments: &["Pressure is listed twice"],
    },
    Case {
        file: "fields_view_inverted.ron",
        code: 2,
        at: Some((13, 68)),
        field: Some("probes[0].view"),
        fragments: &["with x1 > x0 and y1 > y0", "got ((0.2, 0.0), (0.0, 0.3))"],
    },
    Case {
        file: "fields_times_past_end.ron",
        code: 2,
        at: Some((13, 37)),
        field: Some("probes[0].times"),
        fragments: &["ascending order within [0, end_time = 1] s"],
    },
    Case {
        file: "output_interval_too_many_frames.ron",
        code: 2,
        at: Some((13, 5)),
        field: Some("output_interval"),
        fragments: &[
            "must leave at most 1e6 frames over end_time = 1 s",
            "got 1e-7 (1e7 frames)",
        ],
    },
    Case {
        file: "end_time_too_many_steps.ron",
        code: 2,
        at: Some((12, 5)),
        field: Some("end_time"),
        fragments: &[
            "takes at least 7.9",
            "steps of at most dt = 1.26",
            "more than the 1e9 a run may take",
        ],
    },
    Case {
        file: "fixed_time_step_too_many_steps.ron",
        code: 2,
        at: Some((13, 9)),
        field: Some("solver.time_step"),
        fragments: &[
            "takes 1.000e12 steps of dt = 1.000e-12 s",
            "more than the 1e9 a run may take",
        ],
    },
    Case {
        file: "settling_duration_infinite.ron",
        code: 2,
        at: Some((13, 33)),
        field: Some("solver.settling.duration"),
        fragments: &["must be finite and >= 0 s, got inf"],
    },
    Case {
        file: "gate_lift_start_nan.ron",
        code: 2,
        at: Some((14, 23)),
        field: Some("gates[0].release.start"),
        fragments: &["must be finite and >= 0 s, got NaN"],
    },
    Case {
        file: "pressure_sensor_every_too_small.ron",
        code: 2,
        at: Some((13, 76)),
        field: Some("probes[0].every"),
        fragments: &["must be > 0 s and leave at most 1e6 samples", "got 1e-300"],
    },
    Case {
        file: "section_time_nan.ron",
        code: 2,
        at: Some((13, 67)),
        field: Some("probes[0].times"),
        fragments: &["ascending order within [0, end_time = 1] s"],
    },
    Case {
        file: "not_utf8.ron",
        code: 2,
        at: None,
        field: None,
        fragments: &["cannot read the scene", "stream did not contain valid UTF-8"],
    },
];

fn manifest_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Runs `talus check SCENE` from the crate root; `scene` is relative to it.
fn check(scene: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_talus"))
        .arg("check")
        .arg(scene)
        .current_dir(manifest_dir())
        .env("NO_COLOR", "1")
        .env_remove("NO_GRAPHICS")
        .env_remove("FORCE_COLOR")
        .env_remove("CLICOLOR_FORCE")
        .output()
        .expect("talus runs")
}

/// The report's first paragraph: miette's `× ...` line and its `│ ...` continuation lines,
/// or a plain `error: ...` line, with the markers removed and the lines joined.
fn headline(stderr: &str) -> String {
    let mut lines = stderr.lines().map(str::trim_start);
    let Some(first) = lines.find(|l| l.starts_with('×') || l.starts_with("error:")) else {
        return String::new();
    };
    let mut head = first.trim_start_matches('×').trim().to_string();
    for line in lines {
        let Some(rest) = line.strip_prefix('│') else {
            break;
        };
        head.push(' ');
        head.push_str(rest.trim());
    }
    head
}

fn without_whitespace(s: &str) -> String {
    s.chars().filter(|c| !c.is_whitespace()).collect()
}

/// What is wrong with the output for `case`, if anything.
fn problems(case: &Case, scene: &str, output: &Output) -> Vec<String> {
    let stderr = String::from_utf8_lossy(&output.stderr);
    let head = headline(&stderr);
    let compact = without_whitespace(&head);
    let mut problems = Vec::new();
    if output.status.code() != Some(case.code) {
        problems.push(format!(
            "exit status {:?}, expected {}",
            output.status.code(),
            case.code
        ));
    }
    if stderr.contains("panicked") {
        problems.push("the program panicked".into());
    }
    if head.is_empty() {
        problems.push("no report (`× ...` or `error: ...`) on stderr".into());
    }
    match case.at {
        Some((line, col)) => {
            let position = format!("{scene}:{line}:{col}:");
            if !compact.starts_with(&position) {
                problems.push(format!("the first line does not start with `{position}`"));
            }
        }
        None => {
            if !compact.contains(scene) {
                problems.push(format!("the first line does not name `{scene}`"));
            }
        }
    }
    if let Some(field) = case.field {
        let named = format!("field`{field}`:");
        if !compact.contains(&named) {
            problems.push(format!("the first line does not name field `{field}`"));
        }
    }
    for fragment in case.fragments {
        if !compact.contains(&without_whitespace(fragment)) {
            problems.push(format!("the first line does not say `{fragment}`"));
        }
    }
    problems
}

#[test]
fn bad_scenes_are_reported_at_their_defect() {
    let mut failures = Vec::new();
    for case in CASES {
        let scene = format!("tests/bad_scenes/{}", case.file);
        assert!(manifest_dir().join(&scene).is_file(), "{scene} is missing");
        let output = check(Path::new(&scene));
        let problems = problems(case, &scene, &output);
        if !problems.is_empty() {
            failures.push(format!(
                "{scene}:\n  - {}\n  stderr:\n{}",
                problems.join("\n  - "),
                String::from_utf8_lossy(&output.stderr)
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} bad scenes were not reported as expected:\n\n{}",
        failures.len(),
        CASES.len(),
        failures.join("\n")
    );
}

#[test]
fn every_bad_scene_has_a_case() {
    let dir = manifest_dir().join("tests/bad_scenes");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("tests/bad_scenes exists")
        .map(|entry| {
            entry
                .expect("readable entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .filter(|name| name.ends_with(".ron"))
        .collect();
    files.sort();
    let mut cases: Vec<String> = CASES.iter().map(|c| c.file.to_string()).collect();
    cases.sort();
    assert_eq!(
        files, cases,
        "the files in tests/bad_scenes/ and the cases differ"
    );
}

#[test]
fn shipped_scenes_pass_check() {
    let mut scenes: Vec<PathBuf> = std::fs::read_dir(manifest_dir().join("scenes"))
        .expect("scenes/ exists")
        .map(|entry| entry.expect("readable entry").path())
        .filter(|path| path.extension().is_some_and(|e| e == "ron"))
        .collect();
    scenes.sort();
    assert!(!scenes.is_empty(), "no scenes in scenes/");
    let mut failures = Vec::new();
    for scene in &scenes {
        let output = check(scene);
        let stderr = String::from_utf8_lossy(&output.stderr);
        if output.status.code() != Some(0) || stderr.contains("panicked") {
            failures.push(format!(
                "{}: exit status {:?}\n{stderr}",
                scene.display(),
                output.status.code()
            ));
        }
    }
    assert!(
        failures.is_empty(),
        "shipped scenes failed `talus check`:\n{}",
        failures.join("\n")
    );
}

/// Runs `talus ARGS` from the crate root, killed after `limit`: `None` if it was (a run that
/// does not end).
fn talus_within(args: &[&str], limit: std::time::Duration) -> Option<Output> {
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_talus"))
        .args(args)
        .current_dir(manifest_dir())
        .env("NO_COLOR", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("talus runs");
    let started = std::time::Instant::now();
    while child.try_wait().expect("talus can be waited on").is_none() {
        if started.elapsed() > limit {
            child.kill().expect("talus can be killed");
            child.wait().expect("talus ends once killed");
            return None;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    Some(child.wait_with_output().expect("talus's output"))
}

#[test]
fn a_scene_that_cannot_finish_is_refused_by_check_and_run() {
    // Issue 32: frames 1e-300 s apart clamped every step onto the next frame, and `talus run`
    // never left t = 0.
    let out = std::env::temp_dir().join(format!("talus-unending-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&out);
    let set = ["--set", "output_interval=1e-300"];
    let scene = "scenes/chute_periodic.ron";
    let limit = std::time::Duration::from_secs(20);
    for args in [
        vec!["check", scene],
        vec!["run", scene, "--out", out.to_str().unwrap()],
    ] {
        let args = [&args[..], &set[..]].concat();
        let output =
            talus_within(&args, limit).unwrap_or_else(|| panic!("talus {args:?} ran past {limit:?}"));
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "talus {args:?}:\n{stderr}");
        let compact = without_whitespace(&headline(&stderr));
        for fragment in [
            "--set output_interval=1e-300: output_interval must leave at most 1e6 frames",
            "got 1e-300",
        ] {
            assert!(
                compact.contains(&without_whitespace(fragment)),
                "talus {args:?} does not say `{fragment}`:\n{stderr}"
            );
        }
        assert!(!stderr.contains("panicked"), "{stderr}");
    }
    assert!(!out.exists(), "a refused run left its output folder");
}
