//! The scattered cloud of particles that the unit tests of the operator and of its solve
//! run on, and the sums they check against.

use super::ViscousOperator;
use crate::grid::NeighbourGrid;
use crate::kernel::{Kernel, LatticeConstants};
use crate::particles::Kind;
use glam::DVec2;

/// Particles jittered off a 16 x 16 lattice of spacing 1 cm, periodic in x, the bottom
/// five rows boundary particles, with viscosities spread over four decades; r_e = 4 cm.
pub(super) struct Cloud {
    positions: Vec<DVec2>,
    pub(super) kinds: Vec<Kind>,
    eta: Vec<f64>,
    wall_offsets: Vec<DVec2>,
    pub(super) grid: NeighbourGrid,
    /// The operator's form: `ViscousOperator::projection`.
    projection: Option<f64>,
}

/// The two forms of the operator: the Laplacian, and the projected one with the factor
/// of the square lattice at r_e = 4 DL.
pub(super) fn forms() -> [Option<f64>; 2] {
    [None, Some(LatticeConstants::new(0.01, RE).projection_factor())]
}

/// A fixed pseudo-random number in [0, 1) for index `k`.
fn hash(k: usize) -> f64 {
    ((k as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0)
}

pub(super) const RE: f64 = 0.04;
/// (2 D_m / (lambda n0)) dt / rho for a step far beyond the explicit limit.
pub(super) const C: f64 = 50.0;

impl Cloud {
    pub(super) fn new(projection: Option<f64>) -> Self {
        let (mut positions, mut kinds, mut eta, mut wall_offsets) =
            (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for j in 0..16 {
            for i in 0..16 {
                let k = positions.len();
                let jitter = DVec2::new(hash(3 * k) - 0.5, hash(3 * k + 1) - 0.5) * 0.4;
                positions.push((DVec2::new(i as f64, j as f64) + 0.5 + jitter) * 0.01);
                kinds.push(if j < 5 { Kind::Wall } else { Kind::Material });
                // The wall line y = 5 cm.
                let y = positions[k].y;
                wall_offsets.push(if j < 5 {
                    DVec2::new(0.0, 0.05 - y)
                } else {
                    DVec2::ZERO
                });
                eta.push(10f64.powf(4.0 * hash(3 * k + 2) - 1.0));
            }
        }
        let mut grid = NeighbourGrid::new(DVec2::ZERO, DVec2::splat(0.16), RE, 0.005, true);
        grid.rebuild(&positions);
        Self {
            positions,
            kinds,
            eta,
            wall_offsets,
            grid,
            projection,
        }
    }

    pub(super) fn operator(&self) -> ViscousOperator<'_> {
        ViscousOperator {
            projection: self.projection,
            ..ViscousOperator::new(
                &self.grid,
                &self.positions,
                &self.eta,
                &self.kinds,
                &self.wall_offsets,
                Kernel::new(RE),
            )
        }
    }

    /// `f(i)` on material particles, zero on boundary particles.
    pub(super) fn material_vector(&self, f: impl Fn(usize) -> DVec2) -> Vec<DVec2> {
        (0..self.kinds.len())
            .map(|i| match self.kinds[i] {
                Kind::Material => f(i),
                _ => DVec2::ZERO,
            })
            .collect()
    }

    /// A v, with v zero on boundary particles.
    pub(super) fn apply(&self, v: &[DVec2]) -> Vec<DVec2> {
        let operator = self.operator();
        self.material_vector(|i| v[i] - C * gathered_sum(&operator, v, i))
    }
}

/// The operator's sum at particle i, gathered over its neighbours.
pub(super) fn gathered_sum(operator: &ViscousOperator, v: &[DVec2], i: usize) -> DVec2 {
    let mut sum = DVec2::ZERO;
    operator
        .grid
        .for_each_candidate(i, operator.positions[i], operator.positions, |j, rij, r2| {
            sum += operator.pair_term(i, j, rij, r2, v[j] - v[i])
        });
    sum
}

pub(super) fn dot(a: &[DVec2], b: &[DVec2]) -> f64 {
    a.iter().zip(b).map(|(a, b)| a.dot(*b)).sum()
}
