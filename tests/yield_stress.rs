//! The yield-stress rheologies (`papanastasiou1987_bingham.rs`,
//! `herschel_bulkley1926_papanastasiou.rs`) on plane Poiseuille flow, built like the
//! Newtonian one of `tests/viscous.rs`: walls on y = 0 and y = h, periodic in x, driven from
//! rest by the along-channel gravity g_x, implicit viscous term at the acoustic step. With
//! G = rho g_x the shear stress is G s at a distance s from the centre line, so the fluid is
//! rigid (a plug) for s < s0 = tau_y / G and sheared outside, where
//! tau_y + K |du/ds|^n = G s. Integrating from the wall (u = 0 at s = h/2):
//!   u(s) = n / (n + 1) K^(-1/n) / G [ (G h/2 - tau_y)^((n+1)/n) - (G s - tau_y)^((n+1)/n) ]
//! for s >= s0, and the plug moves at u(s0). n = 1, K = eta_p is Bingham's closed form,
//!   u(s) = [ (G h/2 - tau_y)^2 - (G s - tau_y)^2 ] / (2 eta_p G).
//! The regularised laws the scenes run have a steady profile of their own, which the
//! discretisation converges to: G s = eta(gamma) gamma for the shear rate gamma(s), and
//! u(s) = integral of gamma from s to h/2 (computed here by bisection and quadrature). The
//! tests measure both: the distance to the ideal law, and the convergence to the regularised
//! one.

use talus::Simulation;
use talus::systems::motion::viscous_solve::ViscousSolveStats;
use talus::systems::stress::ShearRateLaw;
use talus::systems::stress::herschel_bulkley1926_papanastasiou::HerschelBulkley;
use talus::systems::stress::papanastasiou1987_bingham::Bingham;

use crate::common::{DENSITY, HEIGHT, channel, gravity_x, l2_error};

/// tau_y (Pa): G h / 2 = rho g_x h / 2 = 150 Pa at the walls, so the plug is the middle half
/// of the channel, s0 = h / 4.
const YIELD_STRESS: f64 = 75.0;
/// Papanastasiou's m (s): tau_y m = 1500 Pa s, 100 times eta_p, so the plug shears at under
/// 1 / m = 0.05 1/s. m = 200 s gives the plug 10 times that viscosity: errors 2 to 3 times
/// larger with the arithmetic pair mean, about the same with the harmonic.
const REGULARISATION: f64 = 20.0;
/// eta_p (Pa s) of the Bingham fluid: 30 Pa s at the walls, the plug at 0.0125 m/s.
const PLASTIC_VISCOSITY: f64 = 15.0;
/// K (Pa s^0.5) and n of the Herschel-Bulkley fluid: 24 Pa s at the walls, the plug at
/// 0.0104 m/s.
const CONSISTENCY: f64 = 30.0;
const FLOW_INDEX: f64 = 0.5;

/// The driving stress gradient G = rho g_x (Pa/m).
fn stress_gradient() -> f64 {
    DENSITY * gravity_x()
}

/// The exact steady profile of an ideal Herschel-Bulkley fluid (module comment), u_x at
/// height y.
fn ideal(y: f64, consistency: f64, flow_index: f64) -> f64 {
    let g = stress_gradient();
    let s = (y - 0.5 * HEIGHT).abs().max(YIELD_STRESS / g);
    let power = (flow_index + 1.0) / flow_index;
    flow_index / (flow_index + 1.0) * consistency.powf(-1.0 / flow_index) / g
        * ((0.5 * g * HEIGHT - YIELD_STRESS).powf(power) - (g * s - YIELD_STRESS).powf(power))
}

/// The steady profile of the regularised `law` itself, tabulated at `POINTS` + 1 distances
/// s_k = k h / (2 POINTS) from the centre line.
struct RegularisedProfile(Vec<f64>);

const POINTS: usize = 4000;

impl RegularisedProfile {
    fn new(law: &impl ShearRateLaw) -> Self {
        let g = stress_gradient();
        let ds = 0.5 * HEIGHT / POINTS as f64;
        // eta(gamma) gamma grows with gamma for every law here: bisect for G s.
        let shear_rate = |stress: f64| {
            let (mut lo, mut hi) = (0.0, 1.0);
            while law.viscosity(hi) * hi < stress {
                hi *= 2.0;
            }
            for _ in 0..200 {
                let mid = 0.5 * (lo + hi);
                if law.viscosity(mid) * mid < stress {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            0.5 * (lo + hi)
        };
        let rates: Vec<f64> = (0..=POINTS).map(|k| shear_rate(g * k as f64 * ds)).collect();
        // Trapezoids from the wall (u = 0 at s = h/2) inwards.
        let mut u = vec![0.0; POINTS + 1];
        for k in (0..POINTS).rev() {
            u[k] = u[k + 1] + 0.5 * ds * (rates[k] + rates[k + 1]);
        }
        Self(u)
    }

    /// u_x at height y, interpolated linearly.
    fn at(&self, y: f64) -> f64 {
        let x = ((y - 0.5 * HEIGHT).abs() / (0.5 * HEIGHT) * POINTS as f64).min(POINTS as f64);
        let k = (x as usize).min(POINTS - 1);
        let f = x - k as f64;
        (1.0 - f) * self.0[k] + f * self.0[k + 1]
    }
}

/// The two yield-stress laws of the tests, as the scene writes them and as constants.
trait PlugLaw: ShearRateLaw + Sized {
    fn scene_text(&self) -> String;
    /// (K, n) of the ideal law.
    fn ideal_constants(&self) -> (f64, f64);
}

impl PlugLaw for Bingham {
    fn scene_text(&self) -> String {
        format!(
            "Bingham(plastic_viscosity: {}, yield_stress: {}, regularisation: {})",
            self.plastic_viscosity, self.yield_stress, self.regularisation
        )
    }
    fn ideal_constants(&self) -> (f64, f64) {
        (self.plastic_viscosity, 1.0)
    }
}

impl PlugLaw for HerschelBulkley {
    fn scene_text(&self) -> String {
        format!(
            "HerschelBulkley(consistency: {}, flow_index: {}, yield_stress: {}, regularisation: {}, viscosity_cap: {:e})",
            self.consistency, self.flow_index, self.yield_stress, self.regularisation, self.viscosity_cap
        )
    }
    fn ideal_constants(&self) -> (f64, f64) {
        (self.consistency, self.flow_index)
    }
}

/// Relative L2 distance of the regularised law's profile to the ideal law's, across the
/// channel.
fn regularisation_distance(regularised: &RegularisedProfile, consistency: f64, flow_index: f64) -> f64 {
    let (mut error, mut norm) = (0.0, 0.0);
    for k in 0..=POINTS {
        let y = 0.5 * HEIGHT * k as f64 / POINTS as f64;
        let expected = ideal(y, consistency, flow_index);
        error += (regularised.at(y) - expected).powi(2);
        norm += expected * expected;
    }
    (error / norm).sqrt()
}

/// Relative L2 errors at steady state (t = 0.1 s): against the ideal law and against the
/// regularised law's own profile.
struct SteadyErrors {
    ideal: f64,
    regularised: f64,
}

/// Runs the channel to steady state and returns its errors, printing them with the cost.
fn steady_errors(rows: usize, law: &impl PlugLaw, mean: Option<&str>) -> SteadyErrors {
    let mut scene = channel(rows, &law.scene_text(), "viscous_term: Implicit()", 0.1);
    if let Some(mean) = mean {
        scene.solver.viscosity_mean = ron::from_str(mean).unwrap();
    }
    let regularised = RegularisedProfile::new(law);
    let (consistency, flow_index) = law.ideal_constants();
    let mut sim = Simulation::new(&scene).unwrap();
    let mut errors = Vec::new();
    for t in [0.05, 0.1] {
        sim.run_until(t).unwrap();
        errors.push(l2_error(&sim, |_, y| ideal(y, consistency, flow_index)));
    }
    let to_regularised = l2_error(&sim, |_, y| regularised.at(y));
    let s = *sim.world.resource::<ViscousSolveStats>();
    println!(
        "{}, h/DL = {rows}, {} mean: relative L2 error against the ideal law {:.4} at t = 0.05 s, {:.4} at 0.1 s; against the regularised law's profile {to_regularised:.4} (the regularised profile is {:.4} off the ideal); {} steps, {:.1} CG iterations a step, {} unconverged",
        law.scene_text(),
        mean.unwrap_or("the rheology's"),
        errors[0],
        errors[1],
        regularisation_distance(&regularised, consistency, flow_index),
        sim.clock().step,
        s.total_iterations as f64 / s.solves as f64,
        s.unconverged
    );
    assert_eq!(s.unconverged, 0);
    SteadyErrors {
        ideal: errors[1],
        regularised: to_regularised,
    }
}

const BINGHAM: Bingham = Bingham {
    plastic_viscosity: PLASTIC_VISCOSITY,
    yield_stress: YIELD_STRESS,
    regularisation: REGULARISATION,
};

fn herschel_bulkley(regularisation: f64) -> HerschelBulkley {
    HerschelBulkley {
        consistency: CONSISTENCY,
        flow_index: FLOW_INDEX,
        yield_stress: YIELD_STRESS,
        regularisation,
        viscosity_cap: 2e4,
    }
}

/// At h/DL = 20 and 40, with the rheology's pair mean (harmonic): within 10 % of the ideal
/// law at 40, and converging to the regularised law's own profile, the error at least
/// halving from 20 to 40 (the distance between the two profiles does not fall with DL).
fn converges(law: &impl PlugLaw) {
    let coarse = steady_errors(20, law, None);
    let fine = steady_errors(40, law, None);
    assert!(
        fine.ideal < 0.10,
        "h/DL = 40: relative L2 error {:.4} against the ideal law (target 0.10)",
        fine.ideal
    );
    assert!(
        fine.regularised < 0.5 * coarse.regularised,
        "h/DL = 20 to 40: the error against the regularised profile went from {:.4} to {:.4}, not halving",
        coarse.regularised,
        fine.regularised
    );
}

#[test]
fn bingham_poiseuille_converges_to_the_plug_profile() {
    converges(&BINGHAM);
}

#[test]
fn herschel_bulkley_poiseuille_converges_to_the_power_law_plug_profile() {
    converges(&herschel_bulkley(REGULARISATION));
}

/// The table of errors: both laws at h/DL = 20, 40 and 80 with m = 20 and 200 s, with each
/// pair mean.
#[test]
#[ignore = "measurement: cargo test --release --test yield_stress -- --ignored --nocapture"]
fn errors_by_resolution_regularisation_and_mean() {
    for mean in ["Some(Harmonic)", "Some(Arithmetic)"] {
        for m in [20.0, 200.0] {
            for rows in [20, 40, 80] {
                let bingham = Bingham {
                    regularisation: m,
                    ..BINGHAM
                };
                steady_errors(rows, &bingham, Some(mean));
                steady_errors(rows, &herschel_bulkley(m), Some(mean));
            }
        }
    }
}
