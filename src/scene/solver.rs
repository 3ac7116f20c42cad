//! The numerical settings of the WC-MPS solver.

use super::defaults;
pub use crate::systems::boundaries::contact_friction::ContactFriction;
pub use crate::systems::motion::collision::Collision;
pub use crate::systems::motion::corrector::PressureGradient;
pub use crate::systems::motion::settling::Settling;
pub use crate::systems::motion::{PressureSplitting, StressDivergence, ViscosityMean, ViscousTerm};
pub use crate::systems::pressure::{NumberDensity, WallModel};
pub use crate::systems::time::time_step::TimeStep;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Solver {
    /// Numerical speed of sound c0. Default: `Auto`.
    #[serde(default)]
    pub sound_speed: SoundSpeed,
    /// Acoustic Courant number C in dt <= C DL / c0 (eq. 13). Default: 0.25.
    #[serde(default = "defaults::courant")]
    pub courant: f64,
    /// Viscous number C_v in dt <= C_v rho DL^2 / eta_max. Default: 0.125.
    #[serde(default = "defaults::viscous_number")]
    pub viscous_number: f64,
    /// Body-force number C_f in dt <= C_f sqrt(DL / |a|_max). Default: 0.25.
    #[serde(default = "defaults::force_number")]
    pub force_number: f64,
    /// Time-step policy. Default: `Adaptive`.
    #[serde(default)]
    pub time_step: TimeStep,
    /// Free-surface threshold beta: n* < beta n0 marks the surface (eq. 14). Default: 0.97.
    #[serde(default = "defaults::beta")]
    pub free_surface_beta: f64,
    /// Exponent gamma of Tait's equation of state. Default: 7.
    #[serde(default = "defaults::tait_exponent")]
    pub tait_exponent: f64,
    /// Pressure-gradient form. Default: `Hamiltonian`.
    #[serde(default)]
    pub pressure_gradient: PressureGradient,
    /// Whether the predictor applies the previous step's pressure acceleration. Default:
    /// `Incremental`.
    #[serde(default)]
    pub pressure_splitting: PressureSplitting,
    /// How the number density that feeds the equation of state is obtained. Default:
    /// `Summation`.
    #[serde(default)]
    pub density: NumberDensity,
    /// Steps between re-sorting the particles by cell for memory locality. Default: 50.
    #[serde(default = "defaults::reorder_every")]
    pub reorder_every: u32,
    /// An initial settling phase with velocity damping, or none. Default: none.
    #[serde(default)]
    pub settling: Option<Settling>,
    /// Collision guard for particles closer than a fraction of DL, or none.
    /// Default: `Some(Collision(distance_ratio: 0.5, restitution: 0.2))`.
    #[serde(default = "defaults::collision")]
    pub collision: Option<Collision>,
    /// Time integration of the stress divergence in the predictor. Default: `Explicit`.
    #[serde(default)]
    pub viscous_term: ViscousTerm,
    /// Where wall and ghost particles take their pressure from, and whether they hold a
    /// stress of their own. Default: `Continuity`.
    #[serde(default)]
    pub walls: WallModel,
    /// The viscosity eta_ij a pair of particles sees in the viscous operator. Default: the
    /// rheology's, [`Rheology::viscosity_mean`].
    #[serde(default)]
    pub viscosity_mean: Option<ViscosityMean>,
    /// Which stress the viscous operator takes the divergence of. Default: `Laplacian`.
    #[serde(default)]
    pub stress_divergence: StressDivergence,
    /// Whether grains touching a no-slip wall slide on it with at least mu_s times their
    /// weight (`systems/boundaries/contact_friction.rs`). Default: `Weight`.
    #[serde(default)]
    pub contact_friction: ContactFriction,
}

impl Default for Solver {
    fn default() -> Self {
        ron::from_str("()").expect("every solver field has a default")
    }
}

/// How c0 is chosen. A flow at speed u compresses by about (u / c0)^2, so 10 U_max keeps it
/// near the weakly compressible bound of 1 %; an impact at speed u (grains striking a wall
/// or grains at rest) compresses by about u / c0, the water hammer, and needs c0 of about
/// 100 u for that bound, at ten times the steps (docs/physics.md, "Equation of state").
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum SoundSpeed {
    /// c0 = 10 U_max with U_max = sqrt(2 g h), h the height span of the material.
    #[default]
    Auto,
    /// c0 = 10 U_max for an expected maximum speed U_max (m/s).
    FromMaxSpeed(f64),
    /// c0 given directly (m/s).
    Fixed(f64),
}
