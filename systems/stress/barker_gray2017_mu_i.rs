//! The partially regularised mu(I) rheology of Barker & Gray (2017, J. Fluid Mech. 828,
//! "Partial regularisation of the incompressible mu(I)-rheology for granular flow";
//! docs/physics.md, "mu(I) rheology"). Jop's curve mu_J(I) = mu_s + (mu_2 - mu_s) / (I0 / I + 1)
//! makes the incompressible equations ill-posed wherever (Barker et al. 2015, JFM 779;
//! Barker & Gray 2017 eq. 3.9)
//!   C(I) = 4 nu^2 - 4 nu + mu^2 (1 - nu / 2)^2 > 0,   nu = I mu'(I) / mu(I),
//! which holds for I below I_N (and again at large I: the regularisation is partial). Below
//! I_N, the lower root of C for Jop's curve, the curve is replaced by
//!   mu(I) = sqrt(alpha / ln(A / I)),   A = I_N exp(alpha / mu_J(I_N)^2)  (their eq. 6.4),
//! continuous at I_N and going to 0 as I -> 0: there is no static yield, a layer on any slope
//! creeps at I = A exp(-alpha / tan^2 theta). On that branch nu = mu^2 / (2 alpha) and
//! C = nu [4 nu - 4 + 2 alpha (1 - nu / 2)^2], negative (well-posed) for alpha < 2; alpha =
//! 1.9 is their value. The constants as implemented in OpenFOAM-muI (Jarosch, `muIreg`),
//! whose comments cite these equations; they are not verified against the paper's text.
//! The viscosity mu p / |eps| still diverges as |eps| -> 0; it is capped as in
//! `chambon2011_mu_i.rs`, eta = min(mu(I) p / |eps|, eta_max). Eq. 20's switch on mu_s p /
//! |eps| would hide the new branch behind the cap wherever the old curve would not yield.
//!
//! Runs as `jop2006_mu_i::mu_i_stress::<BarkerGrayMuIRheology>`.

use crate::systems::stress::Rheology;
use crate::systems::stress::chambon2011_mu_i::capped_state;
use crate::systems::stress::jop2006_mu_i::MuIRegularisation;
use crate::systems::stress::jop2006_mu_i::{GranularLaw, GranularState, MuIRheology};
use bevy_ecs::prelude::*;

/// The constants of a `MuI(regularisation: BarkerGray2017(..))` material.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct BarkerGrayMuIRheology {
    /// Jop's curve above I_N, the grains and eta_max (`viscosity_cap`).
    pub jop: MuIRheology,
    pub alpha: f64,
    /// I_N, where Jop's curve turns well-posed.
    pub threshold: f64,
    /// A of the low-I branch.
    pub scale: f64,
}

/// C(I) of eq. 3.9 for a friction `mu` and nu = I mu' / mu: positive where the equations are
/// ill-posed.
pub fn ill_posedness(mu: f64, nu: f64) -> f64 {
    4.0 * nu * nu - 4.0 * nu + mu * mu * (1.0 - 0.5 * nu).powi(2)
}

/// C(I) of Jop's curve.
fn jop_ill_posedness(mu_s: f64, mu_2: f64, i0: f64, i: f64) -> f64 {
    let mu = mu_s + (mu_2 - mu_s) / (i0 / i + 1.0);
    let slope = (mu_2 - mu_s) * i0 / (i + i0).powi(2);
    ill_posedness(mu, i * slope / mu)
}

/// I_N: the lowest I at which Jop's curve is well-posed (C changes sign), found by stepping
/// up from 1e-9 I0 by factors of 1.1 to I = 1000 I0 and bisecting the first bracket;
/// `None` if it is ill-posed over that whole range.
pub fn well_posed_threshold(mu_s: f64, mu_2: f64, i0: f64) -> Option<f64> {
    let c = |i: f64| jop_ill_posedness(mu_s, mu_2, i0, i);
    let (mut low, mut high) = (1e-9 * i0, 1e-9 * i0);
    while c(high) >= 0.0 {
        low = high;
        high *= 1.1;
        if high > 1e3 * i0 {
            return None;
        }
    }
    if low == high {
        // Well-posed from the start: nothing to regularise.
        return None;
    }
    for _ in 0..60 {
        let middle = (low * high).sqrt();
        if c(middle) >= 0.0 {
            low = middle;
        } else {
            high = middle;
        }
    }
    Some(high)
}

impl BarkerGrayMuIRheology {
    /// The constants of a Barker & Gray `rheology` in a material of bulk density
    /// `bulk_density`; `None` for another rheology or a curve without I_N (scene validation
    /// refuses those).
    pub fn new(rheology: &Rheology, bulk_density: f64) -> Option<Self> {
        let Rheology::MuI(mu_i) = rheology else {
            return None;
        };
        let MuIRegularisation::BarkerGray2017 { alpha } = mu_i.regularisation else {
            return None;
        };
        Self::with_alpha(mu_i.constants(bulk_density), alpha)
    }

    /// Jop's curve `jop` regularised below its I_N with `alpha`; `None` without I_N.
    pub fn with_alpha(jop: MuIRheology, alpha: f64) -> Option<Self> {
        let threshold = well_posed_threshold(jop.mu_s, jop.mu_2, jop.i0)?;
        let scale = threshold * (alpha / jop.friction(threshold).powi(2)).exp();
        Some(Self {
            jop,
            alpha,
            threshold,
            scale,
        })
    }

    /// mu(I): the low-I branch below I_N, Jop's curve above; 0 at I = 0.
    #[inline]
    pub fn friction(&self, inertial_number: f64) -> f64 {
        if inertial_number < self.threshold {
            (self.alpha / (self.scale / inertial_number).ln()).sqrt()
        } else {
            self.jop.friction(inertial_number)
        }
    }

    /// The inertial number of a steady uniform layer on a slope of friction tan theta, the
    /// inverse of the curve; below the curve's value at I_N it is the creep of the low-I
    /// branch, A exp(-alpha / tan^2 theta).
    pub fn steady_inertial_number(&self, tan_theta: f64) -> f64 {
        let j = &self.jop;
        if tan_theta < j.friction(self.threshold) {
            self.scale * (-self.alpha / (tan_theta * tan_theta)).exp()
        } else {
            j.i0 * (tan_theta - j.mu_s) / (j.mu_2 - tan_theta)
        }
    }
}

impl GranularLaw for BarkerGrayMuIRheology {
    #[inline]
    fn state(&self, p: f64, shear: f64) -> GranularState {
        capped_state(&self.jop, p, shear, |i| self.friction(i))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass_beads() -> BarkerGrayMuIRheology {
        let rheology: Rheology = ron::from_str("MuI(regularisation: BarkerGray2017())").unwrap();
        BarkerGrayMuIRheology::new(&rheology, 1500.0).unwrap()
    }

    #[test]
    fn glass_beads_turn_well_posed_at_i_n() {
        // Computed by hand (bisection of C in double precision): I_N = 0.0193501,
        // mu_J(I_N) = 0.398830, A = I_N exp(1.9 / 0.398830^2) = 2980.15.
        let r = glass_beads();
        assert!((r.threshold - 0.0193501).abs() < 1e-6, "I_N = {}", r.threshold);
        assert!((r.scale - 2980.15).abs() < 0.05, "A = {}", r.scale);
        let j = &r.jop;
        assert!(jop_ill_posedness(j.mu_s, j.mu_2, j.i0, 0.9 * r.threshold) > 0.0);
        assert!(jop_ill_posedness(j.mu_s, j.mu_2, j.i0, 1.1 * r.threshold) < 0.0);
    }

    #[test]
    fn friction_follows_the_low_branch_below_i_n_and_jop_above() {
        let r = glass_beads();
        // sqrt(1.9 / ln(2980.15 / 1e-3)) = 0.357005; at 1e-6: 0.295119.
        assert!((r.friction(1e-3) - 0.357005).abs() < 1e-6, "{}", r.friction(1e-3));
        assert!((r.friction(1e-6) - 0.295119).abs() < 1e-6, "{}", r.friction(1e-6));
        assert_eq!(r.friction(0.0), 0.0);
        assert_eq!(r.friction(0.1), r.jop.friction(0.1));
        let (below, above) = (r.friction(r.threshold * (1.0 - 1e-12)), r.friction(r.threshold));
        assert!(
            (below - above).abs() < 1e-10,
            "jump at I_N: {below} against {above}"
        );
    }

    #[test]
    fn the_low_branch_is_well_posed() {
        let r = glass_beads();
        let mut i = 1e-12;
        while i < r.threshold {
            let mu = r.friction(i);
            let nu = mu * mu / (2.0 * r.alpha);
            assert!(ill_posedness(mu, nu) < 0.0, "ill-posed at I = {i:e}");
            i *= 1.5;
        }
    }

    #[test]
    fn a_layer_below_mu_s_creeps_at_the_inverse_of_the_curve() {
        // At 19 deg: I = 2980.15 exp(-1.9 / tan^2 19 deg) = 3.2695e-4; mu(I) gives tan back.
        let r = glass_beads();
        let tan = 19f64.to_radians().tan();
        let i = r.steady_inertial_number(tan);
        assert!((i - 3.2695e-4).abs() < 1e-8, "I = {i:e}");
        assert!((r.friction(i) - tan).abs() < 1e-12);
        let i = r.steady_inertial_number(24.5f64.to_radians().tan());
        assert!((i - 0.10977).abs() < 5e-5, "I = {i}");
    }

    #[test]
    fn capped_like_chambon() {
        let r = glass_beads();
        assert_eq!(r.state(100.0, 0.0).viscosity, r.jop.viscosity_cap);
        assert_eq!(r.state(0.0, 1.0).viscosity, 0.0);
        // |eps| = 1 1/s at p = 100 Pa: I = 0.01 < I_N, mu = sqrt(1.9 / ln(298015)) = 0.388246,
        // eta = 38.8246 Pa s.
        let s = r.state(100.0, 1.0);
        assert!((s.inertial_number - 0.01).abs() < 1e-15);
        assert!((s.viscosity - 38.8246).abs() < 1e-3, "eta = {}", s.viscosity);
    }
}
