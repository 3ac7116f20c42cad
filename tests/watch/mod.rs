//! The weakly compressible bound that the hard cases of `stability.rs` and `chute.rs` share,
//! checked at every step of their runs.

use talus::Simulation;
use talus::particles::{ContinuityDensities, Kind, Kinds, NumberDensities};

/// Largest n/n0 - 1 of a material particle now, of the density that feeds the equation of
/// state (the continuity density where the scene integrates it, else n*).
pub fn compression(sim: &Simulation) -> f64 {
    let n0 = sim.parameters().lattice.n0;
    let kinds = sim.column::<Kinds>().unwrap();
    let summation = sim.column::<NumberDensities>().unwrap();
    let densities = sim.column::<ContinuityDensities>().unwrap_or(summation);
    densities
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .fold(0.0, |worst, (n, _)| f64::max(worst, n / n0 - 1.0))
}

/// The bound (docs/physics.md): n/n0 - 1 below 1 % for every material particle at every step,
/// `worst` being the largest `compression` a run saw.
pub fn assert_weakly_compressible(name: &str, worst: f64) {
    assert!(
        worst < 0.01,
        "{name}: compressed by {:.2} % (bound 1 %)",
        100.0 * worst
    );
}
