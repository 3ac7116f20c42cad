//! An open channel end: material particles that pass x = outlet leave the simulation
//! (removed from every column), as grains falling off the end of a chute.

use super::remove_particles;
use crate::particles::{Kind, Kinds, Positions};
use bevy_ecs::prelude::*;

/// x of the open end (m).
#[derive(Resource, Clone, Copy, Debug)]
pub struct Outlet(pub f64);

pub fn remove_outflow(world: &mut World) {
    let outlet = world.resource::<Outlet>().0;
    remove_particles(world, |world, keep| {
        let (kinds, positions) = (world.resource::<Kinds>(), world.resource::<Positions>());
        keep.extend(
            (0..kinds.len() as u32)
                .filter(|&i| kinds[i as usize] != Kind::Material || positions[i as usize].x <= outlet),
        );
    });
}
