//! Measurement tools: a granular column collapse of about N particles in a
//! disordered state, the neighbour pairs it holds, and the per-system profile of its steps as
//! a table (`talus bench`). The benchmarks under `benches/` start from the same world.
//!
//! The scene is the engine's target case: glass beads (mu(I), Jop et al. 2006) with the
//! explicit stress term, r_e = 4 DL, the continuity density and the Hamiltonian pressure
//! force, collapsing from a column L x 2L (L = 0.1 m) against the left wall of an open tank
//! 4L wide. Its lattice is disordered before timing: every material particle is displaced by
//! up to 0.2 DL and given a velocity of up to 0.05 m/s along each axis (a fixed seed), then
//! warm-up steps bring every column (n*, n, p, eps, eta) to that state. A lattice at rest
//! would time branches (free surface, regimes, pair counts) no flow takes.

use crate::grid::NeighbourGrid;
use crate::particles::{ContinuityPositions, Kind, Kinds, Positions, Velocities};
use crate::schedule::StageTimings;
use crate::{Scene, Simulation};
use bevy_ecs::prelude::Mut;
use glam::DVec2;
use std::fmt;
use std::time::Instant;

/// Column width L (m); the column is 2L high, the tank 4L wide and 2.5L high.
const WIDTH: f64 = 0.1;
/// Density of the bench scene's glass beads (kg/m^3).
pub const DENSITY: f64 = 1500.0;
/// Largest displacement of the disordering, in DL.
const JITTER: f64 = 0.2;
/// Largest velocity component of the disordering (m/s).
const AGITATION: f64 = 0.05;
/// Steps taken after the disordering and before any timing.
pub const WARM_UP_STEPS: usize = 20;

/// The column collapse with L / DL = `spacings`, which must be even (the tank's height, 2.5 L,
/// then falls on the lattice).
pub fn granular_collapse_scene(spacings: usize) -> Scene {
    assert!(
        spacings >= 2 && spacings.is_multiple_of(2),
        "an even number of spacings across L"
    );
    let dl = WIDTH / spacings as f64;
    let (tank_x, tank_y) = (4.0 * WIDTH, 2.5 * WIDTH);
    let text = format!(
        r#"Scene(
    name: "bench_granular_collapse",
    description: "Glass-bead column L x 2L collapsing in an open tank 4L wide (talus bench)",
    domain: Domain(min: (0.0, 0.0), max: ({tank_x}, {tank_y})),
    material: Material(density: {DENSITY}, rheology: MuI()),
    particle_spacing: {dl:e},
    blocks: [Rectangle(min: (0.0, 0.0), max: ({WIDTH}, {height}))],
    walls: [Tank(min: (0.0, 0.0), max: ({tank_x}, {tank_y}), open_top: true)],
    solver: Solver(sound_speed: Fixed(10.0), viscous_term: Explicit, density: Continuity()),
    end_time: 100.0,
)"#,
        height = 2.0 * WIDTH
    );
    Scene::parse("bench_granular_collapse.ron".as_ref(), &text).expect("the bench scene is valid")
}

/// The even L / DL whose scene holds about `particles` particles: 2k^2 material particles and
/// about 45k boundary ones (a wall row and four ghost rows along 9L of tank).
pub fn spacings_for(particles: usize) -> usize {
    let k = (-45.0 + (45.0f64 * 45.0 + 8.0 * particles as f64).sqrt()) / 4.0;
    2 * ((k / 2.0).round() as usize).max(1)
}

/// The bench scene at about `particles` particles, disordered and warmed up.
pub fn disordered_collapse(particles: usize) -> Result<Simulation, String> {
    let scene = granular_collapse_scene(spacings_for(particles));
    let mut sim = Simulation::new(&scene).map_err(|e| format!("{}: {}", e.field, e.message))?;
    disorder(&mut sim);
    for _ in 0..WARM_UP_STEPS {
        sim.step()?;
    }
    // A step's last grid is built at r*; the pair counts and the benchmarks of single
    // systems query at the positions the step ended with.
    sim.world
        .resource_scope(|world, mut grid: Mut<NeighbourGrid>| grid.rebuild(&world.resource::<Positions>().0));
    Ok(sim)
}

/// Displaces and agitates the material particles by a fixed pseudo-random sequence; the
/// continuity density's reference positions follow, so it does not read the jitter as a
/// compression.
fn disorder(sim: &mut Simulation) {
    let dl = sim.parameters().lattice.dl;
    // Knuth's MMIX linear congruential generator: uniform in [-1, 1).
    let mut state = 0x5eed_u64;
    let mut uniform = move || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        2.0 * ((state >> 11) as f64 / (1u64 << 53) as f64) - 1.0
    };
    let world = &mut sim.world;
    let kinds = world.resource::<Kinds>().0.clone();
    let mut moves = Vec::with_capacity(kinds.len());
    for kind in &kinds {
        let offset = DVec2::new(uniform(), uniform()) * (JITTER * dl);
        let velocity = DVec2::new(uniform(), uniform()) * AGITATION;
        moves.push((*kind == Kind::Material).then_some((offset, velocity)));
    }
    for (r, m) in world.resource_mut::<Positions>().iter_mut().zip(&moves) {
        *r += m.map_or(DVec2::ZERO, |(offset, _)| offset);
    }
    for (u, m) in world.resource_mut::<Velocities>().iter_mut().zip(&moves) {
        *u += m.map_or(DVec2::ZERO, |(_, velocity)| velocity);
    }
    let positions = world.resource::<Positions>().0.clone();
    if let Some(mut reference) = world.get_resource_mut::<ContinuityPositions>() {
        reference.0 = positions;
    }
}

/// Neighbour pairs (j within r_e of i, each ordered pair once), by the kind of particle i.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PairCounts {
    pub material: u64,
    pub boundary: u64,
}

impl PairCounts {
    pub fn all(&self) -> u64 {
        self.material + self.boundary
    }
}

/// The neighbour pairs of the current positions, found through the step's grid.
pub fn neighbour_pairs(sim: &Simulation) -> PairCounts {
    let grid = sim.world.resource::<NeighbourGrid>();
    let positions = &sim.world.resource::<Positions>().0;
    let kinds = &sim.world.resource::<Kinds>().0;
    let mut counts = PairCounts::default();
    for (i, &pi) in positions.iter().enumerate() {
        let mut found = 0;
        grid.for_each_neighbour(i, pi, positions, |_, _, _| found += 1);
        match kinds[i] {
            Kind::Material => counts.material += found,
            _ => counts.boundary += found,
        }
    }
    counts
}

/// The pairs a system of the bench scene visits in a step, where it loops over the support:
/// the gathers of material particles (strain rate, predictor, corrector) and the continuity
/// density, which runs over every particle. (The collision guard looks only DL / 2 far.)
fn pairs_visited(system: &str, pairs: PairCounts) -> Option<u64> {
    match system {
        "strain rate" | "predictor" | "corrector" => Some(pairs.material),
        "continuity density" => Some(pairs.all()),
        _ => None,
    }
}

/// One system's row of the bench table.
#[derive(Clone, Debug)]
pub struct BenchRow {
    pub system: &'static str,
    /// Mean wall time per particle and step (ns).
    pub ns_per_particle: f64,
    /// Neighbour pairs visited per second, for systems that loop over pairs.
    pub pairs_per_second: Option<f64>,
    /// Fraction of the step's time.
    pub share: f64,
}

/// What `talus bench` measured.
#[derive(Clone, Debug)]
pub struct BenchReport {
    pub particles: usize,
    pub material: usize,
    pub threads: usize,
    pub steps: usize,
    pub pairs: PairCounts,
    pub rows: Vec<BenchRow>,
    /// Median and mean wall time of a whole step (s).
    pub median_step: f64,
    pub mean_step: f64,
    /// CPU time of the process over the timed steps (s), where the system tells it.
    pub cpu_seconds: Option<f64>,
    /// The system's 1-minute load average before the run, where it tells it.
    pub load_average: Option<f64>,
}

impl BenchReport {
    /// Particle-steps per second from the median step.
    pub fn particle_steps_per_second(&self) -> f64 {
        self.particles as f64 / self.median_step
    }

    /// Neighbour pairs (all particles') per second from the median step.
    pub fn pairs_per_second(&self) -> f64 {
        self.pairs.all() as f64 / self.median_step
    }
}

/// Builds the bench scene at about `particles` particles, warms it up, and times `steps`
/// steps on the current rayon pool.
pub fn run(particles: usize, steps: usize) -> Result<BenchReport, String> {
    let load_average = load_average();
    let mut sim = disordered_collapse(particles)?;
    let pairs = neighbour_pairs(&sim);
    let (material, _, _) = sim.particle_counts();
    let n = sim.world.resource::<Kinds>().len();
    let before: Vec<f64> = seconds(&sim);
    let mut step_times = Vec::with_capacity(steps);
    let cpu_before = process_cpu_seconds();
    for _ in 0..steps.max(1) {
        let started = Instant::now();
        sim.step()?;
        step_times.push(started.elapsed().as_secs_f64());
    }
    let cpu_seconds = cpu_before.zip(process_cpu_seconds()).map(|(a, b)| b - a);
    let profile = sim.profile();
    let after = seconds(&sim);
    let spent: Vec<f64> = (0..profile.len())
        .map(|k| after[k] - before.get(k).copied().unwrap_or(0.0))
        .collect();
    let total: f64 = spent.iter().sum();
    let timed = step_times.len() as f64;
    let rows = profile
        .iter()
        .zip(&spent)
        .map(|(row, &seconds)| BenchRow {
            system: row.system,
            ns_per_particle: 1e9 * seconds / (timed * n as f64),
            pairs_per_second: pairs_visited(row.system, pairs)
                .filter(|_| seconds > 0.0)
                .map(|p| p as f64 * timed / seconds),
            share: seconds / total,
        })
        .collect();
    step_times.sort_by(f64::total_cmp);
    Ok(BenchReport {
        particles: n,
        material,
        threads: rayon::current_num_threads(),
        steps: step_times.len(),
        pairs,
        rows,
        median_step: step_times[step_times.len() / 2],
        mean_step: step_times.iter().sum::<f64>() / timed,
        cpu_seconds,
        load_average,
    })
}

/// User and system CPU time of this process so far (s), from Linux's /proc/self/stat.
fn process_cpu_seconds() -> Option<f64> {
    let stat = std::fs::read_to_string("/proc/self/stat").ok()?;
    // After the command name, in parentheses (it may hold spaces), come fields 3 on: utime
    // and stime are fields 14 and 15, in ticks of 1/100 s (USER_HZ).
    let fields: Vec<&str> = stat[stat.rfind(')')? + 1..].split_whitespace().collect();
    let ticks: f64 = fields.get(11)?.parse::<f64>().ok()? + fields.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// The 1-minute load average, from Linux's /proc/loadavg.
fn load_average() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// Seconds spent so far in each scheduled system.
fn seconds(sim: &Simulation) -> Vec<f64> {
    let timings = sim.world.resource::<StageTimings>();
    timings.totals.iter().map(|d| d.as_secs_f64()).collect()
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter) -> fmt::Result {
        writeln!(
            f,
            "granular column collapse (mu(I), explicit, continuity): {} particles ({} material), {} threads, {} steps after {WARM_UP_STEPS} warm-up",
            self.particles, self.material, self.threads, self.steps
        )?;
        writeln!(
            f,
            "neighbour pairs: {} ({:.1} per particle; {:.1} per material particle)",
            self.pairs.all(),
            self.pairs.all() as f64 / self.particles as f64,
            self.pairs.material as f64 / self.material.max(1) as f64
        )?;
        writeln!(
            f,
            "{:<28} {:>12} {:>12} {:>7}",
            "system", "ns/particle", "pairs/s", "share"
        )?;
        for row in &self.rows {
            let pairs = row
                .pairs_per_second
                .map_or("-".to_string(), |p| format!("{p:.3e}"));
            writeln!(
                f,
                "{:<28} {:>12.1} {:>12} {:>6.1}%",
                row.system,
                row.ns_per_particle,
                pairs,
                100.0 * row.share
            )?;
        }
        writeln!(
            f,
            "step: median {:.3} ms, mean {:.3} ms; {:.3e} particle-steps/s, {:.3e} neighbour pairs/s (median step)",
            1e3 * self.median_step,
            1e3 * self.mean_step,
            self.particle_steps_per_second(),
            self.pairs_per_second()
        )?;
        // On a shared machine the cores this run got say how far its wall times are its own.
        if let Some(cpu) = self.cpu_seconds {
            let wall = self.mean_step * self.steps as f64;
            writeln!(
                f,
                "cpu: {:.2} cores busy on average for {} threads; {:.1} cpu-ns per particle-step",
                cpu / wall,
                self.threads,
                1e9 * cpu / (self.steps * self.particles) as f64
            )?;
        }
        match self.load_average {
            Some(load) => writeln!(f, "load average before the run: {load:.2}"),
            None => Ok(()),
        }
    }
}
