//! Newtonian rheology: tau = eta eps with a constant eta (docs/physics.md, "Continuum"), so that
//! div tau = eta lap u for an incompressible flow.
//!
//! Every particle, walls included, takes eta, so that the no-slip shear reaches the flow.

use crate::particles::{ColumnRegistry, Viscosities};
use crate::schedule::{Assembly, Stage};
use crate::systems::stress::RheologyModel;
use bevy_ecs::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// `Newtonian(viscosity: ..)`: a constant dynamic viscosity.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Newtonian {
    /// eta (Pa s), >= 0, e.g. 1.0e-3 for water.
    pub viscosity: f64,
}

impl RheologyModel for Newtonian {
    fn check(&self) -> Result<(), (String, String)> {
        let eta = self.viscosity;
        if !(eta.is_finite() && eta >= 0.0) {
            return Err(("viscosity".into(), format!("must be >= 0 Pa s, got {eta}")));
        }
        Ok(())
    }

    fn install(&self, slot: &mut Assembly) {
        slot.world.insert_resource(*self);
        ColumnRegistry::insert(slot.world, Viscosities(vec![self.viscosity; slot.particles]));
        slot.schedule.add(Stage::Stress, "newtonian stress", newtonian_stress);
    }

    fn initial_viscosity(&self) -> f64 {
        self.viscosity
    }
}

pub fn newtonian_stress(law: Res<Newtonian>, mut viscosities: ResMut<Viscosities>) {
    let eta = law.viscosity;
    viscosities.par_iter_mut().for_each(|v| *v = eta);
}
