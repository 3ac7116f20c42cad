//! The integration tests, one module per file, built as one binary: one link instead of one
//! per file, and the tests of every file share the test threads, so that no long test runs
//! alone on one core while the other idles. `allocations.rs` is a binary of its own: it
//! counts every allocation of its process.

mod common;
mod one_thread;
mod watch;

mod checkpoint;
mod chute;
mod cli;
mod column_collapse;
mod continuity;
mod dam_break;
mod determinism;
mod export;
mod fuzz_scenes;
mod guard;
mod hydrostatic;
mod interrupt;
mod leave;
mod overrides;
mod pressure_sensor;
mod recording;
mod scene_errors;
mod schedule;
mod stability;
mod strain_rate;
mod study;
mod validation;
mod viscous;
mod yield_stress;

/// With `autotests = false` a file of `tests/` runs only if it is declared: every one is,
/// here or as a `[[test]]` of Cargo.toml.
#[test]
fn every_file_of_tests_is_built() {
    let main = std::fs::read_to_string("tests/main.rs").unwrap();
    let manifest = std::fs::read_to_string("Cargo.toml").unwrap();
    for entry in std::fs::read_dir("tests").unwrap() {
        let path = entry.unwrap().path();
        let (Some(stem), Some("rs")) = (path.file_stem(), path.extension().and_then(|e| e.to_str())) else {
            continue;
        };
        let stem = stem.to_str().unwrap();
        let declared = main.contains(&format!("\nmod {stem};\n"))
            || manifest.contains(&format!("path = \"tests/{stem}.rs\""));
        assert!(
            declared,
            "tests/{stem}.rs is neither a module of tests/main.rs nor a [[test]]"
        );
    }
}
