//! Checks and recording at the end of a step, and the probes that sample the flow.
pub mod bottom_pressure;
pub mod depth_profile;
pub mod guard;
pub mod pressure_sensor;
pub mod record;
pub mod runout;
pub mod surface_profile;
pub mod vertical_section;

use crate::parameters::SimClock;
use crate::particles::{FrictionFactors, InertialNumbers, Kind, Kinds, StrainRates, Viscosities};
use crate::schedule::{Assembly, Stage};
use bevy_ecs::prelude::*;
use bevy_ecs::system::SystemParam;
use serde::{Deserialize, Serialize};

/// Installs the `Output` stage's checks: the blow-up guard.
pub fn install(a: &mut Assembly) {
    a.schedule
        .add(Stage::Output, "blow-up guard", guard::guard_blow_up);
}

/// Indices of the material particles, in column order (a fixed order: sums over them do not
/// depend on the thread count).
pub fn material(kinds: &Kinds) -> impl Iterator<Item = usize> + '_ {
    (0..kinds.len()).filter(|&i| kinds[i] == Kind::Material)
}

/// The columns of the stress slot a probe reads, where the scene's rheology writes them.
#[derive(SystemParam)]
pub struct StressColumns<'w> {
    viscosities: Option<Res<'w, Viscosities>>,
    strain_rates: Option<Res<'w, StrainRates>>,
    frictions: Option<Res<'w, FrictionFactors>>,
    inertial_numbers: Option<Res<'w, InertialNumbers>>,
}

impl StressColumns<'_> {
    /// Shear stress tau_xy = eta eps_xy and |tau| = eta |eps| (eq. 18-19), friction factor mu
    /// and inertial number I of particle `i`; NaN for what the rheology does not provide.
    pub fn values(&self, i: usize) -> [f64; 4] {
        let (tau_xy, tau) = match (&self.viscosities, &self.strain_rates) {
            (Some(eta), Some(eps)) => (eta[i] * eps[i].xy, eta[i] * eps[i].norm()),
            _ => (f64::NAN, f64::NAN),
        };
        [
            tau_xy,
            tau,
            self.frictions.as_ref().map_or(f64::NAN, |m| m[i]),
            self.inertial_numbers.as_ref().map_or(f64::NAN, |n| n[i]),
        ]
    }
}

/// The listed times of a snapshot probe, and the times its snapshots were taken.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SnapshotTimes {
    /// Requested times (s), ascending.
    pub times: Vec<f64>,
    /// Time each snapshot was taken (s): the first step at or after its requested time; NaN
    /// until taken.
    pub taken: Vec<f64>,
    next: usize,
}

impl SnapshotTimes {
    pub fn new(times: &[f64]) -> Self {
        Self {
            times: times.to_vec(),
            taken: vec![f64::NAN; times.len()],
            next: 0,
        }
    }

    /// The next snapshot due at the clock's time, marked as taken now; call until `None`
    /// (several listed times may fall in one step).
    pub fn due(&mut self, clock: &SimClock) -> Option<usize> {
        let tolerance = 1e-9 * clock.time.abs().max(1.0);
        let k = self.next;
        (k < self.times.len() && self.times[k] <= clock.time + tolerance).then(|| {
            self.taken[k] = clock.time;
            self.next += 1;
            k
        })
    }
}

/// Per-bin sums of a few quantities over the particles of one snapshot, and how many finite
/// values went into each (bins times quantities, flat).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BinnedMeans {
    quantities: usize,
    sums: Vec<f64>,
    counts: Vec<u64>,
}

impl BinnedMeans {
    pub fn new(bins: usize, quantities: usize) -> Self {
        Self {
            quantities,
            sums: vec![0.0; bins * quantities],
            counts: vec![0; bins * quantities],
        }
    }

    pub fn quantities(&self) -> usize {
        self.quantities
    }

    pub fn bins(&self) -> usize {
        self.sums.len() / self.quantities
    }

    /// Adds `value` to quantity `q` of `bin` if it is finite (I is infinite where p = 0).
    pub fn add(&mut self, bin: usize, q: usize, value: f64) {
        if value.is_finite() {
            self.sums[bin * self.quantities + q] += value;
            self.counts[bin * self.quantities + q] += 1;
        }
    }

    /// How many finite values of quantity `q` went into `bin`.
    pub fn count(&self, bin: usize, q: usize) -> u64 {
        self.counts[bin * self.quantities + q]
    }

    /// Sum of quantity `q` in `bin` (0 if no value went in).
    pub fn sum(&self, bin: usize, q: usize) -> f64 {
        self.sums[bin * self.quantities + q]
    }

    /// Mean of quantity `q` in `bin`, if any value went in.
    pub fn mean(&self, bin: usize, q: usize) -> Option<f64> {
        let k = bin * self.quantities + q;
        (self.counts[k] > 0).then(|| self.sums[k] / self.counts[k] as f64)
    }
}
