//! Settling damping: while t < duration, u <- u exp(-dt / damping_time) for material
//! particles, so that a block released from an unstressed lattice reaches its compressed
//! equilibrium without ringing (dynamic relaxation). Scheduled only when the scene asks.

use crate::parameters::SimClock;
use crate::particles::{Kind, Kinds, Velocities};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The scene's settling phase.
#[derive(Resource, Clone, Debug)]
pub struct SettlingPhase(pub Settling);

/// Run condition: the settling phase has not ended.
pub fn settling_active(clock: Res<SimClock>, phase: Res<SettlingPhase>) -> bool {
    clock.time < phase.0.duration
}

pub fn damp_velocities(
    clock: Res<SimClock>,
    phase: Res<SettlingPhase>,
    kinds: Res<Kinds>,
    mut velocities: ResMut<Velocities>,
) {
    let factor = (-clock.dt / phase.0.damping_time).exp();
    velocities
        .par_iter_mut()
        .zip(kinds.par_iter())
        .with_min_len(CHUNK)
        .for_each(|(u, k)| {
            if *k == Kind::Material {
                *u *= factor;
            }
        });
}

/// Initial settling: velocities relax as exp(-t / damping_time) until `duration` (s), so a
/// column released from an unstressed lattice reaches equilibrium before the run proper.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Settling {
    /// How long damping acts (s).
    pub duration: f64,
    /// Relaxation time of the velocity (s).
    pub damping_time: f64,
}

impl Settling {
    /// Range checks: the offending field, relative to `solver.settling`, and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        // Damping past end_time is harmless (the run ends), but an infinite phase is no phase.
        if !(self.duration.is_finite() && self.duration >= 0.0) {
            return Err((
                "duration".into(),
                format!("must be finite and >= 0 s, got {}", self.duration),
            ));
        }
        if !(self.damping_time.is_finite() && self.damping_time > 0.0) {
            return Err((
                "damping_time".into(),
                format!("must be > 0 s, got {}", self.damping_time),
            ));
        }
        Ok(())
    }
}
