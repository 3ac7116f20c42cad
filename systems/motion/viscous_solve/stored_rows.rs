//! The implicit solve's operator as sparse rows: each material particle's nonzero W_ij,
//! stored once a step (positions and viscosities are fixed through the solve), from which
//! L(u^k) and every CG product are summed without a neighbour search.

use super::operator::{ViscousOperator, projected};
use crate::particles::Kind;
use glam::DVec2;

/// The nonzero W_ij of one chunk's rows (material particles; a boundary particle's row is
/// empty), stored in the neighbour loop's order, so that sums over them are bit for bit
/// those of [`ViscousOperator::pair_term`] in that order.
#[derive(Debug, Default)]
pub(super) struct StoredRows {
    /// Row l of the chunk is `ends[l - 1]..ends[l]` (from 0 for l = 0).
    ends: Vec<u32>,
    neighbours: Vec<u32>,
    /// W_ij, times the projection factor K in the projected form.
    weights: Vec<f64>,
    /// e_ij = r_ij / |r_ij| of each pair in the projected form; empty in the Laplacian form.
    directions: Vec<DVec2>,
    /// The diagonal of the row's block per component: D_ii = sum_j W_ij in both components
    /// (Laplacian form), sum_j K W_ij (e_x^2, e_y^2) (projected form).
    pub(super) diagonals: Vec<DVec2>,
}

impl StoredRows {
    pub(super) fn with_rows(rows: usize, pairs: usize) -> Self {
        Self {
            ends: Vec::with_capacity(rows),
            neighbours: Vec::with_capacity(pairs),
            weights: Vec::with_capacity(pairs),
            directions: Vec::new(),
            diagonals: Vec::with_capacity(rows),
        }
    }

    /// Stores the rows of particles `first..first + count`.
    pub(super) fn store(&mut self, operator: &ViscousOperator, kinds: &[Kind], first: usize, count: usize) {
        self.ends.clear();
        self.neighbours.clear();
        self.weights.clear();
        self.directions.clear();
        self.diagonals.clear();
        for (i, &kind) in kinds.iter().enumerate().skip(first).take(count) {
            let mut diagonal = DVec2::ZERO;
            if kind == Kind::Material {
                operator.for_each_weight(i, |j, w, rij, r2| {
                    if w == 0.0 {
                        return;
                    }
                    self.neighbours.push(j as u32);
                    match operator.projection {
                        None => {
                            self.weights.push(w);
                            diagonal += DVec2::splat(w);
                        }
                        Some(k) => {
                            let e = rij / r2.sqrt();
                            self.weights.push(k * w);
                            self.directions.push(e);
                            diagonal += k * w * e * e;
                        }
                    }
                });
            }
            self.ends.push(self.neighbours.len() as u32);
            self.diagonals.push(diagonal);
        }
        self.keep_headroom();
    }

    /// Room for half as many pairs again once they fill four fifths of the storage: the
    /// pair count of a chunk wanders by a few percent from step to step. The projected
    /// form's directions (none in the Laplacian form) get the weights' room.
    fn keep_headroom(&mut self) {
        let len = self.neighbours.len();
        if 5 * len > 4 * self.neighbours.capacity() {
            self.neighbours.reserve(len / 2);
            self.weights.reserve(len / 2);
        }
        if !self.directions.is_empty() && self.directions.capacity() < self.weights.capacity() {
            self.directions
                .reserve_exact(self.weights.capacity() - self.directions.len());
        }
    }

    /// The operator's sum over row `l` of the chunk, particle `i`: sum_j W_ij (v_j - v_i),
    /// or sum_j K W_ij ((v_j - v_i) . e_ij) e_ij in the projected form.
    #[inline(always)]
    pub(super) fn row_sum(&self, l: usize, i: usize, v: &[DVec2]) -> DVec2 {
        let start = if l == 0 { 0 } else { self.ends[l - 1] as usize };
        let end = self.ends[l] as usize;
        let vi = v[i];
        let mut sum = DVec2::ZERO;
        let pairs = self.neighbours[start..end].iter().zip(&self.weights[start..end]);
        if self.directions.is_empty() {
            for (&j, &w) in pairs {
                sum += w * (v[j as usize] - vi);
            }
        } else {
            for ((&j, &w), &e) in pairs.zip(&self.directions[start..end]) {
                sum += projected(w, e, v[j as usize] - vi);
            }
        }
        sum
    }
}
