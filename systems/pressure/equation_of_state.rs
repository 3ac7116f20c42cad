//! Pressure from Tait's equation of state (docs/physics.md corrects eq. 12):
//!   p = (rho c0^2 / gamma) [ (n/n0)^gamma - 1 ],  clamped to p >= 0.
//! Negative pressure is clamped, not modelled: a granular medium and a free-surface liquid
//! at these scales carry no tension, and a tensile pressure drives the clumping
//! instability.
//!
//! n is the summation n* (eq. 11), or the continuity density where the scene asks for it
//! (`solver.density`, `continuity.rs`). With n*, p = 0 on the free surface (eq. 14), which
//! the clamp already gives, since n* < beta n0 < n0 there. With the continuity density the
//! surface is not zeroed: its particles are at n0 and carry the small pressure of their
//! depth, and zeroing the two rows that eq. 14 tags on a lattice lets them compress without
//! resistance until the stored compression bursts out and a column at rest blows up.
//!
//! Ghost particles take the pressure of their wall particle (docs/physics.md, "Free surface and
//! walls"), evaluated from that wall particle's density so that the pass needs no second
//! sweep. With the Hamiltonian pressure force every boundary particle takes the pressure of
//! its own density instead: the walls' pressure is then part of the same potential energy
//! as the material's, so walls do no net work on a fluid at rest (a copied pressure is not
//! derivable from a potential and keeps feeding spurious motion near walls). With
//! `walls: Extrapolated` the boundary pressures written here are replaced by the material's,
//! extrapolated (`wall_pressure.rs`, the next system of the stage).

use crate::parameters::SolverParameters;
use crate::particles::{
    ContinuityDensities, FreeSurface, Kind, Kinds, NumberDensities, Pressures, WallParents,
};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Tait's equation of state, clamped at zero.
#[inline]
pub fn tait_pressure(n: f64, params: &SolverParameters) -> f64 {
    let stiffness = params.density * params.sound_speed * params.sound_speed / params.tait_exponent;
    (stiffness * ((n / params.lattice.n0).powf(params.tait_exponent) - 1.0)).max(0.0)
}

pub fn pressure(
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    densities: Res<NumberDensities>,
    continuity: Option<Res<ContinuityDensities>>,
    surface: Res<FreeSurface>,
    parents: Option<Res<WallParents>>,
    mut pressures: ResMut<Pressures>,
) {
    // WallParents exists exactly when ghosts copy their wall particle's pressure, and
    // ContinuityDensities exactly when the scene asks for the continuity density.
    let parents = parents.as_deref().map(|p| &p.0);
    let continuity = continuity.as_deref().map(|c| &c.0);
    pressures
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, p)| {
            let source = match (kinds[i], parents) {
                (Kind::Ghost, Some(parents)) => parents[i] as usize,
                _ => i,
            };
            *p = match continuity {
                Some(continuity) => tait_pressure(continuity[source], &params),
                None if surface[source] != 0 => 0.0,
                None => tait_pressure(densities[source], &params),
            };
        });
}
