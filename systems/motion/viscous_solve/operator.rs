//! The viscous operator: W_ij of a pair (the pair mean of the viscosities, the no-slip
//! factor, the walls' grip), a pair's term in the Laplacian or the projected form, and the
//! explicit predictor's sums evaluated once a pair.

use crate::grid::NeighbourGrid;
use crate::kernel::Kernel;
use crate::parameters::SolverParameters;
use crate::particles::{Kind, WallFrictions, WallGrips};
use crate::systems::motion::{StressDivergence, ViscosityMean};
use glam::DVec2;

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
pub(super) fn projected(kw: f64, e: DVec2, dv: DVec2) -> DVec2 {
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

/// The height of material particle i above the wall line of boundary particle j, along the
/// wall's normal offset / |offset| (`behind` = |offset| > 0), with r_ij = r_j - r_i and
/// `offset` the vector from j to its wall line.
#[inline(always)]
pub fn height_above_wall_line(rij: DVec2, offset: DVec2, behind: f64) -> f64 {
    (-rij - offset).dot(offset) / behind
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
    let above = height_above_wall_line(rij, offset, behind);
    if above * MAX_NO_SLIP_FACTOR <= above + behind {
        MAX_NO_SLIP_FACTOR
    } else {
        1.0 + behind / above
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::LatticeConstants;
    use crate::systems::motion::viscous_solve::test_cloud::{Cloud, RE, dot, forms, gathered_sum};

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
