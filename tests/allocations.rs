//! No allocation in the step loop: after a warm-up that sizes every
//! scratch buffer, steps allocate nothing, counted by a global allocator that wraps the
//! system's. Its own test binary, so that the counting allocator sees only these runs. The
//! steps counted include reorder steps, a lifted gate's motion and its removal, probe
//! samples and CG solves.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use talus::{Scene, Simulation};

/// Counts every allocation and reallocation, on any thread.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The count is global: one test counts at a time, so that another's setup is not counted.
static SERIAL: Mutex<()> = Mutex::new(());

/// Glass beads (mu(I), implicit viscous term, continuity density) behind a gate lifted out
/// of the domain (removed at t = 0.04 s), with a depth-profile probe sampling every
/// 0.005 s.
const GRANULAR: &str = r#"Scene(
    name: "allocations_granular",
    domain: Domain(min: (0.0, 0.0), max: (0.3, 0.12)),
    material: Material(density: 1500.0, rheology: MuI()),
    particle_spacing: 0.004,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.06, 0.08))],
    walls: [Tank(min: (0.0, 0.0), max: (0.3, 0.12), open_top: true)],
    gates: [Gate(
        wall: Polyline(points: [(0.06, 0.0), (0.06, 0.1)], solid_side: Right),
        release: Lift(start: 0.0, speed: 3.0),
    )],
    solver: Solver(
        sound_speed: Fixed(10.0),
        reorder_every: 10,
        viscous_term: Implicit(),
        density: Continuity(),
    ),
    end_time: 1.0,
    probes: [DepthProfile(name: "bed", station: 0.04, half_width: 0.02, start: 0.0, end: 1.0, every: 0.005)],
)"#;

/// Water with the continuity density, collapsing in a tank, with a pressure sensor on its
/// back wall reading every 0.001 s.
const WATER: &str = r#"Scene(
    name: "allocations_water",
    domain: Domain(min: (0.0, 0.0), max: (0.4, 0.3)),
    material: Material(density: 1000.0, rheology: Newtonian(viscosity: 1.0e-3)),
    particle_spacing: 0.005,
    blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.15))],
    walls: [Tank(min: (0.0, 0.0), max: (0.4, 0.3), open_top: true)],
    solver: Solver(sound_speed: FromMaxSpeed(1.7), reorder_every: 10, density: Continuity(diffusion: 0.1)),
    end_time: 1.0,
    probes: [PressureSensor(name: "wall", from: (0.0, 0.01), to: (0.0, 0.05), every: 0.001)],
)"#;

/// What the counted steps did.
struct Counted {
    /// Allocations of each counted step.
    per_step: Vec<u64>,
    /// Wall particles at the first and after the last counted step.
    walls: (usize, usize),
}

/// Allocations over each of `counted` steps taken after `warm_up` steps, on `threads`
/// threads.
fn allocations_per_step(text: &str, threads: usize, warm_up: usize, counted: usize) -> Counted {
    let _serial = SERIAL.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    let scene = Scene::parse("allocations.ron".as_ref(), text).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let mut sim = Simulation::new(&scene).unwrap();
        for _ in 0..warm_up {
            sim.step().unwrap();
        }
        // Warnings of the set-up (a suspect scene) were written before the counted steps.
        sim.take_warnings();
        let walls_before = sim.particle_counts().1;
        let mut per_step = vec![0; counted];
        for count in &mut per_step {
            let before = ALLOCATIONS.load(Ordering::SeqCst);
            sim.step().unwrap();
            *count = ALLOCATIONS.load(Ordering::SeqCst) - before;
        }
        assert!(
            sim.take_warnings().is_empty(),
            "a warning would allocate its text"
        );
        Counted {
            per_step,
            walls: (walls_before, sim.particle_counts().1),
        }
    })
}

/// The steps (after the warm-up) that allocated, and how much.
fn allocating(counted: &Counted, warm_up: usize) -> Vec<(usize, u64)> {
    counted
        .per_step
        .iter()
        .enumerate()
        .filter(|(_, c)| **c > 0)
        .map(|(k, c)| (warm_up + k, *c))
        .collect()
}

#[test]
fn granular_steps_with_walls_gates_probes_and_cg_allocate_nothing() {
    // Three reorders in the warm-up; dt = 1e-4 s (acoustic), so the gate leaves the domain
    // and is removed during the counted steps, at t = 0.04 s.
    let warm_up = 25;
    for threads in [1, 2] {
        let counted = allocations_per_step(GRANULAR, threads, warm_up, 500);
        assert!(
            counted.walls.1 < counted.walls.0,
            "the gate is removed while counting"
        );
        assert_eq!(
            allocating(&counted, warm_up),
            vec![],
            "(step, allocations) on {threads} threads"
        );
    }
}

/// The projected form of the stress divergence stores a direction per pair beside each
/// weight: sized in the warm-up as the weights are.
#[test]
fn granular_steps_with_the_symmetric_stress_divergence_allocate_nothing() {
    let text = GRANULAR.replace(
        "density: Continuity(),",
        "density: Continuity(),\n        stress_divergence: Symmetric,",
    );
    assert_ne!(text, GRANULAR);
    let warm_up = 25;
    for threads in [1, 2] {
        let counted = allocations_per_step(&text, threads, warm_up, 500);
        assert_eq!(
            allocating(&counted, warm_up),
            vec![],
            "(step, allocations) on {threads} threads"
        );
    }
}

#[test]
fn water_steps_with_the_continuity_density_allocate_nothing() {
    let warm_up = 25;
    for threads in [1, 2] {
        let counted = allocations_per_step(WATER, threads, warm_up, 200);
        assert_eq!(
            allocating(&counted, warm_up),
            vec![],
            "(step, allocations) on {threads} threads"
        );
    }
}
