//! Reorders all particle columns by grid cell so that neighbours are near in memory
//! (like SPlisHSPlasH's periodic z-sort). Runs every `solver.reorder_every` steps.
//!
//! Every registered column is permuted (through `ColumnRegistry`); index-valued columns
//! (WallParents) are remapped to the new indices.

use crate::grid::NeighbourGrid;
use crate::parameters::SimClock;
use crate::particles::{ColumnRegistry, Positions, WallParents};
use bevy_ecs::prelude::*;

/// Reused permutation buffers.
#[derive(Resource, Default)]
pub struct ReorderScratch {
    order: Vec<u32>,
    inverse: Vec<u32>,
}

/// How often to reorder, in steps.
#[derive(Resource, Clone, Copy)]
pub struct ReorderInterval(pub u32);

/// Run condition: this step is a reorder step.
pub fn reorder_due(clock: Res<SimClock>, interval: Res<ReorderInterval>) -> bool {
    clock.step.is_multiple_of(interval.0 as u64)
}

pub fn reorder_particles(world: &mut World) {
    world.resource_scope(|world, mut scratch: Mut<ReorderScratch>| {
        let scratch = &mut *scratch;
        world.resource_scope(|world, mut grid: Mut<NeighbourGrid>| {
            grid.rebuild(&world.resource::<Positions>().0);
            scratch.order.clear();
            scratch.order.extend_from_slice(grid.cell_order());
        });
        ColumnRegistry::gather_all(world, &scratch.order);
        if let Some(mut parents) = world.get_resource_mut::<WallParents>() {
            scratch.inverse.resize(scratch.order.len(), 0);
            for (new, &old) in scratch.order.iter().enumerate() {
                scratch.inverse[old as usize] = new as u32;
            }
            for parent in parents.iter_mut() {
                *parent = scratch.inverse[*parent as usize];
            }
        }
    });
}
