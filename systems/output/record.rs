//! Recording: at every output time, and at each time of a `Fields` probe (whose images are
//! drawn from these frames after the run), one particle frame (position, speed, pressure, kind, and
//! with the mu(I) rheology the friction factor, inertial number and regime) and one set of
//! scalars (kinetic energy, maximum speed, maximum density error, particle counts, the last
//! implicit viscous solve's CG iterations and residual, and the material particles lost
//! through the domain's open sides once there are any) into the MCAP recording
//! (`src/recording/`).
//!
//! The density error is that of the number density that feeds the equation of state: n*,
//! or the continuity density where the scene asks for it.
//! A write error halts the run.

use crate::parameters::{Halt, SimClock, SolverParameters};
use crate::particles::{
    ContinuityDensities, FlowRegimes, FrictionFactors, InertialNumbers, Kind, Kinds, NumberDensities,
    Positions, Pressures, Velocities,
};
use crate::recording::{Frame, GranularColumns, Recorder, Scalars};
use crate::systems::boundaries::departures::Departures;
use crate::systems::motion::viscous_solve::ViscousSolveStats;
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// When the next frame is due.
#[derive(Resource, Clone, Debug, Default, Serialize, Deserialize)]
pub struct OutputClock {
    /// Time between frames (s).
    pub interval: f64,
    /// Time of the next frame of the interval (s).
    pub next: f64,
    /// Times (s), ascending, that get a frame besides the interval's: the `Fields` probes'.
    pub probe_times: Vec<f64>,
    /// How many of `probe_times` are passed.
    pub probes_passed: usize,
    /// Time of the last frame written (s), if any.
    pub last: Option<f64>,
}

impl OutputClock {
    /// A clock whose first frame is due at `start`, then every `interval` and at each of
    /// `probe_times` (ascending).
    pub fn new(interval: f64, start: f64, probe_times: Vec<f64>) -> Self {
        Self {
            interval,
            next: start,
            probe_times,
            probes_passed: 0,
            last: None,
        }
    }

    /// Time of the next frame (s), of the interval or of a probe.
    pub fn next_frame(&self) -> f64 {
        self.probe_times
            .get(self.probes_passed)
            .map_or(self.next, |&t| t.min(self.next))
    }

    /// Whether a frame is due at `time` (within a relative tolerance of the interval).
    pub fn due(&self, time: f64) -> bool {
        self.passed(self.next_frame(), time)
    }

    fn passed(&self, at: f64, time: f64) -> bool {
        time >= at - 1e-9 * self.interval
    }

    /// Moves past every frame time up to `time`, after a frame at `time`.
    fn advance(&mut self, time: f64) {
        while self.passed(self.next, time) {
            self.next += self.interval;
        }
        while self
            .probe_times
            .get(self.probes_passed)
            .is_some_and(|&t| self.passed(t, time))
        {
            self.probes_passed += 1;
        }
    }
}

/// The open recording.
#[derive(Resource)]
pub struct Recording(pub Recorder);

/// The columns of the mu(I) rheology, present together or not at all.
type GranularParams<'w> = (
    Option<Res<'w, FrictionFactors>>,
    Option<Res<'w, InertialNumbers>>,
    Option<Res<'w, FlowRegimes>>,
);

/// The scalar series of the current state.
pub fn scalars(
    clock: &SimClock,
    params: &SolverParameters,
    velocities: &[glam::DVec2],
    kinds: &[Kind],
    densities: &[f64],
    viscous: Option<&ViscousSolveStats>,
    lost_particles: u64,
) -> Scalars {
    let mass = params.particle_mass();
    let n0 = params.lattice.n0;
    let mut s = Scalars {
        time: clock.time,
        step: clock.step,
        dt: clock.dt,
        kinetic_energy: 0.0,
        max_speed: 0.0,
        max_density_error: 0.0,
        material_particles: 0,
        wall_particles: 0,
        ghost_particles: 0,
        viscous_iterations: viscous.map(|v| v.iterations),
        viscous_residual: viscous.map(|v| v.residual),
        lost_particles,
    };
    // Sequential sums, so the result does not depend on the thread count.
    for i in 0..kinds.len() {
        match kinds[i] {
            Kind::Material => {
                s.material_particles += 1;
                let u2 = velocities[i].length_squared();
                s.kinetic_energy += 0.5 * mass * u2;
                s.max_speed = s.max_speed.max(u2.sqrt());
                // Compression only: n < n0 carries no pressure (for n*, it is mostly the
                // kernel support cut by a free surface).
                s.max_density_error = s.max_density_error.max(densities[i] / n0 - 1.0);
            }
            Kind::Wall => s.wall_particles += 1,
            Kind::Ghost => s.ghost_particles += 1,
        }
    }
    s
}

pub fn record_frame(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    pressures: Res<Pressures>,
    kinds: Res<Kinds>,
    densities: Res<NumberDensities>,
    granular: GranularParams,
    viscous: Option<Res<ViscousSolveStats>>,
    continuity: Option<Res<ContinuityDensities>>,
    departures: Option<Res<Departures>>,
    mut output: ResMut<OutputClock>,
    mut recording: ResMut<Recording>,
    mut halt: ResMut<Halt>,
) {
    if !output.due(clock.time) {
        return;
    }
    let frame = Frame {
        time: clock.time,
        positions: &positions,
        velocities: &velocities,
        pressures: &pressures,
        kinds: &kinds,
        granular: match &granular {
            (Some(friction_factors), Some(inertial_numbers), Some(regimes)) => Some(GranularColumns {
                friction_factors,
                inertial_numbers,
                regimes,
            }),
            _ => None,
        },
    };
    let densities = continuity.as_deref().map_or(&densities.0, |c| &c.0);
    let s = scalars(
        &clock,
        &params,
        &velocities,
        &kinds,
        densities,
        viscous.as_deref(),
        departures.map_or(0, |d| d.count),
    );
    let written = recording
        .0
        .write_frame(&frame)
        .and_then(|_| recording.0.write_scalars(&s))
        // The first frame, and then one every 10 s of wall time, reach the file at once: a
        // slow run killed early still leaves a readable recording.
        .and_then(|_| recording.0.flush_when_due());
    if let Err(e) = written {
        halt.0 = Some(format!("cannot write the recording: {e}"));
    }
    output.last = Some(clock.time);
    output.advance(clock.time);
}
