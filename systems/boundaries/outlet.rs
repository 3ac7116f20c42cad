//! An open channel end: material particles that pass x = outlet leave the simulation
//! (removed from every column), as grains falling off the end of a chute. A particle whose
//! x is not a number has not passed it: it stays for the blow-up guard
//! (`systems/output/guard.rs`), which stops the run and names it, instead of leaving
//! silently over the outlet.

use super::remove_particles;
use crate::particles::{Kind, Kinds, Positions};
use bevy_ecs::prelude::*;

/// x of the open end (m).
#[derive(Resource, Clone, Copy, Debug)]
pub struct Outlet(pub f64);

impl Outlet {
    /// Whether a particle at `x` has passed the open end (false for a NaN x).
    fn passed(self, x: f64) -> bool {
        x > self.0
    }
}

pub fn remove_outflow(world: &mut World) {
    let outlet = *world.resource::<Outlet>();
    remove_particles(world, |world, keep| {
        let (kinds, positions) = (world.resource::<Kinds>(), world.resource::<Positions>());
        keep.extend(
            (0..kinds.len() as u32)
                .filter(|&i| kinds[i as usize] != Kind::Material || !outlet.passed(positions[i as usize].x)),
        );
    });
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_particle_that_is_not_a_number_stays_for_the_guard() {
        let outlet = Outlet(0.19);
        assert!(outlet.passed(0.2));
        assert!(!outlet.passed(0.19));
        assert!(!outlet.passed(0.1));
        assert!(!outlet.passed(f64::NAN));
    }
}
