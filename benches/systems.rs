//! One benchmark per system of the step, each law of the stress slot among them,
//! and the whole step. Each system is built with `IntoSystem::into_system` and run alone on
//! the world of `talus::bench::disordered_collapse`: a mu(I) column collapse (explicit
//! stress term, continuity density, r_e = 4 DL) whose lattice was displaced by up to 0.2 DL
//! and agitated, then warmed up for 20 steps (`src/bench.rs`). The moving columns
//! (positions, velocities, accelerations) are put back before every run, untimed, so each
//! run sees that state.
//!
//! Sizes: 10k and 100k particles; `TALUS_BENCH_1M=1` adds 1M (a 1M world is slow to
//! prepare). Threads: rayon's global pool, `RAYON_NUM_THREADS=1` for one.
//!
//! ```sh
//! cargo bench --bench systems                      # every benchmark, all cores
//! RAYON_NUM_THREADS=1 cargo bench --bench systems -- step
//! ```
//!
//! Samples: 30 a benchmark, 20 for the whole step, the slowest to run. Counters: particles,
//! so divan's items/s is particles per second (ns per particle is its inverse); `step_pairs`
//! counts neighbour pairs instead. The implicit viscous solve is timed at 0 and 10 CG
//! iterations: one iteration costs the difference over 10.

use bevy_ecs::prelude::*;
use bevy_ecs::system::{IntoSystem, System};
use divan::Bencher;
use divan::counter::ItemsCount;
use glam::DVec2;
use talus::bench::{disordered_collapse, neighbour_pairs};
use talus::grid::NeighbourGrid;
use talus::parameters::SolverParameters;
use talus::particles::{Accelerations, Kind, Kinds, Positions, Velocities, Viscosities, WallOffsets};
use talus::scene::{NumberDensity, Rheology};
use talus::systems::motion::viscous_solve::{self, ViscousOperator, ViscousScratch, ViscousSolver};
use talus::systems::stress::barker_gray2017_mu_i::BarkerGrayMuIRheology;
use talus::systems::stress::herschel_bulkley1926_papanastasiou::HerschelBulkley;
use talus::systems::stress::jop2006_mu_i::{self, MuIRheology};
use talus::systems::stress::papanastasiou1987_bingham::Bingham;
use talus::systems::{motion, neighbours, pressure, stress, time};

fn main() {
    divan::main();
}

fn sizes() -> Vec<usize> {
    let mut sizes = vec![10_000, 100_000];
    if std::env::var_os("TALUS_BENCH_1M").is_some() {
        sizes.push(1_000_000);
    }
    sizes
}

/// The columns a system may move, as they were when the world was prepared.
struct Snapshot {
    positions: Vec<DVec2>,
    velocities: Vec<DVec2>,
    accelerations: Vec<DVec2>,
}

impl Snapshot {
    fn of(world: &World) -> Self {
        Self {
            positions: world.resource::<Positions>().0.clone(),
            velocities: world.resource::<Velocities>().0.clone(),
            accelerations: world.resource::<Accelerations>().0.clone(),
        }
    }

    /// Swaps these columns into `world`; returns what was there, for divan to drop untimed.
    fn swap_into(mut self, world: &mut World) -> Self {
        std::mem::swap(&mut self.positions, &mut world.resource_mut::<Positions>().0);
        std::mem::swap(&mut self.velocities, &mut world.resource_mut::<Velocities>().0);
        std::mem::swap(
            &mut self.accelerations,
            &mut world.resource_mut::<Accelerations>().0,
        );
        self
    }
}

/// Times `system` alone on the prepared world of about `particles` particles, after
/// `prepare` has adjusted that world.
fn bench_system<M>(
    bencher: Bencher,
    particles: usize,
    prepare: impl FnOnce(&mut World),
    system: impl IntoSystem<(), (), M>,
) {
    let mut world = disordered_collapse(particles)
        .expect("the bench scene runs")
        .world;
    prepare(&mut world);
    let n = world.resource::<Kinds>().len();
    let snapshot = Snapshot::of(&world);
    let mut system = IntoSystem::into_system(system);
    system.initialize(&mut world);
    bencher
        .counter(ItemsCount::new(n))
        .with_inputs(|| Snapshot {
            positions: snapshot.positions.clone(),
            velocities: snapshot.velocities.clone(),
            accelerations: snapshot.accelerations.clone(),
        })
        .bench_local_values(|columns| {
            let previous = columns.swap_into(&mut world);
            system.run((), &mut world).expect("the system's resources exist");
            previous
        });
}

fn unchanged(_: &mut World) {}

#[divan::bench(args = sizes(), sample_count = 30)]
fn neighbour_grid(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        neighbours::grid::build_neighbour_grid,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn reorder(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        neighbours::reorder::reorder_particles,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn strain_rate(bencher: Bencher, particles: usize) {
    bench_system(bencher, particles, unchanged, stress::strain_rate::strain_rate);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn mu_i_stress(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        jop2006_mu_i::mu_i_stress::<MuIRheology>,
    );
}

/// The other laws of the stress slot, each on the mu(I) world's strain rates and pressures
/// (the system reads only those and its constants).
#[divan::bench(args = sizes(), sample_count = 30)]
fn mu_i_stress_chambon2011(bencher: Bencher, particles: usize) {
    use stress::chambon2011_mu_i::ChambonMuIRheology;
    let law = |world: &World| ChambonMuIRheology(world.resource::<MuIRheology>().clone());
    bench_law(
        bencher,
        particles,
        law,
        jop2006_mu_i::mu_i_stress::<ChambonMuIRheology>,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn mu_i_stress_barker_gray2017(bencher: Bencher, particles: usize) {
    let law = |_: &World| {
        let rheology: Rheology =
            ron::from_str("MuI(regularisation: BarkerGray2017())").expect("every field has a default");
        BarkerGrayMuIRheology::new(&rheology, talus::bench::DENSITY).expect("glass beads have an I_N")
    };
    bench_law(
        bencher,
        particles,
        law,
        jop2006_mu_i::mu_i_stress::<BarkerGrayMuIRheology>,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn bingham_stress(bencher: Bencher, particles: usize) {
    let law = |_: &World| Bingham {
        plastic_viscosity: 1.0,
        yield_stress: 100.0,
        regularisation: 100.0,
    };
    bench_law(bencher, particles, law, stress::shear_rate_stress::<Bingham>);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn herschel_bulkley_stress(bencher: Bencher, particles: usize) {
    let law = |_: &World| HerschelBulkley {
        consistency: 1.0,
        flow_index: 0.5,
        yield_stress: 100.0,
        regularisation: 100.0,
        viscosity_cap: 1.0e3,
    };
    bench_law(
        bencher,
        particles,
        law,
        stress::shear_rate_stress::<HerschelBulkley>,
    );
}

/// [`bench_system`] of a stress system whose law's constants, a resource, `law` makes from
/// the prepared world.
fn bench_law<L: Resource, M>(
    bencher: Bencher,
    particles: usize,
    law: impl FnOnce(&World) -> L,
    system: impl IntoSystem<(), (), M>,
) {
    let prepare = |world: &mut World| {
        let law = law(world);
        world.insert_resource(law);
    };
    bench_system(bencher, particles, prepare, system);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn newtonian_stress(bencher: Bencher, particles: usize) {
    let law = |_: &World| stress::newtonian::Newtonian { viscosity: 1.0e-3 };
    bench_law(bencher, particles, law, stress::newtonian::newtonian_stress);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn time_step(bencher: Bencher, particles: usize) {
    bench_system(bencher, particles, unchanged, time::time_step::choose_time_step);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn predictor(bencher: Bencher, particles: usize) {
    bench_system(bencher, particles, unchanged, motion::predictor::predict);
}

/// n* over every particle, as a scene with the summation density computes it.
#[divan::bench(args = sizes(), sample_count = 30)]
fn density_summation(bencher: Bencher, particles: usize) {
    let prepare = |world: &mut World| {
        world.resource_mut::<SolverParameters>().number_density = NumberDensity::Summation;
    };
    bench_system(bencher, particles, prepare, pressure::density::number_density);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn density_continuity(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        pressure::continuity::integrate_continuity,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn free_surface(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        pressure::free_surface::tag_free_surface,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn pressure_eos(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        unchanged,
        pressure::equation_of_state::pressure,
    );
}

/// `walls: Extrapolated`'s boundary pressures, on the same walls.
#[divan::bench(args = sizes(), sample_count = 30)]
fn wall_pressure(bencher: Bencher, particles: usize) {
    bench_system(
        bencher,
        particles,
        |world| world.insert_resource(pressure::wall_pressure::WallPressureScratch::default()),
        pressure::wall_pressure::extrapolate_wall_pressure,
    );
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn corrector(bencher: Bencher, particles: usize) {
    bench_system(bencher, particles, unchanged, motion::corrector::correct);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn collision(bencher: Bencher, particles: usize) {
    bench_system(bencher, particles, unchanged, motion::collision::collide);
}

/// The implicit viscous solve for a right-hand side g on the material particles, run for
/// exactly `iterations` CG iterations (tolerance 0) at the acoustic time step C DL / c0, with
/// the world's viscosities.
fn viscous_solve(bencher: Bencher, particles: usize, iterations: u32) {
    let prepare = |world: &mut World| {
        let n = world.resource::<Kinds>().len();
        let lattice_neighbours = world.resource::<SolverParameters>().lattice.neighbours;
        world.insert_resource(ViscousScratch::new(n, lattice_neighbours));
        let g = world.resource::<SolverParameters>().gravity;
        let kinds = world.resource::<Kinds>().0.clone();
        for (a, kind) in world.resource_mut::<Accelerations>().iter_mut().zip(kinds) {
            *a = if kind == Kind::Material { g } else { DVec2::ZERO };
        }
    };
    let solve = move |params: Res<SolverParameters>,
                      grid: Res<NeighbourGrid>,
                      kinds: Res<Kinds>,
                      positions: Res<Positions>,
                      viscosities: Res<Viscosities>,
                      wall_offsets: Res<WallOffsets>,
                      mut scratch: ResMut<ViscousScratch>,
                      mut accelerations: ResMut<Accelerations>| {
        let lattice = &params.lattice;
        let operator = ViscousOperator::new(
            &grid,
            &positions,
            &viscosities,
            &kinds,
            &wall_offsets,
            lattice.kernel(),
        );
        let dt = params.courant * lattice.dl / params.sound_speed;
        let c = lattice.laplacian_coefficient() * dt / params.density;
        let solver = ViscousSolver {
            tolerance: 0.0,
            max_iterations: iterations,
        };
        viscous_solve::store_rows(&operator, &kinds, &mut scratch);
        let interrupt = talus::interrupt::Interrupt::new();
        let (taken, _) =
            viscous_solve::solve(c, &kinds, &mut accelerations, &mut scratch, &solver, &interrupt)
                .expect("not interrupted");
        assert_eq!(taken, iterations);
    };
    bench_system(bencher, particles, prepare, solve);
}

/// The solve's start (storing the rows, the residual of the explicit guess and the
/// preconditioner), no iteration.
#[divan::bench(args = sizes(), sample_count = 30)]
fn viscous_cg_start(bencher: Bencher, particles: usize) {
    viscous_solve(bencher, particles, 0);
}

#[divan::bench(args = sizes(), sample_count = 30)]
fn viscous_cg_start_and_10_iterations(bencher: Bencher, particles: usize) {
    viscous_solve(bencher, particles, 10);
}

/// The whole step of the bench scene, counted in particle-steps.
#[divan::bench(args = sizes(), sample_count = 20)]
fn step(bencher: Bencher, particles: usize) {
    let mut sim = disordered_collapse(particles).expect("the bench scene runs");
    let n = sim.world.resource::<Kinds>().len();
    bencher
        .counter(ItemsCount::new(n))
        .bench_local(|| sim.step().expect("the step runs"));
}

/// The same, counted in neighbour pairs (every particle's, ordered) of the prepared state.
#[divan::bench(args = sizes(), sample_count = 20)]
fn step_pairs(bencher: Bencher, particles: usize) {
    let mut sim = disordered_collapse(particles).expect("the bench scene runs");
    let pairs = neighbour_pairs(&sim).all();
    bencher
        .counter(ItemsCount::new(pairs as usize))
        .bench_local(|| sim.step().expect("the step runs"));
}
