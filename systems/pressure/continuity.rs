//! Continuity density (`solver.density: Continuity`): the continuity equation
//!   Dn_i/Dt = -n_i (div u)_i + D_i,
//! integrated from n0 on the initial lattice, as in enhanced WC-MPS (Jandaghian &
//! Shakibaeinia 2020, CMAME 367) and delta-SPH (Antuono et al. 2010, CPC 181). Only relative
//! motion changes n, so a particle whose support is cut by the free surface keeps n0
//! instead of the deficient sum of eq. 11, and carries pressure from the first compression.
//!
//! Divergence: the dual of the Hamiltonian pressure force (`corrector.rs`),
//!   (div u)_i = -(1 / M) sum_j w'(|r_ij|) (u_j - u_i) . r_ij / |r_ij|,
//!   M = (1/2) sum_j |r_ij| |w'(|r_ij|)| on the lattice,
//! exact for a linear velocity field on the lattice, like eq. 8's form
//! (D_m / n0) sum_j (u_j - u_i) . r_ij / |r_ij|^2 w_ij. The pressure force's power is then
//! exactly the rate of an energy of the densities, so a column at rest conserves energy as
//! with the summation; eq. 8's form does not, and a settled column gains kinetic energy.
//!
//! Time integration: n_i <- n_i (1 - (div d)_i) + D_i dt, with d_j = r*_j - (r*_j of the
//! previous step) each particle's displacement since the last evaluation (its minimum image
//! along a periodic axis), so that n follows exactly the positions at which the pressure
//! force is evaluated, whatever moved them (predictor, corrector, collision guard, gates).
//! The step's velocities would not do: u* holds the g dt that the pressure then takes back,
//! so a fluid at rest on a wall gains g dt^2 / DL of density every step, and u^{k+1} lags
//! the positions by a step.
//!
//! Boundaries: wall and ghost particles integrate the same equation from the material's
//! motion (their own displacement is a gate's, or zero), as DualSPHysics' dynamic boundary
//! particles do, so that they too take part in that energy; their pressure then comes from
//! their continuity density.
//!
//! Diffusion (delta-SPH, Molteni & Colagrossi 2009, CPC 180, written with the Laplacian of
//! eq. 9), with the hydrostatic part of the density removed as in Fourtakas et al. 2019
//! (Comput. Fluids 190):
//!   D_i = delta h c0 (2 D_m / (lambda n0)) sum_j [(n_j - n_i) - s_ij n0 g . r_ij / c0^2] w_ij,
//!   s_ij = 1 - (gamma - 1) ((n_i + n_j) / (2 n0) - 1),
//! over material pairs, h = r_e / 2 (the smoothing length of an SPH support of radius 2h).
//! s_ij n0 g . r_ij / c0^2 is the difference of density between j and i in a fluid at rest,
//! from the slope of Tait's equation at the pair's mean density: without it, the term of a
//! hydrostatic field does not vanish where the support is cut by the surface and keeps
//! moving density up to it (Antuono et al. 2012, CPC 183, cure that with renormalised
//! gradients, at the cost of a second pass), and with the slope at n0 alone (s_ij = 1) it
//! pulls the deep layers towards a steeper profile than the hydrostatic one
//! (tests/hydrostatic.rs). Both corrections are antisymmetric, so the diffusion conserves
//! sum_i n_i. Without diffusion the density noise of a settled packing scatters the layer
//! pressures.
//!
//! The sums are taken once a pair (`NeighbourGrid::sum_over_pairs`), with half the kernel
//! evaluations of a gather per particle (docs/performance.md, "Where the time goes"): the
//! compression term is symmetric in i and j (d_j - d_i and r_ij both change sign), w_ij too,
//! and the diffusion term antisymmetric.
//!
//! A boundary particle none of whose candidates has moved since the last evaluation (nor
//! itself), and none of which is material, has no pair term to give: its compression terms
//! are exactly zero and it has no n* or diffusion terms, so it evaluates no pair, and its
//! density, whose sum is then exactly zero, stays as it was. Deep ghost rows and walls far
//! from the material are most of the particles of a small scene; found by a running count
//! of the particles that moved or are material, in cell order
//! (`NeighbourGrid::count_flagged`), one subtraction a row of the query.
//!
//! Free-surface number density: the same pass also sums n*_i = sum_j w_ij (eq. 11) of the
//! material particles, which then only tags the free surface (eq. 14), so that no pass of
//! `density.rs` of its own is needed (n0 elsewhere, as there).

use crate::grid::{NeighbourGrid, PairSumBuffer};
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{ContinuityDensities, ContinuityPositions, Kind, Kinds, NumberDensities, Positions};
use crate::systems::CHUNK;
use crate::systems::pressure::NumberDensity;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// Buffers of the pass (resized to the particle count, so allocated once): each particle's
/// displacement since the last evaluation, the running count of the particles that moved
/// or are material in cell order, and the new densities while they are gathered.
#[derive(Resource, Default)]
pub struct ContinuityScratch {
    displacements: Vec<DVec2>,
    active: Vec<u32>,
    densities: Vec<f64>,
}

/// A particle's sums over its pairs: sum_j w'_ij (d_j - d_i) . r_ij / r_ij, the diffusion's
/// sum, and n*'s sum_j w_ij.
#[derive(Clone, Copy, Default, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct PairSums {
    compression: f64,
    spread: f64,
    weights: f64,
}

impl std::ops::AddAssign for PairSums {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        self.compression += other.compression;
        self.spread += other.spread;
        self.weights += other.weights;
    }
}

pub fn integrate_continuity(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    mut densities: ResMut<ContinuityDensities>,
    mut number_densities: ResMut<NumberDensities>,
    mut previous: ResMut<ContinuityPositions>,
    mut scratch: ResMut<ContinuityScratch>,
    mut pair_sums: ResMut<PairSumBuffer>,
) {
    let NumberDensity::Continuity { diffusion } = params.number_density else {
        unreachable!("scheduled only with the continuity density");
    };
    let lattice = &params.lattice;
    let (kernel, c0) = (lattice.kernel(), params.sound_speed);
    let divergence = -1.0 / lattice.derivative_moment;
    let diffusivity = clock.dt * diffusion * 0.5 * lattice.re * c0 * lattice.laplacian_coefficient();
    let (half_inverse_n0, stiffening) = (0.5 / lattice.n0, params.tait_exponent - 1.0);
    let n0 = lattice.n0;
    let hydrostatic = n0 / (c0 * c0) * params.gravity;
    let scratch = &mut *scratch;
    scratch.displacements.resize(positions.len(), DVec2::ZERO);
    scratch
        .displacements
        .par_iter_mut()
        .zip(positions.par_iter().zip(previous.par_iter()))
        .with_min_len(CHUNK)
        .for_each(|(d, (r, before))| {
            *d = *r - *before;
            if let Some(period) = params.period_x {
                d.x -= period * (d.x / period).round();
            }
        });
    let displacements = &scratch.displacements;
    let material = |j: usize| kinds[j] == Kind::Material;
    grid.count_flagged(&mut scratch.active, |j| {
        material(j) || displacements[j] != DVec2::ZERO
    });
    let (active, old) = (&scratch.active, &densities.0);
    // A boundary particle none of whose candidates (nor itself) has moved or is material
    // has no pair term to give: its compression terms are zero, and it has no n* or
    // diffusion terms.
    let takes_part = |i: usize| material(i) || grid.any_flagged_candidate(positions[i], active);
    let sums = pair_sums.view::<PairSums>(positions.len());
    grid.sum_over_pairs(&positions, sums, takes_part, |i, j, rij, r2| {
        let r = r2.sqrt();
        // Symmetric in i and j: both the displacement difference and r_ij change sign.
        let compression = kernel.derivative(r) / r * (displacements[j] - displacements[i]).dot(rij);
        let w = kernel.weight(r);
        // Antisymmetric: the diffusion moves density from one particle to the other.
        let spread = if material(i) && material(j) {
            let (ni, nj) = (old[i], old[j]);
            let slope = 1.0 - stiffening * ((nj + ni) * half_inverse_n0 - 1.0);
            (nj - ni - slope * hydrostatic.dot(rij)) * w
        } else {
            0.0
        };
        let term = |spread| PairSums {
            compression,
            spread,
            weights: w,
        };
        (term(spread), term(-spread))
    });
    let sums = &*sums;
    scratch.densities.resize(old.len(), 0.0);
    scratch
        .densities
        .par_iter_mut()
        .zip(number_densities.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, (n, surface))| {
            let sums = grid.pair_sum(i, sums);
            *n = old[i] * (1.0 - divergence * sums.compression) + diffusivity * sums.spread;
            *surface = if material(i) { sums.weights } else { n0 };
        });
    std::mem::swap(&mut densities.0, &mut scratch.densities);
    previous.copy_from_slice(&positions);
}
