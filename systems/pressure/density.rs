//! Number density at the predicted positions (eq. 11): n*_i = sum_{j != i} w(|r*_j - r*_i|).
//!
//! Computed for material and wall particles (walls need a pressure). Ghost particles only
//! fill the support and get n0, except with the Hamiltonian pressure force, where every
//! boundary particle carries the pressure of its own number density (see
//! `equation_of_state.rs`). With the continuity density n* only tags the free surface
//! (eq. 14), and `continuity.rs` sums it for the material particles in its own pass: this
//! system then runs only for the initial state (material particles alone, as there).

use crate::grid::NeighbourGrid;
use crate::parameters::SolverParameters;
use crate::particles::{Kind, Kinds, NumberDensities, Positions};
use crate::systems::CHUNK;
use crate::systems::pressure::NumberDensity;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

pub fn number_density(
    params: Res<SolverParameters>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    mut densities: ResMut<NumberDensities>,
) {
    let (kernel, n0) = (params.lattice.kernel(), params.lattice.n0);
    let summation = params.number_density == NumberDensity::Summation;
    let needed = |kind| match kind {
        Kind::Material => true,
        Kind::Wall => summation,
        Kind::Ghost => summation && !params.ghosts_copy_walls(),
    };
    densities
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, n)| {
            if !needed(kinds[i]) {
                *n = n0;
                return;
            }
            let mut sum = 0.0;
            grid.for_each_candidate(i, positions[i], &positions, |_, _, r2| {
                sum += kernel.weight(r2.sqrt());
            });
            *n = sum;
        });
}
