//! Gates: walls that release the material. A `Lift` gate moves up at its speed from its start
//! time, its particles carrying that velocity (the no-slip wall the material feels); a gate
//! is removed (its particles deleted from every column) at its `Remove` time, or once a
//! lifted gate has left the domain.
//!
//! `remove_open_gates` takes the whole world, since it changes the particle count.

use super::remove_particles;
use crate::parameters::SimClock;
use crate::particles::{GateMembers, NO_GATE, Positions, Velocities};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// One gate of the scene and its state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct GateState {
    pub release: Release,
    /// Lowest y of the gate's particles at the start (m).
    pub initial_bottom: f64,
    /// Whether the gate's particles have been removed.
    pub removed: bool,
}

/// The scene's gates, indexed as in `GateMembers`.
#[derive(Resource, Clone, Debug, Serialize, Deserialize)]
pub struct Gates {
    pub gates: Vec<GateState>,
    /// Top of the domain (m): a lifted gate above it is removed.
    pub domain_top: f64,
}

impl Gates {
    /// Velocity of gate `g` at time `t`.
    fn velocity(&self, g: usize, t: f64) -> DVec2 {
        match self.gates[g].release {
            Release::Lift { start, speed } if t >= start => DVec2::new(0.0, speed),
            _ => DVec2::ZERO,
        }
    }

    /// Gates due for removal at time `t` (after a step that started at `t - dt`).
    fn due(&self, g: usize, t: f64) -> bool {
        let gate = &self.gates[g];
        !gate.removed
            && match gate.release {
                Release::Remove { at } => t >= at,
                Release::Lift { start, speed } => {
                    gate.initial_bottom + speed * (t - start).max(0.0) > self.domain_top
                }
            }
    }
}

pub fn move_gates(
    clock: Res<SimClock>,
    gates: Res<Gates>,
    members: Res<GateMembers>,
    mut velocities: ResMut<Velocities>,
    mut positions: ResMut<Positions>,
) {
    // The gate moves over this step with the velocity it had at its start.
    let (t, dt) = (clock.time, clock.dt);
    positions
        .par_iter_mut()
        .zip(velocities.par_iter_mut())
        .zip(members.par_iter())
        .with_min_len(CHUNK)
        .for_each(|((r, u), &g)| {
            if g != NO_GATE {
                *u = gates.velocity(g as usize, t);
                *r += *u * dt;
            }
        });
}

pub fn remove_open_gates(world: &mut World) {
    let time = world.resource::<SimClock>().time;
    let gates = world.resource::<Gates>();
    // Without collecting the due gates: a step must not allocate.
    if !(0..gates.gates.len()).any(|g| gates.due(g, time)) {
        return;
    }
    remove_particles(world, |world, keep| {
        let (gates, members) = (world.resource::<Gates>(), world.resource::<GateMembers>());
        keep.extend(
            (0..members.len() as u32).filter(|&i| {
                members[i as usize] == NO_GATE || !gates.due(members[i as usize] as usize, time)
            }),
        );
    });
    let mut gates = world.resource_mut::<Gates>();
    for g in 0..gates.gates.len() {
        if gates.due(g, time) {
            gates.gates[g].removed = true;
        }
    }
}

/// How a gate opens.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Release {
    /// The gate disappears at time `at` (s).
    Remove { at: f64 },
    /// From time `start` (s) the gate moves up (+y) at `speed` (m/s), dragging the material
    /// it touches (no slip); it is removed once it has left the domain.
    Lift { start: f64, speed: f64 },
}
