//! The backward-Euler system's conjugate-gradient solve, Jacobi-preconditioned, on both
//! velocity components at once: its settings, its statistics, its preallocated vectors, and
//! the iteration, with every dot product summed per fixed chunk in order.

use super::operator::ViscousOperator;
use super::stored_rows::StoredRows;
use crate::interrupt::Interrupt;
use crate::particles::Kind;
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// CG settings of `ViscousTerm::Implicit`.
#[derive(Resource, Clone, Copy, Debug)]
pub struct ViscousSolver {
    /// Relative residual at which CG stops.
    pub tolerance: f64,
    /// Iterations after which CG stops unconverged.
    pub max_iterations: u32,
}

/// What the solves did: the last step's, and totals over the run.
#[derive(Resource, Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ViscousSolveStats {
    /// CG iterations of the last step.
    pub iterations: u32,
    /// Final relative residual |r| / |a_e| of the last step.
    pub residual: f64,
    /// Steps solved so far.
    pub solves: u64,
    /// CG iterations over all steps.
    pub total_iterations: u64,
    /// Steps that stopped at max_iterations above the tolerance.
    pub unconverged: u64,
}

/// The CG vectors, one entry per particle, sized for the particle count when the solver is
/// installed (gates only remove particles, so it never grows), and the stored rows, sized
/// for a quarter more pairs than the lattice has.
#[derive(Resource, Debug)]
pub struct ViscousScratch {
    residual: Vec<DVec2>,
    direction: Vec<DVec2>,
    product: Vec<DVec2>,
    /// 1 / diag(A), per velocity component.
    inverse_diagonal: Vec<DVec2>,
    /// Per-chunk partial dot products, up to three (each per component) a pass.
    partials: Vec<[DVec2; 3]>,
    /// The operator's rows, one block per chunk.
    rows: Vec<StoredRows>,
    /// Whether the stored operator couples the velocity components (the projected form).
    coupled: bool,
}

impl ViscousScratch {
    /// For `particles` particles with `lattice_neighbours` neighbours each inside the
    /// initial lattice.
    pub fn new(particles: usize, lattice_neighbours: usize) -> Self {
        Self {
            residual: vec![DVec2::ZERO; particles],
            direction: vec![DVec2::ZERO; particles],
            product: vec![DVec2::ZERO; particles],
            inverse_diagonal: vec![DVec2::ONE; particles],
            partials: vec![[DVec2::ZERO; 3]; particles.div_ceil(CHUNK)],
            rows: (0..particles.div_ceil(CHUNK))
                .map(|_| StoredRows::with_rows(CHUNK, CHUNK * lattice_neighbours * 5 / 4))
                .collect(),
            coupled: false,
        }
    }

    /// The operator's sum at particle `i` from the stored rows (zero for a boundary
    /// particle).
    #[inline(always)]
    pub fn stored_sum(&self, i: usize, v: &[DVec2]) -> DVec2 {
        self.rows[i / CHUNK].row_sum(i % CHUNK, i, v)
    }
}

/// Stores the operator's rows for this step's positions and viscosities, for
/// [`ViscousScratch::stored_sum`] and [`solve`].
pub fn store_rows(operator: &ViscousOperator, kinds: &[Kind], scratch: &mut ViscousScratch) {
    let n = kinds.len();
    scratch.coupled = operator.projection.is_some();
    scratch.rows[..n.div_ceil(CHUNK)]
        .par_iter_mut()
        .enumerate()
        .for_each(|(chunk, rows)| {
            let first = chunk * CHUNK;
            rows.store(operator, kinds, first, CHUNK.min(n - first));
        });
}

/// The sums of the per-chunk partials, in chunk order.
fn total(partials: &[[DVec2; 3]]) -> [DVec2; 3] {
    partials.iter().fold([DVec2::ZERO; 3], |sum, p| {
        [sum[0] + p[0], sum[1] + p[1], sum[2] + p[2]]
    })
}

/// CG's step ratio a / b of two per-component dot products: componentwise where the
/// operator acts on each component alone (two solves that share A), of their sums where it
/// couples them (one solve); zero where b is zero (already solved exactly).
fn ratio(coupled: bool, a: DVec2, b: DVec2) -> DVec2 {
    let safe = |a: f64, b: f64| if b > 0.0 { a / b } else { 0.0 };
    if coupled {
        DVec2::splat(safe(a.x + a.y, b.x + b.y))
    } else {
        DVec2::new(safe(a.x, b.x), safe(a.y, b.y))
    }
}

/// Solves A a = a_e in place, A from the rows [`store_rows`] stored: `accelerations` holds
/// a_e on entry (zero on boundary particles) and a on exit. `c` is (2 D_m / (lambda n0))
/// dt / rho. Returns the iterations taken and the final relative residual, or `None` when
/// `interrupt` stopped it (polled before every iteration, [`Interrupt::stop_here`]:
/// `accelerations` then holds an unfinished iterate, and the step is abandoned).
pub fn solve(
    c: f64,
    kinds: &[Kind],
    accelerations: &mut [DVec2],
    scratch: &mut ViscousScratch,
    solver: &ViscousSolver,
    interrupt: &Interrupt,
) -> Option<(u32, f64)> {
    let n = accelerations.len();
    let chunks = n.div_ceil(CHUNK);
    let ViscousScratch {
        residual,
        direction,
        product,
        inverse_diagonal,
        partials,
        rows,
        coupled,
    } = scratch;
    let coupled = *coupled;
    // Residual, search direction, A p, and M^-1.
    let (r, p, q, m) = (
        &mut residual[..n],
        &mut direction[..n],
        &mut product[..n],
        &mut inverse_diagonal[..n],
    );
    let (partials, rows) = (&mut partials[..chunks], &rows[..chunks]);

    // Start from the explicit predictor, x = a_e: r = a_e - A a_e = c sum_j W_ij (x_j - x_i).
    {
        let x = &*accelerations;
        r.par_chunks_mut(CHUNK)
            .zip(p.par_chunks_mut(CHUNK))
            .zip(m.par_chunks_mut(CHUNK))
            .zip(partials.par_iter_mut().zip(rows.par_iter()))
            .enumerate()
            .for_each(|(chunk, (((r, p), m), (partial, rows)))| {
                *partial = [DVec2::ZERO; 3];
                for l in 0..r.len() {
                    let i = chunk * CHUNK + l;
                    if kinds[i] != Kind::Material {
                        (r[l], p[l], m[l]) = (DVec2::ZERO, DVec2::ZERO, DVec2::ONE);
                        continue;
                    }
                    r[l] = c * rows.row_sum(l, i, x);
                    m[l] = DVec2::ONE / (1.0 + c * rows.diagonals[l]);
                    p[l] = m[l] * r[l];
                    partial[0] += x[i] * x[i];
                    partial[1] += r[l] * p[l];
                    partial[2] += r[l] * r[l];
                }
            });
    }
    let [bb, mut rz, rr] = total(partials);
    let scale = (bb.x + bb.y).sqrt();
    if scale == 0.0 {
        return Some((0, 0.0));
    }
    let mut residual_norm = (rr.x + rr.y).sqrt() / scale;
    let mut iterations = 0;
    while residual_norm > solver.tolerance && iterations < solver.max_iterations {
        // One atomic load an iteration, a pass over every particle: a long solve ends
        // within an iteration of the stop request's grace (`interrupt.rs`).
        if interrupt.stop_here() {
            return None;
        }
        iterations += 1;
        // q = A p, and p . q.
        {
            let p = &*p;
            q.par_chunks_mut(CHUNK)
                .zip(partials.par_iter_mut().zip(rows.par_iter()))
                .enumerate()
                .for_each(|(chunk, (q, (partial, rows)))| {
                    *partial = [DVec2::ZERO; 3];
                    for (l, q) in q.iter_mut().enumerate() {
                        let i = chunk * CHUNK + l;
                        *q = if kinds[i] == Kind::Material {
                            p[i] - c * rows.row_sum(l, i, p)
                        } else {
                            DVec2::ZERO
                        };
                        partial[0] += p[i] * *q;
                    }
                });
        }
        let alpha = ratio(coupled, rz, total(partials)[0]);
        // x += alpha p, r -= alpha q, and r . M^-1 r, r . r.
        accelerations
            .par_chunks_mut(CHUNK)
            .zip(r.par_chunks_mut(CHUNK))
            .zip(p.par_chunks(CHUNK))
            .zip(q.par_chunks(CHUNK))
            .zip(m.par_chunks(CHUNK))
            .zip(partials.par_iter_mut())
            .for_each(|(((((x, r), p), q), m), partial)| {
                *partial = [DVec2::ZERO; 3];
                for l in 0..x.len() {
                    x[l] += alpha * p[l];
                    r[l] -= alpha * q[l];
                    partial[1] += m[l] * r[l] * r[l];
                    partial[2] += r[l] * r[l];
                }
            });
        let [_, rz_new, rr] = total(partials);
        residual_norm = (rr.x + rr.y).sqrt() / scale;
        if residual_norm <= solver.tolerance {
            break;
        }
        let beta = ratio(coupled, rz_new, rz);
        rz = rz_new;
        // p = M^-1 r + beta p.
        p.par_chunks_mut(CHUNK)
            .zip(r.par_chunks(CHUNK))
            .zip(m.par_chunks(CHUNK))
            .for_each(|((p, r), m)| {
                for l in 0..p.len() {
                    p[l] = m[l] * r[l] + beta * p[l];
                }
            });
    }
    Some((iterations, residual_norm))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::systems::motion::viscous_solve::test_cloud::{C, Cloud, dot, forms};

    #[test]
    fn conjugate_gradients_solve_the_system_to_the_tolerance() {
        for form in forms() {
            conjugate_gradients_solve_in(Cloud::new(form));
        }
    }

    fn conjugate_gradients_solve_in(cloud: Cloud) {
        let b = cloud.material_vector(|i| DVec2::new((i as f64).sin(), 1.0));
        let mut x = b.clone();
        let mut scratch = ViscousScratch::new(b.len(), 50);
        let solver = ViscousSolver {
            tolerance: 1e-10,
            max_iterations: 500,
        };
        store_rows(&cloud.operator(), &cloud.kinds, &mut scratch);
        let (iterations, residual) = solve(C, &cloud.kinds, &mut x, &mut scratch, &solver, &Interrupt::new())
            .expect("not interrupted");
        assert!(
            iterations > 1 && iterations < 500 && residual <= 1e-10,
            "{iterations} iterations, residual {residual:.2e}"
        );
        let ax = cloud.apply(&x);
        let error: f64 = ax.iter().zip(&b).map(|(a, b)| (*a - *b).length_squared()).sum();
        assert!(
            error.sqrt() <= 1e-9 * dot(&b, &b).sqrt(),
            "|Ax - b| = {:.2e}",
            error.sqrt()
        );
    }
}
