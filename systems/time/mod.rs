//! Time-step control before the predictor, and the clock at the end of a step.
pub mod clock;
pub mod time_step;

use crate::schedule::{Assembly, Stage};

/// Installs the `TimeStep` and `Clock` stages: dt chosen before the predictor, and the clock
/// advanced by it at the end of the step.
pub fn install(a: &mut Assembly) {
    a.schedule
        .add(Stage::TimeStep, "time step", time_step::choose_time_step);
    a.schedule
        .add(Stage::Clock, "advance clock", clock::advance_clock);
}
