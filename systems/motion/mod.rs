//! The `Predictor` and `Corrector` stages: the predictor and the corrector of the time
//! splitting (docs/physics.md, "Continuum and time splitting"), with the collision guard and the
//! optional settling damping. Each motion system gathers an acceleration per material particle
//! from the current state (so no particle sees a half-updated neighbour), then applies it.
pub mod collision;
pub mod corrector;
pub mod predictor;
pub mod settling;
pub mod viscous_solve;

use crate::particles::{Accelerations, ColumnRegistry, Kind, PressureAccelerations, Velocities, Viscosities};
use crate::schedule::{Assembly, Stage};
use crate::state::StateRegistry;
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Installs the `Predictor` stage: the velocity and acceleration columns (and the pressure
/// acceleration that an incremental `splitting` carries between steps), and the explicit
/// predictor, or the implicit one where `viscous_term` says so and the material has a stress
/// to solve for.
pub fn install_predictor(a: &mut Assembly, viscous_term: &ViscousTerm, splitting: PressureSplitting) {
    let (world, n) = (&mut *a.world, a.particles);
    ColumnRegistry::insert(world, Velocities(vec![DVec2::ZERO; n]));
    ColumnRegistry::insert(world, Accelerations(vec![DVec2::ZERO; n]));
    if splitting == PressureSplitting::Incremental {
        ColumnRegistry::insert(world, PressureAccelerations(vec![DVec2::ZERO; n]));
    }
    match *viscous_term {
        ViscousTerm::Implicit {
            tolerance,
            max_iterations,
        } if world.contains_resource::<Viscosities>() => {
            use viscous_solve::{ViscousScratch, ViscousSolveStats, ViscousSolver};
            world.insert_resource(ViscousSolver {
                tolerance,
                max_iterations,
            });
            world.insert_resource(ViscousScratch::new(n, a.params.lattice.neighbours));
            StateRegistry::insert(world, ViscousSolveStats::default());
            a.schedule.add(
                Stage::Predictor,
                "implicit viscous predictor",
                predictor::predict_implicit,
            );
        }
        _ => a.schedule.add(Stage::Predictor, "predictor", predictor::predict),
    }
}

/// Installs the `Corrector` stage: the corrector, the collision guard where `collision` is
/// given, and the settling damping while `settling` lasts.
pub fn install_corrector(
    a: &mut Assembly,
    collision: Option<&collision::Collision>,
    settling: Option<&settling::Settling>,
) {
    a.world.insert_resource(corrector::CorrectorScratch::default());
    a.schedule.add(Stage::Corrector, "corrector", corrector::correct);
    if let Some(collision) = collision {
        a.world
            .insert_resource(collision::CollisionModel(collision.clone()));
        a.schedule.add(Stage::Corrector, "collision", collision::collide);
    }
    if let Some(settling) = settling {
        a.world.insert_resource(settling::SettlingPhase(settling.clone()));
        a.schedule.add(
            Stage::Corrector,
            "settling damping",
            settling::damp_velocities.run_if(settling::settling_active),
        );
    }
}

/// Sets the acceleration of every material particle `i` to `gather(i)`, and zero elsewhere.
fn gather_accelerations(accelerations: &mut [DVec2], kinds: &[Kind], gather: impl Fn(usize) -> DVec2 + Sync) {
    accelerations
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, a)| {
            *a = if kinds[i] == Kind::Material {
                gather(i)
            } else {
                DVec2::ZERO
            };
        });
}

/// How a velocity change moves the particles.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Motion {
    /// The predictor's: u* = u^k + a dt, r* = r^k + u* dt.
    Advance,
    /// A change at the end of the step (pressure, collision): u += a dt and r += a dt^2, so
    /// that r^{k+1} = r^k + u^{k+1} dt still holds.
    Correct,
}

/// Applies the velocity change a dt to material particles, moving them as `motion` says.
fn apply_velocity_change(
    positions: &mut [DVec2],
    velocities: &mut [DVec2],
    accelerations: &[DVec2],
    kinds: &[Kind],
    dt: f64,
    motion: Motion,
) {
    positions
        .par_iter_mut()
        .zip(velocities.par_iter_mut())
        .zip(accelerations.par_iter())
        .zip(kinds.par_iter())
        .with_min_len(CHUNK)
        .for_each(|(((r, u), a), k)| {
            if *k == Kind::Material {
                *u += *a * dt;
                *r += match motion {
                    Motion::Advance => *u * dt,
                    Motion::Correct => *a * (dt * dt),
                };
            }
        });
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

/// How the predictor integrates the stress divergence (docs/physics.md, "Time step").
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
        /// (relative, both velocity components together), in (0, 1). Default: 1e-4, which
        /// halves the iterations of 1e-6 and keeps every band of `talus validate` it met.
        #[serde(default = "default_tolerance")]
        tolerance: f64,
        /// CG stops after this many iterations, converged or not (a warning says so once),
        /// at least 1. Default: 200.
        #[serde(default = "default_max_iterations")]
        max_iterations: u32,
    },
}

impl ViscousTerm {
    /// Range checks: the offending field, relative to `solver.viscous_term`, and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        if let ViscousTerm::Implicit {
            tolerance,
            max_iterations,
        } = *self
        {
            if !(tolerance > 0.0 && tolerance < 1.0) {
                return Err(("tolerance".into(), format!("must lie in (0, 1), got {tolerance}")));
            }
            if max_iterations == 0 {
                return Err(("max_iterations".into(), "must be at least 1 iteration".into()));
            }
        }
        Ok(())
    }
}

fn default_tolerance() -> f64 {
    1e-4
}

fn default_max_iterations() -> u32 {
    200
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
