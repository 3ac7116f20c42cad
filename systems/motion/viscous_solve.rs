//! The viscous operator of the predictor, and its backward-Euler solve (physics.md, "Time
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
//!     p = 0 (its free surface) and a viscosity that scatters over decades: measured on the
//!     periodic chute at H/DL = 10, the harmonic mean let the layer accelerate to 3.7 m/s in
//!     1.5 s (steady Bagnold surface speed 0.42 m/s); the arithmetic mean holds it within 8 %
//!     of Bagnold;
//!   - harmonic, 2 eta_i eta_j / (eta_i + eta_j), for the yield-stress fluids: with the
//!     arithmetic mean a sheared particle within r_e of a plug (eta ~ tau_y m, 100 to 1000
//!     times the sheared fluid's) is dragged by half the plug's viscosity, and the plug looks
//!     r_e wider. Plane plug flow at h/DL = 20 and 40 (tests/yield_stress.rs): Bingham 32.1 %
//!     and 9.1 % off the exact profile with the arithmetic mean, 4.5 % and 2.5 % with the
//!     harmonic; Herschel-Bulkley 57.3 % and 22.9 %, against 19.0 % and 4.7 %.
//! - With a wall or ghost particle j, eta_ij = beta_ij eta_i: the material particle's own
//!   viscosity (a boundary particle has no rheology of its own), or beta_ij times the pair
//!   mean where walls hold a stress (`WallModel::Extrapolated`, `ExtrapolatedShear`); beta_ij is the no-slip
//!   factor of Morris, Fox & Zhu (1997), which makes j stand for the velocity extrapolated
//!   linearly through the wall line, v_j = v_w - (d_j / d_i)(v_i - v_w), d the distances to
//!   the line: beta = 1 + d_j / d_i, capped at `MAX_NO_SLIP_FACTOR`. With beta = 1 (walls at
//!   rest, the wall velocity on every row) the discrete no-slip plane sat 0.72 DL outside the
//!   wall line: plane Poiseuille flow was 20 % off the parabola at h/DL = 20 and 10 % at 40;
//!   with the extrapolation 0.96 % and 0.27 % (tests/viscous.rs; a cap of 10 gave 0.87 % at
//!   h/DL = 20, 1.5 as Morris et al. 7.8 %).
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
//! factor per pair (measured: docs/performance.md, "Current figures"). The rows cost 12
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
//!   x . A x = |x|^2 + (c / 2) sum_{i,j material} W_ij (x_i - x_j)^2 + c sum_i sum_{j boundary} W_ij x_i^2
//!           >= |x|^2,
//! and the eigenvalues of A lie in [1, 1 + 2 c max_i D_ii] (Gershgorin): the condition
//! number grows like dt over the explicit viscous limit, not like the particle count. (Across
//! a periodic seam the minimum image rounds r_ij and r_ji apart: an asymmetry of round-off
//! size.) The unit tests check symmetry and positivity on a scattered cloud.
//!
//! Conjugate gradients, matrix-free, preconditioned by diag(A) = 1 + c D_ii (Jacobi), on both
//! velocity components at once: in the Laplacian form they share A, each keeps its own
//! alpha and beta; in the projected form they are one system, with one alpha and beta, and
//! D_ii per component, sum_j K W_ij (e_x^2, e_y^2). The first
//! guess is the explicit predictor's, a = a_e. Measured (tolerance 1e-6): behind a lifted
//! gate with a free surface (eta = 1000 Pa s, dt 24 times the explicit limit) it takes 12.4
//! iterations a step against 14.6 from u* = u^k, and Jacobi 12.4 against 12.9 without; in
//! Poiseuille flow (constant D_ii) the guess costs 2-3 % more iterations and Jacobi changes
//! nothing. CG stops when |r| <= tolerance |a_e| (both components together: one velocity
//! scale) or after max_iterations.
//!
//! Every dot product is summed per fixed chunk of `CHUNK` particles into a preallocated
//! partials buffer and then over the chunks in order, so the solve is independent of the
//! thread count. All vectors live in [`ViscousScratch`], sized once; the stored rows of a
//! chunk grow with headroom when its pairs outgrow them, so a settled run stops allocating.

use crate::grid::NeighbourGrid;
use crate::interrupt::Interrupt;
use crate::kernel::Kernel;
use crate::parameters::SolverParameters;
use crate::particles::{Kind, WallFrictions, WallGrips};
use crate::scene::{StressDivergence, ViscosityMean};
use crate::systems::CHUNK;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The viscous Laplacian on the current positions, without its coefficient.
pub struct ViscousOperator<'a> {
    pub grid: &'a NeighbourGrid,
    pub positions: &'a [DVec2],
    /// Effective viscosity eta of every particle (Pa s).
    pub eta: &'a [f64],
    /// What each particle is: a boundary neighbour takes the material particle's eta.
    pub kinds: &'a [Kind],
    /// Boundary particles' offsets to their wall line, for the no-slip extrapolation.
    pub wall_offsets: &'a [DVec2],
    /// The weight function.
    pub kernel: Kernel,
    /// Whether boundary particles hold a viscosity of their own (`WallModel::Extrapolated`,
    /// `ExtrapolatedShear`);
    /// false from [`ViscousOperator::new`], the scene's from [`ViscousOperator::for_scene`].
    pub walls_hold_stress: bool,
    /// How a pair's viscosities are averaged; arithmetic from [`ViscousOperator::new`], the
    /// scene's from [`ViscousOperator::for_scene`].
    pub viscosity_mean: ViscosityMean,
    /// The walls' friction, where the scene has a wall that is not no-slip; none from
    /// [`ViscousOperator::new`], the scene's from [`ViscousOperator::for_scene`].
    pub friction: Option<WallFriction<'a>>,
    /// The factor of the projected pair form (`LatticeConstants::projection_factor`) where
    /// the scene takes the divergence of the whole stress (`StressDivergence::Symmetric`);
    /// none, the Laplacian form, from [`ViscousOperator::new`].
    pub projection: Option<f64>,
}

/// How the walls that are not no-slip grip the material: each boundary particle's friction
/// coefficient mu_w, and each material particle's grip on the walls of Coulomb friction.
#[derive(Clone, Copy)]
pub struct WallFriction<'a> {
    pub coefficients: &'a [f64],
    /// Exists where the scene has a wall of finite, positive friction.
    pub grips: Option<&'a [f64]>,
}

impl<'a> WallFriction<'a> {
    /// The scene's wall friction, if it has a wall that is not no-slip.
    pub fn of(coefficients: Option<&'a WallFrictions>, grips: Option<&'a WallGrips>) -> Option<Self> {
        coefficients.map(|c| Self {
            coefficients: c.as_slice(),
            grips: grips.map(|g| g.as_slice()),
        })
    }

    /// The share of the no-slip traction that boundary particle j's wall exerts on material
    /// particle i: 1 for no slip, 0 for free slip, i's grip for Coulomb friction.
    #[inline(always)]
    pub fn grip(&self, i: usize, j: usize) -> f64 {
        match self.coefficients[j] {
            f64::INFINITY => 1.0,
            0.0 => 0.0,
            _ => self.grips.map_or(1.0, |g| g[i]),
        }
    }
}

impl<'a> ViscousOperator<'a> {
    pub fn new(
        grid: &'a NeighbourGrid,
        positions: &'a [DVec2],
        eta: &'a [f64],
        kinds: &'a [Kind],
        wall_offsets: &'a [DVec2],
        kernel: Kernel,
    ) -> Self {
        Self {
            grid,
            positions,
            eta,
            kinds,
            wall_offsets,
            kernel,
            walls_hold_stress: false,
            viscosity_mean: ViscosityMean::Arithmetic,
            friction: None,
            projection: None,
        }
    }

    /// The operator with the scene's wall model, pair mean, wall friction (where the scene
    /// has a wall that is not no-slip) and form of the stress divergence.
    pub fn for_scene(self, params: &SolverParameters, friction: Option<WallFriction<'a>>) -> Self {
        Self {
            walls_hold_stress: params.walls_hold_stress,
            viscosity_mean: params.viscosity_mean,
            friction,
            projection: (params.stress_divergence == StressDivergence::Symmetric)
                .then(|| params.lattice.projection_factor()),
            ..self
        }
    }

    /// W_ij of material particle `i` and particle `j` at r_ij = r_j - r_i, |r_ij|^2 = `r2`
    /// (zero from r_e on). Symmetric between material particles.
    #[inline(always)]
    pub fn weight(&self, i: usize, j: usize, rij: DVec2, r2: f64) -> f64 {
        let eta_i = self.eta[i];
        let eta_ij = match self.kinds[j] {
            Kind::Material => self.viscosity_mean.of(eta_i, self.eta[j]),
            _ => {
                let eta =
                    wall_pair_viscosity(self.walls_hold_stress, self.viscosity_mean, eta_i, self.eta[j]);
                let grip = self.friction.map_or(1.0, |f| f.grip(i, j));
                eta * grip * no_slip_factor(rij, self.wall_offsets[j])
            }
        };
        eta_ij * self.kernel.weight(r2.sqrt())
    }

    /// The pair's term of the operator's sum at material particle `i`, with dv = v_j - v_i:
    /// W_ij dv in the Laplacian form; K W_ij (dv . e_ij) e_ij, e_ij = r_ij / |r_ij|, in the
    /// projected form, K its `projection` factor.
    #[inline(always)]
    pub fn pair_term(&self, i: usize, j: usize, rij: DVec2, r2: f64, dv: DVec2) -> DVec2 {
        let w = self.weight(i, j, rij, r2);
        match self.projection {
            None => w * dv,
            Some(k) => projected(k * w, rij / r2.sqrt(), dv),
        }
    }

    /// Calls `f(j, W_ij, r_ij, |r_ij|^2)` for the neighbours of material particle `i` (and
    /// candidates with W_ij = 0), in the grid's order.
    #[inline(always)]
    pub fn for_each_weight(&self, i: usize, mut f: impl FnMut(usize, f64, DVec2, f64)) {
        self.grid
            .for_each_candidate(i, self.positions[i], self.positions, |j, rij, r2| {
                f(j, self.weight(i, j, rij, r2), rij, r2)
            });
    }

    /// The operator's sum ([`ViscousOperator::pair_term`]) of every material particle i, each
    /// pair evaluated once (`NeighbourGrid::sum_over_pairs`; read with
    /// `NeighbourGrid::pair_sum`): between material particles W_ij = W_ji and e_ji = -e_ij, so
    /// the pair gives opposite terms to the two; a boundary particle takes part where it has a
    /// material candidate (by the running count `material_counts`), its own sum unused.
    /// The passes that sum once a pair, and what `talus bench` measures of them:
    /// docs/performance.md.
    pub fn pair_sums(&self, v: &[DVec2], material_counts: &[u32], sums: &mut [DVec2]) {
        let (grid, kinds, positions) = (self.grid, self.kinds, self.positions);
        let material = |i: usize| kinds[i] == Kind::Material;
        grid.sum_over_pairs(
            positions,
            sums,
            |i| material(i) || grid.any_flagged_candidate(positions[i], material_counts),
            |i, j, rij, r2| {
                let dv = v[j] - v[i];
                match (material(i), material(j)) {
                    (true, true) => {
                        let term = self.pair_term(i, j, rij, r2, dv);
                        (term, -term)
                    }
                    (true, false) => (self.pair_term(i, j, rij, r2, dv), DVec2::ZERO),
                    (false, true) => (DVec2::ZERO, self.pair_term(j, i, -rij, r2, -dv)),
                    (false, false) => (DVec2::ZERO, DVec2::ZERO),
                }
            },
        );
    }
}

/// A pair's term in the projected form, (kw (dv . e)) e with kw = K W_ij: one expression for
/// the gathered and the stored sums, so that they agree bit for bit.
#[inline(always)]
fn projected(kw: f64, e: DVec2, dv: DVec2) -> DVec2 {
    (kw * dv.dot(e)) * e
}

/// eta_ij of material particle i and a wall or ghost particle j, before the no-slip factor:
/// the pair mean where walls hold a stress (`WallModel::Extrapolated`, `ExtrapolatedShear`),
/// else i's own.
#[inline(always)]
fn wall_pair_viscosity(walls_hold_stress: bool, mean: ViscosityMean, eta_i: f64, eta_j: f64) -> f64 {
    if walls_hold_stress {
        mean.of(eta_i, eta_j)
    } else {
        eta_i
    }
}

/// Largest no-slip factor beta (Morris, Fox & Zhu 1997, J. Comput. Phys. 136).
pub const MAX_NO_SLIP_FACTOR: f64 = 5.0;

/// The no-slip factor beta of a boundary particle j seen from a material particle i, with
/// r_ij = r_j - r_i and `offset` the vector from j to its wall line: the velocity that j
/// stands for is extrapolated linearly through the wall, u_j = u_w - (d_j / d_i)(u_i - u_w),
/// so u_j - u_i = beta (u_w - u_i), beta = 1 + d_j / d_i, capped at `MAX_NO_SLIP_FACTOR`.
#[inline(always)]
pub fn no_slip_factor(rij: DVec2, offset: DVec2) -> f64 {
    let behind = offset.length();
    if behind == 0.0 {
        return 1.0;
    }
    // Height of i above the wall line, along the wall's normal offset / |offset|.
    let above = (-rij - offset).dot(offset) / behind;
    if above * MAX_NO_SLIP_FACTOR <= above + behind {
        MAX_NO_SLIP_FACTOR
    } else {
        1.0 + behind / above
    }
}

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

/// The nonzero W_ij of one chunk's rows (material particles; a boundary particle's row is
/// empty), stored in the neighbour loop's order, so that sums over them are bit for bit
/// those of [`ViscousOperator::pair_term`] in that order.
#[derive(Debug, Default)]
struct StoredRows {
    /// Row l of the chunk is `ends[l - 1]..ends[l]` (from 0 for l = 0).
    ends: Vec<u32>,
    neighbours: Vec<u32>,
    /// W_ij, times the projection factor K in the projected form.
    weights: Vec<f64>,
    /// e_ij = r_ij / |r_ij| of each pair in the projected form; empty in the Laplacian form.
    directions: Vec<DVec2>,
    /// The diagonal of the row's block per component: D_ii = sum_j W_ij in both components
    /// (Laplacian form), sum_j K W_ij (e_x^2, e_y^2) (projected form).
    diagonals: Vec<DVec2>,
}

impl StoredRows {
    fn with_rows(rows: usize, pairs: usize) -> Self {
        Self {
            ends: Vec::with_capacity(rows),
            neighbours: Vec::with_capacity(pairs),
            weights: Vec::with_capacity(pairs),
            directions: Vec::new(),
            diagonals: Vec::with_capacity(rows),
        }
    }

    /// Stores the rows of particles `first..first + count`.
    fn store(&mut self, operator: &ViscousOperator, kinds: &[Kind], first: usize, count: usize) {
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
    fn row_sum(&self, l: usize, i: usize, v: &[DVec2]) -> DVec2 {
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
    use crate::kernel::LatticeConstants;

    /// Particles jittered off a 16 x 16 lattice of spacing 1 cm, periodic in x, the bottom
    /// five rows boundary particles, with viscosities spread over four decades; r_e = 4 cm.
    struct Cloud {
        positions: Vec<DVec2>,
        kinds: Vec<Kind>,
        eta: Vec<f64>,
        wall_offsets: Vec<DVec2>,
        grid: NeighbourGrid,
        /// The operator's form: `ViscousOperator::projection`.
        projection: Option<f64>,
    }

    /// The two forms of the operator: the Laplacian, and the projected one with the factor
    /// of the square lattice at r_e = 4 DL.
    fn forms() -> [Option<f64>; 2] {
        [None, Some(LatticeConstants::new(0.01, RE).projection_factor())]
    }

    /// A fixed pseudo-random number in [0, 1) for index `k`.
    fn hash(k: usize) -> f64 {
        ((k as f64 * 12.9898).sin() * 43758.5453).rem_euclid(1.0)
    }

    const RE: f64 = 0.04;
    /// (2 D_m / (lambda n0)) dt / rho for a step far beyond the explicit limit.
    const C: f64 = 50.0;

    impl Cloud {
        fn new(projection: Option<f64>) -> Self {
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

        fn operator(&self) -> ViscousOperator<'_> {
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
        fn material_vector(&self, f: impl Fn(usize) -> DVec2) -> Vec<DVec2> {
            (0..self.kinds.len())
                .map(|i| match self.kinds[i] {
                    Kind::Material => f(i),
                    _ => DVec2::ZERO,
                })
                .collect()
        }

        /// A v, with v zero on boundary particles.
        fn apply(&self, v: &[DVec2]) -> Vec<DVec2> {
            let operator = self.operator();
            self.material_vector(|i| v[i] - C * gathered_sum(&operator, v, i))
        }
    }

    /// The operator's sum at particle i, gathered over its neighbours.
    fn gathered_sum(operator: &ViscousOperator, v: &[DVec2], i: usize) -> DVec2 {
        let mut sum = DVec2::ZERO;
        operator
            .grid
            .for_each_candidate(i, operator.positions[i], operator.positions, |j, rij, r2| {
                sum += operator.pair_term(i, j, rij, r2, v[j] - v[i])
            });
        sum
    }

    /// The pair sums of the explicit predictor are the gathered ones, up to the order of
    /// their terms, on material particles next to walls across a periodic seam.
    #[test]
    fn pair_sums_are_the_gathered_sums() {
        for form in forms() {
            pair_sums_are_the_gathered_sums_in(Cloud::new(form));
        }
    }

    fn pair_sums_are_the_gathered_sums_in(cloud: Cloud) {
        let operator = cloud.operator();
        let v = cloud.material_vector(|i| DVec2::new((0.3 * i as f64).sin(), (0.7 * i as f64).cos()));
        let (mut counts, mut sums) = (Vec::new(), vec![DVec2::ZERO; cloud.kinds.len()]);
        cloud
            .grid
            .count_flagged(&mut counts, |j| cloud.kinds[j] == Kind::Material);
        operator.pair_sums(&v, &counts, &mut sums);
        let mut checked = 0;
        for i in (0..cloud.kinds.len()).filter(|&i| cloud.kinds[i] == Kind::Material) {
            let (gathered, paired) = (gathered_sum(&operator, &v, i), cloud.grid.pair_sum(i, &sums));
            let scale = operator.eta[i] * 10.0;
            assert!(
                (gathered - paired).length() <= 1e-12 * scale,
                "particle {i}: {paired} against {gathered}"
            );
            checked += 1;
        }
        assert!(checked > 100, "{checked} material particles");
    }

    fn dot(a: &[DVec2], b: &[DVec2]) -> f64 {
        a.iter().zip(b).map(|(a, b)| a.dot(*b)).sum()
    }

    #[test]
    fn the_implicit_operator_is_symmetric_positive_definite() {
        for form in forms() {
            symmetric_positive_definite_in(Cloud::new(form));
        }
    }

    fn symmetric_positive_definite_in(cloud: Cloud) {
        let vector = |seed: f64| {
            cloud.material_vector(|i| {
                let t = seed * (i as f64 + 1.0);
                DVec2::new(t.sin(), (1.7 * t).cos())
            })
        };
        let (x, y) = (vector(0.37), vector(1.91));
        let (ax, ay) = (cloud.apply(&x), cloud.apply(&y));
        let (xay, yax) = (dot(&x, &ay), dot(&y, &ax));
        assert!(
            (xay - yax).abs() <= 1e-12 * dot(&x, &ax).abs(),
            "x.Ay = {xay}, y.Ax = {yax}"
        );
        for v in [&x, &y] {
            let energy = dot(v, &cloud.apply(v));
            assert!(energy >= dot(v, v), "v.Av = {energy} < |v|^2 = {}", dot(v, v));
        }
    }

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

    /// On the lattice, with eta = eta_0 (1 + x / l) and a linear velocity, the projected
    /// form gives div(eta (grad u + grad u^T)) = (grad u + grad u^T) grad eta: zero for a
    /// rigid rotation u = (y, -x) s^-1, (0, 2 eta_0 / l) for the pure shear u = (y, x) s^-1.
    /// The Laplacian form gives div(eta grad u) = (grad u) grad eta: a force on the rotation
    /// (0, -eta_0 / l), and half the shear's, (0, eta_0 / l).
    #[test]
    fn the_projected_form_is_the_divergence_of_the_symmetric_stress() {
        let (dl, eta0, l) = (0.01, 10.0, 0.2);
        let side = 21;
        let positions: Vec<DVec2> = (0..side * side)
            .map(|k| DVec2::new((k % side) as f64, (k / side) as f64) * dl)
            .collect();
        let eta: Vec<f64> = positions.iter().map(|r| eta0 * (1.0 + r.x / l)).collect();
        let kinds = vec![Kind::Material; positions.len()];
        let offsets = vec![DVec2::ZERO; positions.len()];
        let mut grid = NeighbourGrid::new(DVec2::splat(-dl), DVec2::splat(side as f64 * dl), RE, 0.0, false);
        grid.rebuild(&positions);
        let lattice = LatticeConstants::new(dl, RE);
        let centre = side * side / 2;
        let force = |projection: Option<f64>, field: fn(DVec2) -> DVec2| {
            let operator = ViscousOperator {
                projection,
                ..ViscousOperator::new(&grid, &positions, &eta, &kinds, &offsets, Kernel::new(RE))
            };
            let v: Vec<DVec2> = positions.iter().map(|&r| field(r)).collect();
            lattice.laplacian_coefficient() * gathered_sum(&operator, &v, centre)
        };
        let rotation = |r: DVec2| DVec2::new(r.y, -r.x);
        let shear = |r: DVec2| DVec2::new(r.y, r.x);
        let scale = eta0 / l;
        let cases = [
            (
                Some(lattice.projection_factor()),
                rotation as fn(DVec2) -> DVec2,
                DVec2::ZERO,
            ),
            (
                Some(lattice.projection_factor()),
                shear,
                DVec2::new(0.0, 2.0 * scale),
            ),
            (None, rotation, DVec2::new(0.0, -scale)),
            (None, shear, DVec2::new(0.0, scale)),
        ];
        for (projection, field, expected) in cases {
            let got = force(projection, field);
            assert!(
                (got - expected).length() <= 1e-9 * scale,
                "projection {projection:?}: {got} N/m^3, expected {expected}"
            );
        }
    }
}
