//! Stage 2: the strain-rate tensor (docs/physics.md, "mu(I) rheology"):
//!   eps_ab = G_ab + G_ba,
//! with the velocity gradient G from the MPS gradient (eq. 8) in its renormalised form
//! (Randles & Libersky 1996):
//!   G_i = [ sum_j (u_j - u_i) (x) r_ij w_ij / |r_ij|^2 ] C_i^{-1},
//!   C_i = sum_j r_ij (x) r_ij w_ij / |r_ij|^2.
//! On a full lattice support C_i = (n0 / D_m) 1, which is eq. 8; where the support is cut by
//! the free surface the renormalisation keeps the gradient of a linear field exact, where
//! eq. 8 would shrink it by the missing neighbours (and so inflate eta = mu p / |eps|). A
//! particle with too few neighbours for an invertible C_i falls back to eq. 8.
//! Wall and ghost particles take part with the velocity extrapolated through the wall line,
//! u_j - u_i = beta (u_w - u_i), as in the viscous operator (Morris et al. 1997;
//! `systems/motion/viscous_solve.rs`), so a linear shear profile keeps its gradient up to
//! the wall: with the wall velocity itself the first rows see only part of the bed's shear
//! rate, eta = mu p / |eps| rises there, and the layer on a slope runs slower than
//! Bagnold's (tests/chute.rs checks the layer against Bagnold's profile). Only material
//! particles get a strain rate, unless walls hold a stress (`WallModel::Extrapolated`): then
//! a boundary particle gets one too, from its neighbours' velocities as they are (the no-slip
//! extrapolation is the material's view of the wall). With `WallModel::ExtrapolatedShear`
//! it gets instead the Shepard mean of its material neighbours' strain rates,
//!   eps_w = sum_j eps_j w_wj / sum_j w_wj,
//! as its pressure is the material's extrapolated (`systems/pressure/wall_pressure.rs`), so
//! its viscosity mu(I) p_w / |eps_w| is the bed's at the shear the material has there. From
//! its own velocities a ghost row deep in the wall sees a support mostly at rest and a
//! fraction of the bed's shear, and its viscosity rises to the cap: the lower rows of a
//! layer on a slope then stay nearly static, where with the Shepard mean the layer shears
//! down to the bed as Bagnold's does (tests/chute.rs, the thin layer). At a wall of Coulomb
//! friction the extrapolated difference is scaled by the particle's grip on it (the last
//! step's: `systems/boundaries/wall_friction.rs`), so a sliding particle sees the shear
//! that the wall's limited traction sustains. The particles of a free-slip wall
//! (`slip: FreeSlip`, grip 0) stand for a wall moving with the material particle,
//! u_j - u_i = 0: they keep the support of C_i whole, and the wall shears nothing.
//!
//! Both sums are taken once a pair (`NeighbourGrid::sum_over_pairs`), with half the kernel
//! evaluations of a gather per particle (docs/performance.md, "Where the time goes"): C_i's
//! term is symmetric in i and j, and so is the shear term between material particles,
//! (u_i - u_j) (x) r_ji = (u_j - u_i) (x) r_ij; with a boundary particle each side takes its
//! own view of the velocity difference.
//!
//! A boundary particle none of whose candidates moves (nor itself) has a zero strain rate,
//! and one without material candidates a zero Shepard mean: either is set so without its
//! sum, found by a running count of the moving (or material) particles in cell order
//! (`NeighbourGrid::count_flagged`); only the particles with a particle that needs a
//! strain rate among their candidates evaluate their pairs, so the still parts of the walls
//! cost a query each. This matters most where walls are most of the particles, as in the
//! shipped column collapse (docs/performance.md, "Where the time goes").

use crate::grid::{NeighbourGrid, PairSumBuffer};
use crate::kernel::DIMENSIONS;
use crate::parameters::SolverParameters;
use crate::particles::{
    Kind, Kinds, Positions, StrainRates, SymmetricTensor, Velocities, WallFrictions, WallGrips, WallOffsets,
};
use crate::systems::CHUNK;
use crate::systems::motion::viscous_solve::{WallFriction, no_slip_factor};
use bevy_ecs::prelude::*;
use glam::{DMat2, DVec2, DVec3};
use rayon::prelude::*;

/// det C_i below this fraction of the full-lattice value counts as singular.
const SINGULAR: f64 = 1e-3;

/// The pass's buffers (a `Local`, sized once): running counts in cell order, which
/// particles need a strain rate, and the walls' Shepard means.
#[derive(Default)]
pub struct StrainRateScratch {
    counts: Vec<u32>,
    receivers: Vec<bool>,
    receiver_counts: Vec<u32>,
    extrapolated: Vec<SymmetricTensor>,
}

/// A particle's sums over its pairs: sum_j du_ij (x) r_ij w_ij / |r_ij|^2, and C_i's
/// components (xx, xy, yy).
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
#[repr(C)]
struct GradientSums {
    shear: DMat2,
    moments: DVec3,
}

/// Zero, as `sum_over_pairs` starts its sums (glam's default matrix is the identity).
impl Default for GradientSums {
    fn default() -> Self {
        Self {
            shear: DMat2::ZERO,
            moments: DVec3::ZERO,
        }
    }
}

impl std::ops::AddAssign for GradientSums {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        self.shear += other.shear;
        self.moments += other.moments;
    }
}

pub fn strain_rate(
    params: Res<SolverParameters>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    velocities: Res<Velocities>,
    wall_offsets: Res<WallOffsets>,
    frictions: Option<Res<WallFrictions>>,
    grips: Option<Res<WallGrips>>,
    mut strain_rates: ResMut<StrainRates>,
    mut scratch: Local<StrainRateScratch>,
    mut pair_sums: ResMut<PairSumBuffer>,
) {
    let friction = WallFriction::of(frictions.as_deref(), grips.as_deref());
    let (kernel, n0) = (params.lattice.kernel(), params.lattice.n0);
    let lattice_scale = n0 / DIMENSIONS;
    let singular = SINGULAR * lattice_scale * lattice_scale;
    let (positions, velocities) = (&positions.0, &velocities.0);
    let boundary_strain = params.walls_hold_stress && !params.walls_take_material_shear;
    let material = |i: usize| kinds[i] == Kind::Material;
    let scratch = &mut *scratch;
    // The receivers, the particles that need a strain rate: the material ones, and where
    // walls hold a stress of their own, the boundary ones with a moving candidate (or
    // moving themselves). Their pairs are evaluated by whichever of the two is lower in
    // cell order, so every particle with a receiver among its candidates takes part.
    if boundary_strain {
        grid.count_flagged(&mut scratch.counts, |j| velocities[j] != DVec2::ZERO);
        let moving = &scratch.counts;
        scratch.receivers.resize(kinds.len(), false);
        scratch
            .receivers
            .par_iter_mut()
            .enumerate()
            .with_min_len(CHUNK)
            .for_each(|(i, receiver)| {
                *receiver = material(i) || grid.any_flagged_candidate(positions[i], moving);
            });
    } else {
        scratch.receivers.clear();
    }
    let receivers = &scratch.receivers;
    let receiver = |i: usize| material(i) || (boundary_strain && receivers[i]);
    grid.count_flagged(&mut scratch.receiver_counts, receiver);
    let receiver_counts = &scratch.receiver_counts;
    // du of receiver i with neighbour j at r_ij (for the opposite view, swap and negate
    // r_ij): a material receiver sees a boundary neighbour's velocity extrapolated through
    // the wall, scaled by its grip; a boundary receiver sees the velocities as they are.
    let du = |i: usize, j: usize, rij: DVec2| {
        let du = velocities[j] - velocities[i];
        if material(i) && !material(j) {
            let grip = friction.map_or(1.0, |f| f.grip(i, j));
            du * (grip * no_slip_factor(rij, wall_offsets[j]))
        } else {
            du
        }
    };
    let sums = pair_sums.view::<GradientSums>(positions.len());
    grid.sum_over_pairs(
        positions,
        sums,
        |i| receiver(i) || grid.any_flagged_candidate(positions[i], receiver_counts),
        |i, j, rij, r2| {
            let w = kernel.weight(r2.sqrt()) / r2;
            let moments = DVec3::new(rij.x * rij.x, rij.x * rij.y, rij.y * rij.y) * w;
            // Column b of an outer product a (x) r is a * r_b; du_ji (x) r_ji has the same
            // sign as du_ij (x) r_ij.
            let shear = |du: DVec2| DMat2::from_cols(du * (w * rij.x), du * (w * rij.y));
            let sums = |du| GradientSums {
                shear: shear(du),
                moments,
            };
            match (material(i), material(j)) {
                (true, true) => {
                    let term = sums(velocities[j] - velocities[i]);
                    (term, term)
                }
                _ => {
                    let to_i = if receiver(i) {
                        sums(du(i, j, rij))
                    } else {
                        GradientSums::default()
                    };
                    let to_j = if receiver(j) {
                        sums(-du(j, i, -rij))
                    } else {
                        GradientSums::default()
                    };
                    (to_i, to_j)
                }
            }
        },
    );
    let sums = &*sums;
    strain_rates
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, eps)| {
            if !receiver(i) {
                if boundary_strain {
                    *eps = SymmetricTensor::default();
                }
                return;
            }
            let GradientSums { shear, moments: m } = grid.pair_sum(i, sums);
            let moments = DMat2::from_cols(DVec2::new(m.x, m.y), DVec2::new(m.y, m.z));
            let gradient = if moments.determinant() > singular {
                shear * moments.inverse()
            } else {
                shear * (1.0 / lattice_scale)
            };
            *eps = symmetric_part_doubled(gradient);
        });
    if params.walls_take_material_shear {
        grid.count_flagged(&mut scratch.counts, material);
        extrapolate_to_walls(
            &params,
            &grid,
            &kinds.0,
            positions,
            &scratch.counts,
            &mut strain_rates.0,
            &mut scratch.extrapolated,
        );
    }
}

/// eps_w = sum_j eps_j w_wj / sum_j w_wj over the material neighbours j of each boundary
/// particle w (zero without any: none among its candidates by the running count
/// `material_counts`); material particles keep theirs.
fn extrapolate_to_walls(
    params: &SolverParameters,
    grid: &NeighbourGrid,
    kinds: &[Kind],
    positions: &[DVec2],
    material_counts: &[u32],
    strain_rates: &mut Vec<SymmetricTensor>,
    scratch: &mut Vec<SymmetricTensor>,
) {
    let kernel = params.lattice.kernel();
    let material = &*strain_rates;
    scratch.resize(material.len(), SymmetricTensor::default());
    scratch
        .par_iter_mut()
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, eps)| {
            if kinds[i] == Kind::Material {
                *eps = material[i];
                return;
            }
            if !grid.any_flagged_candidate(positions[i], material_counts) {
                *eps = SymmetricTensor::default();
                return;
            }
            let (mut sum, mut weights) = (SymmetricTensor::default(), 0.0);
            grid.for_each_candidate(i, positions[i], positions, |j, _, r2| {
                if kinds[j] == Kind::Material {
                    let w = kernel.weight(r2.sqrt());
                    let e = material[j];
                    (sum.xx, sum.xy, sum.yy) = (sum.xx + w * e.xx, sum.xy + w * e.xy, sum.yy + w * e.yy);
                    weights += w;
                }
            });
            *eps = if weights > 0.0 {
                SymmetricTensor {
                    xx: sum.xx / weights,
                    xy: sum.xy / weights,
                    yy: sum.yy / weights,
                }
            } else {
                SymmetricTensor::default()
            };
        });
    std::mem::swap(strain_rates, scratch);
}

/// G + G^T for a velocity gradient G with G_ab = du_a/dx_b (row a, column b).
fn symmetric_part_doubled(g: DMat2) -> SymmetricTensor {
    let (c0, c1): (DVec2, DVec2) = (g.x_axis, g.y_axis);
    SymmetricTensor {
        xx: 2.0 * c0.x,
        xy: c1.x + c0.y,
        yy: 2.0 * c1.y,
    }
}
