//! Herschel-Bulkley fluid (Herschel & Bulkley 1926, Kolloid-Z. 39) with the regularisation
//! of Papanastasiou (1987), as used for deformable submarine landslides in MPS work:
//!   eta = min(K |eps|^(n-1) + tau_y (1 - exp(-m |eps|)) / |eps|, eta_max),
//! |eps| = sqrt(0.5 eps_ab eps_ab), so that |tau| = tau_y + K |eps|^n wherever |eps| >> 1/m
//! and eta stays below eta_max. The cap is what keeps a shear-thinning law (n < 1) finite
//! at rest, where K |eps|^(n-1) diverges; with n = 1 and K = eta_p the law is Bingham's
//! (`papanastasiou1987_bingham.rs`, whose yield term this shares). Only material particles
//! are evaluated.
//!
//! The slot's system is `stress::shear_rate_stress::<HerschelBulkley>`.

use crate::systems::motion::ViscosityMean;
use crate::systems::stress::papanastasiou1987_bingham::{check_yield_stress, yield_viscosity};
use crate::schedule::Assembly;
use crate::systems::stress::{RheologyModel, ShearRateLaw, check_positive};
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// `HerschelBulkley(consistency: .., flow_index: .., yield_stress: .., regularisation: ..,
/// viscosity_cap: ..)`: every field must be given.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HerschelBulkley {
    /// Consistency K (Pa s^n), > 0.
    pub consistency: f64,
    /// Flow index n, > 0 (n < 1 shear-thinning, n = 1 Bingham).
    pub flow_index: f64,
    /// Yield stress tau_y (Pa), >= 0.
    pub yield_stress: f64,
    /// Papanastasiou's exponent m (s), > 0.
    pub regularisation: f64,
    /// eta_max (Pa s), > 0: bounds the power law's divergence at rest when n < 1.
    pub viscosity_cap: f64,
}

impl RheologyModel for HerschelBulkley {
    fn check(&self) -> Result<(), (String, String)> {
        check_positive(&[
            ("consistency", self.consistency, " Pa s^n"),
            ("flow_index", self.flow_index, ""),
            ("viscosity_cap", self.viscosity_cap, " Pa s"),
        ])?;
        check_yield_stress(self.yield_stress, self.regularisation)
    }

    fn install(&self, slot: &mut Assembly) {
        slot.add_shear_rate_law(*self, "Herschel-Bulkley stress");
    }

    fn initial_viscosity(&self) -> f64 {
        self.viscosity(0.0)
    }

    fn viscosity_mean(&self) -> ViscosityMean {
        ViscosityMean::Harmonic
    }
}

impl ShearRateLaw for HerschelBulkley {
    /// eta at strain-rate norm `shear` (1/s), Pa s. At |eps| = 0, |eps|^(n-1) is +inf for
    /// n < 1 (so eta_max), 1 for n = 1 and 0 for n > 1, the limits of the law.
    #[inline]
    fn viscosity(&self, shear: f64) -> f64 {
        let power_law = self.consistency * shear.powf(self.flow_index - 1.0);
        (power_law + yield_viscosity(self.yield_stress, self.regularisation, shear)).min(self.viscosity_cap)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::stress::papanastasiou1987_bingham::Bingham;

    const THINNING: HerschelBulkley = HerschelBulkley {
        consistency: 2.0,
        flow_index: 0.5,
        yield_stress: 75.0,
        regularisation: 200.0,
        viscosity_cap: 1e4,
    };

    #[test]
    fn viscosity_at_hand_computed_points() {
        // |eps| = 4 1/s: 2 / sqrt(4) + 75 / 4 = 19.75 Pa s.
        assert!((THINNING.viscosity(4.0) - 19.75).abs() < 1e-12);
        // |eps| = 0.01 1/s: 2 / 0.1 + 7500 (1 - e^-2) = 6504.9854 Pa s.
        assert!((THINNING.viscosity(0.01) - 6504.985376).abs() < 1e-6);
        // At rest and at |eps| = 1e-6 1/s (2000 + 14998.5 Pa s): the cap.
        assert_eq!(THINNING.viscosity(0.0), 1e4);
        assert_eq!(THINNING.viscosity(1e-6), 1e4);
        // Shear-thickening without a yield stress: 3 |eps|^0.5 at |eps| = 4, 0 at rest.
        let thickening = HerschelBulkley {
            consistency: 3.0,
            flow_index: 1.5,
            yield_stress: 0.0,
            ..THINNING
        };
        assert!((thickening.viscosity(4.0) - 6.0).abs() < 1e-12);
        assert_eq!(thickening.viscosity(0.0), 0.0);
    }

    #[test]
    fn flow_index_one_is_bingham() {
        let bingham = Bingham {
            plastic_viscosity: 15.0,
            yield_stress: 75.0,
            regularisation: 200.0,
        };
        let law = HerschelBulkley {
            consistency: 15.0,
            flow_index: 1.0,
            viscosity_cap: 1e9,
            ..THINNING
        };
        for shear in [0.0, 1e-3, 0.1, 10.0] {
            assert_eq!(law.viscosity(shear), bingham.viscosity(shear), "|eps| = {shear}");
        }
    }
}
