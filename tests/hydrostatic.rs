//! A water column at rest in a tank (scenes/hydrostatic_water.ron): after the damped
//! settling, the water stays still and the pressure is hydrostatic, p = rho g (H - y).
//! One test checks both on one settled run: the settling is nearly all of its time.

use crate::one_thread::on_one_thread;
use glam::DVec2;
use talus::particles::{Kind, Kinds, Positions, Pressures, Velocities};
use talus::{Scene, Simulation};

fn material<'a, T: Copy>(sim: &'a Simulation, values: &'a [T]) -> impl Iterator<Item = T> + 'a {
    let kinds = sim.column::<Kinds>().unwrap();
    values
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .map(|(v, _)| *v)
}

/// What a settled run shows.
struct Settled {
    scene: Scene,
    /// Largest material speed seen after settling (m/s), and its bound 1e-3 sqrt(g H).
    worst_speed: f64,
    speed_bound: f64,
    /// Largest kinetic energy of the material after settling (J per metre of depth).
    worst_kinetic_energy: f64,
    /// How far the top row moved after settling (m).
    drift: f64,
    /// Position and pressure of every material particle at the end.
    material: Vec<(DVec2, f64)>,
}

/// Height of the top row of particles (m): the highest centre plus half a spacing.
fn top_row(sim: &Simulation, dl: f64) -> f64 {
    material(sim, sim.column::<Positions>().unwrap())
        .map(|p| p.y)
        .fold(f64::MIN, f64::max)
        + 0.5 * dl
}

fn settle_and_watch() -> Settled {
    let scene = Scene::load("scenes/hydrostatic_water.ron".as_ref()).unwrap();
    let settled = scene.solver.settling.as_ref().unwrap().duration;
    let (g, dl) = (scene.gravity.magnitude, scene.particle_spacing);
    let mut sim = Simulation::new(&scene).unwrap();
    sim.run_until(settled).unwrap();
    let h = top_row(&sim, dl);
    assert!(
        scene.end_time - settled > 5.0 * (h / g).sqrt(),
        "observe several sqrt(H/g)"
    );
    let mass = sim.parameters().particle_mass();
    let (mut worst_speed, mut worst_kinetic_energy): (f64, f64) = (0.0, 0.0);
    let mut t = settled;
    while t < scene.end_time - 1e-9 {
        t = (t + 0.05).min(scene.end_time);
        sim.run_until(t).unwrap();
        let velocities = sim.column::<Velocities>().unwrap();
        worst_speed = material(&sim, velocities)
            .map(|u| u.length())
            .fold(worst_speed, f64::max);
        let kinetic_energy: f64 = material(&sim, velocities)
            .map(|u| 0.5 * mass * u.length_squared())
            .sum();
        worst_kinetic_energy = worst_kinetic_energy.max(kinetic_energy);
    }
    let drift = (top_row(&sim, dl) - h).abs();
    let positions = sim.column::<Positions>().unwrap();
    let pressures = sim.column::<Pressures>().unwrap();
    Settled {
        material: material(&sim, positions).zip(material(&sim, pressures)).collect(),
        speed_bound: 1e-3 * (g * h).sqrt(),
        scene,
        worst_speed,
        worst_kinetic_energy,
        drift,
    }
}

#[test]
fn a_settled_column_stays_at_rest_with_a_hydrostatic_pressure() {
    // On a thread of its own: `one_thread`.
    let s = on_one_thread(settle_and_watch);
    stays_at_rest(&s);
    pressure_is_hydrostatic_below_three_spacings(&s);
}

fn stays_at_rest(s: &Settled) {
    println!(
        "max speed after settling {:.3e} m/s (bound {:.3e}), max kinetic energy {:.2e} J/m, surface drift {:.2e} m",
        s.worst_speed, s.speed_bound, s.worst_kinetic_energy, s.drift
    );
    assert!(
        s.worst_speed < s.speed_bound,
        "spurious motion: {:.3e} m/s",
        s.worst_speed
    );
    assert!(
        s.drift < 0.1 * s.scene.particle_spacing,
        "the surface drifted by {:.2e} m",
        s.drift
    );
}

fn pressure_is_hydrostatic_below_three_spacings(s: &Settled) {
    let (rho, g, dl) = (
        s.scene.material.density,
        s.scene.gravity.magnitude,
        s.scene.particle_spacing,
    );
    // The depth of water, from its volume at rest: particles times DL^2 over the tank's
    // width. It does not depend on how the surface row packs (with the summation density
    // the settled top row packed densest and its height put the surface 0.8 DL too low).
    // The water's mean compression, about 0.5 %, puts the true surface 0.1 DL below this
    // H, which raises rho g (H - y) by up to 3 % at 3.5 DL: against the model, not for it.
    let width = s.scene.domain.max.0 - s.scene.domain.min.0;
    let h = s.material.len() as f64 * dl * dl / width;
    // The pressure profile, averaged over horizontal layers one spacing thick (what a row of
    // pressure sensors reads); single particles scatter by about 13 % in a settled packing.
    let layers = (h / dl).floor() as usize;
    let mut sums = vec![(0.0, 0.0, 0usize); layers];
    for &(r, p) in &s.material {
        let depth = h - r.y;
        if depth > 3.0 * dl {
            let layer = ((depth / dl) as usize).min(layers - 1);
            sums[layer].0 += p;
            sums[layer].1 += depth;
            sums[layer].2 += 1;
        }
    }
    let mut worst: f64 = 0.0;
    for (p, depth, count) in sums.into_iter().filter(|s| s.2 > 0) {
        let (p, depth) = (p / count as f64, depth / count as f64);
        let exact = rho * g * depth;
        println!("depth {depth:.4} m: p = {p:.1} Pa, rho g (H - y) = {exact:.1} Pa");
        worst = worst.max((p - exact).abs() / exact);
    }
    assert!(
        worst < 0.05,
        "layer-averaged pressure off hydrostatic by {:.1} %",
        100.0 * worst
    );
}
