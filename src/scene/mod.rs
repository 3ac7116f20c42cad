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

mod error;
mod overrides;
mod parameters;
mod solver;
mod validate;

pub use crate::systems::boundaries::Side;
pub use crate::systems::boundaries::gates::Release;
pub use crate::systems::output::Probe;
pub use crate::systems::output::fields::{FieldsSpec, ParticleField};
pub use crate::systems::output::{
    bottom_pressure::BottomPressureSpec, depth_profile::DepthProfileSpec,
    pressure_sensor::PressureSensorSpec, runout::RunoutSpec, surface_profile::SurfaceProfileSpec,
    vertical_section::VerticalSectionSpec,
};
pub use crate::systems::stress::Rheology;
pub use crate::systems::stress::jop2006_mu_i::MuIRegularisation;
pub use error::SceneError;
use error::offset_of;
pub use solver::*;

use serde::{Deserialize, Serialize};
use std::path::Path;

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
    /// Support radius over spacing, r_e / DL. Default: 4.0 (docs/physics.md).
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
/// A region filled with material particles at the lattice points inside it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Block {
    /// Axis-aligned rectangle from `min` to `max` (m).
    Rectangle { min: Point, max: Point },
    /// Simple polygon given by its vertices in order (m).
    Polygon { points: Vec<Point> },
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
mod defaults {
    pub fn support_ratio() -> f64 {
        4.0
    }
    pub fn output_interval() -> f64 {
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
    pub fn reorder_every() -> u32 {
        50
    }
    pub fn collision() -> Option<super::Collision> {
        Some(super::Collision {
            distance_ratio: 0.5,
            restitution: 0.2,
        })
    }
}

impl Scene {
    /// Reads and checks a scene file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|e| SceneError::unreadable(path, &e))?;
        Self::parse(path, &text)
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
    /// The scene with every default written out, as RON.
    pub fn to_ron(&self) -> String {
        crate::struct_variants::to_ron(self).expect("a scene always serialises")
    }

    /// The fixed walls' lines, for the wall guard and the departures' test of sides.
    pub fn wall_lines(&self) -> crate::systems::boundaries::wall_guard::WallLines {
        let walls = self.walls.iter().map(Wall::polyline);
        crate::systems::boundaries::wall_guard::WallLines::new(walls, self.particle_spacing)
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
    /// compressible density bound of 1 % needs (docs/physics.md).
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
