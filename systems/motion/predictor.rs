//! Predictor (eq. 3-4): u* = u^k + (div tau / rho + g + a_p^{k-1}) dt ;  r* = r^k + u* dt,
//! with a_p^{k-1} the previous step's pressure acceleration where the scene's pressure
//! splitting is `Incremental` (the default; zero for `NonIncremental`, which is eq. 3 as
//! printed; `corrector.rs` says why).
//!
//! The stress divergence of a generalised Newtonian material is the MPS Laplacian (eq. 9)
//! weighted by pair viscosities, div(eta grad u) for a smooth eta, or its projected form,
//! div(eta (grad u + grad u^T)) (the scene's `solver.stress_divergence`; `viscous_solve.rs`
//! states both and the pair viscosities). Wall and ghost particles take part with the
//! velocity extrapolated through the wall (no slip). Only material particles move.
//!
//! `predict` takes the stress term at u^k (forward Euler); `predict_implicit` at u*
//! (backward Euler, solved in `viscous_solve.rs`), from the same operator. Where grains
//! touch a rough wall, both then add the contact friction that the wall pairs lack
//! (`systems/boundaries/contact_friction.rs`).

use super::viscous_solve::{
    self, ViscousOperator, ViscousScratch, ViscousSolveStats, ViscousSolver, WallFriction,
};
use super::{Motion, apply_velocity_change, gather_accelerations};
use crate::grid::{NeighbourGrid, PairSumBuffer};
use crate::interrupt::Interrupt;
use crate::parameters::{SimClock, SolverParameters, Warnings};
use crate::particles::{
    Accelerations, Kind, Kinds, Positions, PressureAccelerations, Velocities, Viscosities, WallFrictions,
    WallGrips, WallOffsets,
};
use crate::systems::boundaries::contact_friction::{ContactDeficits, apply_contact_friction};
use bevy_ecs::prelude::*;
use glam::DVec2;

/// The running count of the material particles in cell order, for the explicit stress
/// term's pair sums (sized once).
#[derive(Default)]
pub struct StressScratch {
    material: Vec<u32>,
}

pub fn predict(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    viscosities: Option<Res<Viscosities>>,
    wall_offsets: Option<Res<WallOffsets>>,
    frictions: Option<Res<WallFrictions>>,
    grips: Option<Res<WallGrips>>,
    pressure: Option<Res<PressureAccelerations>>,
    mut accelerations: ResMut<Accelerations>,
    mut velocities: ResMut<Velocities>,
    mut positions: ResMut<Positions>,
    mut scratch: Local<StressScratch>,
    (mut pair_sums, contacts): (ResMut<PairSumBuffer>, Option<Res<ContactDeficits>>),
) {
    let operator = viscosities
        .as_deref()
        .zip(wall_offsets.as_deref())
        .map(|(eta, offsets)| {
            ViscousOperator::new(&grid, &positions, eta, &kinds, offsets, params.lattice.kernel())
                .for_scene(&params, WallFriction::of(frictions.as_deref(), grips.as_deref()))
        });
    let sums = pair_sums.view::<DVec2>(kinds.len());
    if let Some(operator) = &operator {
        grid.count_flagged(&mut scratch.material, |j| kinds[j] == Kind::Material);
        operator.pair_sums(&velocities, &scratch.material, sums);
    }
    let sums = &*sums;
    let stress = operator.as_ref().map(|_| |i| grid.pair_sum(i, sums));
    explicit_accelerations(&params, &kinds, pressure.as_deref(), stress, &mut accelerations);
    if let Some(contacts) = contacts.as_deref() {
        apply_contact_friction(contacts, &velocities, &mut accelerations, clock.dt);
    }
    apply_velocity_change(
        &mut positions,
        &mut velocities,
        &accelerations,
        &kinds,
        clock.dt,
        Motion::Advance,
    );
}

pub fn predict_implicit(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    viscosities: Res<Viscosities>,
    wall_offsets: Res<WallOffsets>,
    frictions: Option<Res<WallFrictions>>,
    grips: Option<Res<WallGrips>>,
    // One parameter for two: a system takes at most 16.
    (solver, interrupt, contacts): (Res<ViscousSolver>, Res<Interrupt>, Option<Res<ContactDeficits>>),
    mut scratch: ResMut<ViscousScratch>,
    mut stats: ResMut<ViscousSolveStats>,
    mut warnings: ResMut<Warnings>,
    pressure: Option<Res<PressureAccelerations>>,
    mut accelerations: ResMut<Accelerations>,
    mut velocities: ResMut<Velocities>,
    mut positions: ResMut<Positions>,
) {
    let operator = ViscousOperator::new(
        &grid,
        &positions,
        &viscosities,
        &kinds,
        &wall_offsets,
        params.lattice.kernel(),
    )
    .for_scene(&params, WallFriction::of(frictions.as_deref(), grips.as_deref()));
    viscous_solve::store_rows(&operator, &kinds, &mut scratch);
    let stress = |i| scratch.stored_sum(i, &velocities);
    explicit_accelerations(
        &params,
        &kinds,
        pressure.as_deref(),
        Some(stress),
        &mut accelerations,
    );
    let c = params.lattice.laplacian_coefficient() * clock.dt / params.density;
    let Some((iterations, residual)) =
        viscous_solve::solve(c, &kinds, &mut accelerations, &mut scratch, &solver, &interrupt)
    else {
        // Stopped from outside: the step is abandoned, its state never used.
        return;
    };
    stats.iterations = iterations;
    stats.residual = residual;
    stats.solves += 1;
    stats.total_iterations += u64::from(iterations);
    if residual > solver.tolerance {
        stats.unconverged += 1;
        if stats.unconverged == 1 {
            warnings.0.push(format!(
                "WARNING: at t = {:.4} s the implicit viscous solve stopped after {iterations} CG iterations at a relative residual of {residual:.2e} (tolerance {:.1e}); raise solver.viscous_term.max_iterations",
                clock.time, solver.tolerance
            ));
        }
    }
    if let Some(contacts) = contacts.as_deref() {
        apply_contact_friction(contacts, &velocities, &mut accelerations, clock.dt);
    }
    apply_velocity_change(
        &mut positions,
        &mut velocities,
        &accelerations,
        &kinds,
        clock.dt,
        Motion::Advance,
    );
}

/// a_i = g + a_p,i + (div tau)_i(u^k) / rho for material particles (without a stress term
/// or the previous pressure acceleration a_p where the scene has none), zero elsewhere;
/// `stress(i)` is sum_j W_ij (u^k_j - u^k_i).
fn explicit_accelerations(
    params: &SolverParameters,
    kinds: &[Kind],
    pressure: Option<&PressureAccelerations>,
    stress: Option<impl Fn(usize) -> DVec2 + Sync>,
    accelerations: &mut [DVec2],
) {
    let g = params.gravity;
    let laplacian = params.lattice.laplacian_coefficient() / params.density;
    gather_accelerations(accelerations, kinds, |i| {
        let body = pressure.map_or(g, |pressure| g + pressure[i]);
        match &stress {
            Some(stress) => body + laplacian * stress(i),
            None => body,
        }
    });
}
