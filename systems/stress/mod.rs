//! The `StrainRate` and `Stress` stages: the stress slot. The scene's rheology chooses which
//! system fills it; each rheology writes the effective viscosity eta of every particle into
//! `Viscosities`, which the predictor turns into the stress divergence.
//!
//! A rheology is one file here, named after its model and paper: its parameters (the
//! scene's `material.rheology` variant, with their defaults), their range checks, its
//! system, its viscosity at the start and what it installs, through [`RheologyModel`]; and
//! one line in [`Rheology`]'s list below. `docs/extending.md` walks through adding one.

crate::struct_variants! {
    /// The rheology scheduled in the stress slot: a scene's `material.rheology`. `Inviscid`
    /// has no deviatoric stress: neither strain-rate nor stress systems are scheduled.
    pub enum Rheology: dyn RheologyModel [Inviscid] {
        Newtonian(newtonian::Newtonian),
        MuI(jop2006_mu_i::MuI),
        Bingham(papanastasiou1987_bingham::Bingham),
        HerschelBulkley(herschel_bulkley1926_papanastasiou::HerschelBulkley),
        PowerLaw(power_law::PowerLaw),
    }
}

// The regularisations of `MuI`, chosen by its `regularisation` field, and the strain rate.
pub mod barker_gray2017_mu_i;
pub mod chambon2011_mu_i;
pub mod strain_rate;

use crate::parameters::SolverParameters;
use crate::particles::{ColumnRegistry, Kind, Kinds, StrainRates, SymmetricTensor, Viscosities};
use crate::schedule::{Assembly, Stage};
use crate::systems::CHUNK;
use crate::systems::motion::ViscosityMean;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// What a rheology's parameters provide.
pub trait RheologyModel {
    /// Range checks: the offending field, relative to `material.rheology`, and why.
    fn check(&self) -> Result<(), (String, String)>;
    /// Inserts the law's resources and the columns it writes, and schedules its system in
    /// `Stage::Stress` (and the strain rate in `Stage::StrainRate` if it needs eps).
    fn install(&self, slot: &mut Assembly);
    /// The largest viscosity the law gives at the start (Pa s), against which a fixed time
    /// step is checked before the run.
    fn initial_viscosity(&self) -> f64;
    /// The pair viscosity the law is measured with (why: `systems/motion/viscous_solve.rs`):
    /// harmonic for yield-stress fluids, arithmetic otherwise.
    fn viscosity_mean(&self) -> ViscosityMean {
        ViscosityMean::Arithmetic
    }
}

/// The range check that each `(field, value, unit)` is finite and > 0.
pub fn check_positive(fields: &[(&str, f64, &str)]) -> Result<(), (String, String)> {
    for &(name, value, unit) in fields {
        if !(value.is_finite() && value > 0.0) {
            return Err((name.into(), format!("must be > 0{unit}, got {value}")));
        }
    }
    Ok(())
}

impl Assembly<'_> {
    /// The columns, the strain-rate system and the stress system `name` of a law eta(|eps|),
    /// every particle starting at its viscosity at rest.
    pub fn add_shear_rate_law<L: ShearRateLaw>(&mut self, law: L, name: &'static str) {
        let n = self.particles;
        ColumnRegistry::insert(self.world, StrainRates(vec![SymmetricTensor::default(); n]));
        ColumnRegistry::insert(self.world, Viscosities(vec![law.viscosity(0.0); n]));
        self.world.insert_resource(law);
        self.schedule
            .add(Stage::StrainRate, "strain rate", strain_rate::strain_rate);
        self.schedule.add(Stage::Stress, name, shear_rate_stress::<L>);
    }
}

impl Rheology {
    /// Installs the `StrainRate` and `Stress` stages: the rheology's columns and resources,
    /// and its systems. `Inviscid` adds nothing.
    pub fn install(&self, a: &mut Assembly) {
        if let Some(law) = self.params() {
            law.install(a);
        }
    }

    /// The range checks of the rheology's parameters: the offending field's path and why.
    pub fn check(&self) -> Result<(), (String, String)> {
        self.params().map_or(Ok(()), |law| {
            law.check()
                .map_err(|(field, message)| (format!("material.rheology.{field}"), message))
        })
    }

    /// The largest viscosity the rheology gives at the start (Pa s).
    pub fn initial_viscosity(&self) -> f64 {
        self.params().map_or(0.0, |law| law.initial_viscosity())
    }

    /// The pair viscosity the rheology is measured with.
    pub fn viscosity_mean(&self) -> ViscosityMean {
        self.params()
            .map_or(ViscosityMean::Arithmetic, |law| law.viscosity_mean())
    }

    /// The mu(I) rheology of glass beads (Jop et al. 2006), every constant at its default.
    pub fn glass_beads() -> Rheology {
        Rheology::MuI(jop2006_mu_i::MuI::default())
    }
}

/// A rheology whose viscosity depends on the strain-rate norm |eps| alone (Bingham,
/// Herschel-Bulkley): its constants are a resource, and [`shear_rate_stress`] fills the slot.
pub trait ShearRateLaw: Resource {
    /// eta (Pa s) at |eps| = `shear` (1/s).
    fn viscosity(&self, shear: f64) -> f64;
}

/// The stress slot of a [`ShearRateLaw`]: eta = law(|eps|) on every material particle (at a
/// wall the viscous operator uses the material particle's own viscosity), and on boundary
/// particles too where walls hold a stress (`WallModel::Extrapolated`, `ExtrapolatedShear`).
pub fn shear_rate_stress<L: ShearRateLaw>(
    law: Res<L>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    strain_rates: Res<StrainRates>,
    mut viscosities: ResMut<Viscosities>,
) {
    viscosities
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, eta)| {
            if kinds[i] == Kind::Material || params.walls_hold_stress {
                *eta = law.viscosity(strain_rates[i].norm());
            }
        });
}
