//! The probes a scene may declare: what each measures during a run.

use super::{Point, defaults};
use serde::{Deserialize, Serialize};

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
    /// The recorded point field it draws (`src/recording/mod.rs`).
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
