//! Scene files: what a simulation is made of, declared in RON.
//!
//! A scene is read with `#[serde(deny_unknown_fields)]` and externally tagged enums, so a
//! misspelt field or variant is an error listing the expected names. After parsing, the
//! scene is checked for physically impossible values before anything is allocated; every
//! error names the file, line, column and field (see [`SceneError`]).
//!
//! Coordinates are metres in the scene frame: x to the right (down the slope when the
//! gravity has a slope angle), y up (normal to the bed). Particles sit on the cell centres
//! of a square lattice of spacing DL anchored at the origin, at ((i + 1/2) DL, (j + 1/2) DL),
//! so that a wall drawn on a multiple of DL lies half a spacing from the first particles.

use crate::systems::stress::barker_gray2017_mu_i::well_posed_threshold;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A point or vector (x, y) in metres.
pub type Point = (f64, f64);

/// A whole scene. Fields with a default may be left out.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Short name; the default output folder is `out/<name>`.
    pub name: String,
    /// What the scene is for and where its set-up comes from. Default: empty.
    #[serde(default)]
    pub description: String,
    /// The region particles may occupy; what becomes of a material particle that leaves it
    /// is the domain's `leave`.
    pub domain: Domain,
    /// The flowing material.
    pub material: Material,
    /// Initial particle spacing DL (m).
    pub particle_spacing: f64,
    /// Support radius over spacing, r_e / DL. Default: 4.0 (physics.md).
    #[serde(default = "defaults::support_ratio")]
    pub support_ratio: f64,
    /// Regions filled with material particles on the lattice.
    pub blocks: Vec<Block>,
    /// Fixed solid walls. Default: none.
    #[serde(default)]
    pub walls: Vec<Wall>,
    /// Walls that are removed or lifted during the run. Default: none.
    #[serde(default)]
    pub gates: Vec<Gate>,
    /// Gravity and slope. Default: 9.81 m/s^2 straight down, no slope.
    #[serde(default)]
    pub gravity: Gravity,
    /// Whether the domain is periodic along x (its x extent is the period). Default: false.
    #[serde(default)]
    pub periodic_x: bool,
    /// An open end: material particles past this x (m) leave the simulation, as grains off
    /// the end of a chute. Default: none (a particle leaving the domain is then what the
    /// domain's `leave` says).
    #[serde(default)]
    pub outlet: Option<f64>,
    /// Numerical settings. Default: see [`Solver`].
    #[serde(default)]
    pub solver: Solver,
    /// Simulated time at which the run ends (s).
    pub end_time: f64,
    /// Simulated time between recorded frames (s). Default: 0.01.
    #[serde(default = "defaults::output_interval")]
    pub output_interval: f64,
    /// Measurements written as CSV and PNG into the output folder. Default: none.
    #[serde(default)]
    pub probes: Vec<Probe>,
    /// What the results are compared with, for `talus study` (src/reference.rs). Default:
    /// none.
    #[serde(default)]
    pub reference: Option<Reference>,
}

/// A scene's reference solution or data, and the error measure against it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Reference {
    /// Bagnold's steady uniform layer (thesis eq. 21-23) at the `DepthProfile` probe named
    /// `probe`. Errors: the relative L2 error of u over the lower 80 % of the depth (the
    /// primary measure), and the largest relative errors of p and tau and the largest
    /// |mu - tan theta| below the top two particle layers.
    Bagnold { probe: String },
    /// Measured surge-front points: a CSV file `data` (relative to the scene file) of lines
    /// `T,Z`, with Z = (x_front - origin) / L and T = t sqrt(2 g / L) for a column of width L =
    /// `column_width` (m) whose back is at x = `origin` (m; default 0), as Martin & Moyce
    /// (1952) give them; points with Z at or above `until_z` (the far wall) are left out.
    /// Errors: the largest relative front error over the points (primary) and their mean.
    SurgeFront {
        data: String,
        column_width: f64,
        #[serde(default)]
        origin: f64,
        until_z: f64,
    },
}

/// A measurement taken during a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Probe {
    /// Profiles along the bed normal at a station: velocity, U_d = |u| / sqrt(g H), pressure,
    /// shear stress, mu and I. Material particles with |x - station| <= half_width (minimum
    /// image along a periodic x) are binned by height above the bed in bins one DL high,
    /// and each bin's mean is taken over all samples from `start` to `end`. The flow depth
    /// H is measured from the particles, as the volume they fill over the strip's width
    /// (particles times DL^2 over 2 half_width).
    DepthProfile {
        /// File stem of the probe's outputs, `<name>.csv` and `<name>.png`.
        name: String,
        /// x of the strip's centre (m).
        station: f64,
        /// Half-width of the strip along x (m).
        half_width: f64,
        /// y of the bed (m). Default: 0.
        #[serde(default)]
        bed: f64,
        /// First sample time (s).
        start: f64,
        /// Last sample time (s); equal to `start` for a single snapshot.
        end: f64,
        /// Time between samples (s): a sample is taken at the first step at or after each
        /// sample time. Default: 0.01.
        #[serde(default = "defaults::output_interval")]
        every: f64,
    },
    /// Snapshots along y at a station x, at given times: speed |u|, pressure p, shear stress
    /// tau_xy and |tau| = eta |eps| (eq. 19), mu and I, each the mean over the material
    /// particles with |x - station| <= half_width in bins one DL high from the domain's
    /// bottom. Written as `<name>.csv` and `<name>.png`, one curve per time.
    VerticalSection {
        /// File stem of the probe's outputs.
        name: String,
        /// x of the section (m).
        x: f64,
        /// Half-width of the strip along x (m), at least DL / 2.
        half_width: f64,
        /// Snapshot times (s), ascending, in [0, end_time]; each is taken at the first step
        /// at or after it (t = 0: the initial state).
        times: Vec<f64>,
    },
    /// Free-surface height h(x) at given times: in bins two DL wide across the domain, the
    /// highest free-surface material particle (FreeSurface column, eq. 14) plus DL / 2 (the
    /// surface lies half a spacing above the top row's centres). Written as `<name>.csv` and
    /// `<name>.png`.
    SurfaceProfile {
        /// File stem of the probe's outputs.
        name: String,
        /// Snapshot times (s), as for `VerticalSection`.
        times: Vec<f64>,
    },
    /// The load on the plate at given times, as a force plate reads it, over windows
    /// `width` wide tiled across the domain from its left edge: the mean pressure of the
    /// material particles in the first row above the bed (0 <= y - bed < DL), and of the
    /// plate's wall particles (-DL <= y - bed < 0), 0 where nothing lies on a window; the
    /// shear stress the material exerts on the plate along x (in a scene with a rheology),
    /// and its ratio to the plate's pressure, the bed's apparent friction.
    /// Written as `<name>.csv` and `<name>.png`.
    BottomPressure {
        /// File stem of the probe's outputs.
        name: String,
        /// Snapshot times (s), as for `VerticalSection`.
        times: Vec<f64>,
        /// Width of a sensor window (m), at least DL.
        width: f64,
        /// y of the plate (m). Default: 0.
        #[serde(default)]
        bed: f64,
    },
    /// Time series every `every` s and at the end of the run: the material's front on each
    /// side of `origin` (its extreme particle plus DL / 2), its maximum height above `bed`,
    /// kinetic energy and potential energy (J per metre of depth, particle mass rho DL^2).
    /// After the run: the final deposit's surface (as `SurfaceProfile`), the runout
    /// (L_inf - L_0) / L_0 on each side (L_0 the front at t = 0), the final height, and the
    /// time the flow stops: the first sample after the kinetic energy's peak from which on
    /// it stays below `stop_fraction` of the peak. Written as `<name>.csv`, `<name>.png`,
    /// `<name>_deposit.csv` and `<name>_deposit.png`.
    Runout {
        /// File stem of the probe's outputs.
        name: String,
        /// Time between samples (s). Default: 0.01.
        #[serde(default = "defaults::output_interval")]
        every: f64,
        /// x from which the fronts are measured (m): the column's centre, or its back wall.
        /// Default: 0.
        #[serde(default)]
        origin: f64,
        /// y of the plate (m), from which heights are measured. Default: 0.
        #[serde(default)]
        bed: f64,
        /// Fraction of the peak kinetic energy below which the flow counts as stopped, in
        /// (0, 1). Default: 0.01.
        #[serde(default = "defaults::stop_fraction")]
        stop_fraction: f64,
        /// Depth (m) of the final deposit at its measured fronts: the summary also gives the
        /// fronts where the deposit is at least this deep (the outer edges of the outermost
        /// surface bins, 2 DL wide, that deep), a runout that converges with the particle
        /// spacing where the extreme particle's does not. Two grain diameters is a natural
        /// choice. Default: none.
        #[serde(default)]
        front_depth: Option<f64>,
    },
    /// A wall pressure gauge, a point or a segment: at t = 0 and at the first step at or after
    /// each multiple of `every`, the Shepard-normalised kernel mean of the material particles'
    /// pressures, p(x) = sum_j w(|x - r_j|) p_j / sum_j w(|x - r_j|) (w with the scene's r_e;
    /// 0 where no material particle lies within r_e), averaged over the sensor's points: the
    /// point of a point gauge, else the midpoints of ceil(length / (DL / 2)) equal
    /// sub-segments (TrixiParticles.jl's dam-break sensors). Written as `<name>.csv` and
    /// `<name>.png`; the report gives the peak.
    PressureSensor {
        /// File stem of the probe's outputs.
        name: String,
        /// One end of the sensor segment (m), inside the domain.
        from: Point,
        /// The other end (m), inside the domain; equal to `from` for a point gauge.
        to: Point,
        /// Time between readings (s). Default: 0.01.
        #[serde(default = "defaults::output_interval")]
        every: f64,
    },
    /// Images of the particles coloured by a field at given times, drawn after the run from
    /// the recording, which gets a frame at each of the times (the adaptive step lands on
    /// them): one PNG per time and field, `<name>_<field>_<k>.png` (k the time's index), with
    /// the field, its unit and the time above, a colour bar (a legend of the regimes and their
    /// thresholds for `Regime`) and the walls in grey. The thesis's velocity fields (figure
    /// 17) are these at 0.6 .. 3.5 tau_c.
    Fields {
        /// File stem prefix of the probe's images.
        name: String,
        /// Times (s), as for `VerticalSection`; each image shows the first frame at or after
        /// its time.
        times: Vec<f64>,
        /// The fields drawn, one image each per time; at least one, each once.
        fields: Vec<ParticleField>,
        /// The region drawn, `Some((lower_left, upper_right))` (m). Default: `None`, the box
        /// around every recorded particle, walls included.
        #[serde(default)]
        view: Option<(Point, Point)>,
    },
}

/// A field that a `Fields` probe draws over the particles.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ParticleField {
    /// Speed |u| (m/s).
    Speed,
    /// Pressure p (Pa).
    Pressure,
    /// Flow regime from the friction factor mu = |tau| / p (physics.md, "mu(I) rheology"):
    /// quasi-static, dense or gaseous; mu(I) scenes only.
    Regime,
}

impl ParticleField {
    /// The recorded point field it draws (`src/recording.rs`).
    pub fn point_field(self) -> &'static str {
        match self {
            ParticleField::Speed => "speed",
            ParticleField::Pressure => "pressure",
            ParticleField::Regime => "regime",
        }
    }
}

impl Probe {
    /// The probe's name, the stem of its output files.
    pub fn name(&self) -> &str {
        match self {
            Probe::DepthProfile { name, .. }
            | Probe::VerticalSection { name, .. }
            | Probe::SurfaceProfile { name, .. }
            | Probe::BottomPressure { name, .. }
            | Probe::Runout { name, .. }
            | Probe::PressureSensor { name, .. }
            | Probe::Fields { name, .. } => name,
        }
    }
}

/// The fields of a `Probe::DepthProfile`, as one value.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DepthProfileSpec {
    pub name: String,
    pub station: f64,
    pub half_width: f64,
    pub bed: f64,
    pub start: f64,
    pub end: f64,
    pub every: f64,
}

impl DepthProfileSpec {
    /// The fields of a depth-profile probe; `None` for another probe.
    pub fn new(probe: &Probe) -> Option<Self> {
        let Probe::DepthProfile {
            name,
            station,
            half_width,
            bed,
            start,
            end,
            every,
        } = probe.clone()
        else {
            return None;
        };
        Some(Self {
            name,
            station,
            half_width,
            bed,
            start,
            end,
            every,
        })
    }
}

/// An axis-aligned rectangle of the scene frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Domain {
    /// Lower-left corner (m).
    pub min: Point,
    /// Upper-right corner (m).
    pub max: Point,
    /// What a material particle that leaves the domain through a side with no wall does.
    /// Default: `Remove`.
    #[serde(default)]
    pub leave: Leave,
}

/// What becomes of a material particle that leaves the domain's box (widened by DL / 2)
/// through a side with no wall there: an open top, or beyond a wall's end
/// (`systems/boundaries/departures.rs`). With `periodic_x` the box's x sides wrap, so only
/// its bottom and top can be left. Wall and ghost particles are not material and never
/// leave. A particle outside the box on a wall's solid side has crossed that wall: the
/// blow-up guard stops the run either way.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum Leave {
    /// It is removed from the simulation and counted (the run's `lost_particles`), as peer
    /// codes drop such particles; the first one raises a warning.
    #[default]
    Remove,
    /// The blow-up guard stops the run (exit 3), as for a numerical failure.
    Stop,
}

/// The flowing material: its bulk density and its rheology (the stress slot).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Bulk density rho (kg/m^3): of the granular medium, not of a grain.
    pub density: f64,
    /// The constitutive law that gives the deviatoric stress.
    pub rheology: Rheology,
}

/// The rheology scheduled in the stress slot.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Rheology {
    /// No deviatoric stress: neither strain-rate nor stress systems are scheduled.
    Inviscid,
    /// Constant dynamic viscosity (Pa s), e.g. 1.0e-3 for water.
    Newtonian { viscosity: f64 },
    /// The mu(I) rheology of Jop, Forterre & Pouliquen (2006) with the reference's viscosity
    /// cap (physics.md, "mu(I) rheology"; eq. 15-20). Every constant defaults to the glass
    /// beads of Jop et al. 2006, so `MuI()` is those beads; give a field to override it.
    MuI {
        /// Static (minimum, I -> 0) friction coefficient mu_s. Default: tan 20.9 deg = 0.38186.
        #[serde(default = "defaults::mu_s")]
        mu_s: f64,
        /// Limiting (maximum, I -> infinity) friction coefficient mu_2. Default: tan 32.76 deg
        /// = 0.64347.
        #[serde(default = "defaults::mu_2")]
        mu_2: f64,
        /// Inertial number I0 at which mu is halfway between mu_s and mu_2. Default: 0.279.
        #[serde(default = "defaults::i0")]
        i0: f64,
        /// Grain diameter d (m). Default: 0.002.
        #[serde(default = "defaults::grain_diameter")]
        grain_diameter: f64,
        /// Solid volume fraction phi: the grain density is rho / phi. Default: 0.6.
        #[serde(default = "defaults::solid_fraction")]
        solid_fraction: f64,
        /// Viscosity cap eta_t (Pa s) of eq. 20, and eta_max of the other regularisations.
        /// Default: 500.
        #[serde(default = "defaults::viscosity_cap")]
        viscosity_cap: f64,
        /// How the viscosity mu p / |eps|, which diverges as |eps| -> 0, is bounded (and,
        /// for `BarkerGray2017`, which friction curve holds at small I). Default: `Reference`.
        #[serde(default)]
        regularisation: MuIRegularisation,
    },
    /// Bingham plastic with the regularisation of Papanastasiou (1987):
    /// eta = eta_p + tau_y (1 - exp(-m |eps|)) / |eps|, eta_p + tau_y m at rest
    /// (`systems/stress/papanastasiou1987_bingham.rs`). Every field must be given.
    Bingham {
        /// Plastic viscosity eta_p (Pa s), >= 0.
        plastic_viscosity: f64,
        /// Yield stress tau_y (Pa), >= 0.
        yield_stress: f64,
        /// Papanastasiou's exponent m (s), > 0: the regularised law departs from Bingham's
        /// where |eps| is below a few 1 / m.
        regularisation: f64,
    },
    /// Herschel-Bulkley (1926) fluid with the same Papanastasiou regularisation, capped:
    /// eta = min(K |eps|^(n-1) + tau_y (1 - exp(-m |eps|)) / |eps|, eta_max)
    /// (`systems/stress/herschel_bulkley1926_papanastasiou.rs`). Every field must be given.
    HerschelBulkley {
        /// Consistency K (Pa s^n), > 0.
        consistency: f64,
        /// Flow index n, > 0 (n < 1 shear-thinning, n = 1 Bingham).
        flow_index: f64,
        /// Yield stress tau_y (Pa), >= 0.
        yield_stress: f64,
        /// Papanastasiou's exponent m (s), > 0.
        regularisation: f64,
        /// eta_max (Pa s), > 0: bounds the power law's divergence at rest when n < 1.
        viscosity_cap: f64,
    },
}

/// How a mu(I) material's viscosity mu p / |eps| is kept finite where |eps| -> 0, all with
/// the `viscosity_cap` of the rheology.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MuIRegularisation {
    /// The reference's eq. 20: eta = eta_t where mu_s p / |eps| > eta_t, mu(I) p / |eps|
    /// otherwise (`systems/stress/jop2006_mu_i.rs`).
    #[default]
    Reference,
    /// The maximum-viscosity regularisation of Chambon et al. (2011):
    /// eta = min(mu(I) p / |eps|, eta_max), continuous where eq. 20 jumps
    /// (`systems/stress/chambon2011_mu_i.rs`).
    Chambon2011,
    /// The partially regularised mu(I) of Barker & Gray (2017, JFM 828): below the inertial
    /// number I_N where Jop's curve turns ill-posed, mu(I) = sqrt(alpha / ln(A / I)), A set
    /// for continuity at I_N; eta = min(mu(I) p / |eps|, eta_max)
    /// (`systems/stress/barker_gray2017_mu_i.rs`).
    BarkerGray2017 {
        /// alpha of the low-I curve, in (0, 2) (the curve is well-posed only for alpha < 2).
        /// Default: 1.9 (Barker & Gray 2017).
        #[serde(default = "defaults::barker_gray_alpha")]
        alpha: f64,
    },
}

impl Rheology {
    /// The pair viscosity the rheology is measured with: harmonic for the yield-stress
    /// fluids, arithmetic otherwise (why, with the measurements:
    /// `systems/motion/viscous_solve.rs`).
    pub fn viscosity_mean(&self) -> ViscosityMean {
        match self {
            Rheology::Bingham { .. } | Rheology::HerschelBulkley { .. } => ViscosityMean::Harmonic,
            _ => ViscosityMean::Arithmetic,
        }
    }

    /// The mu(I) rheology of glass beads (Jop et al. 2006), every constant at its default.
    pub fn glass_beads() -> Rheology {
        ron::from_str("MuI()").expect("every mu(I) field has a default")
    }
}

/// A region filled with material particles at the lattice points inside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Block {
    /// Axis-aligned rectangle from `min` to `max` (m).
    Rectangle { min: Point, max: Point },
    /// Simple polygon given by its vertices in order (m).
    Polygon { points: Vec<Point> },
}

/// Which side of a polyline, walking from its first point to its last, is solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    Left,
    Right,
}

/// Wall geometry. Wall particles are placed on the lattice row next to the line on its
/// solid side, and ceil(r_e / DL) ghost layers behind them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Wall {
    /// A chain of segments through `points`, solid on `solid_side`.
    Polyline {
        points: Vec<Point>,
        solid_side: Side,
        /// Default: `NoSlip`.
        #[serde(default)]
        slip: Slip,
    },
    /// A box whose inside holds the material; solid outside. `open_top` leaves the top out.
    Tank {
        min: Point,
        max: Point,
        #[serde(default)]
        open_top: bool,
        /// Default: `NoSlip`.
        #[serde(default)]
        slip: Slip,
    },
}

/// How a wall holds the material along it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub enum Slip {
    /// The material sticks: the stress terms see the wall's velocity extrapolated through the
    /// wall line (a rough bed, a rough plate).
    #[default]
    NoSlip,
    /// The material slides freely along the wall (a smooth side wall): the wall and ghost
    /// particles take part in the density, the pressure and the collisions, but the strain
    /// rate and the stress divergence see them moving with each material particle, so the
    /// wall exerts no shear stress.
    FreeSlip,
    /// Coulomb friction with coefficient `friction` (mu_w >= 0): the material sticks while the
    /// no-slip traction stays within mu_w times the wall's normal force, and slides with
    /// mu_w times it beyond (`systems/boundaries/wall_friction.rs`). 0 is `FreeSlip`; a
    /// coefficient at or above the material's own friction sticks as `NoSlip`.
    Coulomb { friction: f64 },
}

impl Slip {
    /// The wall's friction coefficient mu_w: infinite for `NoSlip`, 0 for `FreeSlip`.
    pub fn friction(self) -> f64 {
        match self {
            Slip::NoSlip => f64::INFINITY,
            Slip::FreeSlip => 0.0,
            Slip::Coulomb { friction } => friction,
        }
    }
}

/// A wall that releases the material.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gate {
    /// The gate's geometry.
    pub wall: Wall,
    /// How it opens.
    pub release: Release,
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

/// Gravity in the scene frame: magnitude g along -y, or, with a slope angle theta, the
/// frame is the bed's frame and g = |g| (sin theta, -cos theta).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Gravity {
    /// |g| (m/s^2). Default: 9.81.
    #[serde(default = "defaults::gravity")]
    pub magnitude: f64,
    /// Bed inclination theta (degrees); x runs down the slope. Default: 0.
    #[serde(default)]
    pub slope_deg: f64,
}

impl Default for Gravity {
    fn default() -> Self {
        Self {
            magnitude: defaults::gravity(),
            slope_deg: 0.0,
        }
    }
}

impl Gravity {
    /// The gravity vector in the scene frame (m/s^2).
    pub fn vector(&self) -> glam::DVec2 {
        let theta = self.slope_deg.to_radians();
        self.magnitude * glam::DVec2::new(theta.sin(), -theta.cos())
    }
}

/// Numerical settings of the WC-MPS solver.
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

mod defaults {
    // Glass beads of Jop, Forterre & Pouliquen (2006), used for every case of the thesis.
    pub fn mu_s() -> f64 {
        20.9_f64.to_radians().tan()
    }
    pub fn mu_2() -> f64 {
        32.76_f64.to_radians().tan()
    }
    pub fn i0() -> f64 {
        0.279
    }
    pub fn grain_diameter() -> f64 {
        0.002
    }
    pub fn solid_fraction() -> f64 {
        0.6
    }
    pub fn viscosity_cap() -> f64 {
        500.0
    }
    pub fn barker_gray_alpha() -> f64 {
        1.9
    }
    pub fn support_ratio() -> f64 {
        4.0
    }
    pub fn output_interval() -> f64 {
        0.01
    }
    pub fn stop_fraction() -> f64 {
        0.01
    }
    pub fn gravity() -> f64 {
        9.81
    }
    pub fn courant() -> f64 {
        0.25
    }
    pub fn viscous_number() -> f64 {
        0.125
    }
    pub fn force_number() -> f64 {
        0.25
    }
    pub fn beta() -> f64 {
        0.97
    }
    pub fn tait_exponent() -> f64 {
        7.0
    }
    pub fn diffusion() -> f64 {
        0.1
    }
    pub fn reorder_every() -> u32 {
        50
    }
    pub fn viscous_tolerance() -> f64 {
        1e-6
    }
    pub fn viscous_max_iterations() -> u32 {
        200
    }
    pub fn collision() -> Option<super::Collision> {
        Some(super::Collision {
            distance_ratio: 0.5,
            restitution: 0.2,
        })
    }
}

/// For a bare `--set` word in RON's `Variant(value)` form: the JSON that spells it, which
/// `--set` reads (`{"Fixed":20.0}` for `Fixed(20.0)`); empty for any other word.
fn variant_hint(value: &str) -> String {
    let Some((name, inner)) = value.strip_suffix(')').and_then(|v| v.split_once('(')) else {
        return String::new();
    };
    let name = name.trim();
    if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
        return String::new();
    }
    match serde_json::from_str::<serde_json::Value>(inner) {
        Ok(inner) => format!(
            " (VALUE is JSON: write {}, not {value})",
            serde_json::json!({ name: inner })
        ),
        Err(_) => format!(
            " (VALUE is JSON, not RON: a struct is {{\"field\": value, ..}}, a variant holding values {{\"{name}\": ..}})"
        ),
    }
}

/// The node at dotted `path` in a scene's JSON tree (see [`Scene::with_overrides`]).
fn field_at<'a>(tree: &'a mut serde_json::Value, path: &str) -> Result<&'a mut serde_json::Value, String> {
    use serde_json::Value;
    let mut node = tree;
    for key in path.split('.') {
        // An enum holding a struct variant is {"Variant": {...}}: look inside for a field.
        let variant = matches!(&*node, Value::Object(map) if !map.contains_key(key)
            && map.len() == 1
            && map.keys().all(|k| k.starts_with(|c: char| c.is_ascii_uppercase())));
        if variant && let Value::Object(map) = node {
            node = map.values_mut().next().expect("one entry");
        }
        node = match node {
            Value::Object(map) => {
                let names = map.keys().cloned().collect::<Vec<_>>().join(", ");
                map.get_mut(key)
                    .ok_or_else(|| format!("no field `{key}` here; the fields are {names}"))?
            }
            Value::Array(items) => {
                let count = items.len();
                key.parse::<usize>()
                    .ok()
                    .and_then(|k| items.get_mut(k))
                    .ok_or_else(|| format!("`{key}` is not an index below {count}"))?
            }
            _ => return Err(format!("`{key}`: the value before it has no fields")),
        };
    }
    Ok(node)
}

/// The most samples a probe may take over a run (its `every` against `end_time`).
const MAX_PROBE_SAMPLES: f64 = 1e6;

/// The most frames a run may record (`end_time / output_interval`): a million frames of even
/// a small scene fill a disk, and the adaptive step lands on each frame, so a tiny interval
/// is also a tiny step (at 1e-300 s, a run that never left t = 0).
const MAX_FRAMES: f64 = 1e6;

/// The most time steps a scene may imply (`end_time` over the largest step it can take, see
/// [`Scene::largest_time_step`]): 1e9 steps are days at a millisecond a step, and a step
/// far below the clock's resolution never advances it.
const MAX_STEPS: f64 = 1e9;

/// The most particles a scene may ask for: what fits in memory at a generous 1 kB each.
fn particle_budget() -> usize {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|info| {
            info.lines()
                .find(|l| l.starts_with("MemAvailable:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<usize>().ok())
        })
        .map(|kib| kib * 1024)
        .unwrap_or(16 << 30);
    available / 1024
}

impl Scene {
    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::unreadable(path, &e))?;
        Self::parse(path, &text)
    }

    /// An error in a field of the scene text, located in the text.
    pub fn field_error(file: &Path, text: &str, field: &str, message: String) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            source: text.to_string(),
            span: locate_field(text, field),
            field: Some(field.to_string()),
            message,
        }
    }

    /// Parses and checks scene text; `file` names it in errors.
    pub fn parse(file: &Path, text: &str) -> Result<Scene, SceneError> {
        let scene: Scene = ron::from_str(text).map_err(|e| {
            let start = offset_of(text, e.span.start.line, e.span.start.col);
            let end = offset_of(text, e.span.end.line, e.span.end.col).max(start + 1);
            SceneError {
                file: file.to_path_buf(),
                source: text.to_string(),
                span: Some((start, end - start)),
                field: None,
                message: e.code.to_string(),
            }
        })?;
        scene
            .validate()
            .map_err(|(field, message)| Self::field_error(file, text, &field, message))?;
        Ok(scene)
    }

    /// The scene with `overrides` applied, each `PATH=VALUE` (the `--set` of the command line),
    /// and checked again. PATH is a dotted path of field names (`solver.courant`), array
    /// indices (`blocks.0.max`) and, optionally, enum variant names: a field of the variant an
    /// enum holds is found without naming it (`material.rheology.mu_s`). VALUE is JSON (a
    /// number, `true`, `[0.1, 0.2]` for a pair, `null` for none, which RON's `None` also
    /// spells) or else a bare word, read as a string (a unit variant such as `Summation`, a
    /// name). An error names the override.
    pub fn with_overrides(&self, overrides: &[String]) -> Result<Scene, String> {
        if overrides.is_empty() {
            return Ok(self.clone());
        }
        let mut tree = serde_json::to_value(self).map_err(|e| format!("cannot edit the scene: {e}"))?;
        // What to suggest if a bare word in RON's `Variant(value)` form is refused.
        let mut hint = String::new();
        for set in overrides {
            let Some((path, value)) = set.split_once('=') else {
                return Err(format!(
                    "--set {set}: expected PATH=VALUE, e.g. solver.courant=0.1"
                ));
            };
            let (path, value) = (path.trim(), value.trim());
            // A scene file writes an absent option `None`; no variant of the scene has that name.
            let value = match value {
                "None" => serde_json::Value::Null,
                _ => serde_json::from_str(value).unwrap_or_else(|_| {
                    if hint.is_empty() {
                        hint = variant_hint(value);
                    }
                    serde_json::Value::String(value.into())
                }),
            };
            *field_at(&mut tree, path).map_err(|e| format!("--set {set}: {e}"))? = value;
        }
        let scene: Scene =
            serde_json::from_value(tree).map_err(|e| format!("--set {}: {e}{hint}", overrides.join(" ")))?;
        scene
            .validate()
            .map_err(|(field, message)| format!("--set {}: {field} {message}", overrides.join(" ")))?;
        Ok(scene)
    }

    /// The reference's fields checked that need no file: a named probe that exists, lengths
    /// that are positive.
    fn validate_reference(&self) -> Result<(), (String, String)> {
        match &self.reference {
            None => Ok(()),
            Some(Reference::Bagnold { probe }) => {
                let names: Vec<String> = self
                    .probes
                    .iter()
                    .filter_map(DepthProfileSpec::new)
                    .map(|d| d.name)
                    .collect();
                if names.contains(probe) {
                    Ok(())
                } else {
                    Err((
                        "reference.probe".into(),
                        format!(
                            "names no depth-profile probe of the scene: got {probe:?}, they are {names:?}"
                        ),
                    ))
                }
            }
            Some(Reference::SurgeFront {
                column_width,
                origin,
                until_z,
                ..
            }) => {
                if !(column_width.is_finite()
                    && *column_width > 0.0
                    && origin.is_finite()
                    && until_z.is_finite()
                    && *until_z > 0.0)
                {
                    Err((
                        "reference".into(),
                        "column_width and until_z must be > 0 and origin finite".into(),
                    ))
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The scene with every default written out, as RON.
    pub fn to_ron(&self) -> String {
        ron::ser::to_string_pretty(self, ron::ser::PrettyConfig::default())
            .expect("a scene always serialises")
    }

    /// Support radius r_e (m).
    pub fn support_radius(&self) -> f64 {
        self.support_ratio * self.particle_spacing
    }

    /// Number of ghost layers behind a wall: ceil(r_e / DL).
    pub fn ghost_layers(&self) -> usize {
        self.support_ratio.ceil() as usize
    }

    /// Lowest and highest y of the material blocks (m).
    pub fn material_height_span(&self) -> (f64, f64) {
        let mut span = (f64::INFINITY, f64::NEG_INFINITY);
        for block in &self.blocks {
            for &(_, y) in block.vertices().iter() {
                span = (span.0.min(y), span.1.max(y));
            }
        }
        span
    }

    /// Warnings for legal but suspect values, each naming its field: a material fewer than 5
    /// spacings deep, and a speed of sound `sound_speed` (m/s, as resolved) under 10 times the
    /// free-fall speed sqrt(2 |g| H) over the material's height H, which the weakly
    /// compressible density bound of 1 % needs (physics.md).
    pub fn suspect_values(&self, sound_speed: f64) -> Vec<String> {
        let mut warnings = Vec::new();
        let (lo, hi) = self.material_height_span();
        let depth = hi - lo;
        if depth.is_finite() && depth < 5.0 * self.particle_spacing {
            warnings.push(format!(
                "WARNING: blocks: the material is {:.1} particle spacings deep (H / DL below 5): profiles across it are poorly resolved",
                depth / self.particle_spacing
            ));
        }
        let free_fall = (2.0 * self.gravity.vector().length() * depth.max(0.0)).sqrt();
        if sound_speed < 10.0 * free_fall * (1.0 - 1e-9) {
            warnings.push(format!(
                "WARNING: solver.sound_speed: c0 = {sound_speed:.3} m/s is under 10 U_max = {:.3} m/s (U_max = sqrt(2 g H) over the material's height H = {depth:.4} m): the density error may pass the weakly compressible 1 % bound",
                10.0 * free_fall
            ));
        }
        warnings
    }

    /// The largest time step (s) a run of the scene takes, and the limit that sets it: the
    /// fixed step, or else the smallest of the limits that hold with the material at rest
    /// (the acoustic C DL / c0 and the body force's; `stable_time_step` with no speed and no
    /// viscosity, the step the run's first step takes without a stress). The advection and
    /// viscous limits only shorten it, so `end_time` over it is the fewest steps the run can
    /// take.
    pub fn largest_time_step(&self) -> (f64, crate::parameters::TimeStepLimit) {
        match self.solver.time_step {
            TimeStep::Fixed(dt) => (dt, crate::parameters::TimeStepLimit::Fixed),
            TimeStep::Adaptive => crate::systems::time::time_step::stable_time_step(
                &crate::parameters::SolverParameters::from_scene(self),
                0.0,
                0.0,
            ),
        }
    }

    /// How many steps of `dt` (s) the run takes: `talus check`'s estimate, from the step it
    /// measures, and the bound on a scene's steps, from [`Scene::largest_time_step`].
    pub fn steps_at(&self, dt: f64) -> f64 {
        self.end_time / dt
    }

    /// Whether a run to `end_time` can finish: at most `MAX_FRAMES` frames and `MAX_STEPS`
    /// steps at the largest step the scene can take. Checked by the scene's validation, and
    /// again for a run that `--until` takes to another end. The offending field and why.
    pub fn check_run_length(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, message: String| Err((field.to_string(), message));
        let frames = self.end_time / self.output_interval;
        if frames > MAX_FRAMES {
            return fail(
                "output_interval",
                format!(
                    "must leave at most {MAX_FRAMES:e} frames over end_time = {} s, got {:e} ({frames:.0e} frames)",
                    self.end_time, self.output_interval
                ),
            );
        }
        let (dt, limit) = self.largest_time_step();
        let steps = self.steps_at(dt);
        if steps.is_nan() || steps > MAX_STEPS {
            return match limit {
                crate::parameters::TimeStepLimit::Fixed => fail(
                    "solver.time_step",
                    format!(
                        "the run takes {steps:.3e} steps of dt = {dt:.3e} s over end_time = {} s, more than the {MAX_STEPS:e} a run may take",
                        self.end_time
                    ),
                ),
                _ => fail(
                    "end_time",
                    format!(
                        "the run takes at least {steps:.3e} steps of at most dt = {dt:.3e} s (the {limit} limit) over end_time = {} s, more than the {MAX_STEPS:e} a run may take",
                        self.end_time
                    ),
                ),
            };
        }
        Ok(())
    }

    /// Checks physical and numerical ranges. Returns the offending field's path and why.
    fn validate(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, message: String| Err((field.to_string(), message));
        let finite_positive = |v: f64| v.is_finite() && v > 0.0;
        let dl = self.particle_spacing;
        if !finite_positive(dl) {
            return fail("particle_spacing", format!("must be > 0 m, got {dl}"));
        }
        if !(self.support_ratio.is_finite() && self.support_ratio >= 2.0 && self.support_ratio <= 8.0) {
            return fail(
                "support_ratio",
                format!("r_e / DL must lie in [2, 8], got {}", self.support_ratio),
            );
        }
        if !finite_positive(self.material.density) {
            return fail(
                "material.density",
                format!("must be > 0 kg/m^3, got {}", self.material.density),
            );
        }
        match self.material.rheology {
            Rheology::Inviscid => {}
            Rheology::Newtonian { viscosity } => {
                if !(viscosity.is_finite() && viscosity >= 0.0) {
                    return fail(
                        "material.rheology.viscosity",
                        format!("must be >= 0 Pa s, got {viscosity}"),
                    );
                }
            }
            Rheology::MuI {
                mu_s,
                mu_2,
                i0,
                grain_diameter,
                solid_fraction,
                viscosity_cap,
                ref regularisation,
            } => {
                if !(mu_s.is_finite() && mu_s > 0.0) {
                    return fail("material.rheology.mu_s", format!("must be > 0, got {mu_s}"));
                }
                if !(mu_2.is_finite() && mu_2 > mu_s) {
                    return fail(
                        "material.rheology.mu_2",
                        format!("must exceed mu_s = {mu_s}, got {mu_2}"),
                    );
                }
                let positive = [
                    ("i0", i0, ""),
                    ("grain_diameter", grain_diameter, " m"),
                    ("viscosity_cap", viscosity_cap, " Pa s"),
                ];
                for (name, value, unit) in positive {
                    if !finite_positive(value) {
                        return fail(
                            &format!("material.rheology.{name}"),
                            format!("must be > 0{unit}, got {value}"),
                        );
                    }
                }
                if !(solid_fraction > 0.0 && solid_fraction <= 1.0) {
                    return fail(
                        "material.rheology.solid_fraction",
                        format!("must lie in (0, 1], got {solid_fraction}"),
                    );
                }
                if let MuIRegularisation::BarkerGray2017 { alpha } = *regularisation {
                    if !(alpha > 0.0 && alpha < 2.0) {
                        return fail(
                            "material.rheology.regularisation.alpha",
                            format!("must lie in (0, 2), got {alpha}"),
                        );
                    }
                    if well_posed_threshold(mu_s, mu_2, i0).is_none() {
                        return fail(
                            "material.rheology.regularisation",
                            format!(
                                "Jop's curve with mu_s = {mu_s}, mu_2 = {mu_2}, I0 = {i0} is nowhere well-posed: there is no I_N to regularise below"
                            ),
                        );
                    }
                }
            }
            Rheology::Bingham {
                plastic_viscosity,
                yield_stress,
                regularisation,
            } => {
                if !(plastic_viscosity.is_finite() && plastic_viscosity >= 0.0) {
                    return fail(
                        "material.rheology.plastic_viscosity",
                        format!("must be >= 0 Pa s, got {plastic_viscosity}"),
                    );
                }
                check_yield_stress(yield_stress, regularisation)?;
            }
            Rheology::HerschelBulkley {
                consistency,
                flow_index,
                yield_stress,
                regularisation,
                viscosity_cap,
            } => {
                for (name, value, unit) in [
                    ("consistency", consistency, " Pa s^n"),
                    ("flow_index", flow_index, ""),
                    ("viscosity_cap", viscosity_cap, " Pa s"),
                ] {
                    if !finite_positive(value) {
                        return fail(
                            &format!("material.rheology.{name}"),
                            format!("must be > 0{unit}, got {value}"),
                        );
                    }
                }
                check_yield_stress(yield_stress, regularisation)?;
            }
        }
        let (min, max) = (self.domain.min, self.domain.max);
        if ![min.0, min.1, max.0, max.1].iter().all(|v| v.is_finite()) || max.0 <= min.0 || max.1 <= min.1 {
            return fail("domain", "max must lie above and to the right of min".into());
        }
        if self.periodic_x {
            let cells = (max.0 - min.0) / dl;
            if max.0 - min.0 < 3.0 * (self.support_radius() + 0.5 * dl) {
                return fail(
                    "periodic_x",
                    "a periodic domain must be at least 3 support radii wide".into(),
                );
            }
            if (cells - cells.round()).abs() > 1e-6 || (min.0 / dl - (min.0 / dl).round()).abs() > 1e-6 {
                return fail(
                    "periodic_x",
                    "a periodic domain's x bounds must be multiples of particle_spacing".into(),
                );
            }
        }
        if let Some(x) = self.outlet
            && !(x.is_finite() && x > min.0 && x < max.0)
        {
            return fail("outlet", format!("must lie inside the domain's x range, got {x}"));
        }
        if self.periodic_x && self.outlet.is_some() {
            return fail("outlet", "a periodic domain has no open end".into());
        }
        if !finite_positive(self.gravity.magnitude) || !self.gravity.slope_deg.is_finite() {
            return fail("gravity", "magnitude must be > 0 and slope_deg finite".into());
        }
        if self.gravity.slope_deg.abs() >= 90.0 {
            return fail(
                "gravity.slope_deg",
                format!("must lie in (-90, 90), got {}", self.gravity.slope_deg),
            );
        }
        let s = &self.solver;
        if !(s.courant > 0.0 && s.courant < 1.0) {
            return fail("solver.courant", format!("must lie in (0, 1), got {}", s.courant));
        }
        if !(s.viscous_number > 0.0 && s.viscous_number < 1.0) {
            return fail(
                "solver.viscous_number",
                format!("must lie in (0, 1), got {}", s.viscous_number),
            );
        }
        if !(s.force_number > 0.0 && s.force_number < 1.0) {
            return fail(
                "solver.force_number",
                format!("must lie in (0, 1), got {}", s.force_number),
            );
        }
        if !(s.free_surface_beta > 0.0 && s.free_surface_beta < 1.0) {
            return fail(
                "solver.free_surface_beta",
                format!("beta must lie in (0, 1), got {}", s.free_surface_beta),
            );
        }
        if !(s.tait_exponent >= 1.0 && s.tait_exponent <= 10.0) {
            return fail(
                "solver.tait_exponent",
                format!("gamma must lie in [1, 10], got {}", s.tait_exponent),
            );
        }
        match s.sound_speed {
            SoundSpeed::Auto => {}
            SoundSpeed::FromMaxSpeed(u) if finite_positive(u) => {}
            SoundSpeed::Fixed(c) if finite_positive(c) => {}
            _ => return fail("solver.sound_speed", "must be > 0 m/s".into()),
        }
        if let TimeStep::Fixed(dt) = s.time_step
            && !finite_positive(dt)
        {
            return fail("solver.time_step", format!("must be > 0 s, got {dt}"));
        }
        if let NumberDensity::Continuity { diffusion } = s.density
            && !(0.0..=1.0).contains(&diffusion)
        {
            return fail(
                "solver.density.diffusion",
                format!("delta must lie in [0, 1], got {diffusion}"),
            );
        }
        if s.reorder_every == 0 {
            return fail("solver.reorder_every", "must be at least 1 step".into());
        }
        if let Some(settling) = &s.settling {
            // Damping past end_time is harmless (the run ends), but an infinite phase is no
            // phase.
            if !(settling.duration.is_finite() && settling.duration >= 0.0) {
                return fail(
                    "solver.settling.duration",
                    format!("must be finite and >= 0 s, got {}", settling.duration),
                );
            }
            if !finite_positive(settling.damping_time) {
                return fail(
                    "solver.settling.damping_time",
                    format!("must be > 0 s, got {}", settling.damping_time),
                );
            }
        }
        if let Some(c) = &s.collision
            && !(c.distance_ratio > 0.0 && c.distance_ratio < 1.0 && (0.0..=1.0).contains(&c.restitution))
        {
            return fail(
                "solver.collision",
                "distance_ratio must lie in (0, 1) and restitution in [0, 1]".into(),
            );
        }
        if let ViscousTerm::Implicit {
            tolerance,
            max_iterations,
        } = s.viscous_term
        {
            if !(tolerance > 0.0 && tolerance < 1.0) {
                return fail(
                    "solver.viscous_term.tolerance",
                    format!("must lie in (0, 1), got {tolerance}"),
                );
            }
            if max_iterations == 0 {
                return fail(
                    "solver.viscous_term.max_iterations",
                    "must be at least 1 iteration".into(),
                );
            }
        }
        if !finite_positive(self.end_time) {
            return fail("end_time", format!("must be > 0 s, got {}", self.end_time));
        }
        if !finite_positive(self.output_interval) {
            return fail(
                "output_interval",
                format!("must be > 0 s, got {}", self.output_interval),
            );
        }
        for (k, probe) in self.probes.iter().enumerate() {
            let field = |name: &str| format!("probes[{k}].{name}");
            let name = probe.name();
            let safe_name = !name.is_empty()
                && name
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
            if !safe_name {
                return fail(
                    &field("name"),
                    format!("must be a file stem of letters, digits, '_' or '-', got {name:?}"),
                );
            }
            if self.probes[..k].iter().any(|other| other.name() == name) {
                return fail(
                    &field("name"),
                    format!("{name:?} is taken by an earlier probe (their files would clash)"),
                );
            }
            let inside_x = |x: f64| x.is_finite() && x >= min.0 && x <= max.0;
            let inside_y = |y: f64| y.is_finite() && y >= min.1 && y < max.1;
            let check_bed = |bed: f64| match inside_y(bed) {
                true => Ok(()),
                false => fail(&field("bed"), format!("must lie inside the domain, got {bed}")),
            };
            let check_half_width = |half_width: f64| match half_width.is_finite() && half_width >= 0.5 * dl {
                true => Ok(()),
                false => fail(
                    &field("half_width"),
                    format!("must be at least DL / 2 = {} m, got {half_width}", 0.5 * dl),
                ),
            };
            // A sampling interval must be positive and leave at most MAX_PROBE_SAMPLES samples
            // over the run: an interval below the clock's resolution would never advance.
            let check_every = |every: f64| match finite_positive(every)
                && self.end_time / every <= MAX_PROBE_SAMPLES
            {
                true => Ok(()),
                false => fail(
                    &field("every"),
                    format!(
                        "must be > 0 s and leave at most {MAX_PROBE_SAMPLES:e} samples over end_time = {} s, got {every:e}",
                        self.end_time
                    ),
                ),
            };
            let check_times = |times: &[f64]| {
                let ordered = times.windows(2).all(|w| w[0] <= w[1]);
                let within = times
                    .iter()
                    .all(|t| t.is_finite() && *t >= 0.0 && *t <= self.end_time);
                match !times.is_empty() && ordered && within {
                    true => Ok(()),
                    false => fail(
                        &field("times"),
                        format!(
                            "must be one or more times in ascending order within [0, end_time = {}] s",
                            self.end_time
                        ),
                    ),
                }
            };
            match probe {
                Probe::DepthProfile { .. } => {
                    let d = DepthProfileSpec::new(probe).expect("a depth profile");
                    if !inside_x(d.station) {
                        return fail(
                            &field("station"),
                            format!("must lie inside the domain, got {}", d.station),
                        );
                    }
                    check_bed(d.bed)?;
                    check_half_width(d.half_width)?;
                    if !(d.start.is_finite() && d.start >= 0.0 && d.end >= d.start && d.end <= self.end_time)
                    {
                        return fail(
                            &field("start"),
                            "the window must satisfy 0 <= start <= end <= end_time".into(),
                        );
                    }
                    check_every(d.every)?;
                }
                Probe::VerticalSection {
                    x, half_width, times, ..
                } => {
                    if !inside_x(*x) {
                        return fail(&field("x"), format!("must lie inside the domain, got {x}"));
                    }
                    check_half_width(*half_width)?;
                    check_times(times)?;
                }
                Probe::SurfaceProfile { times, .. } => check_times(times)?,
                Probe::BottomPressure {
                    times, width, bed, ..
                } => {
                    check_times(times)?;
                    if !(width.is_finite() && *width >= dl && *width <= max.0 - min.0) {
                        return fail(
                            &field("width"),
                            format!("must lie between DL = {dl} m and the domain's width, got {width}"),
                        );
                    }
                    check_bed(*bed)?;
                }
                Probe::Runout {
                    every,
                    origin,
                    bed,
                    stop_fraction,
                    front_depth,
                    ..
                } => {
                    check_every(*every)?;
                    if !inside_x(*origin) {
                        return fail(
                            &field("origin"),
                            format!("must lie inside the domain, got {origin}"),
                        );
                    }
                    check_bed(*bed)?;
                    if !(*stop_fraction > 0.0 && *stop_fraction < 1.0) {
                        return fail(
                            &field("stop_fraction"),
                            format!("must lie in (0, 1), got {stop_fraction}"),
                        );
                    }
                    if let Some(depth) = front_depth
                        && !finite_positive(*depth)
                    {
                        return fail(&field("front_depth"), format!("must be > 0 m, got {depth}"));
                    }
                }
                Probe::PressureSensor { from, to, every, .. } => {
                    for (end, at) in [("from", from), ("to", to)] {
                        let inside = at.0.is_finite()
                            && at.1.is_finite()
                            && (min.0..=max.0).contains(&at.0)
                            && (min.1..=max.1).contains(&at.1);
                        if !inside {
                            return fail(
                                &field(end),
                                format!("must be a finite point inside the domain, got {at:?}"),
                            );
                        }
                    }
                    check_every(*every)?;
                }
                Probe::Fields {
                    times, fields, view, ..
                } => {
                    check_times(times)?;
                    if fields.is_empty() {
                        return fail(&field("fields"), "must name one field or more".into());
                    }
                    for (f, &drawn) in fields.iter().enumerate() {
                        let at = field(&format!("fields[{f}]"));
                        if fields[..f].contains(&drawn) {
                            return fail(
                                &at,
                                format!("{drawn:?} is listed twice (their images would clash)"),
                            );
                        }
                        if drawn == ParticleField::Regime
                            && !matches!(self.material.rheology, Rheology::MuI { .. })
                        {
                            return fail(
                                &at,
                                "the scene has no flow regime: Regime needs the MuI rheology".into(),
                            );
                        }
                    }
                    if let Some((lo, hi)) = view
                        && !([lo.0, lo.1, hi.0, hi.1].iter().all(|v| v.is_finite())
                            && hi.0 > lo.0
                            && hi.1 > lo.1)
                    {
                        return fail(
                            &field("view"),
                            format!(
                                "must be ((x0, y0), (x1, y1)), finite, with x1 > x0 and y1 > y0, got ({lo:?}, {hi:?})"
                            ),
                        );
                    }
                }
            }
        }
        if self.blocks.is_empty() {
            return fail("blocks", "a scene needs at least one block of material".into());
        }
        let inside = |p: Point| p.0 >= min.0 && p.0 <= max.0 && p.1 >= min.1 && p.1 <= max.1;
        let mut cells = 0.0;
        for (k, block) in self.blocks.iter().enumerate() {
            let field = format!("blocks[{k}]");
            let vertices = block.vertices();
            if vertices.len() < 3 || vertices.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
                return fail(&field, "a block needs at least 3 finite vertices".into());
            }
            if !vertices.iter().all(|&p| inside(p)) {
                return fail(&field, "the block lies (partly) outside the domain".into());
            }
            let area = block.area();
            if area < dl * dl {
                return fail(
                    &field,
                    "the block holds no lattice point (area below DL^2)".into(),
                );
            }
            cells += area / (dl * dl);
        }
        for (k, wall) in self
            .walls
            .iter()
            .chain(self.gates.iter().map(|g| &g.wall))
            .enumerate()
        {
            let field = if k < self.walls.len() {
                format!("walls[{k}]")
            } else {
                format!("gates[{}]", k - self.walls.len())
            };
            if let Wall::Tank { min, max, .. } = wall
                && !(max.0 > min.0 && max.1 > min.1)
            {
                return fail(
                    &field,
                    "a tank's max must lie above and to the right of its min".into(),
                );
            }
            if let Slip::Coulomb { friction } = wall.slip()
                && !(friction.is_finite() && friction >= 0.0)
            {
                return fail(
                    &format!("{field}.slip.friction"),
                    format!("a wall's friction coefficient must be finite and at least 0, got {friction}"),
                );
            }
            let points = wall.polyline().0;
            if points.len() < 2 || points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
                return fail(&field, "a wall needs at least 2 finite points".into());
            }
            let length: f64 = points
                .windows(2)
                .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
                .sum();
            cells += (length / dl + 2.0 * points.len() as f64) * (self.ghost_layers() + 1) as f64;
        }
        for (k, gate) in self.gates.iter().enumerate() {
            // A release after end_time is legal: the gate stays for the whole run.
            let (name, time) = match gate.release {
                Release::Remove { at } => ("at", at),
                Release::Lift { start, .. } => ("start", start),
            };
            if !(time.is_finite() && time >= 0.0) {
                return fail(
                    &format!("gates[{k}].release.{name}"),
                    format!("must be finite and >= 0 s, got {time}"),
                );
            }
            if let Release::Lift { speed, .. } = gate.release
                && !finite_positive(speed)
            {
                return fail(
                    &format!("gates[{k}].release.speed"),
                    format!("a lift speed must be > 0 m/s, got {speed}"),
                );
            }
        }
        let budget = particle_budget();
        if cells > budget as f64 {
            return fail(
                "particle_spacing",
                format!(
                    "the scene needs about {cells:.3e} particles; this machine's memory holds at most {budget:.3e}"
                ),
            );
        }
        // The neighbour grid covers the domain and a margin of ghost_layers + 2 spacings on
        // each side with cells of side about r_e, one u32 (4 bytes) each, indexed by u32.
        let margin = 2.0 * (self.ghost_layers() + 2) as f64 * dl;
        let re = self.support_radius();
        let grid_cells = ((max.0 - min.0 + margin) / re).max(1.0) * ((max.1 - min.1 + margin) / re).max(1.0);
        let grid_limit = (budget as f64 * 256.0).min(f64::from(u32::MAX - 1));
        if grid_cells > grid_limit {
            return fail(
                "domain",
                format!(
                    "the neighbour grid over the domain needs about {grid_cells:.3e} cells of side r_e; at most {grid_limit:.3e} fit: shrink the domain or enlarge particle_spacing"
                ),
            );
        }
        // Last: the step limits read the resolved solver constants, which need every field
        // above in range.
        self.check_run_length()?;
        self.validate_reference()
    }
}

/// The range checks of a yield stress and its Papanastasiou exponent (Bingham and
/// Herschel-Bulkley).
fn check_yield_stress(yield_stress: f64, regularisation: f64) -> Result<(), (String, String)> {
    if !(yield_stress.is_finite() && yield_stress >= 0.0) {
        return Err((
            "material.rheology.yield_stress".into(),
            format!("must be >= 0 Pa, got {yield_stress}"),
        ));
    }
    if !(regularisation.is_finite() && regularisation > 0.0) {
        return Err((
            "material.rheology.regularisation".into(),
            format!("Papanastasiou's exponent m must be > 0 s, got {regularisation}"),
        ));
    }
    Ok(())
}

impl Block {
    /// The block's outline (m).
    pub fn vertices(&self) -> Vec<Point> {
        match self {
            Block::Rectangle { min, max } => {
                vec![*min, (max.0, min.1), *max, (min.0, max.1)]
            }
            Block::Polygon { points } => points.clone(),
        }
    }

    /// Area enclosed (m^2), by the shoelace formula.
    pub fn area(&self) -> f64 {
        let v = self.vertices();
        let twice: f64 = (0..v.len())
            .map(|i| {
                let (a, b) = (v[i], v[(i + 1) % v.len()]);
                a.0 * b.1 - b.0 * a.1
            })
            .sum();
        0.5 * twice.abs()
    }

    /// Whether a point lies inside (even-odd rule).
    pub fn contains(&self, p: Point) -> bool {
        let v = self.vertices();
        let mut inside = false;
        let mut j = v.len() - 1;
        for i in 0..v.len() {
            let (a, b) = (v[i], v[j]);
            if (a.1 > p.1) != (b.1 > p.1) && p.0 < (b.0 - a.0) * (p.1 - a.1) / (b.1 - a.1) + a.0 {
                inside = !inside;
            }
            j = i;
        }
        inside
    }
}

impl Wall {
    /// How the wall holds the material along it.
    pub fn slip(&self) -> Slip {
        match self {
            Wall::Polyline { slip, .. } | Wall::Tank { slip, .. } => *slip,
        }
    }

    /// The wall as a polyline and its solid side.
    pub fn polyline(&self) -> (Vec<Point>, Side) {
        match self {
            Wall::Polyline {
                points, solid_side, ..
            } => (points.clone(), *solid_side),
            Wall::Tank {
                min, max, open_top, ..
            } => {
                // Counter-clockwise around the inside: the solid is on the right.
                let mut points = vec![(min.0, max.1), *min, (max.0, min.1), *max];
                if !open_top {
                    points.push((min.0, max.1));
                }
                (points, Side::Right)
            }
        }
    }
}

/// A scene that cannot be used: where and why. Renders with the source line (miette).
#[derive(Debug)]
pub struct SceneError {
    /// The scene file.
    pub file: PathBuf,
    /// Its text (empty when it could not be read).
    pub source: String,
    /// Byte offset and length of the offending text, when known.
    pub span: Option<(usize, usize)>,
    /// Path of the offending field (`solver.courant`, `blocks[1]`), for semantic errors.
    pub field: Option<String>,
    /// What is wrong and what was expected.
    pub message: String,
}

impl SceneError {
    /// A scene file that cannot be read as text.
    pub fn unreadable(file: &Path, error: &std::io::Error) -> SceneError {
        SceneError {
            file: file.to_path_buf(),
            source: String::new(),
            span: None,
            field: None,
            message: format!("cannot read the scene file: {error}"),
        }
    }

    /// 1-based line and column of the error, when known.
    pub fn line_col(&self) -> Option<(usize, usize)> {
        let (offset, _) = self.span?;
        let mut offset = offset.min(self.source.len());
        while !self.source.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &self.source[..offset];
        let line = before.matches('\n').count() + 1;
        // Columns count characters, as RON's own positions do (see `offset_of`).
        let col = before[before.rfind('\n').map_or(0, |i| i + 1)..].chars().count() + 1;
        Some((line, col))
    }
}

impl std::fmt::Display for SceneError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some((line, col)) = self.line_col() {
            write!(f, ":{line}:{col}")?;
        }
        write!(f, ": ")?;
        if let Some(field) = &self.field {
            write!(f, "field `{field}`: ")?;
        }
        write!(f, "{}", self.message)
    }
}

impl std::error::Error for SceneError {}

impl miette::Diagnostic for SceneError {
    fn source_code(&self) -> Option<&dyn miette::SourceCode> {
        self.span.map(|_| &self.source as &dyn miette::SourceCode)
    }

    fn labels(&self) -> Option<Box<dyn Iterator<Item = miette::LabeledSpan> + '_>> {
        let (offset, len) = self.span?;
        let label = self.field.clone().unwrap_or_else(|| "here".into());
        Some(Box::new(std::iter::once(miette::LabeledSpan::new(
            Some(label),
            offset,
            len,
        ))))
    }
}

/// Byte offset of a 1-based (line, column) position, clamped to the text.
fn offset_of(text: &str, line: usize, col: usize) -> usize {
    let mut offset = 0;
    for (k, l) in text.split_inclusive('\n').enumerate() {
        if k + 1 == line {
            let col_bytes: usize = l.chars().take(col.saturating_sub(1)).map(char::len_utf8).sum();
            return (offset + col_bytes).min(text.len());
        }
        offset += l.len();
    }
    text.len()
}

/// Finds a field path such as `solver.courant` or `blocks[1]` in RON text: each name is
/// searched as `name:` after the previous one; an index `[k]` then skips to the k-th
/// element of the list. Returns the span of the last name found (or the list element).
fn locate_field(text: &str, path: &str) -> Option<(usize, usize)> {
    // Search the code only: a name in a comment or a string is not a key. The blanked text
    // has the same byte offsets as `text`.
    let code = blank_comments_and_strings(text);
    let text = code.as_str();
    let mut from = 0;
    let mut found = None;
    for part in path.split('.') {
        let (name, index) = match part.split_once('[') {
            Some((name, rest)) => (name, rest.trim_end_matches(']').parse::<usize>().ok()),
            None => (part, None),
        };
        let at = find_key(text, name, from)?;
        found = Some((at, name.len()));
        from = at + name.len();
        if let Some(k) = index {
            let element = nth_list_element(text, from, k)?;
            found = Some((element, 1));
            from = element;
        }
    }
    found
}

/// Offset of `name` used as a key (`name:`, not inside a longer identifier) at or after
/// `from`.
fn find_key(text: &str, name: &str, from: usize) -> Option<usize> {
    let mut start = from;
    while let Some(rel) = text.get(start..)?.find(name) {
        let at = start + rel;
        let before_ok = text[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_'));
        let after = text[at + name.len()..].trim_start();
        if before_ok && after.starts_with(':') {
            return Some(at);
        }
        start = at + name.len();
    }
    None
}

/// Offset of the first character of the k-th element of the list that opens after `from`.
fn nth_list_element(text: &str, from: usize, k: usize) -> Option<usize> {
    let open = from + text[from..].find('[')?;
    let (mut depth, mut index, mut in_element) = (0usize, 0usize, false);
    for (rel, c) in text[open..].char_indices() {
        let at = open + rel;
        let starts_element =
            depth == 1 && !in_element && !c.is_whitespace() && !matches!(c, ',' | ']' | ')' | '}');
        if starts_element {
            if index == k {
                return Some(at);
            }
            in_element = true;
        }
        match c {
            '[' | '(' | '{' => depth += 1,
            ']' | ')' | '}' => {
                depth -= 1;
                if depth == 0 {
                    return None;
                }
            }
            ',' if depth == 1 => {
                in_element = false;
                index += 1;
            }
            _ => {}
        }
    }
    None
}

/// `text` with the contents of comments, strings and character literals replaced by spaces
/// (newlines kept), so that byte offsets and lines are unchanged. Block comments nest, as
/// in RON; raw strings (`r"..."`, `r#"..."#`) are recognised.
fn blank_comments_and_strings(text: &str) -> String {
    let bytes = text.as_bytes();
    let mut out = bytes.to_vec();
    let blank = |out: &mut Vec<u8>, from: usize, to: usize| {
        for b in &mut out[from..to] {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    };
    let is_ident = |b: u8| b.is_ascii_alphanumeric() || b == b'_';
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'/' if bytes.get(i + 1) == Some(&b'/') => {
                let end = bytes[i..]
                    .iter()
                    .position(|&b| b == b'\n')
                    .map_or(bytes.len(), |n| i + n);
                blank(&mut out, i, end);
                i = end;
            }
            b'/' if bytes.get(i + 1) == Some(&b'*') => {
                let (mut j, mut level) = (i + 2, 1);
                while j < bytes.len() && level > 0 {
                    if bytes[j..].starts_with(b"/*") {
                        level += 1;
                        j += 2;
                    } else if bytes[j..].starts_with(b"*/") {
                        level -= 1;
                        j += 2;
                    } else {
                        j += 1;
                    }
                }
                blank(&mut out, i, j);
                i = j;
            }
            b'r' if i == 0
                || !is_ident(bytes[i - 1])
                || (bytes[i - 1] == b'b' && (i < 2 || !is_ident(bytes[i - 2]))) =>
            {
                let hashes = bytes[i + 1..].iter().take_while(|&&b| b == b'#').count();
                if bytes.get(i + 1 + hashes) != Some(&b'"') {
                    i += 1;
                    continue;
                }
                let open = i + 2 + hashes;
                let mut close = vec![b'"'];
                close.extend(std::iter::repeat_n(b'#', hashes));
                let end = bytes[open..]
                    .windows(close.len())
                    .position(|w| w == close.as_slice())
                    .map_or(bytes.len(), |n| open + n);
                blank(&mut out, open, end);
                i = (end + close.len()).min(bytes.len());
            }
            quote @ (b'"' | b'\'') => {
                let mut j = i + 1;
                while j < bytes.len() && bytes[j] != quote {
                    j += if bytes[j] == b'\\' { 2 } else { 1 };
                }
                let end = j.min(bytes.len());
                blank(&mut out, i + 1, end);
                i = end + 1;
            }
            _ => i += 1,
        }
    }
    // Only whole multi-byte characters were replaced (comments and strings are bounded by
    // ASCII delimiters), so the result is still UTF-8.
    String::from_utf8(out).expect("blanking keeps UTF-8")
}
