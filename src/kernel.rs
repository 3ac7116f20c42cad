//! The MPS weight function and the lattice constants n0 and lambda (docs/physics.md, "Kernel and
//! operators"; thesis eq. 7, 10, 11).

/// Spatial dimension D_m of the operators.
pub const DIMENSIONS: f64 = 2.0;

/// The weight function of support radius r_e (eq. 7). It keeps 1 / r_e: the neighbour loops
/// evaluate it for every pair, and a division costs several multiplications.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel {
    inverse_re: f64,
}

impl Kernel {
    pub fn new(re: f64) -> Self {
        Self { inverse_re: 1.0 / re }
    }

    /// Weight w(r) = (1 - r/r_e)^3 for r <= r_e, else 0 (eq. 7).
    #[inline(always)]
    pub fn weight(&self, r: f64) -> f64 {
        let s = (1.0 - r * self.inverse_re).max(0.0);
        s * s * s
    }

    /// Derivative dw/dr = -3 (1 - r/r_e)^2 / r_e for r <= r_e, else 0.
    #[inline(always)]
    pub fn derivative(&self, r: f64) -> f64 {
        let s = (1.0 - r * self.inverse_re).max(0.0);
        -3.0 * s * s * self.inverse_re
    }
}

/// Constants of the operators, computed once from a particle deep inside the initial square
/// lattice of spacing `dl` (never from one near a wall or the surface).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LatticeConstants {
    /// Initial particle spacing DL (m).
    pub dl: f64,
    /// Support radius r_e (m).
    pub re: f64,
    /// Reference number density n0 = sum_j w(r_ij) (eq. 11).
    pub n0: f64,
    /// lambda = sum_j r_ij^2 w_ij / sum_j w_ij (discrete eq. 10), m^2.
    pub lambda: f64,
    /// (1/2) sum_j r_ij |w'(r_ij)|, which equals n0 in the continuum limit: it normalises
    /// the Hamiltonian pressure force so that it is exact for a linear field on the lattice.
    pub derivative_moment: f64,
    /// sum_j r_ij^2 w_ij e_x^2 e_y^2 (e = r_ij / |r_ij|), m^2: the moment by which the
    /// projected pair form of the stress divergence shears (`viscous_solve.rs`).
    pub shear_moment: f64,
    /// Neighbours of a particle inside the lattice (|r_ij| < r_e).
    pub neighbours: usize,
}

impl LatticeConstants {
    pub fn new(dl: f64, re: f64) -> Self {
        let reach = (re / dl).ceil() as i64;
        let kernel = Kernel::new(re);
        let (mut n0, mut moment, mut derivative_moment, mut shear_moment) = (0.0, 0.0, 0.0, 0.0);
        let mut neighbours = 0;
        for i in -reach..=reach {
            for j in -reach..=reach {
                if i == 0 && j == 0 {
                    continue;
                }
                let r = dl * ((i * i + j * j) as f64).sqrt();
                let w = kernel.weight(r);
                neighbours += usize::from(r < re);
                n0 += w;
                moment += r * r * w;
                derivative_moment -= 0.5 * r * kernel.derivative(r);
                shear_moment += dl.powi(4) * (i * i * j * j) as f64 / (r * r) * w;
            }
        }
        Self {
            dl,
            re,
            n0,
            lambda: moment / n0,
            derivative_moment,
            shear_moment,
            neighbours,
        }
    }

    /// The weight function of this support.
    pub fn kernel(&self) -> Kernel {
        Kernel::new(self.re)
    }

    /// Coefficient D_m / n0 of the gradient (eq. 8).
    pub fn gradient_coefficient(&self) -> f64 {
        DIMENSIONS / self.n0
    }

    /// Coefficient 2 D_m / (lambda n0) of the Laplacian (eq. 9).
    pub fn laplacian_coefficient(&self) -> f64 {
        2.0 * DIMENSIONS / (self.lambda * self.n0)
    }

    /// The factor on the Laplacian's coefficient of the projected pair form
    /// sum_j W_ij ((v_j - v_i) . e_ij) e_ij that makes its simple shear exact on the lattice:
    /// lambda n0 / (2 shear_moment), D_m + 2 = 4 for an isotropic support; 4.17 on the square
    /// lattice at r_e = 4 DL, whose fourth moments are 4 % off isotropic.
    pub fn projection_factor(&self) -> f64 {
        self.lambda * self.n0 / (2.0 * self.shear_moment)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_vanishes_at_and_beyond_the_support() {
        let kernel = Kernel::new(1.0);
        assert_eq!(kernel.weight(1.0), 0.0);
        assert_eq!(kernel.weight(2.0), 0.0);
        assert_eq!(kernel.derivative(2.0), 0.0);
        assert_eq!(kernel.weight(0.0), 1.0);
        assert!((kernel.weight(0.5) - 0.125).abs() < 1e-15);
        assert!((kernel.derivative(0.5) + 0.75).abs() < 1e-15);
    }

    #[test]
    fn laplacian_of_a_quadratic_is_exact_on_the_lattice() {
        // phi = x^2 + y^2 has Laplacian 4 everywhere.
        let c = LatticeConstants::new(1.0, 4.0);
        let mut sum = 0.0;
        for i in -4i64..=4 {
            for j in -4i64..=4 {
                let r2 = (i * i + j * j) as f64;
                sum += r2 * Kernel::new(4.0).weight(r2.sqrt());
            }
        }
        assert!((c.laplacian_coefficient() * sum - 4.0).abs() < 1e-12);
    }

    #[test]
    fn gradient_of_a_linear_field_is_exact_on_the_lattice() {
        // phi = 3x - 2y: (D/n0) sum (phi_j - phi_i) r_ij / r^2 w = (3, -2).
        let c = LatticeConstants::new(0.01, 0.04);
        let (mut gx, mut gy) = (0.0, 0.0);
        for i in -4i64..=4 {
            for j in -4i64..=4 {
                if i == 0 && j == 0 {
                    continue;
                }
                let (x, y) = (0.01 * i as f64, 0.01 * j as f64);
                let r2 = x * x + y * y;
                let w = Kernel::new(0.04).weight(r2.sqrt());
                let dphi = 3.0 * x - 2.0 * y;
                gx += dphi * x / r2 * w;
                gy += dphi * y / r2 * w;
            }
        }
        let k = c.gradient_coefficient();
        assert!((k * gx - 3.0).abs() < 1e-12 && (k * gy + 2.0).abs() < 1e-12);
    }
}
