//! Periodic wrap along x: material particles that left the period [x0, x0 + L) come back on
//! the other side (the neighbour grid sees across the seam by minimum image).

use crate::parameters::SolverParameters;
use crate::particles::{Kind, Kinds, Positions};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn wrap_periodic(params: Res<SolverParameters>, kinds: Res<Kinds>, mut positions: ResMut<Positions>) {
    let Some(period) = params.period_x else {
        return;
    };
    let x0 = params.domain_min.x;
    positions
        .par_iter_mut()
        .zip(kinds.par_iter())
        .with_min_len(CHUNK)
        .for_each(|(r, k)| {
            if *k == Kind::Material {
                r.x = x0 + (r.x - x0).rem_euclid(period);
            }
        });
}
