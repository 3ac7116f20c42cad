//! Neighbour grid: bins particles into cells a third of r_e wide by counting sort
//! (`src/grid.rs`). Scheduled twice a step: at r^k, for the strain rate and the predictor,
//! and at r*, for the density, pressure and corrector passes, so that their queries reach
//! r_e and no skin.

use crate::grid::NeighbourGrid;
use crate::particles::Positions;
use bevy_ecs::prelude::*;

pub fn build_neighbour_grid(positions: Res<Positions>, mut grid: ResMut<NeighbourGrid>) {
    grid.rebuild(&positions);
}
