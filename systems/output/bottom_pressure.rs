//! Bottom-pressure probes (scene `probes: [BottomPressure(...)]`): at each of a probe's times,
//! the load on the plate as a force plate reads it, averaged over a window `width` wide (the
//! windows tiled across the domain from its left edge):
//! - the mean pressure p (docs/physics.md, eq. 12) of the material particles in the first row
//!   above the bed (0 <= y - bed < DL), and that of the plate's wall particles
//!   (-DL <= y - bed < 0), whose pressure is what pushes the material off the plate. The two
//!   differ where the material does not rest on the plate; and the first row's mean speed;
//! - with a rheology, the stresses the material exerts on the plate, from the forces of the
//!   plate's particles j (y_j < bed) on the window's material particles i, per metre:
//!   sigma_b = (1 / width) sum_i (DL^2 / M) sum_j (p_i + p_j) w'(r_ij) r_ij,y / |r_ij|,
//!   the walls' pressure force as the Coulomb walls' grip takes it
//!   (`systems/boundaries/wall_friction.rs`), and
//!   tau_b = -(1 / width) sum_i DL^2 (2 D_m / (lambda n0)) sum_j W_ij (u_j - u_i)_x,
//!   minus the wall terms of the viscous operator (`systems/motion/viscous_solve.rs`, W_ij
//!   with the scene's wall model, pair mean, no-slip factor and grip). Their ratio
//!   tau_b / sigma_b is the bed's apparent friction, which mu(I) sets at mu(I_bed) >= mu_s
//!   where the material shears over a rough bed. The contact friction that tops up the
//!   pairs' shear under a film (`systems/boundaries/contact_friction.rs`) is not in tau_b.
//!
//! The stresses are taken at the sample's velocities and pressures (the end of the step) with
//! the step's viscosities and neighbour grid, at positions moved by the corrector since.
//! On the steady periodic chute they balance the layer's weight, and tau_b / sigma_b is
//! close to tan theta (`tests/chute.rs`, the thin layer).
//! The thesis's dam-break pressures (figure 16) are the pressures at 1.5, 2 and 3 tau_c; its
//! tactile sensor averages over 20 sensels across the flume.

/// The quantities per window: the first material row's pressure, the wall particles', the
/// first row's speed, and the normal and shear forces of the plate on each material particle.
pub const MATERIAL: usize = 0;
pub const WALL: usize = 1;
pub const SPEED: usize = 2;
pub const NORMAL: usize = 3;
pub const SHEAR: usize = 4;
const QUANTITIES: usize = SHEAR + 1;

use super::{
    BinnedMeans, ProbeBounds, ProbeOutput, ProbeSpec, ProbeState, Probes, SnapshotTimes, add_probe,
    snapshot_label, write_pair,
};
use crate::grid::NeighbourGrid;
use crate::parameters::{SimClock, SolverParameters};
use crate::particles::{
    Kind, Kinds, Positions, Pressures, Velocities, Viscosities, WallFrictions, WallGrips, WallOffsets,
};
use crate::plot::{LinePanel, Series};
use crate::schedule::Assembly;
use crate::systems::boundaries::wall_friction::wall_pressure_term;
use crate::systems::motion::viscous_solve::{ViscousOperator, WallFriction};
use bevy_ecs::prelude::*;
use glam::DVec2;
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// The load on the plate at given times, as a force plate reads it, over windows
/// `width` wide tiled across the domain from its left edge: the mean pressure of the
/// material particles in the first row above the bed (0 <= y - bed < DL), and of the
/// plate's wall particles (-DL <= y - bed < 0), 0 where nothing lies on a window; the
/// shear stress the material exerts on the plate along x (in a scene with a rheology),
/// and its ratio to the plate's pressure, the bed's apparent friction.
/// Written as `<name>.csv` and `<name>.png`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BottomPressureSpec {
    /// File stem of the probe's outputs.
    pub name: String,
    /// Snapshot times (s), as for `VerticalSection`.
    pub times: Vec<f64>,
    /// Width of a sensor window (m), at least DL.
    pub width: f64,
    /// y of the plate (m). Default: 0.
    #[serde(default)]
    pub bed: f64,
}

impl ProbeSpec for BottomPressureSpec {
    fn name(&self) -> &str {
        &self.name
    }

    fn check(&self, bounds: &ProbeBounds) -> Result<(), (String, String)> {
        bounds.check_times(&self.times)?;
        let (dl, span) = (bounds.dl, bounds.max.0 - bounds.min.0);
        if !(self.width.is_finite() && self.width >= dl && self.width <= span) {
            return Err((
                "width".into(),
                format!("must lie between DL = {dl} m and the domain's width, got {}", self.width),
            ));
        }
        bounds.check_bed(self.bed)
    }

    fn install(&self, a: &mut Assembly) {
        let plate = BottomPressure::new(&self.name, &self.times, self.width, self.bed, a.params);
        add_probe(a, plate, "bottom pressures", sample_bottom_pressures);
    }
}

/// One probe: its windows and a snapshot of their means per time, allocated at set-up.
/// Window k spans [left + k width, left + (k + 1) width).
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BottomPressure {
    pub name: String,
    pub left: f64,
    pub width: f64,
    pub bed: f64,
    pub times: SnapshotTimes,
    pub snapshots: Vec<BinnedMeans>,
}

impl BottomPressure {
    pub fn new(name: &str, times: &[f64], width: f64, bed: f64, params: &SolverParameters) -> Self {
        let windows = ((params.domain_max.x - params.domain_min.x) / width)
            .ceil()
            .max(1.0) as usize;
        Self {
            name: name.into(),
            left: params.domain_min.x,
            width,
            bed,
            times: SnapshotTimes::new(times),
            snapshots: vec![BinnedMeans::new(windows, QUANTITIES); times.len()],
        }
    }

    /// The normal stress sigma_b and shear stress tau_b along x of the material on the plate
    /// in window `bin` of snapshot `k` (Pa).
    pub fn stresses(&self, k: usize, bin: usize) -> (f64, f64) {
        let snapshot = &self.snapshots[k];
        (
            snapshot.sum(bin, NORMAL) / self.width,
            // 0 - x, not -x: a window without shear reads 0, not -0.
            0.0 - snapshot.sum(bin, SHEAR) / self.width,
        )
    }
}

/// The columns the plate's shear stress needs: those of a scene with a rheology.
#[derive(bevy_ecs::system::SystemParam)]
pub struct ShearColumns<'w> {
    velocities: Res<'w, Velocities>,
    viscosities: Option<Res<'w, Viscosities>>,
    wall_offsets: Option<Res<'w, WallOffsets>>,
    frictions: Option<Res<'w, WallFrictions>>,
    grips: Option<Res<'w, WallGrips>>,
}

pub fn sample_bottom_pressures(
    clock: Res<SimClock>,
    params: Res<SolverParameters>,
    grid: Res<NeighbourGrid>,
    kinds: Res<Kinds>,
    positions: Res<Positions>,
    pressures: Res<Pressures>,
    shear: ShearColumns,
    mut probes: ResMut<Probes<BottomPressure>>,
) {
    let (dl, lattice) = (params.lattice.dl, &params.lattice);
    let kernel = lattice.kernel();
    // Forces per metre of depth on a particle of mass rho DL^2.
    let (viscous, normal) = (
        dl * dl * lattice.laplacian_coefficient(),
        dl * dl / lattice.derivative_moment,
    );
    let operator = shear
        .viscosities
        .as_ref()
        .zip(shear.wall_offsets.as_ref())
        .map(|(eta, offsets)| {
            ViscousOperator::new(&grid, &positions, eta, &kinds, offsets, kernel).for_scene(
                &params,
                WallFriction::of(shear.frictions.as_deref(), shear.grips.as_deref()),
            )
        });
    let velocities = &shear.velocities;
    for probe in probes.0.iter_mut() {
        while let Some(k) = probe.times.due(&clock) {
            let snapshot = &mut probe.snapshots[k];
            for i in 0..kinds.len() {
                let r = positions[i];
                let (height, window) = ((r.y - probe.bed) / dl, ((r.x - probe.left) / probe.width).floor());
                if window < 0.0 || window >= snapshot.bins() as f64 {
                    continue;
                }
                let window = window as usize;
                match kinds[i] {
                    Kind::Material => {
                        if (0.0..1.0).contains(&height) {
                            snapshot.add(window, MATERIAL, pressures[i]);
                            snapshot.add(window, SPEED, velocities[i].length());
                        }
                        // Only a particle within r_e of the bed has plate particles in reach.
                        if let Some(operator) = operator.as_ref().filter(|_| r.y - probe.bed < lattice.re) {
                            let (mut traction, mut load) = (DVec2::ZERO, DVec2::ZERO);
                            grid.for_each_neighbour(i, r, &positions, |j, rij, r2| {
                                if kinds[j] != Kind::Material && positions[j].y < probe.bed {
                                    traction +=
                                        operator.pair_term(i, j, rij, r2, velocities[j] - velocities[i]);
                                    let pressure_sum = pressures[i] + pressures[j];
                                    load += wall_pressure_term(kernel, pressure_sum, rij, r2.sqrt());
                                }
                            });
                            if load != DVec2::ZERO {
                                snapshot.add(window, NORMAL, normal * load.y);
                                snapshot.add(window, SHEAR, viscous * traction.x);
                            }
                        }
                    }
                    Kind::Wall if (-1.0..0.0).contains(&height) => snapshot.add(window, WALL, pressures[i]),
                    _ => {}
                }
            }
        }
    }
}

impl ProbeState for BottomPressure {
    fn name(&self) -> &str {
        &self.name
    }

    fn write(&self, output: &ProbeOutput, dir: &Path) -> Result<Vec<PathBuf>, String> {
        write_bottom_pressure(output.scene_name, self, dir)
    }
}

fn write_bottom_pressure(scene_name: &str, probe: &BottomPressure, dir: &Path) -> Result<Vec<PathBuf>, String> {
    let x = |b: usize| probe.left + (b as f64 + 0.5) * probe.width;
    let mut out = format!(
        "# bottom pressure {:?} of {}: over windows {} m wide, the mean p and speed of the material in the first row above y = {} m, the mean p of the plate's wall particles below it, and the normal and shear stresses sigma_b, tau_b (along x) the material exerts on the plate (the plate particles' pressure and viscous forces on the window's material, per metre); friction = tau_b / sigma_b, the bed's apparent friction; x is the window's centre; p = 0 on a window nothing lies on, friction NaN where sigma_b <= 0\n",
        probe.name, scene_name, probe.width, probe.bed
    );
    out.push_str(
        "t_requested_s,t_s,x_m,p_material_Pa,material_particles,speed_material_m_s,p_wall_Pa,wall_particles,sigma_b_Pa,tau_b_Pa,loaded_particles,friction\n",
    );
    let (mut material, mut wall, mut shear) = (Vec::new(), Vec::new(), Vec::new());
    for (k, snapshot) in probe.snapshots.iter().enumerate() {
        let p = |b: usize, q: usize| snapshot.mean(b, q).unwrap_or(0.0);
        for b in 0..snapshot.bins() {
            let (sigma, tau) = probe.stresses(k, b);
            let friction = if sigma > 0.0 { tau / sigma } else { f64::NAN };
            let _ = writeln!(
                out,
                "{},{:.6},{:.6},{:.4},{},{:.5},{:.4},{},{:.4},{:.4},{},{:.4}",
                probe.times.times[k],
                probe.times.taken[k],
                x(b),
                p(b, MATERIAL),
                snapshot.count(b, MATERIAL),
                p(b, SPEED),
                p(b, WALL),
                snapshot.count(b, WALL),
                sigma,
                tau,
                snapshot.count(b, SHEAR),
                friction
            );
        }
        // Each plot spans the windows its pressure loads, with one more on each side: the
        // first material row's, and the plate's under the material, which may float above it.
        // The shear stress is drawn over the plate's loaded windows.
        let span = |q: usize| {
            let loaded: Vec<usize> = (0..snapshot.bins()).filter(|&b| p(b, q) > 0.0).collect();
            match (loaded.first(), loaded.last()) {
                (Some(&a), Some(&b)) => a.saturating_sub(1)..(b + 2).min(snapshot.bins()),
                _ => 0..0,
            }
        };
        let series = |q: usize, value: &dyn Fn(usize) -> f64| Series {
            label: snapshot_label(&probe.times, k),
            points: span(q).map(|b| (x(b), value(b))).collect(),
        };
        material.push(series(MATERIAL, &|b| p(b, MATERIAL)));
        wall.push(series(WALL, &|b| p(b, WALL)));
        shear.push(series(WALL, &|b| probe.stresses(k, b).1));
    }
    let panels = [
        LinePanel {
            horizontal: "x (m)",
            vertical: "p of the first material row (Pa)",
            series: material,
        },
        LinePanel {
            horizontal: "x (m)",
            vertical: "p of the plate's wall particles (Pa)",
            series: wall,
        },
        LinePanel {
            horizontal: "x (m)",
            vertical: "shear stress on the plate along x (Pa)",
            series: shear,
        },
    ];
    let title = format!("{}: load on the plate over {} m windows", scene_name, probe.width);
    write_pair(dir, &probe.name, &out, &title, &panels)
}
