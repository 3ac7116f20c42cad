//! The ECS systems of a step, one file each, grouped by stage. The schedule that orders
//! them (`src/schedule.rs`) is built from the scene in `src/simulation.rs`.

pub mod boundaries;
pub mod motion;
pub mod neighbours;
pub mod output;
pub mod pressure;
pub mod stress;
pub mod time;

/// Particles per rayon task: large enough that scheduling costs little next to a neighbour
/// loop, small enough to balance two to a few dozen threads.
pub(crate) const CHUNK: usize = 256;
