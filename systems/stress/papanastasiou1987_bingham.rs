//! Bingham plastic with the regularisation of Papanastasiou (1987, J. Rheol. 31, "Flows of
//! materials with yield"): tau = eta eps with
//!   eta = eta_p + tau_y (1 - exp(-m |eps|)) / |eps|,   eta_p + tau_y m at |eps| = 0,
//! |eps| = sqrt(0.5 eps_ab eps_ab) (docs/physics.md, "mu(I) rheology"), so that
//! |tau| = eta_p |eps| + tau_y (1 - exp(-m |eps|)): Bingham's tau_y + eta_p |eps| wherever
//! |eps| >> 1 / m, and a fluid of viscosity eta_p + tau_y m in the unyielded plug, where
//! the exact law is rigid. Only material particles are evaluated: at a wall the viscous
//! operator uses the material particle's own viscosity.
//!
//! The slot's system is `stress::shear_rate_stress::<Bingham>`.

use crate::systems::motion::ViscosityMean;
use crate::schedule::Assembly;
use crate::systems::stress::{RheologyModel, ShearRateLaw};
use bevy_ecs::prelude::*;
use serde::{Deserialize, Serialize};

/// `Bingham(plastic_viscosity: .., yield_stress: .., regularisation: ..)`: every field must
/// be given.
#[derive(Resource, Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Bingham {
    /// Plastic viscosity eta_p (Pa s), >= 0.
    pub plastic_viscosity: f64,
    /// Yield stress tau_y (Pa), >= 0.
    pub yield_stress: f64,
    /// Papanastasiou's exponent m (s), > 0: the regularised law departs from Bingham's
    /// where |eps| is below a few 1 / m.
    pub regularisation: f64,
}

impl RheologyModel for Bingham {
    fn check(&self) -> Result<(), (String, String)> {
        let eta = self.plastic_viscosity;
        if !(eta.is_finite() && eta >= 0.0) {
            return Err(("plastic_viscosity".into(), format!("must be >= 0 Pa s, got {eta}")));
        }
        check_yield_stress(self.yield_stress, self.regularisation)
    }

    fn install(&self, slot: &mut Assembly) {
        slot.add_shear_rate_law(*self, "Bingham stress");
    }

    fn initial_viscosity(&self) -> f64 {
        self.viscosity(0.0)
    }

    fn viscosity_mean(&self) -> ViscosityMean {
        ViscosityMean::Harmonic
    }
}

/// The range checks of a yield stress and its Papanastasiou exponent (Bingham and
/// Herschel-Bulkley).
pub fn check_yield_stress(yield_stress: f64, regularisation: f64) -> Result<(), (String, String)> {
    if !(yield_stress.is_finite() && yield_stress >= 0.0) {
        return Err(("yield_stress".into(), format!("must be >= 0 Pa, got {yield_stress}")));
    }
    if !(regularisation.is_finite() && regularisation > 0.0) {
        return Err((
            "regularisation".into(),
            format!("Papanastasiou's exponent m must be > 0 s, got {regularisation}"),
        ));
    }
    Ok(())
}

impl ShearRateLaw for Bingham {
    /// eta at strain-rate norm `shear` (1/s), Pa s.
    #[inline]
    fn viscosity(&self, shear: f64) -> f64 {
        self.plastic_viscosity + yield_viscosity(self.yield_stress, self.regularisation, shear)
    }
}

/// Papanastasiou's yield term tau_y (1 - exp(-m |eps|)) / |eps| (Pa s), with its limit
/// tau_y m at |eps| = 0.
#[inline]
pub fn yield_viscosity(yield_stress: f64, regularisation: f64, shear: f64) -> f64 {
    let x = regularisation * shear;
    // 1 - exp(-x) by exp_m1, which does not cancel as x -> 0; below 1e-8 the series
    // 1 - x / 2 of (1 - exp(-x)) / x is exact in f64 and avoids 0 / 0.
    if x < 1e-8 {
        yield_stress * regularisation * (1.0 - 0.5 * x)
    } else {
        -yield_stress * (-x).exp_m1() / shear
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const LAW: Bingham = Bingham {
        plastic_viscosity: 15.0,
        yield_stress: 75.0,
        regularisation: 200.0,
    };

    #[test]
    fn viscosity_at_hand_computed_points() {
        // At rest: 15 + 75 * 200 = 15015 Pa s.
        assert_eq!(LAW.viscosity(0.0), 15015.0);
        // |eps| = 1e-12 1/s: the series, 15015 - 75 * 200^2 * 1e-12 / 2 = 15015 - 1.5e-6.
        assert!((LAW.viscosity(1e-12) - (15015.0 - 1.5e-6)).abs() < 1e-9);
        // |eps| = 0.01 1/s, m |eps| = 2: 15 + 7500 (1 - e^-2) = 6499.9854 Pa s.
        assert!((LAW.viscosity(0.01) - 6499.985376).abs() < 1e-6);
        // |eps| = 1 1/s: exp(-200) is below round-off, 15 + 75 = 90 Pa s.
        assert_eq!(LAW.viscosity(1.0), 90.0);
    }

    #[test]
    fn stress_approaches_binghams_law_above_a_few_one_over_m() {
        for shear in [0.05, 0.5, 5.0, 50.0] {
            let stress = LAW.viscosity(shear) * shear;
            let bingham = LAW.yield_stress + LAW.plastic_viscosity * shear;
            let gap = LAW.yield_stress * (-LAW.regularisation * shear).exp();
            assert!(
                (bingham - stress - gap).abs() < 1e-9 * bingham,
                "|eps| = {shear}: {stress} Pa against {bingham} Pa"
            );
        }
    }

    #[test]
    fn the_yield_term_is_smooth_through_the_series_switch() {
        let (below, above) = (1e-8 * (1.0 - 1e-6) / 200.0, 1e-8 * (1.0 + 1e-6) / 200.0);
        let (a, b) = (
            yield_viscosity(75.0, 200.0, below),
            yield_viscosity(75.0, 200.0, above),
        );
        assert!((a - b).abs() < 1e-12 * a, "{a} against {b}");
    }
}
