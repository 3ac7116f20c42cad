//! The mu(I) rheology of Jop, Forterre & Pouliquen (Nature 441, 2006), with the viscosity
//! cap of the reference (docs/physics.md, "mu(I) rheology"; thesis eq. 15-20):
//!   |eps| = sqrt(0.5 eps_ab eps_ab),   I = |eps| d / sqrt(p / rho_s),   rho_s = rho / phi,
//!   mu(I) = mu_s + (mu_2 - mu_s) / (I0 / I + 1),
//!   eta = eta_t                 where mu_s p / |eps| > eta_t (below yield, or at rest),
//!   eta = mu(I) p / |eps|       otherwise,
//! so that tau = eta eps and |tau| = eta |eps|. Guards: p <= 0 (the free surface, or a
//! particle without confinement) carries no stress, eta = 0; |eps| = 0 with p > 0 is at rest
//! and takes the cap. The friction factor mu = |tau| / p and the regime follow; where p <= 0
//! the friction factor is the I -> infinity limit mu_2 if the particle shears (gaseous),
//! and 0 if it does not.
//! Only material particles are evaluated, and at a wall the viscous operator uses the
//! material particle's own viscosity, unless walls hold a stress (`WallModel::Extrapolated`,
//! `ExtrapolatedShear`): then boundary particles are evaluated too, at their extrapolated
//! pressure and their strain rate (`systems/stress/strain_rate.rs` says which).
//!
//! The scene's `MuI(..)` ([`MuI`]) also chooses the regularisation, whose law runs in the same
//! system, [`mu_i_stress`]: `chambon2011_mu_i.rs` and `barker_gray2017_mu_i.rs`.

use crate::parameters::SolverParameters;
use crate::particles::{
    FlowRegimes, FrictionFactors, InertialNumbers, Kind, Kinds, Pressures, Regime, StrainRates,
    SymmetricTensor, Viscosities,
};
use crate::particles::ColumnRegistry;
use crate::schedule::{Assembly, Stage};
use crate::systems::CHUNK;
use crate::systems::stress::barker_gray2017_mu_i::{BarkerGrayMuIRheology, well_posed_threshold};
use crate::systems::stress::chambon2011_mu_i::ChambonMuIRheology;
use crate::systems::stress::{Rheology, RheologyModel, check_positive, strain_rate};
use bevy_ecs::prelude::*;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// `MuI(..)`: every constant defaults to the glass beads of Jop et al. 2006, so `MuI()` is
/// those beads; give a field to override it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MuI {
    /// Static (minimum, I -> 0) friction coefficient mu_s. Default: tan 20.9 deg = 0.38186.
    #[serde(default = "defaults::mu_s")]
    pub mu_s: f64,
    /// Limiting (maximum, I -> infinity) friction coefficient mu_2. Default: tan 32.76 deg
    /// = 0.64347.
    #[serde(default = "defaults::mu_2")]
    pub mu_2: f64,
    /// Inertial number I0 at which mu is halfway between mu_s and mu_2. Default: 0.279.
    #[serde(default = "defaults::i0")]
    pub i0: f64,
    /// Grain diameter d (m). Default: 0.002.
    #[serde(default = "defaults::grain_diameter")]
    pub grain_diameter: f64,
    /// Solid volume fraction phi: the grain density is rho / phi. Default: 0.6.
    #[serde(default = "defaults::solid_fraction")]
    pub solid_fraction: f64,
    /// Viscosity cap eta_t (Pa s) of eq. 20, and eta_max of the other regularisations.
    /// Default: 500.
    #[serde(default = "defaults::viscosity_cap")]
    pub viscosity_cap: f64,
    /// How the viscosity mu p / |eps|, which diverges as |eps| -> 0, is bounded (and,
    /// for `BarkerGray2017`, which friction curve holds at small I). Default: `Reference`.
    #[serde(default)]
    pub regularisation: MuIRegularisation,
}

/// How a mu(I) material's viscosity mu p / |eps| is kept finite where |eps| -> 0, all with
/// the `viscosity_cap` of the rheology.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub enum MuIRegularisation {
    /// The reference's eq. 20: eta = eta_t where mu_s p / |eps| > eta_t, mu(I) p / |eps|
    /// otherwise (this file).
    #[default]
    Reference,
    /// The maximum-viscosity regularisation of Chambon et al. (2011):
    /// eta = min(mu(I) p / |eps|, eta_max), continuous where eq. 20 jumps
    /// (`chambon2011_mu_i.rs`).
    Chambon2011,
    /// The partially regularised mu(I) of Barker & Gray (2017, JFM 828): below the inertial
    /// number I_N where Jop's curve turns ill-posed, mu(I) = sqrt(alpha / ln(A / I)), A set
    /// for continuity at I_N; eta = min(mu(I) p / |eps|, eta_max)
    /// (`barker_gray2017_mu_i.rs`).
    BarkerGray2017 {
        /// alpha of the low-I curve, in (0, 2) (the curve is well-posed only for alpha < 2).
        /// Default: 1.9 (Barker & Gray 2017).
        #[serde(default = "defaults::barker_gray_alpha")]
        alpha: f64,
    },
}

mod defaults {
    // Glass beads of Jop, Forterre & Pouliquen (2006), used for every case of the thesis.
    pub fn mu_s() -> f64 {
        20.9_f64.to_radians().tan()
    }
    pub fn mu_2() -> f64 {
        32.76_f64.to_radians().tan()
    }
    pub fn i0() -> f64 {
        0.279
    }
    pub fn grain_diameter() -> f64 {
        0.002
    }
    pub fn solid_fraction() -> f64 {
        0.6
    }
    pub fn viscosity_cap() -> f64 {
        500.0
    }
    pub fn barker_gray_alpha() -> f64 {
        1.9
    }
}

impl Default for MuI {
    /// The glass beads of Jop et al. 2006 with the reference's regularisation.
    fn default() -> Self {
        Self {
            mu_s: defaults::mu_s(),
            mu_2: defaults::mu_2(),
            i0: defaults::i0(),
            grain_diameter: defaults::grain_diameter(),
            solid_fraction: defaults::solid_fraction(),
            viscosity_cap: defaults::viscosity_cap(),
            regularisation: MuIRegularisation::Reference,
        }
    }
}

impl RheologyModel for MuI {
    fn check(&self) -> Result<(), (String, String)> {
        let fail = |field: &str, message: String| Err((field.to_string(), message));
        let MuI {
            mu_s, mu_2, i0, ..
        } = *self;
        if !(mu_s.is_finite() && mu_s > 0.0) {
            return fail("mu_s", format!("must be > 0, got {mu_s}"));
        }
        if !(mu_2.is_finite() && mu_2 > mu_s) {
            return fail("mu_2", format!("must exceed mu_s = {mu_s}, got {mu_2}"));
        }
        check_positive(&[
            ("i0", i0, ""),
            ("grain_diameter", self.grain_diameter, " m"),
            ("viscosity_cap", self.viscosity_cap, " Pa s"),
        ])?;
        let phi = self.solid_fraction;
        if !(phi > 0.0 && phi <= 1.0) {
            return fail("solid_fraction", format!("must lie in (0, 1], got {phi}"));
        }
        if let MuIRegularisation::BarkerGray2017 { alpha } = self.regularisation {
            if !(alpha > 0.0 && alpha < 2.0) {
                return fail("regularisation.alpha", format!("must lie in (0, 2), got {alpha}"));
            }
            if well_posed_threshold(mu_s, mu_2, i0).is_none() {
                return fail(
                    "regularisation",
                    format!(
                        "Jop's curve with mu_s = {mu_s}, mu_2 = {mu_2}, I0 = {i0} is nowhere well-posed: there is no I_N to regularise below"
                    ),
                );
            }
        }
        Ok(())
    }

    fn install(&self, slot: &mut Assembly) {
        let constants = self.constants(slot.params.density);
        let schedule = &mut *slot.schedule;
        match self.regularisation {
            MuIRegularisation::Reference => {
                slot.world.insert_resource(constants);
                schedule.add(Stage::Stress, "mu(I) stress", mu_i_stress::<MuIRheology>);
            }
            MuIRegularisation::Chambon2011 => {
                slot.world.insert_resource(ChambonMuIRheology(constants));
                schedule.add(
                    Stage::Stress,
                    "mu(I) stress, Chambon et al. 2011 cap",
                    mu_i_stress::<ChambonMuIRheology>,
                );
            }
            MuIRegularisation::BarkerGray2017 { alpha } => {
                let law = BarkerGrayMuIRheology::with_alpha(constants, alpha).expect("scene validation found I_N");
                slot.world.insert_resource(law);
                schedule.add(
                    Stage::Stress,
                    "mu(I) stress, Barker & Gray 2017 partial regularisation",
                    mu_i_stress::<BarkerGrayMuIRheology>,
                );
            }
        }
        let (world, n) = (&mut *slot.world, slot.particles);
        ColumnRegistry::insert(world, StrainRates(vec![SymmetricTensor::default(); n]));
        ColumnRegistry::insert(world, Viscosities(vec![self.viscosity_cap; n]));
        ColumnRegistry::insert(world, FrictionFactors(vec![0.0; n]));
        ColumnRegistry::insert(world, InertialNumbers(vec![0.0; n]));
        ColumnRegistry::insert(world, FlowRegimes(vec![Regime::QuasiStatic; n]));
        schedule.add(Stage::StrainRate, "strain rate", strain_rate::strain_rate);
    }

    fn initial_viscosity(&self) -> f64 {
        self.viscosity_cap
    }
}

impl MuI {
    /// The law's constants in a material of bulk density `bulk_density` (kg/m^3).
    pub fn constants(&self, bulk_density: f64) -> MuIRheology {
        MuIRheology {
            mu_s: self.mu_s,
            mu_2: self.mu_2,
            i0: self.i0,
            grain_diameter: self.grain_diameter,
            solid_fraction: self.solid_fraction,
            grain_density: bulk_density / self.solid_fraction,
            viscosity_cap: self.viscosity_cap,
        }
    }
}

/// The rheology's constants ([`MuI`]), with the grain density resolved.
#[derive(Resource, Clone, Debug, PartialEq)]
pub struct MuIRheology {
    pub mu_s: f64,
    pub mu_2: f64,
    pub i0: f64,
    /// Grain diameter d (m).
    pub grain_diameter: f64,
    /// Solid volume fraction phi.
    pub solid_fraction: f64,
    /// Grain density rho_s = rho / phi (kg/m^3).
    pub grain_density: f64,
    /// eta_t (Pa s).
    pub viscosity_cap: f64,
}

/// What the rheology gives one particle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GranularState {
    pub viscosity: f64,
    pub friction: f64,
    pub inertial_number: f64,
    pub regime: Regime,
}

impl MuIRheology {
    /// The constants of a mu(I) `rheology` in a material of bulk density `bulk_density`;
    /// `None` for another rheology.
    pub fn new(rheology: &Rheology, bulk_density: f64) -> Option<Self> {
        match rheology {
            Rheology::MuI(mu_i) => Some(mu_i.constants(bulk_density)),
            _ => None,
        }
    }

    /// mu(I) (eq. 16); `f64::INFINITY` gives mu_2.
    #[inline]
    pub fn friction(&self, inertial_number: f64) -> f64 {
        self.mu_s + (self.mu_2 - self.mu_s) / (self.i0 / inertial_number + 1.0)
    }

    /// The regime of a friction factor.
    #[inline]
    pub fn regime(&self, friction: f64) -> Regime {
        if friction <= self.mu_s {
            Regime::QuasiStatic
        } else if friction < self.mu_2 {
            Regime::Dense
        } else {
            Regime::Gaseous
        }
    }

    /// eta, mu, I and the regime at pressure `p` (Pa) and strain-rate norm `shear` (1/s).
    #[inline]
    pub fn state(&self, p: f64, shear: f64) -> GranularState {
        let m = self;
        if p <= 0.0 {
            return self.unconfined(shear);
        }
        let inertial_number = shear * m.grain_diameter / (p / self.grain_density).sqrt();
        let (viscosity, friction) = if m.mu_s * p > m.viscosity_cap * shear {
            (m.viscosity_cap, m.viscosity_cap * shear / p)
        } else {
            let friction = self.friction(inertial_number);
            (friction * p / shear, friction)
        };
        GranularState {
            viscosity,
            friction,
            inertial_number,
            regime: self.regime(friction),
        }
    }

    /// A particle without confinement (p <= 0) carries no stress; its friction factor is
    /// the I -> infinity limit mu_2 if it shears (gaseous), 0 if it does not.
    #[inline]
    pub fn unconfined(&self, shear: f64) -> GranularState {
        let sheared = shear > 0.0;
        let friction = if sheared { self.mu_2 } else { 0.0 };
        GranularState {
            viscosity: 0.0,
            friction,
            inertial_number: if sheared { f64::INFINITY } else { 0.0 },
            regime: self.regime(friction),
        }
    }
}

/// A mu(I) law: what it gives one particle at pressure `p` (Pa) and strain-rate norm
/// `shear` (1/s). Each regularisation implements it and runs as [`mu_i_stress`] over it.
pub trait GranularLaw: Resource {
    fn state(&self, p: f64, shear: f64) -> GranularState;
}

impl GranularLaw for MuIRheology {
    #[inline]
    fn state(&self, p: f64, shear: f64) -> GranularState {
        MuIRheology::state(self, p, shear)
    }
}

pub fn mu_i_stress<L: GranularLaw>(
    rheology: Res<L>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    pressures: Res<Pressures>,
    strain_rates: Res<StrainRates>,
    mut viscosities: ResMut<Viscosities>,
    mut frictions: ResMut<FrictionFactors>,
    mut inertial_numbers: ResMut<InertialNumbers>,
    mut regimes: ResMut<FlowRegimes>,
) {
    let walls_hold_stress = params.walls_hold_stress;
    write_states(
        |i| walls_hold_stress || kinds[i] == Kind::Material,
        &pressures,
        &strain_rates,
        &mut viscosities,
        &mut frictions,
        &mut inertial_numbers,
        &mut regimes,
        |p, shear| rheology.state(p, shear),
    );
}

/// Writes `state(p, |eps|)` of every `evaluated` particle (the material, and the boundary
/// particles where walls hold a stress) into the granular columns: the per-particle loop of
/// [`mu_i_stress`].
fn write_states(
    evaluated: impl Fn(usize) -> bool + Sync,
    pressures: &[f64],
    strain_rates: &[SymmetricTensor],
    viscosities: &mut [f64],
    frictions: &mut [f64],
    inertial_numbers: &mut [f64],
    regimes: &mut [Regime],
    state: impl Fn(f64, f64) -> GranularState + Sync,
) {
    viscosities
        .par_iter_mut()
        .zip(frictions.par_iter_mut())
        .zip(inertial_numbers.par_iter_mut())
        .zip(regimes.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, (((eta, mu), inertial), regime))| {
            if !evaluated(i) {
                return;
            }
            let state = state(pressures[i], strain_rates[i].norm());
            (*eta, *mu, *inertial, *regime) = (
                state.viscosity,
                state.friction,
                state.inertial_number,
                state.regime,
            );
        });
}

#[cfg(test)]
mod tests {
    use super::*;

    fn glass_beads() -> MuIRheology {
        MuIRheology::new(&Rheology::glass_beads(), 1500.0).unwrap()
    }

    #[test]
    fn friction_runs_from_mu_s_to_mu_2() {
        let r = glass_beads();
        let m = &r;
        assert!((r.friction(1e-12) - m.mu_s).abs() < 1e-9);
        assert_eq!(r.friction(f64::INFINITY), m.mu_2);
        assert!((r.friction(m.i0) - 0.5 * (m.mu_s + m.mu_2)).abs() < 1e-12);
    }

    #[test]
    fn steady_chute_inverts_to_i_theta() {
        // docs/physics.md: at 24.5 deg, tan theta = mu(I_theta) with I_theta = 0.10977.
        let r = glass_beads();
        let mu = r.friction(0.10977);
        assert!((mu - 24.5_f64.to_radians().tan()).abs() < 1e-4, "mu = {mu}");
    }

    #[test]
    fn guards_give_finite_viscosities() {
        let r = glass_beads();
        let at_rest = r.state(100.0, 0.0);
        assert_eq!(at_rest.viscosity, r.viscosity_cap);
        assert_eq!(at_rest.regime, Regime::QuasiStatic);
        let unconfined = r.state(0.0, 5.0);
        assert_eq!((unconfined.viscosity, unconfined.regime), (0.0, Regime::Gaseous));
        assert_eq!(r.state(0.0, 0.0).viscosity, 0.0);
        let flowing = r.state(100.0, 50.0);
        assert_eq!(flowing.regime, Regime::Dense);
        assert!((flowing.viscosity * 50.0 / 100.0 - flowing.friction).abs() < 1e-12);
    }
}
