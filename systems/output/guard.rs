//! Blow-up guard: after each step, a material particle with a non-finite position or
//! velocity, outside the scene's domain, or compressed beyond [`MAX_COMPRESSION`], stops the
//! run with a diagnostic (which check, which particle, where) instead of letting it go on
//! silently. The domain is widened by
//! half a spacing: a wall drawn on the domain's edge has its wall particles there, and a
//! particle pressed against a wall may graze its face without having crossed it. With
//! `domain.leave: Remove` (the default) a particle that left through a side with no wall is
//! removed before the guard sees it (`systems/boundaries/departures.rs`): one still outside
//! has crossed a wall.
//! The compression is that of the density that feeds the equation of state (n*, or the
//! continuity density).

use crate::parameters::{Halt, SimClock, SolverParameters};
use crate::particles::{ContinuityDensities, Kind, Kinds, NumberDensities, Positions, Velocities};
use crate::systems::CHUNK;
use crate::systems::boundaries::departures::Departures;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Largest n/n0 - 1 the guard lets pass: thirty times the weakly compressible bound of 1 %
/// (docs/physics.md), which hard granular cases at the default c0 exceed several times; beyond
/// 30 % the Tait pressure is 5.3 rho c0^2 / gamma, a particle jammed into a wall or a
/// neighbour.
pub const MAX_COMPRESSION: f64 = 0.3;

/// The domain's box widened by DL / 2, without its x sides when the domain is periodic in x.
#[derive(Clone, Copy, Debug)]
pub struct DomainBox {
    lo: glam::DVec2,
    hi: glam::DVec2,
    periodic: bool,
}

impl DomainBox {
    pub fn of(params: &SolverParameters) -> Self {
        let margin = glam::DVec2::splat(0.5 * params.lattice.dl);
        Self {
            lo: params.domain_min - margin,
            hi: params.domain_max + margin,
            periodic: params.period_x.is_some(),
        }
    }

    /// Whether `r` lies in the box (false when `r` is not finite).
    #[inline]
    pub fn contains(&self, r: glam::DVec2) -> bool {
        (self.periodic || (r.x >= self.lo.x && r.x <= self.hi.x)) && r.y >= self.lo.y && r.y <= self.hi.y
    }
}

pub fn guard_blow_up(
    params: Res<SolverParameters>,
    clock: Res<SimClock>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    summation: Res<NumberDensities>,
    continuity: Option<Res<ContinuityDensities>>,
    departures: Option<Res<Departures>>,
    mut halt: ResMut<Halt>,
) {
    let densities = continuity.as_deref().map_or(&summation.0, |c| &c.0);
    let dense = (1.0 + MAX_COMPRESSION) * params.lattice.n0;
    let bounds = DomainBox::of(&params);
    // The lowest offending index, so the report does not depend on the thread count.
    let offender = (0..kinds.len())
        .into_par_iter()
        .with_min_len(CHUNK)
        .filter(|&i| {
            let (r, u) = (positions[i], velocities[i]);
            kinds[i] == Kind::Material
                && !(r.is_finite() && u.is_finite() && bounds.contains(r) && densities[i] <= dense)
        })
        .min();
    if let Some(i) = offender {
        let (r, u) = (positions[i], velocities[i]);
        let compression = densities[i] / params.lattice.n0 - 1.0;
        let check = if !(r.is_finite() && u.is_finite()) {
            "has a non-finite position or velocity".to_string()
        } else if densities[i] > dense {
            format!("has n/n0 - 1 = {compression:.3}, beyond {MAX_COMPRESSION}")
        } else if departures.is_some() {
            // Those that leave through an open side are removed before the guard.
            "left the domain through a wall (it lies on the wall's solid side)".to_string()
        } else {
            "left the domain".to_string()
        };
        halt.0 = Some(format!(
            "blow-up guard at step {}, t = {:.6} s: material particle {i} {check} (r = ({:.4e}, {:.4e}) m, u = ({:.3e}, {:.3e}) m/s; domain ({}, {}) to ({}, {}) widened by DL/2)",
            clock.step,
            clock.time,
            r.x,
            r.y,
            u.x,
            u.y,
            params.domain_min.x,
            params.domain_min.y,
            params.domain_max.x,
            params.domain_max.y
        ));
    }
}
