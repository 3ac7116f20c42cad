//! Stage 10: no material particle behind a wall line (docs/physics.md, "Free surface and walls":
//! particles must not cross walls). A material particle whose centre lies on the solid side
//! of a fixed wall's polyline, less than DL from its nearest point q there (the setup's
//! test of sides, vertices included: `boundaries::solid_nearest_point`), is put back on the line
//! and loses its approach to it, with n = (q - r) / |q - r| pointing out of the solid:
//!   r <- q,  u <- u - min(u . n, 0) n.
//! A geometric safeguard, not a force: it acts only on a particle that has already crossed,
//! and leaves the pressure, the stress and the collisions to keep the others out. Why: the
//! wall and ghost particles repel by their pressure, which under a thin, fast front is the
//! front's small load, and the particle collisions (`systems/motion/collision.rs`) act
//! between particles, so a particle can pass between two wall particles DL apart. Gates move
//! or vanish, so their lines are not guarded.

use crate::parameters::SolverParameters;
use crate::particles::{Kind, Kinds, Positions, Velocities};
use crate::systems::CHUNK;
use crate::systems::boundaries::Side;
use crate::systems::boundaries::solid_nearest_point;
use bevy_ecs::prelude::*;
use glam::DVec2;
use rayon::prelude::*;

/// One fixed wall: its polyline, its solid side, and the polyline's bounding box widened
/// by DL (a particle outside it is not behind the wall).
#[derive(Clone, Debug, PartialEq)]
pub struct WallLine {
    pub vertices: Vec<DVec2>,
    pub side: Side,
    pub min: DVec2,
    pub max: DVec2,
}

/// The scene's fixed walls.
#[derive(Resource, Clone, Debug, Default)]
pub struct WallLines(pub Vec<WallLine>);

impl WallLines {
    /// The walls given as (polyline points, solid side), each box widened by `dl` (m).
    pub fn new(walls: impl IntoIterator<Item = (Vec<(f64, f64)>, Side)>, dl: f64) -> Self {
        let margin = DVec2::splat(dl);
        let walls = walls.into_iter().map(|(points, side)| {
            let vertices: Vec<DVec2> = points.into_iter().map(DVec2::from).collect();
            let (min, max) = vertices
                .iter()
                .fold((DVec2::INFINITY, DVec2::NEG_INFINITY), |(lo, hi), &v| {
                    (lo.min(v), hi.max(v))
                });
            WallLine {
                vertices,
                side,
                min: min - margin,
                max: max + margin,
            }
        });
        Self(walls.collect())
    }
}

pub fn guard_walls(
    lines: Res<WallLines>,
    params: Res<SolverParameters>,
    kinds: Res<Kinds>,
    mut positions: ResMut<Positions>,
    mut velocities: ResMut<Velocities>,
) {
    let depth = params.lattice.dl;
    positions
        .0
        .par_iter_mut()
        .zip(velocities.0.par_iter_mut())
        .enumerate()
        .with_min_len(CHUNK)
        .for_each(|(i, (r, u))| {
            if kinds[i] != Kind::Material {
                return;
            }
            for line in &lines.0 {
                if r.cmplt(line.min).any() || r.cmpgt(line.max).any() {
                    continue;
                }
                let Some(q) = solid_nearest_point(*r, &line.vertices, line.side) else {
                    continue;
                };
                let behind = q - *r;
                let distance = behind.length();
                if distance > 0.0 && distance < depth {
                    let n = behind / distance;
                    *r = q;
                    *u -= u.dot(n).min(0.0) * n;
                }
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Scene, Slip, Wall};
    use bevy_ecs::system::RunSystemOnce;

    /// A tank 1 m wide, open at the top, DL = 0.01 m.
    fn tank() -> Scene {
        Scene::parse(
            "tank.ron".as_ref(),
            r#"Scene(
    name: "tank",
    domain: Domain(min: (0.0, 0.0), max: (1.0, 1.0)),
    material: Material(density: 1000.0, rheology: Inviscid),
    particle_spacing: 0.01,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.5, 0.5))],
    walls: [Tank(min: (0.0, 0.0), max: (1.0, 1.0), open_top: true)],
    end_time: 0.1,
)"#,
        )
        .unwrap()
    }

    fn run(positions: Vec<DVec2>, velocities: Vec<DVec2>) -> (Vec<DVec2>, Vec<DVec2>) {
        run_in(&tank(), positions, velocities)
    }

    fn run_in(scene: &Scene, positions: Vec<DVec2>, velocities: Vec<DVec2>) -> (Vec<DVec2>, Vec<DVec2>) {
        let mut world = World::new();
        let n = positions.len();
        world.insert_resource(scene.wall_lines());
        world.insert_resource(SolverParameters::from_scene(scene));
        world.insert_resource(Kinds(vec![Kind::Material; n]));
        world.insert_resource(Positions(positions));
        world.insert_resource(Velocities(velocities));
        world.run_system_once(guard_walls).unwrap();
        (
            world.resource::<Positions>().0.clone(),
            world.resource::<Velocities>().0.clone(),
        )
    }

    #[test]
    fn a_particle_behind_the_floor_is_put_back_and_stops_approaching() {
        let inward = DVec2::new(0.25, -2.0);
        let (r, u) = run(
            vec![
                DVec2::new(0.5, -0.002), // behind the floor, over it
                DVec2::new(0.5, 0.002),  // in front of it
                DVec2::new(1.5, -0.002), // behind the floor's line, beyond its end
                DVec2::new(0.5, -0.05),  // deeper than DL: not one that has just crossed
            ],
            vec![inward; 4],
        );
        assert_eq!(r[0], DVec2::new(0.5, 0.0));
        assert_eq!(u[0], DVec2::new(0.25, 0.0));
        assert_eq!((r[1], u[1]), (DVec2::new(0.5, 0.002), inward));
        assert_eq!((r[2], u[2]), (DVec2::new(1.5, -0.002), inward));
        assert_eq!((r[3], u[3]), (DVec2::new(0.5, -0.05), inward));
    }

    #[test]
    fn a_particle_leaving_the_wall_keeps_its_velocity() {
        let outward = DVec2::new(0.25, 1.0);
        let (r, u) = run(vec![DVec2::new(0.5, -0.001)], vec![outward]);
        assert_eq!(r[0], DVec2::new(0.5, 0.0));
        assert_eq!(u[0], outward);
    }

    #[test]
    fn a_particle_behind_a_concave_corner_is_put_back_on_it() {
        // Nearest to the corner itself: put back on it, its approach along (1, 2) removed.
        let (r, u) = run(vec![DVec2::new(-0.001, -0.002)], vec![DVec2::new(-1.0, -1.0)]);
        assert_eq!(r[0], DVec2::ZERO);
        assert!(u[0].dot(DVec2::new(1.0, 2.0)).abs() < 1e-12, "u = {}", u[0]);
    }

    #[test]
    fn a_particle_beside_a_convex_corner_is_left_alone() {
        // Below the end of a wall's lower face, x = 0.25 to 0.26 at y = 0.036 (solid above):
        // beside its vertical face's line x = 0.25 extended, but in the material's aperture.
        let mut scene = tank();
        scene.walls = vec![Wall::Polyline {
            points: vec![(0.25, 0.35), (0.25, 0.036), (0.26, 0.036), (0.26, 0.35)],
            solid_side: Side::Left,
            slip: Slip::NoSlip,
        }];
        let (r, u) = run_in(&scene, vec![DVec2::new(0.2505, 0.035)], vec![DVec2::X]);
        assert_eq!((r[0], u[0]), (DVec2::new(0.2505, 0.035), DVec2::X));
        // Just inside the lower face it is put back below it.
        let (r, u) = run_in(&scene, vec![DVec2::new(0.255, 0.0365)], vec![DVec2::Y]);
        assert_eq!((r[0], u[0]), (DVec2::new(0.255, 0.036), DVec2::ZERO));
    }
}
