//! The implicit viscous predictor (`solver.viscous_term: Implicit(..)`,
//! `systems/motion/viscous_solve.rs`) on plane Poiseuille flow: a Newtonian fluid between two
//! no-slip walls at y = 0 and y = h, periodic in x, driven from rest by the along-channel
//! component of gravity. The viscosity puts the explicit viscous limit 30 (h/DL = 20) and 60
//! (h/DL = 40) times below the acoustic one.

use std::time::Instant;
use talus::kernel::LatticeConstants;
use talus::parameters::TimeStepLimit;
use talus::particles::Velocities;
use talus::recording::{Recorder, read_scalars};
use talus::scene::{Slip, Wall};
use talus::systems::motion::viscous_solve::{MAX_NO_SLIP_FACTOR, ViscousSolveStats, ViscousSolver};
use talus::{Scene, Simulation};

use crate::common::{DENSITY, HEIGHT, SOUND_SPEED, channel, gravity_x, l2_error};

/// eta (Pa s): nu = 0.015 m^2/s, so h^2 / nu = 0.027 s.
const VISCOSITY: f64 = 15.0;
/// Time to steady state, about 1.9 h^2 / nu: the slowest mode has decayed by 1e-8.
const STEADY: f64 = 0.05;

/// The Poiseuille scene with `rows` particle rows across the channel.
fn poiseuille(rows: usize, viscous_term: &str, time_step: &str, end_time: f64) -> Scene {
    channel(
        rows,
        &format!("Newtonian(viscosity: {VISCOSITY})"),
        &format!("time_step: {time_step}, viscous_term: {viscous_term}"),
        end_time,
    )
}

/// The exact steady profile, with no slip on the wall lines y = 0 and y = h (setup.rs puts
/// the wall particles DL / 2 outside them).
fn parabola(y: f64) -> f64 {
    DENSITY * gravity_x() / (2.0 * VISCOSITY) * y * (HEIGHT - y)
}

/// The steady state of the discrete operator itself: the lattice's rows, the material rows
/// as unknowns and the wall and ghost rows standing for the velocity extrapolated through the
/// wall (no-slip factor beta of `viscous_solve.rs`), solve
///   (2 D_m / (lambda n0)) (eta / rho) sum_dj S(dj) beta_dj (u_{j+dj} - u_j) = -g_x,
/// S(dj) the kernel summed along a row at offset dj, beta = 1 between material rows. Returns
/// u by row (row j at (j + 1/2) DL).
fn discrete_steady_state(rows: usize) -> Vec<f64> {
    let dl = HEIGHT / rows as f64;
    let lattice = LatticeConstants::new(dl, 4.0 * dl);
    let reach = 4i64;
    let row_sum = |dj: i64| -> f64 {
        (-reach..=reach)
            .filter(|&di| (di, dj) != (0, 0))
            .map(|di| lattice.kernel().weight(dl * ((di * di + dj * dj) as f64).sqrt()))
            .sum()
    };
    let k = lattice.laplacian_coefficient() * VISCOSITY / DENSITY;
    let mut a = vec![vec![0.0; rows]; rows];
    let mut b = vec![-gravity_x(); rows];
    // Heights in DL above the nearer wall line, of material row j and of boundary row m
    // behind it.
    let above = |j: i64| (j.min(rows as i64 - 1 - j) as f64) + 0.5;
    let behind = |m: i64| {
        if m < 0 {
            -m as f64 - 0.5
        } else {
            (m - rows as i64) as f64 + 0.5
        }
    };
    for j in 0..rows as i64 {
        for dj in -reach..=reach {
            let m = j + dj;
            if (0..rows as i64).contains(&m) {
                let s = k * row_sum(dj);
                a[j as usize][j as usize] -= s;
                a[j as usize][m as usize] += s;
            } else {
                let beta = (1.0 + behind(m) / above(j)).min(MAX_NO_SLIP_FACTOR);
                a[j as usize][j as usize] -= beta * k * row_sum(dj);
            }
        }
    }
    // Gaussian elimination (the matrix is symmetric negative definite: no pivoting needed).
    for p in 0..rows {
        let (above, below) = a.split_at_mut(p + 1);
        let (pivot, bp) = (&above[p], b[p]);
        for (k, row) in below.iter_mut().enumerate() {
            let f = row[p] / pivot[p];
            for (x, y) in row[p..].iter_mut().zip(&pivot[p..]) {
                *x -= f * y;
            }
            b[p + 1 + k] -= f * bp;
        }
    }
    let mut u = vec![0.0; rows];
    for p in (0..rows).rev() {
        let tail: f64 = (p + 1..rows).map(|c| a[p][c] * u[c]).sum();
        u[p] = (b[p] - tail) / a[p][p];
    }
    u
}

/// u_x of the discrete steady state at height y.
fn discrete_profile(steady: &[f64]) -> impl Fn(usize, f64) -> f64 + '_ {
    let dl = HEIGHT / steady.len() as f64;
    move |_, y| steady[((y / dl - 0.5).round().max(0.0) as usize).min(steady.len() - 1)]
}

fn stats(sim: &Simulation) -> ViscousSolveStats {
    *sim.world.resource::<ViscousSolveStats>()
}

/// The explicit viscous limit C_v rho DL^2 / eta of the scene.
fn explicit_limit(scene: &Scene) -> f64 {
    scene.solver.viscous_number * DENSITY * scene.particle_spacing.powi(2) / VISCOSITY
}

#[test]
fn implicit_poiseuille_at_the_acoustic_step_reaches_the_discrete_steady_state_and_converges_to_the_parabola()
{
    for rows in [20, 40] {
        let scene = poiseuille(rows, "Implicit()", "Adaptive", STEADY);
        let mut sim = Simulation::new(&scene).unwrap();
        sim.step().unwrap();
        let acoustic = scene.solver.courant * scene.particle_spacing / SOUND_SPEED;
        assert_eq!(sim.clock().limit, TimeStepLimit::Acoustic);
        assert!(
            sim.clock().dt == acoustic && acoustic > 25.0 * explicit_limit(&scene),
            "dt = {:.3e} s, acoustic {acoustic:.3e} s, explicit viscous limit {:.3e} s",
            sim.clock().dt,
            explicit_limit(&scene)
        );
        sim.run_until(scene.end_time).unwrap();
        let steady = discrete_steady_state(rows);
        let to_discrete = l2_error(&sim, discrete_profile(&steady));
        let to_parabola = l2_error(&sim, |_, y| parabola(y));
        let s = stats(&sim);
        println!(
            "h/DL = {rows}: {} steps of {:.3e} s, {:.1} CG iterations a step; relative L2 distance to the discrete steady state {to_discrete:.2e}, to the parabola {to_parabola:.4}",
            sim.clock().step,
            acoustic,
            s.total_iterations as f64 / s.solves as f64
        );
        assert_eq!(s.unconverged, 0);
        assert!(
            to_discrete < 1e-3,
            "h/DL = {rows}: the steady state is {to_discrete:.2e} from the discrete one (target 1e-3)"
        );
    }
}

/// With zero-velocity wall and ghost rows the no-slip plane sat 0.72 DL outside the wall line
/// (20 % error at h/DL = 20, 10 % at 40); the extrapolation through the wall (Morris et al.
/// 1997) puts it on the line.
#[test]
fn implicit_poiseuille_matches_the_parabola_within_two_percent() {
    for rows in [20, 40] {
        let scene = poiseuille(rows, "Implicit()", "Adaptive", STEADY);
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run_until(scene.end_time).unwrap();
        let error = l2_error(&sim, |_, y| parabola(y));
        assert!(
            error < 0.02,
            "h/DL = {rows}: relative L2 error {error:.4} (target 0.02)"
        );
    }
}

/// The projected form of the stress divergence (`solver.stress_divergence: Symmetric`) is
/// div(eta (grad u + grad u^T)): in this simple shear along the lattice it is the Laplacian's
/// eta u''(y), so it reaches the same parabola through the same wall extrapolation.
#[test]
fn the_symmetric_stress_divergence_matches_the_parabola_within_two_percent() {
    let scene = channel(
        20,
        &format!("Newtonian(viscosity: {VISCOSITY})"),
        "time_step: Adaptive, viscous_term: Implicit(), stress_divergence: Symmetric",
        STEADY,
    );
    let mut sim = Simulation::new(&scene).unwrap();
    sim.run_until(scene.end_time).unwrap();
    let error = l2_error(&sim, |_, y| parabola(y));
    assert!(error < 0.02, "relative L2 error {error:.4} (target 0.02)");
}

/// The explicit predictor's projected form (the pair sums of `ViscousOperator::sums`, not
/// the stored rows of the implicit solve), at its own viscous limit (`time_step.rs`): in this
/// shear its start-up is the Laplacian form's, within 1 % (measured: 0.26 %).
#[test]
fn an_explicit_symmetric_start_up_agrees_with_the_laplacian_forms() {
    let end_time = 0.004;
    let run = |form: &str| {
        let scene = channel(
            20,
            &format!("Newtonian(viscosity: {VISCOSITY})"),
            &format!("time_step: Adaptive, viscous_term: Explicit, stress_divergence: {form}"),
            end_time,
        );
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run_until(end_time).unwrap();
        sim
    };
    let (laplacian, symmetric) = (run("Laplacian"), run("Symmetric"));
    let u_symmetric = symmetric.column::<Velocities>().unwrap();
    let difference = l2_error(&laplacian, |i, _| u_symmetric[i].x);
    println!("relative L2 difference {difference:.3e}");
    assert!(
        difference < 0.01,
        "relative L2 difference {difference:.3e} (target 0.01)"
    );
}

/// u_x of every material particle after the start-up to `end_time` with a fixed `dt`.
fn start_up(viscous_term: &str, dt: f64, end_time: f64) -> Simulation {
    let scene = poiseuille(20, viscous_term, &format!("Fixed({dt})"), end_time);
    let mut sim = Simulation::new(&scene).unwrap();
    sim.run_until(end_time).unwrap();
    sim
}

#[test]
fn implicit_and_explicit_start_ups_agree_to_first_order_in_dt() {
    // A step both can take (just inside the explicit limit, 8.33e-6 s), and half of it, to
    // 0.15 h^2 / nu, when the centre has reached about 60 % of its final speed.
    let end_time = 0.004;
    let lambda = std::f64::consts::PI.powi(2) * VISCOSITY / DENSITY / HEIGHT.powi(2);
    let mut differences = Vec::new();
    for dt in [8e-6, 4e-6] {
        let implicit = start_up("Implicit()", dt, end_time);
        let explicit = start_up("Explicit", dt, end_time);
        let u_explicit = explicit.column::<Velocities>().unwrap();
        let difference = l2_error(&implicit, |i, _| u_explicit[i].x);
        // Forward and backward Euler differ by lambda^2 dt t e^(-lambda t) in a mode of rate
        // lambda: for the slowest one here, 0.34 lambda dt of its amplitude.
        println!(
            "dt = {dt:.1e} s: relative L2 difference {difference:.3e} = {:.3} lambda_1 dt",
            difference / (lambda * dt)
        );
        assert!(
            difference < lambda * dt,
            "dt = {dt:.1e} s: implicit and explicit differ by {difference:.3e}, above lambda_1 dt = {:.3e}",
            lambda * dt
        );
        differences.push(difference);
    }
    let ratio = differences[1] / differences[0];
    assert!(
        (0.4..=0.6).contains(&ratio),
        "halving dt scaled the difference by {ratio:.3}, expected 0.5 (first order)"
    );
}

#[test]
fn an_unconverged_solve_is_warned_once_and_counted() {
    let scene = poiseuille(
        20,
        "Implicit(tolerance: 1e-10, max_iterations: 2)",
        "Adaptive",
        1.0,
    );
    let mut sim = Simulation::new(&scene).unwrap();
    // The set-up may warn of a suspect scene (here c0 under 10 U_max); only the solve counts.
    sim.take_warnings();
    for _ in 0..10 {
        sim.step().unwrap();
    }
    let warnings = sim.take_warnings();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("max_iterations"), "{}", warnings[0]);
    let s = stats(&sim);
    assert_eq!((s.iterations, s.solves, s.unconverged), (2, 10, 10));
    assert!(s.residual > 1e-10);
}

#[test]
fn the_scalars_carry_the_solves_iterations_and_residual() {
    let path = std::env::temp_dir().join(format!("talus-viscous-{}.mcap", std::process::id()));
    let mut recorded = Vec::new();
    for term in ["Implicit()", "Explicit"] {
        let scene = poiseuille(20, term, "Adaptive", 0.02);
        let mut sim = Simulation::new(&scene).unwrap();
        sim.start_recording(
            Recorder::create(&path, &scene.name, &scene.to_ron(), sim.point_fields()).unwrap(),
            0.01,
        );
        sim.run_until(scene.end_time).unwrap();
        sim.finish_recording().unwrap();
        recorded.push((
            read_scalars(&path).unwrap(),
            sim.world.get_resource::<ViscousSolveStats>().copied(),
            sim.world.get_resource::<ViscousSolver>().map(|s| s.tolerance),
        ));
    }
    std::fs::remove_file(&path).unwrap();
    let (implicit, stats, tolerance) = &recorded[0];
    let last = implicit.last().unwrap();
    let (stats, tolerance) = (stats.unwrap(), tolerance.unwrap());
    assert_eq!(implicit.len(), 3);
    assert_eq!(last.viscous_iterations, Some(stats.iterations));
    // JSON keeps about 16 significant digits.
    let residual = last.viscous_residual.unwrap();
    assert!((residual - stats.residual).abs() <= 1e-14 * stats.residual);
    assert!(
        stats.iterations > 1 && stats.residual <= tolerance,
        "{} iterations, residual {:.2e} (tolerance {tolerance:.0e})",
        stats.iterations,
        stats.residual
    );
    let (explicit, none, _) = &recorded[1];
    assert!(none.is_none());
    assert!(
        explicit
            .iter()
            .all(|s| s.viscous_iterations.is_none() && s.viscous_residual.is_none())
    );
}

#[test]
fn implicit_is_scheduled_only_with_a_stress_term() {
    let sim = Simulation::new(&poiseuille(20, "Implicit()", "Adaptive", 1.0)).unwrap();
    assert!(
        sim.schedule()
            .iter()
            .any(|l| l == "Predictor: implicit viscous predictor")
    );
    let text = r#"Scene(name: "s", domain: Domain(min: (0.0, 0.0), max: (0.2, 0.2)),
        material: Material(density: 1000.0, rheology: Inviscid), particle_spacing: 0.01,
        blocks: [Rectangle(min: (0.0, 0.0), max: (0.1, 0.1))], end_time: 0.1,
        solver: Solver(viscous_term: Implicit(tolerance: 1e-8, max_iterations: 50)))"#;
    let sim = Simulation::new(&Scene::parse("s.ron".as_ref(), text).unwrap()).unwrap();
    assert!(sim.schedule().iter().any(|l| l == "Predictor: predictor"));
    assert!(sim.world.get_resource::<ViscousSolveStats>().is_none());
}

/// Steps `sim` until its profile is within 1e-3 of the discrete steady state; returns the
/// simulated time, steps and wall time taken.
fn time_to_steady(mut sim: Simulation, steady: &[f64]) -> (Simulation, f64, u64, f64) {
    let started = Instant::now();
    while l2_error(&sim, discrete_profile(steady)) > 1e-3 {
        sim.step().unwrap();
    }
    let wall = started.elapsed().as_secs_f64();
    let (time, steps) = (sim.time(), sim.clock().step);
    (sim, time, steps, wall)
}

#[test]
#[ignore = "measurement: cargo test --release --test viscous -- --ignored --nocapture cost"]
fn cost_to_steady_state_implicit_and_explicit() {
    for rows in [20, 40] {
        let steady = discrete_steady_state(rows);
        for term in ["Implicit()", "Explicit"] {
            let scene = poiseuille(rows, term, "Adaptive", 1.0);
            let sim = Simulation::new(&scene).unwrap();
            let (material, _, _) = sim.particle_counts();
            let (sim, time, steps, wall) = time_to_steady(sim, &steady);
            let predictor = sim
                .profile()
                .into_iter()
                .find(|row| row.system.contains("predictor"))
                .unwrap();
            let line = format!(
                "h/DL = {rows}, {term}: steady within 1e-3 at t = {time:.4} s after {steps} steps, {wall:.2} s wall ({:.0} us a step; predictor {:.0} us a step)",
                1e6 * wall / steps as f64,
                1e6 * predictor.seconds / steps as f64
            );
            match sim.world.get_resource::<ViscousSolveStats>() {
                // Each step applies the operator once for a_e, once for the first residual
                // and once per CG iteration.
                Some(s) => {
                    let applications = s.total_iterations + 2 * s.solves;
                    println!(
                        "{line}; {:.1} CG iterations a step, {:.0} ns per material particle and operator application",
                        s.total_iterations as f64 / s.solves as f64,
                        1e9 * predictor.seconds / (applications as f64 * material as f64)
                    );
                }
                None => println!(
                    "{line}; {:.0} ns per material particle and step in the predictor",
                    1e9 * predictor.seconds / (steps as f64 * material as f64)
                ),
            }
        }
    }
}

/// Free-slip walls (`slip: FreeSlip`) exert no shear: started from rest, the channel's fluid
/// accelerates as a plug, u = g_x t at every height, where no-slip walls hold back boundary
/// layers sqrt(nu t) = 6.7 mm thick (a third of the channel) by t = 0.003 s.
#[test]
fn free_slip_walls_let_the_channel_accelerate_as_a_plug() {
    let end_time = 0.003;
    let run = |slip: Slip| {
        let mut scene = poiseuille(20, "Implicit()", "Adaptive", end_time);
        for wall in &mut scene.walls {
            if let Wall::Polyline { slip: s, .. } = wall {
                *s = slip;
            }
        }
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run_until(end_time).unwrap();
        let plug = gravity_x() * sim.time();
        l2_error(&sim, |_, _| plug)
    };
    let (free, held) = (run(Slip::FreeSlip), run(Slip::NoSlip));
    println!("relative L2 distance from the plug g_x t: free slip {free:.2e}, no slip {held:.2e}");
    assert!(free < 1e-3, "free-slip walls: {free:.2e} from the plug");
    assert!(
        held > 0.05,
        "no-slip walls must hold the fluid back: {held:.2e} from the plug"
    );
}
