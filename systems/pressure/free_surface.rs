//! Free-surface tagging (eq. 14): a material particle is on the free surface when
//! n*_i < beta n0. Wall particles are never tagged: a wall particle's support is half
//! boundary, so the rule would zero its pressure whenever fluid arrives thin and fast, and
//! the wall would stop repelling it. It runs before the pressure, which is zero there
//! (eq. 14).

use crate::parameters::SolverParameters;
use crate::particles::{FreeSurface, Kind, Kinds, NumberDensities};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Eq. 14: whether a particle of number density `n` is on the free surface.
#[inline]
pub fn on_free_surface(n: f64, params: &SolverParameters) -> bool {
    n < params.beta * params.lattice.n0
}

pub fn tag_free_surface(
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    densities: Res<NumberDensities>,
    mut surface: ResMut<FreeSurface>,
) {
    surface
        .par_iter_mut()
        .zip(kinds.par_iter())
        .zip(densities.par_iter())
        .with_min_len(CHUNK)
        .for_each(|((flag, kind), &n)| {
            *flag = (*kind == Kind::Material && on_free_surface(n, &params)) as u8;
        });
}
