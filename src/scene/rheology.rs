//! The rheologies a scene may choose for its material.

use super::ViscosityMean;
use super::defaults;
use serde::{Deserialize, Serialize};

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum Rheology {
    /// No deviatoric stress: neither strain-rate nor stress systems are scheduled.
    Inviscid,
    /// Constant dynamic viscosity (Pa s), e.g. 1.0e-3 for water.
    Newtonian { viscosity: f64 },
    /// The mu(I) rheology of Jop, Forterre & Pouliquen (2006) with the reference's viscosity
    /// cap (physics.md, "mu(I) rheology"; eq. 15-20). Every constant defaults to the glass
    /// beads of Jop et al. 2006, so `MuI()` is those beads; give a field to override it.
    MuI {
        /// Static (minimum, I -> 0) friction coefficient mu_s. Default: tan 20.9 deg = 0.38186.
        #[serde(default = "defaults::mu_s")]
        mu_s: f64,
        /// Limiting (maximum, I -> infinity) friction coefficient mu_2. Default: tan 32.76 deg
        /// = 0.64347.
        #[serde(default = "defaults::mu_2")]
        mu_2: f64,
        /// Inertial number I0 at which mu is halfway between mu_s and mu_2. Default: 0.279.
        #[serde(default = "defaults::i0")]
        i0: f64,
        /// Grain diameter d (m). Default: 0.002.
        #[serde(default = "defaults::grain_diameter")]
        grain_diameter: f64,
        /// Solid volume fraction phi: the grain density is rho / phi. Default: 0.6.
        #[serde(default = "defaults::solid_fraction")]
        solid_fraction: f64,
        /// Viscosity cap eta_t (Pa s) of eq. 20, and eta_max of the other regularisations.
        /// Default: 500.
        #[serde(default = "defaults::viscosity_cap")]
        viscosity_cap: f64,
        /// How the viscosity mu p / |eps|, which diverges as |eps| -> 0, is bounded (and,
        /// for `BarkerGray2017`, which friction curve holds at small I). Default: `Reference`.
        #[serde(default)]
        regularisation: MuIRegularisation,
    },
    /// Bingham plastic with the regularisation of Papanastasiou (1987):
    /// eta = eta_p + tau_y (1 - exp(-m |eps|)) / |eps|, eta_p + tau_y m at rest
    /// (`systems/stress/papanastasiou1987_bingham.rs`). Every field must be given.
    Bingham {
        /// Plastic viscosity eta_p (Pa s), >= 0.
        plastic_viscosity: f64,
        /// Yield stress tau_y (Pa), >= 0.
        yield_stress: f64,
        /// Papanastasiou's exponent m (s), > 0: the regularised law departs from Bingham's
        /// where |eps| is below a few 1 / m.
        regularisation: f64,
    },
    /// Herschel-Bulkley (1926) fluid with the same Papanastasiou regularisation, capped:
    /// eta = min(K |eps|^(n-1) + tau_y (1 - exp(-m |eps|)) / |eps|, eta_max)
    /// (`systems/stress/herschel_bulkley1926_papanastasiou.rs`). Every field must be given.
    HerschelBulkley {
        /// Consistency K (Pa s^n), > 0.
        consistency: f64,
        /// Flow index n, > 0 (n < 1 shear-thinning, n = 1 Bingham).
        flow_index: f64,
        /// Yield stress tau_y (Pa), >= 0.
        yield_stress: f64,
        /// Papanastasiou's exponent m (s), > 0.
        regularisation: f64,
        /// eta_max (Pa s), > 0: bounds the power law's divergence at rest when n < 1.
        viscosity_cap: f64,
    },
}

/// How a mu(I) material's viscosity mu p / |eps| is kept finite where |eps| -> 0, all with
/// the `viscosity_cap` of the rheology.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MuIRegularisation {
    /// The reference's eq. 20: eta = eta_t where mu_s p / |eps| > eta_t, mu(I) p / |eps|
    /// otherwise (`systems/stress/jop2006_mu_i.rs`).
    #[default]
    Reference,
    /// The maximum-viscosity regularisation of Chambon et al. (2011):
    /// eta = min(mu(I) p / |eps|, eta_max), continuous where eq. 20 jumps
    /// (`systems/stress/chambon2011_mu_i.rs`).
    Chambon2011,
    /// The partially regularised mu(I) of Barker & Gray (2017, JFM 828): below the inertial
    /// number I_N where Jop's curve turns ill-posed, mu(I) = sqrt(alpha / ln(A / I)), A set
    /// for continuity at I_N; eta = min(mu(I) p / |eps|, eta_max)
    /// (`systems/stress/barker_gray2017_mu_i.rs`).
    BarkerGray2017 {
        /// alpha of the low-I curve, in (0, 2) (the curve is well-posed only for alpha < 2).
        /// Default: 1.9 (Barker & Gray 2017).
        #[serde(default = "defaults::barker_gray_alpha")]
        alpha: f64,
    },
}

impl Rheology {
    /// The pair viscosity the rheology is measured with: harmonic for the yield-stress
    /// fluids, arithmetic otherwise (why, with the measurements:
    /// `systems/motion/viscous_solve.rs`).
    pub fn viscosity_mean(&self) -> ViscosityMean {
        match self {
            Rheology::Bingham { .. } | Rheology::HerschelBulkley { .. } => ViscosityMean::Harmonic,
            _ => ViscosityMean::Arithmetic,
        }
    }

    /// The mu(I) rheology of glass beads (Jop et al. 2006), every constant at its default.
    pub fn glass_beads() -> Rheology {
        ron::from_str("MuI()").expect("every mu(I) field has a default")
    }
}
