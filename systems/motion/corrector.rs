//! Corrector (eq. 5-6): u^{k+1} = u* + (a_p^k - a_p^{k-1}) dt ;  r^{k+1} = r^k + u^{k+1} dt,
//! applied as r^{k+1} = r* + (a_p^k - a_p^{k-1}) dt^2, which is the same thing, with the
//! pressure acceleration a_p^k = -grad p / rho below. With the incremental splitting (the
//! default) the predictor has already applied a_p^{k-1}, the last step's, and the corrector
//! adds its change (Goda 1979; van Kan 1986, SIAM J. Sci. Stat. Comput. 7); with
//! `NonIncremental` a_p^{k-1} = 0 (eq. 5 as printed). Over a step both apply g + a_p^k and
//! the stress term; they differ in the u* at which an implicit stress term is taken. Without
//! a_p^{k-1} in u*, gravity's increment g dt is not yet held up by the pressure when the
//! implicit stress term, stiff at eta ~ 1e3 Pa s, resists its shear against the resting
//! walls, so the stress term carries part of the weight near a wall: on a layer below yield
//! the pressure falls short of the weight over the lower rows, which yield at mu_s and creep
//! far faster than the viscosity cap allows. With the incremental splitting the pressure
//! carries the weight, mu = tan theta, and the layer creeps only at the cap's own rate
//! (tests/chute.rs, the layer at 19 deg for ten seconds; docs/physics.md, "Continuum and
//! time splitting").
//!
//! Pressure gradient (eq. 8) at r*:
//!   <grad p>_i = (D_m / n0) sum_j (p_j - p^_i) r_ij / |r_ij|^2 w_ij,
//! with p^_i = min(p_i, min_j p_j) for `MinimumPressure` (always repulsive; Koshizuka & Oka
//! 1996) or p^_i = p_i for `Plain`. The `Hamiltonian` form divides by the number density
//! that fed the equation of state (n*, or the continuity density when the scene asks for
//! it), so that its work is the rate of that density's energy; each particle's p / n^2 is
//! computed once, before the pair loop, and each pair's term once
//! (`NeighbourGrid::sum_over_pairs`: it is antisymmetric in i and j), with half the kernel
//! evaluations of a gather per particle (docs/performance.md, "Where the time goes"). The
//! other forms gather per particle.

use super::{Motion, apply_velocity_change, gather_accelerations};
use crate::grid::{NeighbourGrid, PairSumBuffer};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{
    Accelerations, ContinuityDensities, Kind, Kinds, NumberDensities, Positions, PressureAccelerations,
    Pressures, Velocities,
};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Each particle's p / n^2 for the Hamiltonian form, and the running count of the material
/// particles in cell order (resized to the particle count, so allocated once).
#[derive(Resource, Default)]
pub struct CorrectorScratch {
    scaled: Vec<f64>,
    material: Vec<u32>,
}

pub fn correct(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    pressures: Res<Pressures>,
    densities: Res<NumberDensities>,
    continuity: Option<Res<ContinuityDensities>>,
    mut accelerations: ResMut<Accelerations>,
    pressure: Option<ResMut<PressureAccelerations>>,
    mut velocities: ResMut<Velocities>,
    mut positions: ResMut<Positions>,
    mut scratch: ResMut<CorrectorScratch>,
    mut pair_sums: ResMut<PairSumBuffer>,
) {
    let kernel = params.lattice.kernel();
    let coefficient = -params.lattice.gradient_coefficient() / params.density;
    let form = params.pressure_gradient;
    let lattice = &params.lattice;
    let hamiltonian = lattice.n0 * lattice.n0 / (lattice.derivative_moment * params.density);
    {
        let densities = continuity.as_deref().map_or(&densities.0, |c| &c.0);
        let (positions, pressures) = (&positions.0, &pressures.0);
        if form == PressureGradient::Hamiltonian {
            let scratch = &mut *scratch;
            scratch.scaled.resize(pressures.len(), 0.0);
            scratch
                .scaled
                .par_iter_mut()
                .zip(pressures.par_iter().zip(densities.par_iter()))
                .with_min_len(CHUNK)
                .for_each(|(scaled, (p, n))| *scaled = p / (n * n));
            let scaled = &scratch.scaled;
            grid.count_flagged(&mut scratch.material, |j| kinds[j] == Kind::Material);
            let material = &scratch.material;
            let sums = pair_sums.view::<DVec2>(positions.len());
            grid.sum_over_pairs(
                positions,
                sums,
                |i| kinds[i] == Kind::Material || grid.any_flagged_candidate(positions[i], material),
                |i, j, rij, r2| {
                    let r = r2.sqrt();
                    let term = (scaled[i] + scaled[j]) * kernel.derivative(r) / r * rij;
                    (term, -term)
                },
            );
            let sums = &*sums;
            gather_accelerations(&mut accelerations, &kinds, |i| {
                hamiltonian * grid.pair_sum(i, sums)
            });
        } else {
            gather_accelerations(&mut accelerations, &kinds, |i| {
                let pi = positions[i];
                let mut sum = DVec2::ZERO;
                // p_j - reference is the pair's pressure difference.
                let reference = match form {
                    PressureGradient::Plain => pressures[i],
                    PressureGradient::Hamiltonian => unreachable!("summed over pairs above"),
                    PressureGradient::Symmetric => -pressures[i],
                    PressureGradient::MinimumPressure => {
                        let mut minimum = pressures[i];
                        grid.for_each_neighbour(i, pi, positions, |j, _, _| {
                            minimum = minimum.min(pressures[j]);
                        });
                        minimum
                    }
                };
                grid.for_each_candidate(i, pi, positions, |j, rij, r2| {
                    sum += (pressures[j] - reference) * kernel.weight(r2.sqrt()) / r2 * rij;
                });
                coefficient * sum
            });
        }
    }
    if let Some(mut previous) = pressure {
        // Applies a_p^k - a_p^{k-1} and keeps a_p^k for the next predictor.
        accelerations
            .par_iter_mut()
            .zip(previous.par_iter_mut())
            .with_min_len(CHUNK)
            .for_each(|(a, previous)| *previous = std::mem::replace(a, *a - *previous));
    }
    apply_velocity_change(
        &mut positions,
        &mut velocities,
        &accelerations,
        &kinds,
        clock.dt,
        Motion::Correct,
    );
}

/// Form of the pressure gradient (eq. 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PressureGradient {
    /// The force derived from the potential energy of the number density (Hamiltonian MPS,
    /// Suzuki, Koshizuka & Oka 2007): (p_i / n_i^2 + p_j / n_j^2) w'(r_ij) e_ij, normalised to
    /// be exact for a linear field on the lattice. With every boundary particle carrying the
    /// pressure of its own n*, it conserves momentum and energy, walls included, so it feeds
    /// no spurious motion into a fluid at rest; the p_min form does (tests/hydrostatic.rs).
    #[default]
    Hamiltonian,
    /// (p_j - p_min,i): always repulsive, suppresses tensile clumping (Koshizuka & Oka 1996),
    /// but not conservative: a column at rest keeps gaining kinetic energy.
    MinimumPressure,
    /// (p_j - p_i), eq. 8 as printed: tensile-unstable (a column at rest blows up).
    Plain,
    /// (p_i + p_j): antisymmetric pair forces, so momentum is conserved.
    Symmetric,
}
