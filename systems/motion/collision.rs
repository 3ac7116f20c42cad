//! Particle collision (Koshizuka, Tamako & Oka 1998; Lee et al. 2011, J. Comput. Phys. 230):
//! two particles closer than alpha DL that still approach exchange the approaching part of
//! their relative velocity, inelastically with restitution e:
//!   v_n = (u_i - u_j) . e_ij > 0,  e_ij = r_ij / |r_ij|,
//!   du_i = -m_j / (m_i + m_j) (1 + e) v_n e_ij   (m_j = infinity for a wall or ghost),
//! and r_i moves by du_i dt. The pressure of a thin, fast sheet of material is zero (eq. 14),
//! so without this a splash or a lone particle crosses a wall; the gather is per particle,
//! so it is deterministic and conserves momentum between material pairs.

use super::{Motion, apply_velocity_change, gather_accelerations};
use crate::grid::NeighbourGrid;
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{Accelerations, Kind, Kinds, Positions, Velocities};
use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// The scene's collision settings.
#[derive(Resource, Clone, Debug)]
pub struct CollisionModel(pub Collision);

pub fn collide(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    model: Res<CollisionModel>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    mut accelerations: ResMut<Accelerations>,
    mut velocities: ResMut<Velocities>,
    mut positions: ResMut<Positions>,
) {
    let dt = clock.dt;
    let reach = model.0.distance_ratio * params.lattice.dl;
    let bounce = 1.0 + model.0.restitution;
    {
        let (positions, velocities) = (&positions.0, &velocities.0);
        gather_accelerations(&mut accelerations, &kinds, |i| {
            let ui = velocities[i];
            let mut du = DVec2::ZERO;
            grid.for_each_closer_than(reach, i, positions[i], positions, |j, rij, r2| {
                if r2 == 0.0 {
                    return;
                }
                let e = rij / r2.sqrt();
                let vn = (ui - velocities[j]).dot(e);
                if vn > 0.0 {
                    let share = if kinds[j] == Kind::Material { 0.5 } else { 1.0 };
                    du -= share * bounce * vn * e;
                }
            });
            du / dt
        });
    }
    apply_velocity_change(
        &mut positions,
        &mut velocities,
        &accelerations,
        &kinds,
        dt,
        Motion::Correct,
    );
}

/// Inelastic collision of particles that approach closer than `distance_ratio` DL
/// (Lee et al. 2011), which keeps thin, fast, pressure-free sheets out of walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collision {
    /// Collision distance over DL, in (0, 1).
    pub distance_ratio: f64,
    /// Coefficient of restitution e, in [0, 1].
    pub restitution: f64,
}

impl Collision {
    /// Range checks: the offending field, relative to `solver.collision`, and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        let distance = self.distance_ratio > 0.0 && self.distance_ratio < 1.0;
        match distance && (0.0..=1.0).contains(&self.restitution) {
            true => Ok(()),
            false => Err((
                String::new(),
                "distance_ratio must lie in (0, 1) and restitution in [0, 1]".into(),
            )),
        }
    }
}
