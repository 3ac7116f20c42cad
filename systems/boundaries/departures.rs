//! Material that leaves the domain through a side with no wall (`domain.leave: Remove`, the
//! default): removed from every column, as the outlet removes it, and counted. A splash over
//! an open top is not a numerical failure; peer codes drop such particles and go on.
//!
//! "Leaves the domain": a material particle with a finite position and velocity outside the
//! domain's box widened by DL / 2 (the blow-up guard's box, [`DomainBox`]); with `periodic_x`
//! only below or above it, the x sides wrap. Wall and ghost particles are not material and
//! are never removed. A particle outside the box on the solid side of a fixed wall has
//! crossed that wall, not an open side: it stays, and the blow-up guard stops the run. The
//! solid side is the setup's test (`boundaries::solid_nearest_point`), except where the nearest
//! point is an open end of the wall's polyline: a particle there has passed beyond the wall's
//! end (off the end of a bed, over the top of a side wall). Gates move or vanish and are not
//! tested, as in the wall guard. A non-finite particle is left to the guard.
//!
//! The first departure raises a warning (its time, the end of the step, and position); the
//! count goes into the recording's scalars, the report and the run's last line, and into
//! checkpoints.

use super::remove_particles;
use super::wall_guard::{WallLine, WallLines};
use crate::parameters::{SimClock, SolverParameters, Warnings};
use crate::particles::{Kind, Kinds, Positions, Velocities};
use crate::systems::CHUNK;
use crate::systems::boundaries::solid_nearest_point;
use crate::systems::output::guard::DomainBox;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The first material particle that left the domain.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Departure {
    /// The end of the step in which it left (s).
    pub time: f64,
    /// Its position then (m).
    pub position: DVec2,
}

/// Material particles removed so far for leaving the domain (a scene with `leave: Remove`).
#[derive(Resource, Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Departures {
    pub count: u64,
    pub first: Option<Departure>,
}

/// Whether particle i has left the domain through an open side.
struct Test<'w> {
    bounds: DomainBox,
    kinds: &'w [Kind],
    positions: &'w [DVec2],
    velocities: &'w [DVec2],
    lines: &'w [WallLine],
}

impl<'w> Test<'w> {
    fn of(world: &'w World) -> Self {
        Self {
            bounds: DomainBox::of(world.resource::<SolverParameters>()),
            kinds: world.resource::<Kinds>(),
            positions: world.resource::<Positions>(),
            velocities: world.resource::<Velocities>(),
            lines: world.get_resource::<WallLines>().map_or(&[], |l| l.0.as_slice()),
        }
    }

    fn departed(&self, i: usize) -> bool {
        let (r, u) = (self.positions[i], self.velocities[i]);
        self.kinds[i] == Kind::Material
            && r.is_finite()
            && u.is_finite()
            && !self.bounds.contains(r)
            && !self.lines.iter().any(|line| behind(line, r))
    }
}

/// Whether `r` lies on the solid side of `line`, not beyond one of its open ends.
pub fn behind(line: &WallLine, r: DVec2) -> bool {
    let v = &line.vertices;
    let (start, end) = (v[0], v[v.len() - 1]);
    let closed = v.len() > 2 && start.distance(end) < 1e-12;
    let at = |q: DVec2, p: DVec2| q.distance(p) <= 1e-12 * (1.0 + p.length());
    solid_nearest_point(r, v, line.side).is_some_and(|q| closed || !(at(q, start) || at(q, end)))
}

pub fn remove_departed(world: &mut World) {
    let first = {
        let test = Test::of(world);
        (0..test.kinds.len())
            .into_par_iter()
            .with_min_len(CHUNK)
            .find_first(|&i| test.departed(i))
            .map(|i| test.positions[i])
    };
    let Some(position) = first else {
        return;
    };
    let before = world.resource::<Kinds>().len();
    remove_particles(world, |world, keep| {
        let test = Test::of(world);
        keep.extend((0..test.kinds.len() as u32).filter(|&i| !test.departed(i as usize)));
    });
    let removed = (before - world.resource::<Kinds>().len()) as u64;
    // The clock advances after the boundaries: this is the time the step ends at.
    let clock = world.resource::<SimClock>();
    let time = clock.time + clock.dt;
    let mut departures = world.resource_mut::<Departures>();
    departures.count += removed;
    if departures.first.is_none() {
        departures.first = Some(Departure { time, position });
        world.resource_mut::<Warnings>().0.push(format!(
            "WARNING: at t = {time:.4} s a material particle left the domain at ({:.4}, {:.4}) m through a side with no wall: removed, as every one that leaves after it (domain.leave: Remove; the count is the recording's lost_particles)",
            position.x, position.y
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn lines(walls: &str) -> WallLines {
        let scene = Scene::parse(
            "t.ron".as_ref(),
            &format!(
                r#"Scene(
    name: "t",
    domain: Domain(min: (0.0, 0.0), max: (1.0, 1.0)),
    material: Material(density: 1000.0, rheology: Inviscid),
    particle_spacing: 0.01,
    blocks: [Rectangle(min: (0.2, 0.2), max: (0.5, 0.5))],
    walls: [{walls}],
    end_time: 0.1,
)"#
            ),
        )
        .unwrap();
        scene.wall_lines()
    }

    #[test]
    fn behind_a_wall_is_its_solid_side_short_of_its_open_ends() {
        let tank = &lines("Tank(min: (0.0, 0.0), max: (1.0, 0.8), open_top: true)").0[0];
        assert!(behind(tank, DVec2::new(0.5, -0.2)), "under the floor");
        assert!(behind(tank, DVec2::new(-0.1, -0.1)), "beyond a corner");
        assert!(behind(tank, DVec2::new(-0.1, 0.5)), "beside a side wall");
        assert!(!behind(tank, DVec2::new(0.5, 1.2)), "above the open top");
        assert!(!behind(tank, DVec2::new(-0.1, 0.9)), "over a side wall's top end");
        let bed = &lines("Polyline(points: [(0.0, 0.5), (0.6, 0.5)], solid_side: Right)").0[0];
        assert!(behind(bed, DVec2::new(0.3, 0.4)));
        assert!(!behind(bed, DVec2::new(0.7, -0.2)), "fallen off the bed's end");
        let closed = &lines("Tank(min: (0.0, 0.0), max: (1.0, 0.8), open_top: false)").0[0];
        assert!(behind(closed, DVec2::new(0.5, 1.2)), "above a closed lid");
    }
}
