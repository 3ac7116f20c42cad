//! Stage 3: the stress slot. The scene's rheology chooses which system fills it; each
//! rheology lives in a file named after its model (and paper, where there is one) and writes
//! the effective viscosity eta of every particle into `Viscosities`, which the predictor
//! turns into the stress divergence. A new rheology adds a file here, a variant to
//! `scene::Rheology`, and one arm each to [`install`] and [`initial_viscosity`]; no other
//! system changes.

pub mod barker_gray2017_mu_i;
pub mod chambon2011_mu_i;
pub mod herschel_bulkley1926_papanastasiou;
pub mod jop2006_mu_i;
pub mod newtonian;
pub mod papanastasiou1987_bingham;
pub mod strain_rate;

use crate::parameters::SolverParameters;
use crate::particles::{
    ColumnRegistry, FlowRegimes, FrictionFactors, InertialNumbers, Kind, Kinds, Regime, StrainRates,
    SymmetricTensor, Viscosities,
};
use crate::scene::{MuIRegularisation, Rheology};
use crate::schedule::{Stage, StepSchedule};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use rayon::prelude::*;

/// Adds the rheology's columns to `world` and its systems to the stress slot of `schedule`.
/// `Inviscid` adds nothing.
pub fn install(
    rheology: &Rheology,
    bulk_density: f64,
    particles: usize,
    world: &mut World,
    schedule: &mut StepSchedule,
) {
    match *rheology {
        Rheology::Inviscid => {}
        Rheology::Newtonian { viscosity } => {
            world.insert_resource(newtonian::NewtonianViscosity(viscosity));
            ColumnRegistry::insert(world, Viscosities(vec![viscosity; particles]));
            schedule.add(Stage::Stress, "newtonian stress", newtonian::newtonian_stress);
        }
        Rheology::MuI {
            viscosity_cap,
            ref regularisation,
            ..
        } => {
            let constants = jop2006_mu_i::MuIRheology::new(rheology, bulk_density).expect("a mu(I) rheology");
            match regularisation {
                MuIRegularisation::Reference => {
                    world.insert_resource(constants);
                    schedule.add(
                        Stage::Stress,
                        "mu(I) stress",
                        jop2006_mu_i::mu_i_stress::<jop2006_mu_i::MuIRheology>,
                    );
                }
                MuIRegularisation::Chambon2011 => {
                    world.insert_resource(chambon2011_mu_i::ChambonMuIRheology(constants));
                    schedule.add(
                        Stage::Stress,
                        "mu(I) stress, Chambon et al. 2011 cap",
                        jop2006_mu_i::mu_i_stress::<chambon2011_mu_i::ChambonMuIRheology>,
                    );
                }
                MuIRegularisation::BarkerGray2017 { .. } => {
                    let law = barker_gray2017_mu_i::BarkerGrayMuIRheology::new(rheology, bulk_density)
                        .expect("scene validation found I_N");
                    world.insert_resource(law);
                    schedule.add(
                        Stage::Stress,
                        "mu(I) stress, Barker & Gray 2017 partial regularisation",
                        jop2006_mu_i::mu_i_stress::<barker_gray2017_mu_i::BarkerGrayMuIRheology>,
                    );
                }
            }
            let at_rest = viscosity_cap;
            ColumnRegistry::insert(world, StrainRates(vec![SymmetricTensor::default(); particles]));
            ColumnRegistry::insert(world, Viscosities(vec![at_rest; particles]));
            ColumnRegistry::insert(world, FrictionFactors(vec![0.0; particles]));
            ColumnRegistry::insert(world, InertialNumbers(vec![0.0; particles]));
            ColumnRegistry::insert(world, FlowRegimes(vec![Regime::QuasiStatic; particles]));
            schedule.add(Stage::StrainRate, "strain rate", strain_rate::strain_rate);
        }
        Rheology::Bingham {
            plastic_viscosity,
            yield_stress,
            regularisation,
        } => {
            let law = papanastasiou1987_bingham::BinghamRheology {
                plastic_viscosity,
                yield_stress,
                regularisation,
            };
            install_shear_rate_law(world, schedule, particles, law, "Bingham stress");
        }
        Rheology::HerschelBulkley {
            consistency,
            flow_index,
            yield_stress,
            regularisation,
            viscosity_cap,
        } => {
            let law = herschel_bulkley1926_papanastasiou::HerschelBulkleyRheology {
                consistency,
                flow_index,
                yield_stress,
                regularisation,
                viscosity_cap,
            };
            install_shear_rate_law(world, schedule, particles, law, "Herschel-Bulkley stress");
        }
    }
}

/// The columns, the strain-rate system and the stress system `name` of a law eta(|eps|),
/// every particle starting at its viscosity at rest.
fn install_shear_rate_law<L: ShearRateLaw>(
    world: &mut World,
    schedule: &mut StepSchedule,
    particles: usize,
    law: L,
    name: &'static str,
) {
    ColumnRegistry::insert(world, StrainRates(vec![SymmetricTensor::default(); particles]));
    ColumnRegistry::insert(world, Viscosities(vec![law.viscosity(0.0); particles]));
    world.insert_resource(law);
    schedule.add(Stage::StrainRate, "strain rate", strain_rate::strain_rate);
    schedule.add(Stage::Stress, name, shear_rate_stress::<L>);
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
///
/// Reads: L, SolverParameters, Kinds, StrainRates. Writes: Viscosities.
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

/// The largest viscosity the rheology gives at the start (Pa s), for checking a fixed time
/// step against the viscous limit before the run.
pub fn initial_viscosity(rheology: &Rheology) -> f64 {
    match *rheology {
        Rheology::Inviscid => 0.0,
        Rheology::Newtonian { viscosity } => viscosity,
        Rheology::MuI { viscosity_cap, .. } => viscosity_cap,
        Rheology::Bingham {
            plastic_viscosity,
            yield_stress,
            regularisation,
        } => plastic_viscosity + yield_stress * regularisation,
        Rheology::HerschelBulkley {
            consistency,
            flow_index,
            yield_stress,
            regularisation,
            viscosity_cap,
        } => herschel_bulkley1926_papanastasiou::HerschelBulkleyRheology {
            consistency,
            flow_index,
            yield_stress,
            regularisation,
            viscosity_cap,
        }
        .viscosity(0.0),
    }
}
