//! The viscous operator of the predictor, and its backward-Euler solve (docs/physics.md, "Time
//! step": a semi-implicit viscous predictor).
//!
//! Operator, in the form the scene's `solver.stress_divergence` names:
//! - `Laplacian` (default): the MPS Laplacian (eq. 9) weighted by pair viscosities,
//!   L_i(v) = (2 D_m / (lambda n0)) sum_j W_ij (v_j - v_i),   W_ij = eta_ij w_ij,
//!   which is div(eta grad v) for a smooth eta (either mean below is eta + O(r^2) at the
//!   pair's midpoint): div tau (eq. 2) where eta is uniform, or in a simple shear along the
//!   viscosity's gradient (the chute), without the term (grad v)^T grad eta elsewhere. It
//!   even exerts eta_0 / l on a rigid rotation where eta = eta_0 (1 + x / l).
//! - `Symmetric`: each pair's velocity difference projected on the line between the two,
//!   L_i(v) = (2 D_m / (lambda n0)) sum_j K W_ij ((v_j - v_i) . e_ij) e_ij,
//!   e_ij = r_ij / |r_ij|, K the lattice's projection factor (`LatticeConstants`; 4 for an
//!   isotropic support). Expanded to second order with eta_ij = eta_i + grad eta . r_ij / 2,
//!   it is eta lap v + 2 eta grad(div v) + (div v) grad eta + 2 D grad eta (D the strain
//!   rate) = div(eta (grad v + grad v^T)) + grad(eta div v): the whole deviatoric stress
//!   divergence and a bulk viscosity eta, small where the weakly compressible material
//!   keeps div v small.
//!   K makes it exact on the lattice for a linear eta and velocity (unit test); a rigid
//!   rotation feels none of it. It is symmetric positive semi-definite as the Laplacian's
//!   (a pair's (x_i - x_j) . e_ij squared replaces |x_i - x_j|^2 below) but couples the
//!   two velocity components.
//! - Between material particles, eta_ij is the mean of eta_i and eta_j that the scene's
//!   `solver.viscosity_mean` names, by default its rheology's (`Rheology::viscosity_mean`):
//!   - arithmetic, (eta_i + eta_j) / 2, for mu(I): the harmonic mean of Shakibaeinia & Jin
//!     (2011) vanishes with either viscosity, and a mu(I) material has eta = 0 wherever
//!     p = 0 (its free surface) and a viscosity that scatters over decades: with the
//!     harmonic mean the layer on the periodic chute accelerates far past Bagnold's steady
//!     speed, where the arithmetic mean holds it near Bagnold's profile (tests/chute.rs);
//!   - harmonic, 2 eta_i eta_j / (eta_i + eta_j), for the yield-stress fluids: with the
//!     arithmetic mean a sheared particle within r_e of a plug (eta ~ tau_y m, 100 to 1000
//!     times the sheared fluid's) is dragged by half the plug's viscosity, and the plug looks
//!     r_e wider. In plane plug flow the harmonic mean brings the Bingham and
//!     Herschel-Bulkley profiles much closer to the exact ones than the arithmetic mean
//!     (tests/yield_stress.rs, the table of errors by mean).
//! - With a wall or ghost particle j, eta_ij = beta_ij eta_i: the material particle's own
//!   viscosity (a boundary particle has no rheology of its own), or beta_ij times the pair
//!   mean where walls hold a stress (`WallModel::Extrapolated`, `ExtrapolatedShear`);
//!   beta_ij is the no-slip factor of Morris, Fox & Zhu (1997), which makes j stand for the
//!   velocity extrapolated linearly through the wall line, v_j = v_w - (d_j / d_i)(v_i - v_w),
//!   d the distances to the line: beta = 1 + d_j / d_i, capped at `MAX_NO_SLIP_FACTOR`. With
//!   beta = 1 (walls at rest, the wall velocity on every row) the discrete no-slip plane sits
//!   outside the wall line, and plane Poiseuille flow misses the parabola; the extrapolation
//!   puts the plane on the line (tests/viscous.rs). A higher cap gains little, and Morris et
//!   al.'s cap of 1.5 leaves much of the error.
//! - With a particle of a wall of Coulomb friction mu_w (`slip: Coulomb(friction: ..)`),
//!   eta_ij is multiplied by the material particle's grip g_i in [0, 1]: 1 while it sticks,
//!   the share of the no-slip traction that mu_w times the wall's normal force allows when
//!   it slides (`systems/boundaries/wall_friction.rs`). A free-slip wall (`slip: FreeSlip`)
//!   is mu_w = 0, g = 0: W_ij = 0, j stands for a wall that moves with the material particle,
//!   so the wall exerts no shear stress (its pressure still holds the material:
//!   `corrector.rs`).
//!
//! W_ij is evaluated in one place, `ViscousOperator::weight`, for two loops: the explicit
//! predictor sums W_ij (u_j - u_i) once a pair ([`ViscousOperator::pair_sums`]), and the
//! implicit one stores each material particle's row of W_ij once per step
//! ([`ViscousOperator::for_each_weight`], [`store_rows`]; positions and viscosities are
//! fixed through the solve), then takes L(u^k) and every CG product from the stored rows: a
//! sparse product, not a neighbour search with a kernel, a viscosity mean and a no-slip
//! factor per pair (docs/performance.md, "Current figures"). The rows cost 12
//! bytes per pair of a material particle, 28 in the projected form (its e_ij).
//!
//! Backward Euler in the stress term, eta lagged from the stress stage (one Picard
//! linearisation per step):
//!   u*_i - (dt / rho) L_i(u*) = u^k_i + g dt.
//! Material particles are the unknowns. Wall and ghost particles keep their current velocity
//! through the step (zero, or a lifting gate's): they are Dirichlet values. Written for the
//! increment a = (u* - u^k) / dt, which is zero on them, the system is
//!   A a = a_e,  (A a)_i = a_i - c sum_{j material} W_ij (a_j - a_i) + c sum_{j boundary} W_ij a_i,
//!   c = (2 D_m / (lambda n0)) dt / rho,
//! where a_e = g + L(u^k) / rho is the explicit predictor's acceleration: the Dirichlet
//! values enter the right-hand side through L(u^k).
//!
//! A is symmetric positive definite. On the material particles A = I + c (D - W), with
//! W_ij = W_ji >= 0 between material particles (w depends on |r_ij| alone, the mean is
//! symmetric, and so is the neighbour relation |r_ij| < r_e) and D_ii = sum_j W_ij over all
//! neighbours, boundary particles included (their W_ij only enters D_ii, so it need not be
//! symmetric). Hence
//!   x . A x = |x|^2 + (c / 2) sum_{i,j material} W_ij (x_i - x_j)^2
//!             + c sum_i sum_{j boundary} W_ij x_i^2
//!           >= |x|^2,
//! and the eigenvalues of A lie in [1, 1 + 2 c max_i D_ii] (Gershgorin): the condition
//! number grows like dt over the explicit viscous limit, not like the particle count. (Across
//! a periodic seam the minimum image rounds r_ij and r_ji apart: an asymmetry of round-off
//! size.) The unit tests check symmetry and positivity on a scattered cloud.
//!
//! Conjugate gradients, matrix-free, preconditioned by diag(A) = 1 + c D_ii (Jacobi), on both
//! velocity components at once: in the Laplacian form they share A, each keeps its own
//! alpha and beta; in the projected form they are one system, with one alpha and beta, and
//! D_ii per component, sum_j K W_ij (e_x^2, e_y^2). The first guess is the explicit
//! predictor's, a = a_e: behind a lifted gate with a free surface (eta = 1000 Pa s, dt 24
//! times the explicit limit) it takes fewer iterations than a start from u* = u^k, and
//! Jacobi slightly fewer still; in Poiseuille flow (constant D_ii) the guess costs slightly
//! more iterations and Jacobi changes nothing. CG stops when |r| <= tolerance |a_e| (both
//! components together: one velocity scale) or after max_iterations.
//!
//! Every dot product is summed per fixed chunk of `CHUNK` particles into a preallocated
//! partials buffer and then over the chunks in order, so the solve is independent of the
//! thread count. All vectors live in [`ViscousScratch`], sized once; the stored rows of a
//! chunk grow with headroom when its pairs outgrow them, so a settled run stops allocating.
//!
//! The parts: the operator and its explicit pair sums (`operator.rs`); its rows, stored once a
//! step for the implicit solve (`stored_rows.rs`); the conjugate-gradient solve, with its
//! settings, statistics and scratch (`conjugate_gradients.rs`).

mod conjugate_gradients;
mod operator;
mod stored_rows;
#[cfg(test)]
mod test_cloud;

pub use conjugate_gradients::{ViscousScratch, ViscousSolveStats, ViscousSolver, solve, store_rows};
pub use operator::{
    MAX_NO_SLIP_FACTOR, ViscousOperator, WallFriction, height_above_wall_line, no_slip_factor,
};
