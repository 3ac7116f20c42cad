//! Contact friction of grains on a rough wall (`solver.contact_friction: Weight`, the
//! default of a mu(I) material): every material particle whose centre lies within one DL of
//! a no-slip wall line, and whose weight presses it onto that wall, slides on it with at
//! least Coulomb's friction mu_s times that weight,
//!   D_i   = max(0, mu_s g_n - |T_i|),            g_n = max(0, -g . n),
//!   a_i  -= min(|s_i| / dt, D_i) s_i / |s_i|,    s_i = the slip of u_i + a_i dt along the wall,
//! with n the wall's normal into the flow, a_i the predictor's acceleration (after the
//! implicit solve, where there is one) and T_i the no-slip traction of the wall pairs per
//! unit mass at the step's velocities, (2 D_m / (lambda n0 rho)) sum_j eta_ij beta_ij w_ij
//! (u_j - u_i) (`systems/motion/viscous_solve/operator.rs`). The change stops the slip at
//! most: it never reverses it.
//!
//! Why. The wall grips the material through the viscous pairs of the rows within r_e of it.
//! Their shares add up to the rheology's traction eta |eps| under a deep layer; a layer one
//! particle thick gets 68 % of it (the first row's share on the lattice, 0.676 at r_e = 4 DL
//! with beta capped at 5), and less where it has sunk towards the wall line. Worse, a film
//! that spreads dilates, its pressure falls to zero, mu(I) gives it eta = 0, and the wall
//! pairs almost no traction at all: a film of grains at the front runs on without friction.
//! Real grains one layer deep still carry their weight on the floor and stop by Coulomb friction
//! (the basal law tau_b = mu p_b of depth-averaged granular models, Savage & Hutter 1989,
//! J. Fluid Mech. 199). D_i adds what the pairs lack up to mu_s times the weight's normal
//! component, the least friction of grains that slide: under a layer a few particles deep
//! |T_i| >> mu_s g and D_i = 0, so the deep flows are as before. Walls at rest only: a
//! gate's particles move, but gates stand upright, where g_n = 0.
//!
//! Reads the positions, velocities, viscosities and wall offsets at the step's start (in
//! `Stage::Stress`, after the rheology); writes `ContactDeficits`' deficits and normals,
//! which the predictor applies ([`apply_contact_friction`]).

use crate::grid::NeighbourGrid;
use crate::parameters::SolverParameters;
use crate::particles::{Kind, Kinds, Positions, Velocities, Viscosities, WallFrictions, WallOffsets};
use crate::schedule::{Assembly, Stage};
use crate::systems::CHUNK;
use crate::systems::motion::viscous_solve::{ViscousOperator, height_above_wall_line};
use crate::systems::stress::Rheology;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Whether grains touching a wall slide on it with at least Coulomb friction through their
/// weight (`solver.contact_friction`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ContactFriction {
    /// mu_s times the normal component of each touching particle's weight, at least, for a
    /// mu(I) material (this file); nothing for other rheologies.
    #[default]
    Weight,
    /// The walls grip through the viscous pairs alone.
    Off,
}

/// Each material particle's friction deficit D_i (m/s^2; 0 where it touches no wall) and
/// the normal of the wall it touches, rewritten every step; and the running count of the
/// boundary particles in cell order (`NeighbourGrid::count_flagged`), so that a particle
/// with none among its candidates skips its pairs.
#[derive(Resource, Default)]
pub struct ContactDeficits {
    pub deficits: Vec<f64>,
    pub normals: Vec<DVec2>,
    boundary: Vec<u32>,
}

/// The friction coefficient of the contacts: the material's mu_s.
#[derive(Resource, Clone, Copy)]
pub struct ContactCoefficient(pub f64);

/// Installs the deficits' system in `Stage::Stress`, after the rheology's, where the
/// material is mu(I) and the scene asks for contact friction.
pub fn install(a: &mut Assembly, rheology: &Rheology, setting: ContactFriction) {
    let Rheology::MuI(mu_i) = rheology else {
        return;
    };
    if setting == ContactFriction::Off || !a.world.contains_resource::<WallOffsets>() {
        return;
    }
    a.world.insert_resource(ContactCoefficient(mu_i.mu_s));
    a.world.insert_resource(ContactDeficits {
        deficits: vec![0.0; a.particles],
        normals: vec![DVec2::ZERO; a.particles],
        boundary: Vec::with_capacity(a.particles + 1),
    });
    a.schedule
        .add(Stage::Stress, "contact friction", contact_deficits);
}

pub fn contact_deficits(
    params: Res<SolverParameters>,
    coefficient: Res<ContactCoefficient>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    viscosities: Res<Viscosities>,
    wall_offsets: Res<WallOffsets>,
    frictions: Option<Res<WallFrictions>>,
    mut contacts: ResMut<ContactDeficits>,
) {
    let lattice = &params.lattice;
    let traction = lattice.laplacian_coefficient() / params.density;
    let (g, dl, mu_s) = (params.gravity, lattice.dl, coefficient.0);
    let (positions, velocities) = (&positions.0, &velocities.0);
    // The no-slip pairs alone: a wall of Coulomb friction has its own limit.
    let operator = ViscousOperator::new(
        &grid,
        positions,
        &viscosities,
        &kinds,
        &wall_offsets,
        lattice.kernel(),
    )
    .for_scene(&params, None);
    let no_slip = |j: usize| frictions.as_ref().is_none_or(|f| f[j] == f64::INFINITY);
    let n = kinds.len();
    let ContactDeficits {
        deficits,
        normals,
        boundary,
    } = &mut *contacts;
    deficits.truncate(n);
    normals.truncate(n);
    grid.count_flagged(boundary, |j| kinds[j] != Kind::Material);
    let boundary = &*boundary;
    deficits
        .par_iter_mut()
        .zip(normals.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, (deficit, normal))| {
            *deficit = 0.0;
            if kinds[i] != Kind::Material || !grid.any_flagged_candidate(positions[i], boundary) {
                return;
            }
            let ui = velocities[i];
            let (mut pairs, mut pressing) = (DVec2::ZERO, (0.0, DVec2::ZERO));
            grid.for_each_neighbour(i, positions[i], positions, |j, rij, r2| {
                if kinds[j] == Kind::Material || !no_slip(j) {
                    return;
                }
                pairs += operator.pair_term(i, j, rij, r2, velocities[j] - ui);
                let offset = wall_offsets[j];
                let behind = offset.length();
                if behind == 0.0 {
                    return;
                }
                // i's height above j's wall line, and how hard its weight presses on it.
                let e = offset / behind;
                let (above, g_n) = (height_above_wall_line(rij, offset, behind), -g.dot(e));
                if above < dl && g_n > pressing.0 {
                    pressing = (g_n, e);
                }
            });
            let (g_n, e) = pressing;
            if g_n > 0.0 {
                *deficit = (mu_s * g_n - traction * pairs.length()).max(0.0);
                *normal = e;
            }
        });
}

/// Applies the deficits to the predictor's accelerations `a` of material particles at
/// velocities `u`, over a step `dt`: the slip along the wall of u + a dt shrinks by up to
/// D_i dt, down to zero.
pub fn apply_contact_friction(contacts: &ContactDeficits, u: &[DVec2], a: &mut [DVec2], dt: f64) {
    a.par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, a)| {
            let deficit = contacts.deficits[i];
            if deficit == 0.0 {
                return;
            }
            let e = contacts.normals[i];
            let predicted = u[i] + *a * dt;
            let slip = predicted - predicted.dot(e) * e;
            let speed = slip.length();
            if speed > 0.0 {
                *a -= (speed.min(deficit * dt) / (dt * speed)) * slip;
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(deficit: f64, normal: DVec2) -> ContactDeficits {
        ContactDeficits {
            deficits: vec![deficit],
            normals: vec![normal],
            boundary: Vec::new(),
        }
    }

    /// The slip along the wall shrinks by D dt; the motion along the normal is untouched.
    #[test]
    fn the_slip_shrinks_by_the_deficit_and_the_normal_motion_stays() {
        let (u, dt) = ([DVec2::new(0.3, -0.1)], 1e-3);
        let mut a = [DVec2::new(1.0, -9.81)];
        apply_contact_friction(&one(50.0, DVec2::Y), &u, &mut a, dt);
        let predicted = u[0] + a[0] * dt;
        assert!((predicted.x - (0.3 + 1e-3 - 0.05)).abs() < 1e-12, "{predicted}");
        assert!((predicted.y - (-0.1 - 9.81e-3)).abs() < 1e-12, "{predicted}");
    }

    /// A deficit larger than the slip over the step stops it, and does not reverse it.
    #[test]
    fn a_large_deficit_stops_the_slip_without_reversing_it() {
        let (u, dt) = ([DVec2::new(-0.02, 0.0)], 1e-3);
        let mut a = [DVec2::ZERO];
        let normal = DVec2::new(1.0, 1.0).normalize();
        apply_contact_friction(&one(1e3, normal), &u, &mut a, dt);
        let predicted = u[0] + a[0] * dt;
        let slip = predicted - predicted.dot(normal) * normal;
        assert!(slip.length() < 1e-15, "slip left: {slip}");
        assert!((predicted.dot(normal) - u[0].dot(normal)).abs() < 1e-15);
    }
}
