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
