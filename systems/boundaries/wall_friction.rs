//! Coulomb wall friction (`slip: Coulomb(friction: mu_w)`): each material particle's grip
//! g_i in [0, 1] on the walls of finite, positive friction, the share of the no-slip
//! traction that they transmit:
//!   T_i = (2 D_m / (lambda n0 rho)) sum_j eta_ij beta_ij w_ij (u_j - u_i)
//!         (projected on e_ij, times K, where the scene's stress divergence is `Symmetric`),
//!   N_i = (1 / (M rho)) sum_j mu_w,j (p_i + p_j) w'(r_ij) r_ij / |r_ij|,
//!   g_i = min(1, |N_i| / |T_i|),
//! over the particles j of those walls, with eta_ij and beta_ij as the viscous operator
//! pairs them (`systems/motion/viscous_solve.rs`) and N_i the walls' pressure force on i in
//! the Hamiltonian form at n = n0 (M the lattice's derivative moment), weighted by each wall's
//! mu_w. A particle sticks while the no-slip traction is within mu_w times the wall's normal
//! force on it, and slides with the traction mu_w |N_i| beyond. Since the walls' pressure
//! forces on all the particles add up to the walls' normal load, a sliding plug feels
//! mu_w times its normal load in all, as Coulomb's law says (tests/chute.rs: a layer on an
//! inclined bed accelerates at g (sin theta - mu_w cos theta)). A cap on each pair's
//! stress at mu_w p_i instead transmits too little, since the rows within r_e of the wall
//! carry less pressure than the wall line, and with the wall particles' own pressure in
//! place of p_i too much.
//! The grip uses the velocities at the step's start, this step's eta and the last step's
//! pressure (lagged, as eta is); the strain rate of the next step reads it too.

use crate::grid::NeighbourGrid;
use crate::kernel::Kernel;
use crate::parameters::SolverParameters;
use crate::particles::{
    ColumnRegistry, Kind, Kinds, Positions, Pressures, Velocities, Viscosities, WallFrictions, WallGrips,
    WallOffsets,
};
use crate::schedule::{Assembly, Stage};
use crate::systems::CHUNK;
use crate::systems::motion::viscous_solve::ViscousOperator;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// Installs, where the material holds a stress, the walls' columns the stress terms read:
/// each boundary particle's offset to its wall line, its wall's friction where some wall is
/// not no-slip, and, where some wall has a finite positive friction, the grip, whose system
/// runs in `Stage::Stress` after the rheology's.
pub fn install(a: &mut Assembly) {
    if !a.world.contains_resource::<Viscosities>() {
        return;
    }
    let offsets = std::mem::take(&mut a.initial.wall_offsets);
    ColumnRegistry::insert(a.world, WallOffsets(offsets));
    let frictions = std::mem::take(&mut a.initial.wall_frictions);
    if frictions.iter().any(|&mu| mu > 0.0 && mu.is_finite()) {
        ColumnRegistry::insert(a.world, WallGrips(vec![1.0; a.particles]));
        a.schedule.add(Stage::Stress, "Coulomb wall friction", grip_walls);
    }
    if frictions.iter().any(|mu| mu.is_finite()) {
        ColumnRegistry::insert(a.world, WallFrictions(frictions));
    }
}

/// The pressure term (p_i + p_j) w'(r_ij) r_ij / |r_ij| of boundary particle j on material
/// particle i in the Hamiltonian form at n = n0: times 1 / (M rho), the walls' pressure
/// force on i per unit mass (the bottom-pressure probe's normal load too).
#[inline(always)]
pub fn wall_pressure_term(kernel: Kernel, pressure_sum: f64, rij: DVec2, r: f64) -> DVec2 {
    pressure_sum * kernel.derivative(r) / r * rij
}

pub fn grip_walls(
    params: Res<SolverParameters>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    viscosities: Res<Viscosities>,
    pressures: Res<Pressures>,
    wall_offsets: Res<WallOffsets>,
    frictions: Res<WallFrictions>,
    mut grips: ResMut<WallGrips>,
) {
    let lattice = &params.lattice;
    let kernel = lattice.kernel();
    let traction = lattice.laplacian_coefficient() / params.density;
    let normal = 1.0 / (lattice.derivative_moment * params.density);
    let (positions, velocities, p) = (&positions.0, &velocities.0, &pressures.0);
    // The no-slip traction, without the grips this system computes.
    let operator = ViscousOperator::new(&grid, positions, &viscosities, &kinds, &wall_offsets, kernel)
        .for_scene(&params, None);
    grips
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, grip)| {
            if kinds[i] != Kind::Material {
                return;
            }
            let ui = velocities[i];
            let (mut no_slip, mut limit) = (DVec2::ZERO, DVec2::ZERO);
            grid.for_each_neighbour(i, positions[i], positions, |j, rij, r2| {
                let mu = frictions[j];
                if kinds[j] == Kind::Material || mu == 0.0 || mu == f64::INFINITY {
                    return;
                }
                no_slip += operator.pair_term(i, j, rij, r2, velocities[j] - ui);
                limit += mu * wall_pressure_term(kernel, p[i] + p[j], rij, r2.sqrt());
            });
            let (no_slip, limit) = (traction * no_slip.length(), normal * limit.length());
            *grip = if no_slip <= limit { 1.0 } else { limit / no_slip };
        });
}
