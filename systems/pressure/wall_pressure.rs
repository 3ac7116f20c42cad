//! Wall pressure extrapolated from the material (`WallModel::Extrapolated` and
//! `ExtrapolatedShear`; docs/physics.md, "Free surface and walls": a wall pressure equation;
//! Adami, Hu & Adams 2012, J. Comput. Phys. 231, eq. 27), for every wall and ghost particle
//! i with material neighbours j:
//!   p_i = max(0, [sum_j p_j w_ij + rho (g - a_i) . sum_j (r_i - r_j) w_ij] / sum_j w_ij),
//! zero without material neighbours (found for a whole query by a running count of the
//! material particles in cell order, `NeighbourGrid::count_flagged`, without its sum).
//! Walls are at rest or move at a gate's constant speed, so a_i = 0. Runs after the
//! equation of state, whose boundary pressures it replaces.
//!
//! Why: a boundary particle that integrates the continuity density (DualSPHysics' dynamic
//! boundaries) keeps the compression of every impact and every passing front, so that under
//! a front one particle thick its pressure can be many times the front's weight: the front
//! floats above the wall row at p = 0 and slides on. The extrapolated pressure is the load
//! the bed carries, and with `walls_hold_stress` it is also the pressure of the bed's
//! friction. The hydrostatic water column keeps the continuity walls: with these it moves
//! after settling faster than its bound of 1e-3 sqrt(g H) (tests/hydrostatic.rs; a pressure
//! copied onto the walls is not derived from an energy of the densities:
//! `equation_of_state.rs`).

use crate::grid::NeighbourGrid;
use crate::parameters::SolverParameters;
use crate::particles::{Kind, Kinds, Positions, Pressures};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// The extrapolated pressures while they are gathered, and the running count of the
/// material particles in cell order (sized once).
#[derive(Resource, Default)]
pub struct WallPressureScratch {
    pressures: Vec<f64>,
    material: Vec<u32>,
}

pub fn extrapolate_wall_pressure(
    params: Res<SolverParameters>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    mut pressures: ResMut<Pressures>,
    mut scratch: ResMut<WallPressureScratch>,
) {
    let (kernel, rho_g) = (params.lattice.kernel(), params.density * params.gravity);
    let scratch = &mut *scratch;
    grid.count_flagged(&mut scratch.material, |j| kinds[j] == Kind::Material);
    let (material, counts) = (&pressures.0, &scratch.material);
    scratch.pressures.resize(material.len(), 0.0);
    scratch
        .pressures
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, p)| {
            if kinds[i] == Kind::Material {
                *p = material[i];
                return;
            }
            if !grid.any_flagged_candidate(positions[i], counts) {
                *p = 0.0;
                return;
            }
            let (mut sum, mut weights) = (0.0, 0.0);
            grid.for_each_candidate(i, positions[i], &positions, |j, rij, r2| {
                if kinds[j] == Kind::Material {
                    let w = kernel.weight(r2.sqrt());
                    sum += (material[j] - rho_g.dot(rij)) * w;
                    weights += w;
                }
            });
            *p = if weights > 0.0 {
                (sum / weights).max(0.0)
            } else {
                0.0
            };
        });
    std::mem::swap(&mut pressures.0, &mut scratch.pressures);
}
