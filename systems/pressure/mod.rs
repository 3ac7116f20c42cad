//! The `Density`, `FreeSurface` and `Pressure` stages: number density at r* (the summation, or
//! the continuity density, whose pass also sums n* for the surface tag, where the scene asks
//! for it), free-surface tagging, and pressure.
pub mod continuity;
pub mod density;
pub mod equation_of_state;
pub mod free_surface;
pub mod wall_pressure;

use crate::particles::{
    ColumnRegistry, ContinuityDensities, ContinuityPositions, FreeSurface, Kind, Kinds, NumberDensities,
    Positions, Pressures, WallParents,
};
use crate::schedule::{Assembly, Stage};
use crate::systems::{boundaries::periodic, neighbours::grid};
use serde::{Deserialize, Serialize};

/// Installs the `Density`, `FreeSurface` and `Pressure` stages. Their passes, and the
/// corrector's, query at r*: the grid is rebuilt there (within the period first), so that
/// their queries need no skin. The continuity density's pass also sums n* of the material
/// particles, which tags the free surface. Ghosts copy their wall particle's pressure where
/// the pressure gradient needs them to, and boundary particles take the material's
/// extrapolated pressure where `walls` says so.
pub fn install(a: &mut Assembly, number_density: &NumberDensity, walls: WallModel) {
    let (n, n0) = (a.particles, a.params.lattice.n0);
    let world = &mut *a.world;
    ColumnRegistry::insert(world, NumberDensities(vec![n0; n]));
    ColumnRegistry::insert(world, FreeSurface(vec![0; n]));
    ColumnRegistry::insert(world, Pressures(vec![0.0; n]));
    let kinds = &world.resource::<Kinds>().0;
    let has_ghosts = kinds.contains(&Kind::Ghost);
    let has_boundaries = kinds.iter().any(|&k| k != Kind::Material);
    if a.params.ghosts_copy_walls() && has_ghosts {
        ColumnRegistry::insert(world, WallParents(std::mem::take(&mut a.initial.wall_parents)));
    }
    let step = &mut *a.schedule;
    if a.params.period_x.is_some() {
        step.add(Stage::Density, "periodic wrap of r*", periodic::wrap_periodic);
    }
    step.add(Stage::Density, "neighbour grid at r*", grid::build_neighbour_grid);
    if let NumberDensity::Continuity { .. } = number_density {
        ColumnRegistry::insert(world, ContinuityDensities(vec![n0; n]));
        let initial = world.resource::<Positions>().0.clone();
        ColumnRegistry::insert(world, ContinuityPositions(initial));
        world.insert_resource(continuity::ContinuityScratch::default());
        step.add(
            Stage::Density,
            "continuity density",
            continuity::integrate_continuity,
        );
    } else {
        step.add(Stage::Density, "number density", density::number_density);
    }
    step.add(Stage::FreeSurface, "free surface", free_surface::tag_free_surface);
    step.add(Stage::Pressure, "pressure", equation_of_state::pressure);
    if walls.extrapolates() && has_boundaries {
        world.insert_resource(wall_pressure::WallPressureScratch::default());
        step.add(
            Stage::Pressure,
            "wall pressure",
            wall_pressure::extrapolate_wall_pressure,
        );
    }
}

/// How wall and ghost particles take part in pressure and stress (docs/physics.md, "Free surface
/// and walls").
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum WallModel {
    /// Boundary particles carry the pressure of their own density (the continuity density
    /// where the scene integrates it, as DualSPHysics' dynamic boundaries), and at a wall
    /// the viscous term uses the material particle's own viscosity. For material at rest or
    /// in steady flow along walls: a wall keeps the compression of an impact.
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
        #[serde(default = "default_diffusion")]
        diffusion: f64,
    },
}

impl NumberDensity {
    /// Range checks: the offending field, relative to `solver.density`, and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        match *self {
            NumberDensity::Continuity { diffusion } if !(0.0..=1.0).contains(&diffusion) => Err((
                "diffusion".into(),
                format!("delta must lie in [0, 1], got {diffusion}"),
            )),
            _ => Ok(()),
        }
    }
}

fn default_diffusion() -> f64 {
    0.1
}
