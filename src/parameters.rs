//! Resources shared by the systems: the solver's constants and the clock.

use crate::kernel::LatticeConstants;
use crate::systems::motion::corrector::PressureGradient;
use crate::systems::motion::{StressDivergence, ViscosityMean, ViscousTerm};
use crate::systems::pressure::NumberDensity;
use crate::systems::time::time_step::TimeStep;
use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// Constants of a run, resolved from the scene once.
#[derive(Resource, Clone, Debug)]
pub struct SolverParameters {
    /// DL, r_e, n0, lambda.
    pub lattice: LatticeConstants,
    /// Bulk density rho (kg/m^3).
    pub density: f64,
    /// Numerical speed of sound c0 (m/s).
    pub sound_speed: f64,
    /// Tait exponent gamma.
    pub tait_exponent: f64,
    /// Free-surface threshold beta.
    pub beta: f64,
    /// Gravity vector in the scene frame (m/s^2).
    pub gravity: DVec2,
    /// Courant, viscous and body-force numbers.
    pub courant: f64,
    pub viscous_number: f64,
    pub force_number: f64,
    pub time_step: TimeStep,
    pub pressure_gradient: PressureGradient,
    /// Explicit or implicit stress term: whether the viscous time-step limit applies.
    pub viscous_term: ViscousTerm,
    /// Where the equation of state takes its number density from.
    pub number_density: NumberDensity,
    /// Whether boundary particles hold a stress of their own (`WallModel::Extrapolated`,
    /// `ExtrapolatedShear`).
    pub walls_hold_stress: bool,
    /// Whether their strain rate is the material's extrapolated (`ExtrapolatedShear`).
    pub walls_take_material_shear: bool,
    /// The viscous operator's pair viscosity.
    pub viscosity_mean: ViscosityMean,
    /// The stress the viscous operator takes the divergence of.
    pub stress_divergence: StressDivergence,
    /// Domain corners (m).
    pub domain_min: DVec2,
    pub domain_max: DVec2,
    /// Period along x (m), when periodic.
    pub period_x: Option<f64>,
}

impl SolverParameters {
    /// Whether ghost particles copy the pressure of their wall particle (docs/physics.md), rather
    /// than carry the pressure of their own number density, as every boundary particle does
    /// under the Hamiltonian force (see `systems/pressure/equation_of_state.rs`).
    pub fn ghosts_copy_walls(&self) -> bool {
        self.pressure_gradient != PressureGradient::Hamiltonian
    }

    /// Mass of a particle per metre of depth, rho DL^2 (kg/m).
    pub fn particle_mass(&self) -> f64 {
        self.density * self.lattice.dl * self.lattice.dl
    }
}

/// Simulated time and the step being taken.
#[derive(Resource, Clone, Debug, Default, Serialize, Deserialize)]
pub struct SimClock {
    /// Time at the start of the current step (s).
    pub time: f64,
    /// Steps completed.
    pub step: u64,
    /// Step size chosen for the current step (s).
    pub dt: f64,
    /// The limit that set dt.
    pub limit: TimeStepLimit,
    /// The step must not go past this time (end of run, next output).
    pub stop_at: f64,
}

/// Which bound set the time step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TimeStepLimit {
    #[default]
    Acoustic,
    Advection,
    Viscous,
    BodyForce,
    Fixed,
    Deadline,
}

impl std::fmt::Display for TimeStepLimit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            TimeStepLimit::Acoustic => "acoustic CFL, C DL / c0",
            TimeStepLimit::Advection => "advection, C DL / u_max",
            TimeStepLimit::Viscous => "viscous, C_v rho DL^2 / eta_max",
            TimeStepLimit::BodyForce => "body force, C_f sqrt(DL / |g|)",
            TimeStepLimit::Fixed => "fixed by the scene",
            TimeStepLimit::Deadline => "next output or end time",
        })
    }
}

/// Messages for the user raised during a step (printed by the driver, once each).
#[derive(Resource, Default, Debug)]
pub struct Warnings(pub Vec<String>);

/// Set by a system that must stop the run (a write error, a blow-up); the driver stops
/// after the current step and reports the reason.
#[derive(Resource, Default, Debug)]
pub struct Halt(pub Option<String>);
