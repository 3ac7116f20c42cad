//! Moving, removed, open and periodic boundaries, and the walls' friction.
pub mod contact_friction;
pub mod departures;
pub mod gates;
pub mod outlet;
pub mod periodic;
pub mod wall_friction;
pub mod wall_guard;

use crate::particles::{ColumnRegistry, GateMembers, Kinds, Positions, WallParents};
use crate::schedule::{Assembly, Stage};
use crate::state::StateRegistry;
use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize};

/// What happens at the boundaries after the corrector: the gates and how each is released,
/// the outlet's x, the walls' lines that the guard keeps the material behind, and whether
/// material that leaves the domain through an open side is removed.
pub struct BoundarySettings {
    pub gates: Vec<gates::Release>,
    pub outlet: Option<f64>,
    pub walls: Option<wall_guard::WallLines>,
    pub remove_departed: bool,
}

/// Installs the `Boundaries` stage, in its order: the gates move and are removed once open,
/// the outlet, the periodic wrap, the wall guard, and last (after the wrap and the guard have
/// put back what they put back) the removal of departed material.
pub fn install(a: &mut Assembly, settings: BoundarySettings) {
    let (world, step, n) = (&mut *a.world, &mut *a.schedule, a.particles);
    if !settings.gates.is_empty() || settings.outlet.is_some() || settings.remove_departed {
        world.insert_resource(RemovalScratch::new(n));
    }
    if !settings.gates.is_empty() {
        let members = std::mem::take(&mut a.initial.gate_members);
        let positions = &world.resource::<Positions>().0;
        let gate_states = (settings.gates.into_iter().enumerate())
            .map(|(g, release)| gates::GateState {
                release,
                initial_bottom: (0..n)
                    .filter(|&i| members[i] == g as u16)
                    .map(|i| positions[i].y)
                    .fold(f64::INFINITY, f64::min),
                removed: false,
            })
            .collect();
        let domain_top = a.params.domain_max.y;
        StateRegistry::insert(
            world,
            gates::Gates {
                gates: gate_states,
                domain_top,
            },
        );
        ColumnRegistry::insert(world, GateMembers(members));
        step.add(Stage::Boundaries, "move gates", gates::move_gates);
        step.add(Stage::Boundaries, "remove open gates", gates::remove_open_gates);
    }
    if let Some(x) = settings.outlet {
        world.insert_resource(outlet::Outlet(x));
        step.add(Stage::Boundaries, "outlet", outlet::remove_outflow);
    }
    if a.params.period_x.is_some() {
        step.add(Stage::Boundaries, "periodic wrap", periodic::wrap_periodic);
    }
    if let Some(lines) = settings.walls {
        world.insert_resource(lines);
        step.add(Stage::Boundaries, "wall guard", wall_guard::guard_walls);
    }
    if settings.remove_departed {
        StateRegistry::insert(world, departures::Departures::default());
        step.add(
            Stage::Boundaries,
            "remove departed particles",
            departures::remove_departed,
        );
    }
}

/// Buffers for removing particles, sized for the particle count when the scene has gates, an
/// outlet or `domain.leave: Remove` (removals only shrink it), so that a removal does not
/// allocate.
#[derive(Resource, Default)]
pub struct RemovalScratch {
    keep: Vec<u32>,
    inverse: Vec<u32>,
}

impl RemovalScratch {
    pub fn new(particles: usize) -> Self {
        Self {
            keep: Vec::with_capacity(particles),
            inverse: Vec::with_capacity(particles),
        }
    }
}

/// Deletes particles from every column: `select(world, keep)` pushes the indices of the
/// particles that stay, in increasing order. Ghosts' parent indices are remapped (a ghost's
/// parent is removed only with the ghost). Does nothing when every particle stays.
pub fn remove_particles(world: &mut World, select: impl FnOnce(&World, &mut Vec<u32>)) {
    // Moved out and back rather than `resource_scope`d: a scope's first use of a type
    // registers it with the world, an allocation in the middle of a run.
    let mut scratch = std::mem::take(&mut *world.resource_mut::<RemovalScratch>());
    let count = world.resource::<Kinds>().len();
    scratch.keep.clear();
    select(world, &mut scratch.keep);
    if scratch.keep.len() < count {
        scratch.inverse.clear();
        scratch.inverse.resize(count, u32::MAX);
        for (new, &old) in scratch.keep.iter().enumerate() {
            scratch.inverse[old as usize] = new as u32;
        }
        ColumnRegistry::gather_all(world, &scratch.keep);
        if let Some(mut parents) = world.get_resource_mut::<WallParents>() {
            for parent in parents.iter_mut() {
                *parent = scratch.inverse[*parent as usize];
            }
        }
    }
    *world.resource_mut::<RemovalScratch>() = scratch;
}

/// Which side of a polyline, walking from its first point to its last, is solid.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    Left,
    Right,
}

/// The nearest point of the polyline to `p` if `p` lies on its solid side (or on it), else
/// `None`.
pub fn solid_nearest_point(p: DVec2, v: &[DVec2], side: Side) -> Option<DVec2> {
    let closed = v.len() > 2 && v[0].distance(v[v.len() - 1]) < 1e-12;
    let solid_normal = |k: usize| {
        let d = (v[k + 1] - v[k]).normalize_or_zero();
        match side {
            Side::Right => DVec2::new(d.y, -d.x),
            Side::Left => DVec2::new(-d.y, d.x),
        }
    };
    let segments = v.len() - 1;
    // Nearest feature: (distance, segment, Some(vertex) when the nearest point is a vertex,
    // the nearest point).
    let mut best = (f64::INFINITY, 0usize, None::<usize>, p);
    for k in 0..segments {
        let (a, b) = (v[k], v[k + 1]);
        let d = b - a;
        let t = if d.length_squared() > 0.0 {
            ((p - a).dot(d) / d.length_squared()).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let nearest = a + t * d;
        let distance = p.distance(nearest);
        if distance < best.0 {
            let vertex = if t <= 0.0 {
                Some(k)
            } else if t >= 1.0 {
                Some(k + 1)
            } else {
                None
            };
            best = (distance, k, vertex, nearest);
        }
    }
    let (distance, segment, vertex, nearest) = best;
    let normal = match vertex {
        None => solid_normal(segment),
        Some(k) => {
            // Pseudo-normal of a vertex: the sum of its segments' normals.
            let (before, after) = if closed && (k == 0 || k == segments) {
                (Some(segments - 1), Some(0))
            } else {
                (k.checked_sub(1), (k < segments).then_some(k))
            };
            before.map_or(DVec2::ZERO, solid_normal) + after.map_or(DVec2::ZERO, solid_normal)
        }
    };
    let anchor = match vertex {
        Some(k) => v[k],
        None => v[segment],
    };
    ((p - anchor).dot(normal) >= -1e-12 * (1.0 + distance)).then_some(nearest)
}
