//! Hard cases stay numerically stable. Each run is watched every step: no NaN or infinity and
//! no material particle out of the domain or through a wall (the blow-up guard stops the run
//! and fails the test), kinetic energy bounded by the potential energy released since the
//! start plus a margin, the compression of the density that feeds the equation of state
//! under the weakly compressible bound of 1 % (docs/physics.md), and each case ends in the state
//! it must. An impact at speed u compresses a weakly compressible medium by about u / c0 (the
//! water hammer), where a flow compresses by (u / c0)^2: the cases whose grains strike a
//! wall take the c0 that keeps that under 1 %, not the default 10 U_max (docs/physics.md,
//! "Equation of state").

use crate::one_thread::on_one_thread;
use crate::watch::{self, assert_weakly_compressible};
use talus::particles::{Kind, Kinds, Positions, Velocities};
use talus::{Scene, Simulation};

/// What a watched run saw.
#[derive(Debug)]
struct Watched {
    /// Largest kinetic energy, and the largest excess of kinetic energy over the potential
    /// energy released so far, both as fractions of the potential energy of the material
    /// above its lowest particle at the start (J/m over J/m).
    peak_kinetic: f64,
    worst_excess: f64,
    /// Largest n/n0 - 1 of a material particle.
    worst_compression: f64,
    /// Kinetic energy at the end, as a fraction of the releasable energy.
    final_kinetic: f64,
    /// Largest material speed at the end (m/s), and the material's extent then.
    final_speed: f64,
    final_top: f64,
    final_left: f64,
    final_right: f64,
}

/// Energy and extent of the material: (potential, kinetic, top, left, right, max speed).
fn state(sim: &Simulation) -> (f64, f64, f64, f64, f64, f64) {
    let p = sim.parameters();
    let (mass, g) = (p.particle_mass(), p.gravity);
    let kinds = sim.column::<Kinds>().unwrap();
    let (r, u) = (
        sim.column::<Positions>().unwrap(),
        sim.column::<Velocities>().unwrap(),
    );
    let (mut potential, mut kinetic, mut speed) = (0.0, 0.0, 0.0f64);
    let (mut top, mut left, mut right) = (f64::NEG_INFINITY, f64::INFINITY, f64::NEG_INFINITY);
    for i in (0..kinds.len()).filter(|&i| kinds[i] == Kind::Material) {
        potential -= mass * g.dot(r[i]);
        kinetic += 0.5 * mass * u[i].length_squared();
        speed = speed.max(u[i].length());
        (top, left, right) = (top.max(r[i].y), left.min(r[i].x), right.max(r[i].x));
    }
    (potential, kinetic, top, left, right, speed)
}

fn watch(text: &str, until: f64) -> Watched {
    on_one_thread(|| {
        let scene = Scene::parse("stability.ron".as_ref(), text).unwrap();
        let mut sim = Simulation::new(&scene).unwrap();
        let (potential0, ..) = state(&sim);
        // The potential energy there is to release: of the material above its lowest particle.
        let kinds = sim.column::<Kinds>().unwrap();
        let g = sim.parameters().gravity;
        let lowest = (0..kinds.len())
            .filter(|&i| kinds[i] == Kind::Material)
            .map(|i| -g.dot(sim.column::<Positions>().unwrap()[i]))
            .fold(f64::INFINITY, f64::min);
        let material = kinds.iter().filter(|&&k| k == Kind::Material).count() as f64;
        let available = potential0 - material * sim.parameters().particle_mass() * lowest;
        let mut watched = Watched {
            peak_kinetic: 0.0,
            worst_excess: f64::NEG_INFINITY,
            worst_compression: 0.0,
            final_kinetic: 0.0,
            final_speed: 0.0,
            final_top: 0.0,
            final_left: 0.0,
            final_right: 0.0,
        };
        while sim.time() < until * (1.0 - 1e-12) {
            let step = sim.step();
            assert!(step.is_ok(), "{}: {}", scene.name, step.unwrap_err());
            let (potential, kinetic, ..) = state(&sim);
            watched.peak_kinetic = watched.peak_kinetic.max(kinetic / available);
            watched.worst_excess = watched
                .worst_excess
                .max((kinetic - (potential0 - potential)) / available);
            watched.worst_compression = watched.worst_compression.max(watch::compression(&sim));
        }
        let (_, kinetic, top, left, right, speed) = state(&sim);
        watched.final_kinetic = kinetic / available;
        (
            watched.final_top,
            watched.final_left,
            watched.final_right,
            watched.final_speed,
        ) = (top, left, right, speed);
        println!("{}: {watched:?}", scene.name);
        watched
    })
}

/// The energy check every case shares: kinetic energy never above the potential energy
/// released plus `margin` (a fraction of the releasable energy).
fn assert_energy_bounded(name: &str, w: &Watched, margin: f64) {
    assert!(
        w.worst_excess <= margin,
        "{name}: kinetic energy exceeds the potential energy released by {:.2} % of the releasable energy (margin {:.1} %)",
        100.0 * w.worst_excess,
        100.0 * margin
    );
}

/// A granular scene: glass beads (mu(I)) with the continuity density and the implicit
/// viscous term, as the shipped granular scenes use; `blocks`, `walls`, `extra` are RON.
fn granular(name: &str, domain: (f64, f64), dl: f64, rheology: &str, blocks: &str, solver: &str) -> String {
    format!(
        r#"Scene(
    name: "{name}",
    domain: Domain(min: (0.0, 0.0), max: ({}, {})),
    material: Material(density: 1500.0, rheology: {rheology}),
    particle_spacing: {dl},
    blocks: [{blocks}],
    walls: [Tank(min: (0.0, 0.0), max: ({}, {}), open_top: true)],
    solver: Solver(viscous_term: Implicit(), density: Continuity(){solver}),
    end_time: 10.0,
)"#,
        domain.0, domain.1, domain.0, domain.1
    )
}

/// The hard cases, each as (scene, end time).
fn tall_column() -> (String, f64) {
    // 0.02 m wide, 0.2 m tall, in the middle of a 0.6 m plate, to 2.5 tau_c = 2.5 sqrt(H / g).
    // Its grains strike the column's foot at 1-2 m/s, and its front's tip the side walls at
    // up to 0.85 m/s near the end: c0 = 100 m/s, 100 times that speed as docs/physics.md
    // asks of impacts, keeps them within the bound (0.34 %, measured; 0.47 % without contact
    // friction). At 60 m/s one grain of the tip struck the left wall at 1.2 % with contact
    // friction and 0.71 % without; the default 19.8 m/s gave 4.5 %.
    let text = granular(
        "tall_column",
        (0.6, 0.25),
        0.004,
        "MuI()",
        "Rectangle(min: (0.29, 0.0), max: (0.31, 0.2))",
        ", sound_speed: Fixed(100.0)",
    );
    (text, 2.5 * (0.2f64 / 9.81).sqrt())
}

fn impact() -> (String, f64) {
    // Released 0.05 m above the floor: its top strikes the grains below at up to
    // sqrt(2 g 0.1 m) = 1.4 m/s. c0 = 200 m/s, 140 times that, keeps the impact within the
    // bound (the default, 10 times the free fall over the block's own height, 9.9 m/s: 9.4 %).
    // DL = 5 mm (10 x 10 grains): an impact compresses by u / c0 at any spacing, and the
    // steps are then ten times those of the default c0 at DL = 2.5 mm, not twenty. The tank
    // just holds the block and its splash, and the run ends 0.1 s after the impact (at
    // t = 0.1 s): its walls' particles are most of the cost.
    let text = granular(
        "impact",
        (0.25, 0.12),
        0.005,
        "MuI()",
        "Rectangle(min: (0.1, 0.05), max: (0.15, 0.1))",
        ", sound_speed: Fixed(200.0)",
    );
    (text, 0.2)
}

fn layer_between_walls() -> (String, f64) {
    // A layer 0.03 m deep filling a 0.2 m tank: two corners, and nowhere to flow.
    let text = granular(
        "corners",
        (0.2, 0.1),
        0.0025,
        "MuI()",
        "Rectangle(min: (0.0, 0.0), max: (0.2, 0.03))",
        "",
    );
    (text, 0.3)
}

fn stiff_cap() -> (String, f64) {
    // eta_t = 1e4 Pa s, 20 times the reference's, at its DL = 2 mm, c0 = 10 m/s and
    // dt = 5e-5 s: the explicit viscous limit would be 0.125 rho DL^2 / eta_t = 7.5e-11 s.
    let text = granular(
        "stiff_cap",
        (0.3, 0.15),
        0.002,
        "MuI(viscosity_cap: 1.0e4)",
        "Rectangle(min: (0.0, 0.0), max: (0.05, 0.1))",
        ", sound_speed: Fixed(10.0), time_step: Fixed(5.0e-5)",
    );
    (text, 0.2)
}

fn fine() -> (String, f64) {
    let text = granular(
        "fine",
        (0.06, 0.04),
        0.0005,
        "MuI()",
        "Rectangle(min: (0.0, 0.0), max: (0.02, 0.02))",
        "",
    );
    (text, 0.02)
}

#[test]
fn a_column_of_aspect_ratio_10_collapses_and_spreads() {
    let (text, until) = tall_column();
    let w = watch(&text, until);
    assert_energy_bounded("tall column", &w, 0.02);
    assert_weakly_compressible("tall column", w.worst_compression);
    assert!(
        w.final_top < 0.5 * 0.2,
        "the column must have collapsed: top at {:.3} m",
        w.final_top
    );
    assert!(
        w.final_left < 0.29 - 0.04 && w.final_right > 0.31 + 0.04,
        "it must have spread both ways: {:.3} to {:.3} m",
        w.final_left,
        w.final_right
    );
}

#[test]
fn a_block_dropped_onto_the_floor_loses_energy_in_the_impact() {
    let (text, until) = impact();
    let w = watch(&text, until);
    assert_energy_bounded("impact", &w, 0.02);
    assert_weakly_compressible("impact", w.worst_compression);
    assert!(
        w.final_kinetic < 0.5 * w.peak_kinetic,
        "the impact must dissipate: kinetic energy {:.3} at the end against {:.3} at its peak",
        w.final_kinetic,
        w.peak_kinetic
    );
}

#[test]
fn a_layer_between_two_walls_stays_at_rest() {
    let (text, until) = layer_between_walls();
    let w = watch(&text, until);
    assert_energy_bounded("corners", &w, 0.02);
    assert_weakly_compressible("corners", w.worst_compression);
    // At rest: below 1 % of the free-fall speed over its depth.
    let bound = 0.01 * (2.0 * 9.81 * 0.03f64).sqrt();
    assert!(
        w.final_speed < bound,
        "speed {:.2e} m/s at the end (bound {bound:.2e})",
        w.final_speed
    );
}

#[test]
fn a_stiff_viscosity_cap_of_1e4_pa_s_stays_stable_at_the_references_step() {
    let (text, until) = stiff_cap();
    let w = watch(&text, until);
    assert_energy_bounded("stiff cap", &w, 0.02);
    assert_weakly_compressible("stiff cap", w.worst_compression);
    assert!(
        w.final_top < 0.1,
        "the column must have slumped: top at {:.3} m",
        w.final_top
    );
}

#[test]
fn a_fine_resolution_of_half_a_millimetre_stays_stable() {
    let (text, until) = fine();
    let w = watch(&text, until);
    assert_energy_bounded("fine", &w, 0.02);
    assert_weakly_compressible("fine", w.worst_compression);
    assert!(
        w.final_right > 0.02,
        "the column must have begun to spread: front at {:.4} m",
        w.final_right
    );
}
