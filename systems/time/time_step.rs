//! Time step (docs/physics.md, "Time step"): the largest dt allowed by
//!   acoustic CFL     dt <= C DL / c0                 (eq. 13),
//!   advection        dt <= C DL / u_max              (keeps a step's motion inside the grid skin),
//!   viscous          dt <= C_v rho DL^2 / (K eta_max) (explicit stress term only: the
//!                                                    implicit one is unconditionally stable),
//!   body force       dt <= C_f sqrt(DL / |g|),
//! with K = 1 for the Laplacian form of the stress divergence and the projection factor
//! (4.17 at r_e = 4 DL) for the projected one (`viscous_solve.rs`): a pair's
//! ((v_j - v_i) . e)^2 <= |v_j - v_i|^2, so the projected operator's largest eigenvalue is
//! at most K times the Laplacian's (on the periodic lattice it is 2.63 times).
//! And no later than the next output (a frame of the interval or a `Fields` probe's) or the
//! end of the run, unless that cuts it below 1e-6 of the acoustic step (`DEADLINE_FLOOR`).
//! A fixed dt from the scene is checked against the same limits; breaking one raises a
//! warning once.

use crate::parameters::{SimClock, SolverParameters, TimeStepLimit, Warnings};
use crate::particles::{Kind, Kinds, Velocities, Viscosities};
use crate::systems::CHUNK;
use crate::systems::motion::{StressDivergence, ViscousTerm};
use bevy_ecs::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The shortest step a deadline (the next output, the end of the run) may cut a step to, as
/// a fraction of the larger of the step and the acoustic one.
pub const DEADLINE_FLOOR: f64 = 1e-6;

/// The smallest of the time-step limits for a given maximum speed and viscosity, and which
/// it is.
pub fn stable_time_step(
    params: &SolverParameters,
    max_speed: f64,
    max_viscosity: f64,
) -> (f64, TimeStepLimit) {
    let dl = params.lattice.dl;
    let mut best = (params.courant * dl / params.sound_speed, TimeStepLimit::Acoustic);
    let mut consider = |dt: f64, limit| {
        if dt < best.0 {
            best = (dt, limit);
        }
    };
    if max_speed > 0.0 {
        consider(params.courant * dl / max_speed, TimeStepLimit::Advection);
    }
    if max_viscosity > 0.0 && params.viscous_term == ViscousTerm::Explicit {
        let stiffness = match params.stress_divergence {
            StressDivergence::Laplacian => 1.0,
            StressDivergence::Symmetric => params.lattice.projection_factor(),
        };
        consider(
            params.viscous_number * params.density * dl * dl / (stiffness * max_viscosity),
            TimeStepLimit::Viscous,
        );
    }
    consider(
        params.force_number * (dl / params.gravity.length()).sqrt(),
        TimeStepLimit::BodyForce,
    );
    best
}

pub fn choose_time_step(
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    velocities: Res<Velocities>,
    viscosities: Option<Res<Viscosities>>,
    output: Option<Res<crate::systems::output::record::OutputClock>>,
    mut clock: ResMut<SimClock>,
    mut warnings: ResMut<Warnings>,
    mut warned: Local<bool>,
) {
    let max_speed = velocities
        .par_iter()
        .zip(kinds.par_iter())
        .with_min_len(CHUNK)
        .filter(|(_, k)| **k == Kind::Material)
        .map(|(u, _)| u.length())
        .reduce(|| 0.0, f64::max);
    // Boundary particles' viscosities are not used: the operator takes the material's.
    let max_viscosity = viscosities.map_or(0.0, |v| {
        v.par_iter()
            .zip(kinds.par_iter())
            .with_min_len(CHUNK)
            .filter(|(_, k)| **k == Kind::Material)
            .map(|(eta, _)| *eta)
            .reduce(|| 0.0, f64::max)
    });
    let (stable, limit) = stable_time_step(&params, max_speed, max_viscosity);
    let (mut dt, mut why) = match params.time_step {
        TimeStep::Adaptive => (stable, limit),
        TimeStep::Fixed(dt) => {
            if dt > stable && !*warned {
                *warned = true;
                warnings.0.push(format!(
                    "WARNING: at t = {:.4} s the fixed time step {dt:.3e} s breaks the {limit} limit ({stable:.3e} s); the run may become unstable",
                    clock.time
                ));
            }
            (dt, TimeStepLimit::Fixed)
        }
    };
    let mut deadline = clock.stop_at;
    if let (Some(output), TimeStep::Adaptive) = (output, &params.time_step) {
        deadline = deadline.min(output.next_frame());
    }
    // The step lands on the deadline, but is never cut below DEADLINE_FLOOR of the larger of
    // itself and the acoustic step: a deadline closer than that is passed by a whole step
    // (the frame is then written just after its time). So no output interval, probe time or
    // end time can force the step below 1e-6 C DL / c0, however close the frames lie; and
    // the scene's bound on its frames (at most 1e6) bounds how many steps they shorten.
    let acoustic = params.courant * params.lattice.dl / params.sound_speed;
    let remaining = deadline - clock.time;
    if remaining > DEADLINE_FLOOR * dt.max(acoustic) && remaining < dt {
        dt = remaining;
        why = TimeStepLimit::Deadline;
    }
    clock.dt = dt;
    clock.limit = why;
}

/// How the time step is chosen.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// The largest step allowed by the acoustic, viscous, body-force and advection limits.
    #[default]
    Adaptive,
    /// A fixed step (s); refused if it breaks a limit known before the run.
    Fixed(f64),
}

impl TimeStep {
    /// Range checks: the offending field, relative to `solver.time_step`, and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        match *self {
            TimeStep::Fixed(dt) if !(dt.is_finite() && dt > 0.0) => {
                Err((String::new(), format!("must be > 0 s, got {dt}")))
            }
            _ => Ok(()),
        }
    }
}
