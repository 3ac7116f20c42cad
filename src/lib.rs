//! Talus: dense granular flows (and water) with the weakly-compressible Moving Particle
//! Semi-implicit method (WC-MPS) and the mu(I) rheology, in 2D, on `bevy_ecs`.
//!
//! The model is stated in `docs/physics.md`; the step's stages are listed in
//! [`schedule`]; each system lives in its own file under `systems/`.

pub mod analytical;
pub mod bench;
pub mod checkpoint;
pub mod commands;
pub mod export;
pub mod grid;
pub mod interrupt;
pub mod kernel;
pub mod parameters;
pub mod particles;
pub mod plot;
pub mod probes;
pub mod profiles;
pub mod recording;
pub mod reference;
pub mod report;
pub mod runner;
pub mod scene;
pub mod schedule;
pub mod setup;
pub mod simulation;
pub mod state;
pub mod struct_variants;
pub mod study;
#[path = "../systems/mod.rs"]
pub mod systems;
pub mod validation;

pub use scene::Scene;
pub use simulation::Simulation;
