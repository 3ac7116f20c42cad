//! The `PressureSensor` probe: on the side wall of a water column at rest it reads the
//! hydrostatic p = rho g (H - y); above the water it reads 0; it reads at t = 0 and at the
//! first step at or after each multiple of its interval.

use crate::one_thread::on_one_thread;
use std::sync::OnceLock;
use talus::particles::{Kind, Kinds, Positions};
use talus::systems::output::pressure_sensor::PressureSensor;
use talus::{Scene, Simulation};

/// scenes/hydrostatic_water.ron at twice its spacing (100 material particles) and a shorter
/// settling, with sensors on the left wall (x = 0) at mid-depth, a point and a segment 4 DL
/// long centred on it, and one above the water.
const SCENE: &str = r#"Scene(
    name: "pressure_sensor",
    domain: Domain(min: (0.0, 0.0), max: (0.1, 0.2)),
    material: Material(density: 1000.0, rheology: Newtonian(viscosity: 1.0e-3)),
    particle_spacing: 0.01,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.1))],
    walls: [Tank(min: (0.0, 0.0), max: (0.1, 0.2), open_top: true)],
    solver: Solver(
        sound_speed: FromMaxSpeed(1.0),
        density: Continuity(diffusion: 0.1),
        collision: None,
        settling: Some(Settling(duration: 2.0, damping_time: 0.3)),
    ),
    end_time: 3.0,
    output_interval: 0.5,
    probes: [
        PressureSensor(name: "point", from: (0.0, 0.05), to: (0.0, 0.05), every: 0.05),
        PressureSensor(name: "segment", from: (0.0, 0.03), to: (0.0, 0.07), every: 0.05),
        PressureSensor(name: "dry", from: (0.05, 0.15), to: (0.09, 0.15)),
    ],
)"#;

/// Settled readings are those from this time on (s): the settling's end.
const SETTLED: f64 = 2.0;

/// What the run gave: the scene, the sensors and the water's surface height at the end (m).
struct Run {
    scene: Scene,
    sensors: Vec<PressureSensor>,
    surface: f64,
}

/// The run, computed by the first test that asks for it (on a thread of its own:
/// `one_thread`; the others wait for it).
fn run() -> &'static Run {
    static RUN: OnceLock<Run> = OnceLock::new();
    RUN.get_or_init(|| {
        on_one_thread(|| {
            let scene = Scene::parse("pressure_sensor.ron".as_ref(), SCENE).unwrap();
            let mut sim = Simulation::new(&scene).unwrap();
            sim.run_until(scene.end_time).unwrap();
            Run {
                surface: surface(&sim, scene.particle_spacing),
                sensors: sim.probes::<PressureSensor>().to_vec(),
                scene,
            }
        })
    })
}

/// Height of the water's surface (m): the highest material centre plus DL / 2.
fn surface(sim: &Simulation, dl: f64) -> f64 {
    let kinds = sim.column::<Kinds>().unwrap();
    let positions = sim.column::<Positions>().unwrap();
    positions
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .map(|(r, _)| r.y)
        .fold(f64::MIN, f64::max)
        + 0.5 * dl
}

#[test]
fn a_wall_sensor_at_mid_depth_reads_the_hydrostatic_pressure() {
    let Run {
        scene,
        sensors,
        surface: h,
    } = run();
    let (rho, g) = (scene.material.density, scene.gravity.magnitude);
    let expected = rho * g * (h - 0.05);
    assert_eq!(sensors.len(), 3);
    assert_eq!(
        (sensors[0].points.len(), sensors[1].points.len()),
        (1, 8),
        "a point, and 0.04 m in sub-segments of DL / 2"
    );
    for sensor in &sensors[..2] {
        let settled: Vec<f64> = sensor
            .rows
            .iter()
            .filter(|r| r.time >= SETTLED)
            .map(|r| r.pressure)
            .collect();
        assert!(settled.len() >= 20, "{} settled readings", settled.len());
        let worst = settled
            .iter()
            .map(|p| (p / expected - 1.0).abs())
            .fold(0.0, f64::max);
        let mean = settled.iter().sum::<f64>() / settled.len() as f64;
        println!(
            "{}: {} points; H = {h:.5} m, rho g (H - y) = {expected:.2} Pa; settled readings: mean {mean:.2} Pa ({:+.4}), worst relative error {worst:.4}",
            sensor.name,
            sensor.points.len(),
            mean / expected - 1.0
        );
        // Measured (DL = 0.01 m, H = 10 DL, 21 readings from 2 to 3 s): means 1.0 % (point)
        // and 1.2 % (segment) above rho g (H - y), worst 1.5 % and 1.6 %. The particles'
        // own pressure is within about 1 % of hydrostatic below 3 DL; 3 % leaves room for
        // the packing's noise and fails on a sensor read one DL off its height (20 % of
        // rho g (H - y) here) or a wrong normalisation.
        assert!(
            worst < 0.03,
            "{}: worst relative error {worst} of rho g (H - y) = {expected} Pa",
            sensor.name
        );
    }
}

#[test]
fn a_sensor_above_the_water_reads_zero() {
    let dry = &run().sensors[2];
    assert_eq!(dry.points.len(), 8, "0.04 m in sub-segments of DL / 2");
    assert!(dry.rows.len() > 10);
    assert!(
        dry.rows.iter().all(|r| r.pressure == 0.0),
        "a dry sensor read {:?}",
        dry.rows.iter().find(|r| r.pressure != 0.0)
    );
}

#[test]
fn a_sensor_reads_at_zero_and_at_the_first_step_at_or_after_each_interval() {
    let Run { scene, sensors, .. } = run();
    let point = &sensors[0];
    let dt_max = 0.25 * scene.particle_spacing / 10.0;
    assert_eq!(point.rows[0].time, 0.0);
    // The initial lattice is unstressed (n = n0, p = 0) and the walls are dry: 0 exactly.
    assert_eq!(point.rows[0].pressure, 0.0, "the initial state");
    assert!(point.rows[1].pressure > 0.0, "the settling column reads wet");
    // 0, 0.05, ..., 3.0: 61 readings.
    assert_eq!(point.rows.len(), 61);
    for (k, row) in point.rows.iter().enumerate() {
        let due = k as f64 * point.every;
        assert!(
            row.time >= due - 1e-9 && row.time < due + dt_max,
            "reading {k} at t = {} for {due}",
            row.time
        );
    }
}
