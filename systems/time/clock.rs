//! Advances the clock at the end of a step: t^{k+1} = t^k + dt.

use crate::parameters::SimClock;
use bevy_ecs::prelude::*;

pub fn advance_clock(mut clock: ResMut<SimClock>) {
    clock.time += clock.dt;
    clock.step += 1;
}
