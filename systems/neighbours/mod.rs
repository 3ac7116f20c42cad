//! The `Neighbours` stage: neighbour search on a cell-linked grid, and the reordering of every
//! column by cell for memory locality.
pub mod grid;
pub mod reorder;

use crate::grid::{NeighbourGrid, PairSumBuffer};
use crate::schedule::{Assembly, Stage};
use bevy_ecs::prelude::*;
use glam::DVec2;

/// Grid skin in units of DL, for the collision guard's query after the corrector: a step may
/// move a particle by at most C DL <= DL / 4 (the advection limit).
const GRID_SKIN: f64 = 0.5;

/// Installs the stage: a grid over the domain and `boundary_layers` layers of boundary
/// particles around it (within the period along a periodic x), rebuilt at every step, and
/// every column reordered by cell every `reorder_every` steps.
pub fn install(a: &mut Assembly, reorder_every: u32, boundary_layers: usize) {
    let (params, dl) = (a.params, a.params.lattice.dl);
    let margin = DVec2::splat((boundary_layers as f64 + 2.0) * dl);
    let (mut lo, mut hi) = (params.domain_min - margin, params.domain_max + margin);
    let periodic = params.period_x.is_some();
    if periodic {
        (lo.x, hi.x) = (params.domain_min.x, params.domain_max.x);
    }
    let world = &mut *a.world;
    world.insert_resource(NeighbourGrid::new(
        lo,
        hi,
        params.lattice.re,
        GRID_SKIN * dl,
        periodic,
    ));
    world.insert_resource(PairSumBuffer::default());
    world.insert_resource(reorder::ReorderInterval(reorder_every));
    world.insert_resource(reorder::ReorderScratch::default());
    a.schedule.add(
        Stage::Neighbours,
        "reorder particles by cell",
        reorder::reorder_particles.run_if(reorder::reorder_due),
    );
    a.schedule
        .add(Stage::Neighbours, "neighbour grid", grid::build_neighbour_grid);
}
