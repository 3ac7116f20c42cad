//! The exact solutions the project checks itself against (docs/physics.md, "Analytical solutions").

use crate::systems::stress::jop2006_mu_i::MuIRheology;

/// The steady uniform layer of depth `depth` on a slope `slope_deg` of a mu(I) material
/// (thesis eq. 21-23), y measured from the bed along its normal.
#[derive(Clone, Debug)]
pub struct UniformLayer {
    pub depth: f64,
    pub slope: f64,
    pub gravity: f64,
    pub bulk_density: f64,
    pub rheology: MuIRheology,
}

impl UniformLayer {
    /// tan theta: the friction factor everywhere in the layer (eq. 21).
    pub fn friction(&self) -> f64 {
        self.slope.tan()
    }

    /// I_theta = I0 (tan theta - mu_s) / (mu_2 - tan theta) (eq. 23); `None` when no steady
    /// flow exists (tan theta outside (mu_s, mu_2)).
    pub fn inertial_number(&self) -> Option<f64> {
        let (m, t) = (&self.rheology, self.friction());
        (t > m.mu_s && t < m.mu_2).then(|| m.i0 * (t - m.mu_s) / (m.mu_2 - t))
    }

    /// p = rho g (H - y) cos theta (eq. 21), Pa.
    pub fn pressure(&self, y: f64) -> f64 {
        self.bulk_density * self.gravity * (self.depth - y).max(0.0) * self.slope.cos()
    }

    /// tau_xy = rho g (H - y) sin theta (eq. 21), Pa.
    pub fn shear_stress(&self, y: f64) -> f64 {
        self.pressure(y) * self.friction()
    }

    /// Bagnold's profile (eq. 22), m/s:
    /// u(y) = (2/3) I_theta sqrt(phi cos theta) (H/d)^{3/2} [1 - (1 - y/H)^{3/2}] sqrt(g d).
    pub fn velocity(&self, y: f64) -> Option<f64> {
        let i = self.inertial_number()?;
        let (d, h) = (self.rheology.grain_diameter, self.depth);
        let s = (1.0 - (y / h).clamp(0.0, 1.0)).powf(1.5);
        Some(
            2.0 / 3.0
                * i
                * (self.rheology.solid_fraction * self.slope.cos()).sqrt()
                * (h / d).powf(1.5)
                * (1.0 - s)
                * (self.gravity * d).sqrt(),
        )
    }
}

/// The steepest free surface a mu(I) material holds at rest, tan theta_max with
/// sin theta_max = mu_s: where it does not flow, |tau| <= mu_s p (eq. 19), and in 2D |tau|
/// is the radius and p the centre of Mohr's circle, so the traction on a plane parallel to
/// a free surface sloping at theta, whose ratio is tan theta (the weight of the grains above
/// it), can be held only while sin theta <= mu_s. For glass beads (mu_s = tan 20.9 deg)
/// theta_max = 22.45 deg, tan theta_max = 0.4132.
pub fn steepest_slope_at_rest(mu_s: f64) -> f64 {
    let sin = mu_s.clamp(0.0, 1.0);
    sin / (1.0 - sin * sin).sqrt()
}

/// What any deposit at rest of a column of aspect ratio `a` = H_0 / L_0 against a back wall
/// that carries no shear (free-slip, or the symmetry plane of a two-sided column; area
/// a L_0^2) can be, its free surface nowhere steeper than `slope` and nowhere above H_0, in
/// units of L_0: from its peak the surface falls by at most `slope` per unit length, so the
/// deposit holds at least the triangle H^2 / (2 slope), and its surface lies below
/// min(H_0, slope (L - x)). A back wall of friction can hold a sliver above these: it
/// carries part of the weight of the grains beside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DepositBounds {
    /// The tallest deposit, H / L_0 <= min(a, sqrt(2 a slope)).
    pub tallest: f64,
    /// The shortest runout (L - L_0) / L_0: a / (2 slope) while a flat top of H_0 can
    /// remain (a <= 2 slope, a truncated cone with its face at `slope`), sqrt(2 a / slope) - 1
    /// above (the triangle of that slope).
    pub shortest_runout: f64,
}

impl DepositBounds {
    pub fn new(a: f64, slope: f64) -> Self {
        let shortest_runout = if a <= 2.0 * slope {
            a / (2.0 * slope)
        } else {
            (2.0 * a / slope).sqrt() - 1.0
        };
        Self {
            tallest: a.min((2.0 * a * slope).sqrt()),
            shortest_runout,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_thesis_chute_matches_physics_md() {
        let layer = UniformLayer {
            depth: 0.029,
            slope: 24.5_f64.to_radians(),
            gravity: 9.81,
            bulk_density: 1500.0,
            rheology: MuIRheology::new(&crate::scene::Rheology::glass_beads(), 1500.0).unwrap(),
        };
        let i = layer.inertial_number().unwrap();
        assert!((i - 0.10977).abs() < 5e-5, "I_theta = {i}");
        let surface = layer.velocity(0.029).unwrap();
        assert!((surface - 0.418).abs() < 1e-3, "surface speed {surface}");
        let ud = surface / (9.81_f64 * 0.029).sqrt();
        assert!((ud - 0.784).abs() < 1e-3, "U_d = {ud}");
    }

    #[test]
    fn glass_beads_deposits_are_bounded_by_their_angle_at_rest() {
        let mu_s = 20.9_f64.to_radians().tan();
        let slope = steepest_slope_at_rest(mu_s);
        assert!((slope.atan().to_degrees() - 22.45).abs() < 0.01, "{slope}");
        // Below a = 2 slope a flat top can remain; the runout bound is continuous there.
        let edge = 2.0 * slope;
        let (below, above) = (
            DepositBounds::new(edge - 1e-9, slope),
            DepositBounds::new(edge + 1e-9, slope),
        );
        assert!((below.shortest_runout - above.shortest_runout).abs() < 1e-6);
        assert!((below.tallest - edge).abs() < 1e-6 && (above.tallest - edge).abs() < 1e-6);
        // a = 1: H <= 0.909 L_0, where Lube et al. 2005 report H_0.
        let one = DepositBounds::new(1.0, slope);
        assert!((one.tallest - 0.9091).abs() < 1e-4, "{one:?}");
        assert!((one.shortest_runout - 1.2001).abs() < 1e-4, "{one:?}");
        // The triangle's area is the column's.
        let six = DepositBounds::new(6.0, slope);
        let (h, l) = (six.tallest, six.shortest_runout + 1.0);
        assert!((h * l / 2.0 - 6.0).abs() < 1e-9 && (h / l - slope).abs() < 1e-12);
    }
}
