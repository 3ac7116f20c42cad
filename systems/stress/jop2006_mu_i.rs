//! The mu(I) rheology of Jop, Forterre & Pouliquen (Nature 441, 2006), with the viscosity
//! cap of the reference (physics.md, "mu(I) rheology"; thesis eq. 15-20):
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
//! Reads: MuIRheology, SolverParameters, Kinds, Pressures (p^k, from the previous step), StrainRates. Writes:
//! Viscosities, FrictionFactors, InertialNumbers, FlowRegimes (material particles).

use crate::parameters::SolverParameters;
use crate::particles::{
    FlowRegimes, FrictionFactors, InertialNumbers, Kind, Kinds, Pressures, Regime, StrainRates,
    SymmetricTensor, Viscosities,
};
use crate::scene::Rheology;
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// The rheology's constants (scene `Rheology::MuI`), with the grain density resolved.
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
        let Rheology::MuI {
            mu_s,
            mu_2,
            i0,
            grain_diameter,
            solid_fraction,
            viscosity_cap,
            ..
        } = *rheology
        else {
            return None;
        };
        Some(Self {
            mu_s,
            mu_2,
            i0,
            grain_diameter,
            solid_fraction,
            grain_density: bulk_density / solid_fraction,
            viscosity_cap,
        })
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
        // physics.md: at 24.5 deg, tan theta = mu(I_theta) with I_theta = 0.10977.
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
