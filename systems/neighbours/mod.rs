//! The `Neighbours` stage: neighbour search.
pub mod grid;
pub mod reorder;
