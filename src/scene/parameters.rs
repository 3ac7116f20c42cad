//! The solver's constants resolved from a scene: the one place where the scene's settings
//! become the systems' parameters.

use super::{Scene, SoundSpeed, WallModel};
use crate::kernel::LatticeConstants;
use crate::parameters::SolverParameters;
use glam::DVec2;

impl SolverParameters {
    /// The constants of a run of `scene`.
    pub fn from_scene(scene: &Scene) -> Self {
        let gravity = scene.gravity.vector();
        let sound_speed = match scene.solver.sound_speed {
            SoundSpeed::Fixed(c0) => c0,
            SoundSpeed::FromMaxSpeed(u) => 10.0 * u,
            SoundSpeed::Auto => {
                let (lo, hi) = scene.material_height_span();
                // Free fall over the material's height, and at least the column's own
                // gravity-wave speed, so that a thin layer still gets a sensible c0.
                let height = (hi - lo).max(scene.particle_spacing);
                10.0 * (2.0 * gravity.length() * height).sqrt()
            }
        };
        Self {
            lattice: LatticeConstants::new(scene.particle_spacing, scene.support_radius()),
            density: scene.material.density,
            sound_speed,
            tait_exponent: scene.solver.tait_exponent,
            beta: scene.solver.free_surface_beta,
            gravity,
            courant: scene.solver.courant,
            viscous_number: scene.solver.viscous_number,
            force_number: scene.solver.force_number,
            time_step: scene.solver.time_step.clone(),
            pressure_gradient: scene.solver.pressure_gradient,
            viscous_term: scene.solver.viscous_term.clone(),
            number_density: scene.solver.density.clone(),
            walls_hold_stress: scene.solver.walls.extrapolates(),
            walls_take_material_shear: scene.solver.walls == WallModel::ExtrapolatedShear,
            viscosity_mean: scene
                .solver
                .viscosity_mean
                .unwrap_or_else(|| scene.material.rheology.viscosity_mean()),
            stress_divergence: scene.solver.stress_divergence,
            domain_min: DVec2::new(scene.domain.min.0, scene.domain.min.1),
            domain_max: DVec2::new(scene.domain.max.0, scene.domain.max.1),
            period_x: scene
                .periodic_x
                .then_some(scene.domain.max.0 - scene.domain.min.0),
        }
    }
}
