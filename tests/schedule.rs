//! A scene gets only the systems and columns its effects need.

use talus::particles::{
    GateMembers, Kind, Kinds, PressureAccelerations, Viscosities, WallFrictions, WallParents,
};
use talus::systems::output::bottom_pressure::BottomPressure;
use talus::systems::output::bottom_pressure::WALL;
use talus::{Scene, Simulation};

/// A block of material in a domain, with `extra` fields appended to the scene.
fn scene(rheology: &str, extra: &str) -> Scene {
    let text = format!(
        r#"Scene(
            name: "schedule",
            domain: Domain(min: (0.0, 0.0), max: (0.2, 0.2)),
            material: Material(density: 1000.0, rheology: {rheology}),
            particle_spacing: 0.01,
            blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.1))],
            end_time: 0.1,
            {extra}
        )"#
    );
    Scene::parse("schedule.ron".as_ref(), &text).unwrap()
}

fn has_stage(sim: &Simulation, stage: &str) -> bool {
    sim.schedule().iter().any(|line| line.starts_with(stage))
}

fn has_system(sim: &Simulation, system: &str) -> bool {
    sim.schedule().iter().any(|line| line.ends_with(system))
}

#[test]
fn a_scene_without_rheology_schedules_no_stress_and_allocates_no_viscosity() {
    let sim = Simulation::new(&scene("Inviscid", "")).unwrap();
    assert!(
        !has_stage(&sim, "StrainRate") && !has_stage(&sim, "Stress"),
        "{:?}",
        sim.schedule()
    );
    assert!(sim.column::<Viscosities>().is_none());

    let sim = Simulation::new(&scene("Newtonian(viscosity: 1.0e-3)", "")).unwrap();
    assert!(has_system(&sim, "newtonian stress"));
    assert!(sim.column::<Viscosities>().is_some());
}

/// The bottom-pressure probe reads the stress columns only where they exist: without a
/// rheology (no viscosities, no wall offsets) it gives the pressures and no plate stresses.
#[test]
fn a_bottom_pressure_probe_runs_without_rheology() {
    let walls = "walls: [Polyline(points: [(0.0, 0.1), (0.0, 0.0), (0.2, 0.0)], solid_side: Right)],";
    let probe = r#"probes: [BottomPressure(name: "plate", times: [0.0, 0.02], width: 0.05)],"#;
    let mut sim = Simulation::new(&scene("Inviscid", &format!("{walls} {probe}"))).unwrap();
    sim.run_until(0.02).unwrap();
    let plate = &sim.probes::<BottomPressure>()[0];
    for k in 0..2 {
        let loaded = plate.snapshots[k].mean(0, WALL).unwrap();
        assert!(
            loaded > 0.0,
            "snapshot {k}: the plate under the block carries no pressure"
        );
        assert_eq!(
            plate.stresses(k, 0),
            (0.0, 0.0),
            "snapshot {k}: stresses without a rheology"
        );
    }
}

#[test]
fn a_scene_without_walls_or_gates_has_no_boundary_particles_or_their_columns() {
    let sim = Simulation::new(&scene("Inviscid", "")).unwrap();
    let (_, walls, ghosts) = sim.particle_counts();
    assert_eq!((walls, ghosts), (0, 0));
    assert!(sim.column::<WallParents>().is_none() && sim.column::<GateMembers>().is_none());
    // Only the removal of material that leaves the domain (`domain.leave: Remove`).
    let boundaries: Vec<String> = sim
        .schedule()
        .into_iter()
        .filter(|s| s.starts_with("Boundaries:"))
        .collect();
    assert_eq!(boundaries, ["Boundaries: remove departed particles"]);
}

#[test]
fn optional_effects_are_scheduled_only_when_the_scene_asks() {
    let plain = Simulation::new(&scene("Inviscid", "solver: Solver(collision: None)")).unwrap();
    for system in [
        "collision",
        "settling damping",
        "periodic wrap",
        "move gates",
        "wall guard",
        "record frame",
    ] {
        assert!(
            !has_system(&plain, system),
            "{system} scheduled in {:?}",
            plain.schedule()
        );
    }
    let full = Simulation::new(&scene(
        "Inviscid",
        r#"periodic_x: true,
           walls: [Polyline(points: [(0.0, 0.0), (0.2, 0.0)], solid_side: Right)],
           gates: [Gate(wall: Polyline(points: [(0.15, 0.0), (0.15, 0.1)], solid_side: Right),
                        release: Remove(at: 0.05))],
           solver: Solver(settling: Some(Settling(duration: 0.1, damping_time: 0.01)),
                          pressure_gradient: MinimumPressure)"#,
    ))
    .unwrap();
    for system in [
        "collision",
        "settling damping",
        "periodic wrap",
        "move gates",
        "wall guard",
    ] {
        assert!(
            has_system(&full, system),
            "{system} missing from {:?}",
            full.schedule()
        );
    }
    // Ghosts copy their wall particle's pressure only outside the Hamiltonian form.
    assert!(full.column::<WallParents>().is_some() && full.column::<GateMembers>().is_some());
    let walled = Simulation::new(&scene(
        "Inviscid",
        "walls: [Tank(min: (0.0, 0.0), max: (0.2, 0.2), open_top: true)]",
    ))
    .unwrap();
    assert!(walled.particle_counts().2 > 0 && walled.column::<WallParents>().is_none());
}

#[test]
fn the_profile_accounts_for_every_scheduled_system_and_step() {
    let mut sim = Simulation::new(&scene("Newtonian(viscosity: 1.0e-3)", "")).unwrap();
    for _ in 0..10 {
        sim.step().unwrap();
    }
    let profile = sim.profile();
    assert_eq!(profile.len(), sim.schedule().len());
    assert!(profile.iter().all(|row| row.steps == 10 && row.seconds >= 0.0));
    let shares: f64 = profile.iter().map(|row| row.share).sum();
    assert!((shares - 1.0).abs() < 1e-9, "shares add up to {shares}");
}

#[test]
fn only_a_scene_with_a_wall_that_is_not_no_slip_holds_the_wall_friction_column() {
    let tank = |slip: &str| format!("walls: [Tank(min: (0.0, 0.0), max: (0.2, 0.2), open_top: true{slip})]");
    let rough = Simulation::new(&scene("Newtonian(viscosity: 1.0e-3)", &tank(""))).unwrap();
    assert!(rough.column::<WallFrictions>().is_none());
    for (slip, friction) in [(", slip: FreeSlip", 0.0), (", slip: Coulomb(friction: 0.3)", 0.3)] {
        let smooth = Simulation::new(&scene("Newtonian(viscosity: 1.0e-3)", &tank(slip))).unwrap();
        let (frictions, kinds) = (
            smooth.column::<WallFrictions>().unwrap(),
            smooth.column::<Kinds>().unwrap(),
        );
        assert!(
            frictions.iter().zip(kinds.iter()).all(|(&mu, &kind)| {
                if kind == Kind::Material {
                    mu == f64::INFINITY
                } else {
                    mu == friction
                }
            }),
            "every wall and ghost particle of the tank has mu_w = {friction}, no material particle has one"
        );
    }
}

#[test]
fn only_the_incremental_pressure_splitting_holds_the_last_pressure_acceleration() {
    let incremental = Simulation::new(&scene("Newtonian(viscosity: 1.0e-3)", "")).unwrap();
    assert!(incremental.column::<PressureAccelerations>().is_some());
    let non_incremental = Simulation::new(&scene(
        "Newtonian(viscosity: 1.0e-3)",
        "solver: Solver(pressure_splitting: NonIncremental),",
    ))
    .unwrap();
    assert!(non_incremental.column::<PressureAccelerations>().is_none());
}

/// A rheology added as one file and one line of `stress::Rheology` (`docs/extending.md`): the
/// power law, read from a scene, checked, scheduled with its strain rate, and stepped.
#[test]
fn a_power_law_fluid_is_read_checked_scheduled_and_stepped() {
    let law = "PowerLaw(consistency: 0.5, flow_index: 0.6, viscosity_cap: 50.0)";
    let mut sim = Simulation::new(&scene(law, "")).unwrap();
    assert!(has_system(&sim, "power-law stress") && has_system(&sim, "strain rate"));
    assert_eq!(sim.column::<Viscosities>().unwrap()[0], 50.0, "at rest: the cap");
    sim.run_until(0.01).unwrap();
    let text = r#"Scene(name: "s", domain: Domain(min: (0.0, 0.0), max: (0.2, 0.2)), particle_spacing: 0.01,
        material: Material(density: 1000.0, rheology: PowerLaw(consistency: 0.5, flow_index: -1.0, viscosity_cap: 50.0)),
        blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.1))], end_time: 0.1)"#;
    let error = Scene::parse("s.ron".as_ref(), text).unwrap_err().to_string();
    assert!(
        error.contains("material.rheology.flow_index") && error.contains("must be > 0"),
        "{error}"
    );
}
