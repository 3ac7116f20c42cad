//! The power-law fluid (Ostwald-de Waele): tau = eta eps with
//!   eta = min(K |eps|^(n-1), eta_max),
//! |eps| = sqrt(0.5 eps_ab eps_ab), so that |tau| = K |eps|^n wherever eta is below its cap:
//! shear-thinning for n < 1, Newtonian for n = 1, shear-thickening for n > 1. The cap keeps a
//! shear-thinning law finite at rest, where |eps|^(n-1) diverges. It is the Herschel-Bulkley
//! law (`herschel_bulkley1926_papanastasiou.rs`) without a yield stress. Only material
//! particles are evaluated.
//!
//! The slot's system is `stress::shear_rate_stress::<PowerLaw>`.

use crate::schedule::Assembly;
use crate::systems::stress::{RheologyModel, ShearRateLaw, check_positive};
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// `PowerLaw(consistency: .., flow_index: .., viscosity_cap: ..)`: every field must be given.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerLaw {
    /// Consistency K (Pa s^n), > 0.
    pub consistency: f64,
    /// Flow index n, > 0.
    pub flow_index: f64,
    /// eta_max (Pa s), > 0.
    pub viscosity_cap: f64,
}

impl RheologyModel for PowerLaw {
    fn check(&self) -> Result<(), (String, String)> {
        check_positive(&[
            ("consistency", self.consistency, " Pa s^n"),
            ("flow_index", self.flow_index, ""),
            ("viscosity_cap", self.viscosity_cap, " Pa s"),
        ])
    }

    fn install(&self, slot: &mut Assembly) {
        slot.add_shear_rate_law(*self, "power-law stress");
    }

    fn initial_viscosity(&self) -> f64 {
        self.viscosity(0.0)
    }
}

impl ShearRateLaw for PowerLaw {
    /// eta at strain-rate norm `shear` (1/s), Pa s: at |eps| = 0, |eps|^(n-1) is +inf for
    /// n < 1 (so eta_max), 1 for n = 1 and 0 for n > 1.
    #[inline]
    fn viscosity(&self, shear: f64) -> f64 {
        (self.consistency * shear.powf(self.flow_index - 1.0)).min(self.viscosity_cap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::stress::herschel_bulkley1926_papanastasiou::HerschelBulkley;

    const THINNING: PowerLaw = PowerLaw {
        consistency: 2.0,
        flow_index: 0.5,
        viscosity_cap: 100.0,
    };

    #[test]
    fn viscosity_at_hand_computed_points() {
        // K |eps|^(n-1) = 2 / sqrt(|eps|): 2 at 1/s, 0.2 at 100/s; the cap below 4e-4/s.
        assert!((THINNING.viscosity(1.0) - 2.0).abs() < 1e-15);
        assert!((THINNING.viscosity(100.0) - 0.2).abs() < 1e-15);
        assert_eq!(THINNING.viscosity(1e-6), 100.0);
        assert_eq!(THINNING.viscosity(0.0), 100.0);
        let newtonian = PowerLaw {
            flow_index: 1.0,
            ..THINNING
        };
        assert_eq!(newtonian.viscosity(0.0), 2.0);
        assert_eq!(newtonian.viscosity(37.0), 2.0);
    }

    #[test]
    fn is_herschel_bulkley_without_a_yield_stress() {
        let herschel_bulkley = HerschelBulkley {
            consistency: THINNING.consistency,
            flow_index: THINNING.flow_index,
            yield_stress: 0.0,
            regularisation: 1.0,
            viscosity_cap: THINNING.viscosity_cap,
        };
        for shear in [1e-5, 0.01, 0.3, 1.0, 7.0, 250.0] {
            let (a, b) = (THINNING.viscosity(shear), herschel_bulkley.viscosity(shear));
            assert!((a - b).abs() <= 1e-14 * a, "at {shear}/s: {a} against {b}");
        }
    }

    #[test]
    fn refuses_a_non_positive_flow_index() {
        let law = PowerLaw {
            flow_index: 0.0,
            ..THINNING
        };
        let (field, message) = law.check().unwrap_err();
        assert_eq!(field, "flow_index");
        assert!(message.contains("must be > 0"), "{message}");
    }
}
