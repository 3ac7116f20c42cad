//! The continuity density (`solver.density: Continuity`, systems/pressure/continuity.rs):
//! its columns and system exist only when asked for, and its divergence is exact for a
//! uniform compression. Its independence of the thread count, through reordering and a
//! gate's removal, is checked in `determinism.rs`.

use bevy_ecs::system::RunSystemOnce;
use talus::particles::{ContinuityDensities, ContinuityPositions, Positions};
use talus::systems::pressure::continuity::integrate_continuity;
use talus::{Scene, Simulation};

/// A square block of still water filling a closed domain, 40 spacings wide;
/// `density` is the scene's `solver.density`.
fn block(density: &str) -> Scene {
    let text = format!(
        r#"Scene(
            name: "block",
            domain: Domain(min: (0.0, 0.0), max: (0.2, 0.2)),
            material: Material(density: 1000.0, rheology: Inviscid),
            particle_spacing: 0.005,
            blocks: [Rectangle(min: (0.0, 0.0), max: (0.2, 0.2))],
            solver: Solver(density: {density}),
            end_time: 1.0,
        )"#
    );
    Scene::parse("block.ron".as_ref(), &text).unwrap()
}

#[test]
fn continuity_columns_and_system_exist_only_when_asked() {
    let summation = Simulation::new(&block("Summation")).unwrap();
    assert!(summation.column::<ContinuityDensities>().is_none());
    assert!(summation.column::<ContinuityPositions>().is_none());
    assert!(
        !summation
            .schedule()
            .iter()
            .any(|s| s.ends_with("continuity density"))
    );

    let continuity = Simulation::new(&block("Continuity()")).unwrap();
    assert!(continuity.column::<ContinuityDensities>().is_some());
    assert!(continuity.column::<ContinuityPositions>().is_some());
    // Its pass also sums the n* that tags the free surface (no summation pass of its own),
    // before the surface tag and the pressure.
    let schedule = continuity.schedule();
    assert!(!schedule.iter().any(|s| s.ends_with("number density")));
    let at = |name: &str| schedule.iter().position(|s| s.ends_with(name)).unwrap();
    assert!(at("predictor") < at("continuity density") && at("continuity density") < at("free surface"));
}

#[test]
fn a_uniform_compression_raises_the_density_by_its_area_ratio() {
    // A block compressed by a factor (1 - eps) along both axes: away from its edges every
    // particle's number density must rise by 2 eps (to first order), as n ~ 1 / area says.
    let mut sim = Simulation::new(&block("Continuity()")).unwrap();
    let (n0, re) = (sim.parameters().lattice.n0, sim.parameters().lattice.re);
    let eps = 1e-4;
    let centre = glam::DVec2::splat(0.1);
    for r in sim.world.resource_mut::<Positions>().iter_mut() {
        *r = centre + (1.0 - eps) * (*r - centre);
    }
    // The clock's dt is still zero, so the diffusion adds nothing.
    sim.world.run_system_once(integrate_continuity).unwrap();
    let positions = sim.column::<Positions>().unwrap();
    let densities = sim.column::<ContinuityDensities>().unwrap();
    let mut interior = 0;
    for (r, n) in positions.iter().zip(densities) {
        let edge = r.x.min(r.y).min(0.2 - r.x).min(0.2 - r.y);
        if edge > re + 0.005 {
            interior += 1;
            let rise = n / n0 - 1.0;
            assert!(
                (rise - 2.0 * eps).abs() < 10.0 * eps * eps,
                "n/n0 - 1 = {rise:.6e} at {r}, expected {:.6e}",
                2.0 * eps
            );
        }
    }
    assert!(interior > 100, "only {interior} interior particles");
}
