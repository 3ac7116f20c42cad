//! Moving, removed, open and periodic boundaries.
pub mod departures;
pub mod gates;
pub mod outlet;
pub mod periodic;
pub mod wall_friction;
pub mod wall_guard;

use crate::particles::{ColumnRegistry, Kinds, WallParents};
use bevy_ecs::prelude::*;

/// Buffers for removing particles, sized for the particle count when the scene has gates, an
/// outlet or `domain.leave: Remove` (removals only shrink it), so that a removal does not
/// allocate.
#[derive(Resource, Default)]
pub struct RemovalScratch {
    keep: Vec<u32>,
    inverse: Vec<u32>,
}

impl RemovalScratch {
    pub fn new(particles: usize) -> Self {
        Self {
            keep: Vec::with_capacity(particles),
            inverse: Vec::with_capacity(particles),
        }
    }
}

/// Deletes particles from every column: `select(world, keep)` pushes the indices of the
/// particles that stay, in increasing order. Ghosts' parent indices are remapped (a ghost's
/// parent is removed only with the ghost). Does nothing when every particle stays.
pub fn remove_particles(world: &mut World, select: impl FnOnce(&World, &mut Vec<u32>)) {
    // Moved out and back rather than `resource_scope`d: a scope's first use of a type
    // registers it with the world, an allocation in the middle of a run.
    let mut scratch = std::mem::take(&mut *world.resource_mut::<RemovalScratch>());
    let count = world.resource::<Kinds>().len();
    scratch.keep.clear();
    select(world, &mut scratch.keep);
    if scratch.keep.len() < count {
        scratch.inverse.clear();
        scratch.inverse.resize(count, u32::MAX);
        for (new, &old) in scratch.keep.iter().enumerate() {
            scratch.inverse[old as usize] = new as u32;
        }
        ColumnRegistry::gather_all(world, &scratch.keep);
        if let Some(mut parents) = world.get_resource_mut::<WallParents>() {
            for parent in parents.iter_mut() {
                *parent = scratch.inverse[*parent as usize];
            }
        }
    }
    *world.resource_mut::<RemovalScratch>() = scratch;
}
