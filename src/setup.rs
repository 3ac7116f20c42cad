//! Turns a scene into particles: material blocks filled on the lattice, and wall and ghost
//! particles generated from the wall geometry (docs/physics.md, "Free surface and walls").
//!
//! Every particle sits on a cell centre ((i + 1/2) DL, (j + 1/2) DL), but for the boundary
//! rows of an axis-aligned wall line that is not on a cell edge: those are shifted across the
//! line to lie (k + 1/2) DL from it, as the rows of a line on a cell edge do, so that the
//! wall's rows stand where the line says at every resolution. A lattice point on the solid
//! side of a wall line is a wall particle if it lies within DL of the line, and a ghost
//! particle if it lies within (ghost_layers + 1) DL; the side of a point nearest to a vertex
//! is decided by the vertex's pseudo-normal, so corners fill correctly. Earlier walls win a
//! lattice point over later ones, fixed walls over gates.

use crate::particles::{InitialParticles, Kind, NO_GATE};
use crate::scene::{Point, Scene};
use crate::systems::boundaries::solid_nearest_point;
use glam::DVec2;
use std::collections::BTreeMap;

/// A scene that cannot be built: which field and why.
#[derive(Debug, Clone, PartialEq)]
pub struct SetupError {
    pub field: String,
    pub message: String,
}

type Lattice = (i64, i64);

/// A boundary particle before it is pushed.
struct BoundaryPoint {
    kind: Kind,
    gate: u16,
    /// From the particle to its wall's nearest point (m).
    offset: DVec2,
    friction: f64,
    position: DVec2,
}

/// Builds the particles of `scene`.
pub fn generate(scene: &Scene) -> Result<InitialParticles, SetupError> {
    let dl = scene.particle_spacing;
    let centre = |(i, j): Lattice| DVec2::new((i as f64 + 0.5) * dl, (j as f64 + 0.5) * dl);
    let in_period = |(i, _): Lattice| {
        !scene.periodic_x || {
            let x = (i as f64 + 0.5) * dl;
            x >= scene.domain.min.0 && x < scene.domain.max.0
        }
    };
    let layers = scene.ghost_layers() as f64;

    // Boundary particles, keyed by lattice point (j, i) so iteration is row-major.
    let mut boundary: BTreeMap<(i64, i64), BoundaryPoint> = BTreeMap::new();
    let walls = scene.walls.iter().map(|w| (w, NO_GATE));
    let gates = scene.gates.iter().enumerate().map(|(k, g)| (&g.wall, k as u16));
    for (wall, gate) in walls.chain(gates) {
        let (points, side) = wall.polyline();
        let friction = wall.slip().friction();
        let vertices: Vec<DVec2> = points.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
        let reach = (layers + 1.0) * dl;
        for point in lattice_points_near(&points, reach, dl) {
            if !in_period(point) || boundary.contains_key(&(point.1, point.0)) {
                continue;
            }
            let lattice_p = centre(point);
            let Some(lattice_nearest) = solid_nearest_point(lattice_p, &vertices, side) else {
                continue;
            };
            let p = lattice_p + row_shift(lattice_nearest, &vertices, dl);
            if let Some(nearest) = solid_nearest_point(p, &vertices, side) {
                let distance = p.distance(nearest);
                let kind = if distance < dl {
                    Kind::Wall
                } else if distance < reach {
                    Kind::Ghost
                } else {
                    continue;
                };
                let offset = nearest - p;
                boundary.insert(
                    (point.1, point.0),
                    BoundaryPoint {
                        kind,
                        gate,
                        offset,
                        friction,
                        position: p,
                    },
                );
            }
        }
    }

    let mut particles = InitialParticles::default();
    let mut material: BTreeMap<(i64, i64), ()> = BTreeMap::new();
    for (k, block) in scene.blocks.iter().enumerate() {
        let vertices = block.vertices();
        let (lo, hi) = bounds(&vertices);
        for j in lattice_range(lo.1, hi.1, dl) {
            for i in lattice_range(lo.0, hi.0, dl) {
                let p = centre((i, j));
                if !block.contains((p.x, p.y)) || !in_period((i, j)) {
                    continue;
                }
                if boundary.contains_key(&(j, i)) {
                    return Err(SetupError {
                        field: format!("blocks[{k}]"),
                        message: format!(
                            "the block overlaps a wall at ({:.4}, {:.4}) m: walls must not cross material",
                            p.x, p.y
                        ),
                    });
                }
                material.insert((j, i), ());
            }
        }
    }
    for &(j, i) in material.keys() {
        particles.positions.push(centre((i, j)));
        particles.kinds.push(Kind::Material);
        particles.gate_members.push(NO_GATE);
        particles.wall_offsets.push(DVec2::ZERO);
        particles.wall_frictions.push(f64::INFINITY);
    }

    // Index of each wall particle by lattice point, for the ghosts' parents.
    let first_boundary = particles.positions.len();
    let mut wall_index: BTreeMap<(i64, i64), (u32, u16)> = BTreeMap::new();
    for (n, (&(j, i), b)) in boundary.iter().enumerate() {
        particles.positions.push(b.position);
        particles.kinds.push(b.kind);
        particles.gate_members.push(b.gate);
        particles.wall_offsets.push(b.offset);
        particles.wall_frictions.push(b.friction);
        if b.kind == Kind::Wall {
            wall_index.insert((j, i), ((first_boundary + n) as u32, b.gate));
        }
    }
    particles.wall_parents = (0..particles.positions.len() as u32).collect();
    let search = layers as i64 + 2;
    for (n, (&(j, i), &BoundaryPoint { kind, gate, .. })) in boundary.iter().enumerate() {
        if kind != Kind::Ghost {
            continue;
        }
        // Nearest wall particle of the same wall group (a gate's ghosts copy the gate).
        let mut best: Option<(i64, u32)> = None;
        for dj in -search..=search {
            for di in -search..=search {
                if let Some(&(index, g)) = wall_index.get(&(j + dj, i + di))
                    && g == gate
                {
                    let d2 = di * di + dj * dj;
                    if best.is_none_or(|(b, _)| d2 < b) {
                        best = Some((d2, index));
                    }
                }
            }
        }
        if let Some((_, parent)) = best {
            particles.wall_parents[first_boundary + n] = parent;
        }
    }
    Ok(particles)
}

/// The shift of a boundary point whose nearest wall point is `nearest` that puts its rows at
/// (k + 1/2) DL from an axis-aligned segment's line through `nearest`: zero for a line on a
/// cell edge.
fn row_shift(nearest: DVec2, vertices: &[DVec2], dl: f64) -> DVec2 {
    let off_edge = |line: f64| {
        let off = line - dl * (line / dl).round();
        // A line on a cell edge up to round-off keeps the lattice exactly.
        if off.abs() < 1e-9 * dl { 0.0 } else { off }
    };
    let mut shift = DVec2::ZERO;
    for w in vertices.windows(2) {
        let (a, b) = (w[0], w[1]);
        let within = |t: f64, lo: f64, hi: f64| t >= lo.min(hi) - 1e-12 && t <= lo.max(hi) + 1e-12;
        if (a.x - b.x).abs() < 1e-12 && (nearest.x - a.x).abs() < 1e-12 && within(nearest.y, a.y, b.y) {
            shift.x = off_edge(a.x);
        }
        if (a.y - b.y).abs() < 1e-12 && (nearest.y - a.y).abs() < 1e-12 && within(nearest.x, a.x, b.x) {
            shift.y = off_edge(a.y);
        }
    }
    shift
}

fn bounds(points: &[Point]) -> (Point, Point) {
    points.iter().fold(
        (
            (f64::INFINITY, f64::INFINITY),
            (f64::NEG_INFINITY, f64::NEG_INFINITY),
        ),
        |(lo, hi), &(x, y)| ((lo.0.min(x), lo.1.min(y)), (hi.0.max(x), hi.1.max(y))),
    )
}

/// Lattice indices k whose centres (k + 1/2) DL lie in [lo, hi] (widened by half a spacing so
/// that rounding cannot drop an edge row; callers test containment themselves).
fn lattice_range(lo: f64, hi: f64, dl: f64) -> std::ops::RangeInclusive<i64> {
    ((lo / dl - 1.0).floor() as i64)..=((hi / dl).ceil() as i64)
}

/// Lattice points within `reach` of each segment's bounding box (points near a vertex come
/// twice), visited lazily: nothing is stored, whatever the wall's extent.
fn lattice_points_near(points: &[Point], reach: f64, dl: f64) -> impl Iterator<Item = Lattice> + '_ {
    points.windows(2).flat_map(move |segment| {
        let (lo, hi) = bounds(segment);
        lattice_range(lo.1 - reach, hi.1 + reach, dl)
            .flat_map(move |j| lattice_range(lo.0 - reach, hi.0 + reach, dl).map(move |i| (i, j)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tank_scene(open_top: bool) -> Scene {
        let text = format!(
            "Scene(name: \"t\", domain: Domain(min: (-0.1, -0.1), max: (1.1, 1.1)),
             material: Material(density: 1000.0, rheology: Inviscid), particle_spacing: 0.1,
             blocks: [Rectangle(min: (0.0, 0.0), max: (0.5, 0.5))],
             walls: [Tank(min: (0.0, 0.0), max: (1.0, 1.0), open_top: {open_top})],
             end_time: 1.0)"
        );
        Scene::parse(std::path::Path::new("t.ron"), &text).unwrap()
    }

    #[test]
    fn tank_gets_one_wall_layer_and_full_ghost_layers_with_filled_corners() {
        let particles = generate(&tank_scene(true)).unwrap();
        let count = |k: Kind| particles.kinds.iter().filter(|&&x| x == k).count();
        assert_eq!(count(Kind::Material), 25);
        // Every boundary point on the lattice within the support of a wall particle exists:
        // the corner square below-left of the tank is filled, out to the ghost layers.
        let has = |x: f64, y: f64| {
            particles
                .positions
                .iter()
                .any(|p| (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9)
        };
        for (x, y) in [
            (-0.05, -0.05),
            (-0.35, -0.35),
            (-0.45, -0.05),
            (-0.05, -0.45),
            (1.05, -0.25),
        ] {
            assert!(has(x, y), "missing boundary particle at ({x}, {y})");
        }
        // Wall particles lie in the first row outside the tank.
        for (p, &k) in particles.positions.iter().zip(&particles.kinds) {
            if k == Kind::Wall {
                let outside_x = (p.x + 0.05).abs() < 1e-9 || (p.x - 1.05).abs() < 1e-9;
                let outside_y = (p.y + 0.05).abs() < 1e-9;
                assert!(outside_x || outside_y, "wall particle off the wall row at {p}");
            }
        }
    }

    /// A tank side off the cell edges (x = 0.95 at DL = 0.1): its rows are shifted to lie DL / 2,
    /// 3 DL / 2, ... beyond its line, as the rows of the sides on cell edges do; the lattice
    /// would put them 0, DL, ... beyond it, on the line itself.
    #[test]
    fn rows_of_a_side_off_the_cell_edges_lie_half_a_spacing_beyond_its_line() {
        let mut scene = tank_scene(true);
        scene.walls = vec![crate::scene::Wall::Tank {
            min: (0.0, 0.0),
            max: (0.95, 1.0),
            open_top: true,
            slip: crate::scene::Slip::NoSlip,
        }];
        let particles = generate(&scene).unwrap();
        let beyond_right: Vec<f64> = (particles.positions.iter().zip(&particles.kinds))
            .filter(|(p, k)| **k != Kind::Material && p.x > 0.95 && p.y > 0.2)
            .map(|(p, _)| p.x - 0.95)
            .collect();
        assert!(!beyond_right.is_empty());
        for d in beyond_right {
            let rows = d / 0.1 - 0.5;
            assert!(
                (rows - rows.round()).abs() < 1e-9,
                "a row {d:.4} m beyond the line"
            );
        }
        for (p, &k) in particles.positions.iter().zip(&particles.kinds) {
            if k == Kind::Wall && p.y > 0.2 {
                let distance = (p.x + 0.05).abs().min((p.x - 1.0).abs());
                assert!(distance < 1e-9, "wall particle off the wall rows at {p}");
            }
        }
    }

    #[test]
    fn ghosts_copy_the_nearest_wall_particle() {
        let particles = generate(&tank_scene(false)).unwrap();
        for (i, &k) in particles.kinds.iter().enumerate() {
            let parent = particles.wall_parents[i] as usize;
            if k == Kind::Ghost {
                assert_eq!(particles.kinds[parent], Kind::Wall);
                assert!(particles.positions[i].distance(particles.positions[parent]) < 0.1 * 4.6);
            } else {
                assert_eq!(parent, i);
            }
        }
    }
}
