//! The mu(I) rheology of Jop, Forterre & Pouliquen (2006) with the maximum-viscosity
//! regularisation of Chambon et al. (2011) in place of the reference's eq. 20 (docs/physics.md,
//! "mu(I) rheology"):
//!   I = |eps| d / sqrt(p / rho_s),   mu(I) = mu_s + (mu_2 - mu_s) / (I0 / I + 1),
//!   eta = min(mu(I) p / |eps|, eta_max),
//! so that |tau| = min(mu(I) p, eta_max |eps|): a Newtonian fluid of viscosity eta_max below
//! the yield, mu(I) above it, continuous across it (eq. 20 switches on mu_s p / |eps| and
//! jumps from eta_t to mu(I) p / |eps| > eta_t there). The form is Chambon et al.'s as it
//! is cited, eta = min(mu p / |gamma_dot|, eta_max); it is not verified against the paper.
//! Guards as in `jop2006_mu_i.rs`: p <= 0 carries no stress; |eps| = 0 with p > 0 takes
//! eta_max. The friction factor mu = |tau| / p and the regime follow.
//!
//! Runs as `jop2006_mu_i::mu_i_stress::<ChambonMuIRheology>`.

use crate::systems::stress::jop2006_mu_i::{GranularLaw, GranularState, MuIRheology};
use bevy_ecs::prelude::*;

/// The constants of a `MuI(regularisation: Chambon2011)` material; eta_max is
/// `viscosity_cap`.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct ChambonMuIRheology(pub MuIRheology);

impl GranularLaw for ChambonMuIRheology {
    #[inline]
    fn state(&self, p: f64, shear: f64) -> GranularState {
        capped_state(&self.0, p, shear, |i| self.0.friction(i))
    }
}

/// eta = min(mu p / |eps|, eta_max) and what follows from it, at pressure `p` (Pa) and
/// strain-rate norm `shear` (1/s), for the friction curve `friction` (Jop's, or Barker &
/// Gray's, which shares this cap).
#[inline]
pub fn capped_state(m: &MuIRheology, p: f64, shear: f64, friction: impl Fn(f64) -> f64) -> GranularState {
    if p <= 0.0 {
        return m.unconfined(shear);
    }
    let inertial_number = shear * m.grain_diameter / (p / m.grain_density).sqrt();
    let mu = friction(inertial_number);
    // At rest (|eps| = 0) this takes the cap even where mu(0) = 0 (Barker & Gray's curve:
    // mu p / |eps| still diverges there, mu falling only as 1 / sqrt(ln(1 / I))).
    let (viscosity, friction) = if mu * p >= m.viscosity_cap * shear {
        (m.viscosity_cap, m.viscosity_cap * shear / p)
    } else {
        (mu * p / shear, mu)
    };
    GranularState {
        viscosity,
        friction,
        inertial_number,
        regime: m.regime(friction),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::particles::Regime;
    use crate::systems::stress::Rheology;

    fn glass_beads() -> ChambonMuIRheology {
        ChambonMuIRheology(MuIRheology::new(&Rheology::glass_beads(), 1500.0).unwrap())
    }

    #[test]
    fn viscosity_is_the_lesser_of_mu_p_over_shear_and_the_cap() {
        let r = glass_beads();
        let m = &r.0;
        // p = 100 Pa, rho_s = 2500 kg/m^3: sqrt(p / rho_s) = 0.2 m/s, I = |eps| 0.002 / 0.2.
        // |eps| = 50 1/s: I = 0.5, mu = 0.38186 + 0.26161 / (0.279 / 0.5 + 1) = 0.549774,
        // mu p / |eps| = 1.09955 Pa s, far below the cap.
        let flowing = r.state(100.0, 50.0);
        assert!((flowing.inertial_number - 0.5).abs() < 1e-12);
        let mu = m.mu_s + (m.mu_2 - m.mu_s) / (m.i0 / 0.5 + 1.0);
        assert!((mu - 0.549774).abs() < 1e-6, "mu = {mu}");
        assert!((flowing.viscosity - mu * 100.0 / 50.0).abs() < 1e-12);
        assert_eq!(flowing.regime, Regime::Dense);
        // |eps| = 0.05 1/s: I = 5e-4, mu = 0.38233, mu p / |eps| = 764.7 Pa s > 500: capped,
        // and the friction factor is what the capped stress gives, 500 * 0.05 / 100 = 0.25.
        let slow = r.state(100.0, 0.05);
        assert_eq!(slow.viscosity, 500.0);
        assert!((slow.friction - 0.25).abs() < 1e-12);
        assert_eq!(slow.regime, Regime::QuasiStatic);
    }

    #[test]
    fn continuous_where_the_reference_jumps() {
        // Eq. 20 switches at mu_s p / |eps| = eta_t; just above that |eps| it gives
        // mu(I) p / |eps| > eta_t, a jump. The min form does not jump anywhere.
        let r = glass_beads();
        let reference = &r.0;
        let switch = reference.mu_s * 100.0 / reference.viscosity_cap;
        let (below, above) = (switch * (1.0 - 1e-9), switch * (1.0 + 1e-9));
        let jump = reference.state(100.0, above).viscosity - reference.state(100.0, below).viscosity;
        assert!(jump > 0.1, "eq. 20 jumps by {jump} Pa s");
        let mut shear = 1e-4;
        let mut last = r.state(100.0, shear).viscosity;
        while shear < 100.0 {
            shear *= 1.001;
            let eta = r.state(100.0, shear).viscosity;
            assert!(eta <= last && last - eta < 2e-3 * last, "jump at |eps| = {shear}");
            last = eta;
        }
    }

    #[test]
    fn guards_give_finite_viscosities() {
        let r = glass_beads();
        assert_eq!(r.state(100.0, 0.0).viscosity, 500.0);
        let unconfined = r.state(0.0, 5.0);
        assert_eq!((unconfined.viscosity, unconfined.regime), (0.0, Regime::Gaseous));
        assert_eq!(r.state(-1.0, 0.0).viscosity, 0.0);
    }
}
