//! The numerical settings of the WC-MPS solver.

use super::defaults;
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
}

/// Which stress the viscous operator takes the divergence of
/// (`systems/motion/viscous_solve.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum StressDivergence {
    /// div(eta grad u), the MPS Laplacian of each velocity component weighted by the pair
    /// viscosity: div tau where eta is uniform or the flow is a simple shear, without the
    /// term (grad u)^T grad eta elsewhere.
    #[default]
    Laplacian,
    /// div(eta (grad u + grad u^T)), the whole of div tau (eq. 2, 18): each pair's velocity
    /// difference projected on the line between the two.
    Symmetric,
}

/// How the viscous operator pairs two particles' viscosities
/// (`systems/motion/viscous_solve.rs`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ViscosityMean {
    /// (eta_i + eta_j) / 2: keeps a pair coupled where one side has eta = 0 (a mu(I)
    /// material's free surface), but lets a stiff plug drag its sheared neighbours.
    Arithmetic,
    /// 2 eta_i eta_j / (eta_i + eta_j) (Shakibaeinia & Jin 2011): the soft side governs, as
    /// in layers in series, so a yield-stress fluid's plug ends where it yields.
    Harmonic,
}

impl ViscosityMean {
    /// eta_ij of a pair of viscosities.
    #[inline(always)]
    pub fn of(self, eta_i: f64, eta_j: f64) -> f64 {
        match self {
            ViscosityMean::Arithmetic => 0.5 * (eta_i + eta_j),
            // Zero where both are (max keeps 0 / 0 out).
            ViscosityMean::Harmonic => 2.0 * eta_i * eta_j / (eta_i + eta_j).max(f64::MIN_POSITIVE),
        }
    }
}

/// How wall and ghost particles take part in pressure and stress (physics.md, "Free surface
/// and walls").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WallModel {
    /// Boundary particles carry the pressure of their own density (the continuity density
    /// where the scene integrates it, as DualSPHysics' dynamic boundaries), and at a wall
    /// the viscous term uses the material particle's own viscosity.
    #[default]
    Continuity,
    /// Boundary particles carry the material's pressure extrapolated to them with its
    /// hydrostatic part (Adami, Hu & Adams 2012), and hold a stress: the rheology evaluates
    /// them at that pressure and their own strain rate, and wall pairs take the mean
    /// viscosity, as material pairs do (the thesis, section 2.2). The bed's friction is then
    /// mu times the load it carries, which a thin front whose own pressure is zero lacks.
    Extrapolated,
    /// As `Extrapolated`, but a boundary particle's strain rate is its material neighbours'
    /// Shepard mean instead of its own (`systems/stress/strain_rate.rs`): its viscosity is
    /// then the bed's at the material's shear, where the ghost rows' own strain rates, from
    /// a support mostly at rest, drive their viscosity up to the cap.
    ExtrapolatedShear,
}

impl WallModel {
    /// Whether boundary particles carry the material's extrapolated pressure and hold a
    /// stress.
    pub fn extrapolates(self) -> bool {
        self != WallModel::Continuity
    }
}

/// How the predictor integrates the stress divergence (physics.md, "Time step").
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum ViscousTerm {
    /// Forward Euler: stable only for dt <= C_v rho DL^2 / eta_max, which the time-step
    /// control enforces.
    #[default]
    Explicit,
    /// Backward Euler with eta lagged from the stress stage, solved by Jacobi-preconditioned
    /// conjugate gradients (`systems/motion/viscous_solve.rs`): no viscous time-step limit.
    Implicit {
        /// CG stops once the residual is below this fraction of the right-hand side
        /// (relative, both velocity components together), in (0, 1). Default: 1e-6.
        #[serde(default = "defaults::viscous_tolerance")]
        tolerance: f64,
        /// CG stops after this many iterations, converged or not (a warning says so once),
        /// at least 1. Default: 200.
        #[serde(default = "defaults::viscous_max_iterations")]
        max_iterations: u32,
    },
}

/// Inelastic collision of particles that approach closer than `distance_ratio` DL
/// (Lee et al. 2011), which keeps thin, fast, pressure-free sheets out of walls.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Collision {
    /// Collision distance over DL, in (0, 1).
    pub distance_ratio: f64,
    /// Coefficient of restitution e, in [0, 1].
    pub restitution: f64,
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

/// How the time step is chosen.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum TimeStep {
    /// The largest step allowed by the acoustic, viscous, body-force and advection limits.
    #[default]
    Adaptive,
    /// A fixed step (s); refused if it breaks a limit known before the run.
    Fixed(f64),
}

/// Form of the pressure gradient (eq. 8).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PressureGradient {
    /// The force derived from the potential energy of the number density (Hamiltonian MPS,
    /// Suzuki, Koshizuka & Oka 2007): (p_i / n_i^2 + p_j / n_j^2) w'(r_ij) e_ij, normalised to
    /// be exact for a linear field on the lattice. With every boundary particle carrying the
    /// pressure of its own n*, it conserves momentum and energy, walls included, so it feeds
    /// no spurious motion into a fluid at rest; the p_min form does (tests/hydrostatic.rs).
    #[default]
    Hamiltonian,
    /// (p_j - p_min,i): always repulsive, suppresses tensile clumping (Koshizuka & Oka 1996),
    /// but not conservative: a column at rest keeps gaining kinetic energy.
    MinimumPressure,
    /// (p_j - p_i), eq. 8 as printed: tensile-unstable (a column at rest blows up).
    Plain,
    /// (p_i + p_j): antisymmetric pair forces, so momentum is conserved.
    Symmetric,
}

/// How the time splitting shares the pressure term between predictor and corrector
/// (`systems/motion/corrector.rs`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum PressureSplitting {
    /// The predictor applies the previous step's pressure acceleration with gravity and the
    /// stress term, the corrector only its change (incremental pressure correction: Goda
    /// 1979; van Kan 1986). The stress term then sees a u* that the pressure already holds
    /// up, so it carries no weight.
    #[default]
    Incremental,
    /// The thesis's eq. 3-6: the predictor without pressure, the corrector with all of it.
    /// An implicit stress term then resists gravity's increment g dt against the walls and
    /// carries part of the weight: a layer at 19 deg had 6-8 % less pressure than its weight
    /// and crept at 100 times its viscosity cap's rate (docs/physics.md, "Continuum and time
    /// splitting").
    NonIncremental,
}

/// How the number density that feeds the equation of state is obtained. The free surface
/// (eq. 14) is always detected from the summation n*.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum NumberDensity {
    /// n*_i = sum_j w(|r*_ij|) at the predicted positions (eq. 11). Deficient wherever the
    /// support is cut by the free surface, so near-surface material must pack denser before
    /// it carries any pressure.
    #[default]
    Summation,
    /// The continuity equation Dn_i/Dt = -n_i (div u)_i, integrated from n0 on the initial
    /// lattice by every particle, walls included (enhanced WC-MPS, Jandaghian & Shakibaeinia
    /// 2020; delta-SPH, Antuono et al. 2010), with the divergence dual to the Hamiltonian
    /// pressure force and a density diffusion that leaves a hydrostatic field alone (see
    /// `systems/pressure/continuity.rs`).
    Continuity {
        /// delta of the diffusion term delta h c0 lap(n - n_hydrostatic), h = r_e / 2, in
        /// [0, 1]; 0 turns it off. Default: 0.1.
        #[serde(default = "defaults::diffusion")]
        diffusion: f64,
    },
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
