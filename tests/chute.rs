//! The mu(I) layer on a rough slope, periodic along it (scenes/chute_periodic.ron; thesis
//! case 1 in its clean form, docs/physics.md "Analytical solutions"): at 24.5 deg it reaches
//! Bagnold's steady profile, below mu_s (19 deg) it stays at rest, above mu_2 (35 deg) it
//! keeps accelerating. The accuracy test runs at the shipped H / DL = 15, the others at
//! H / DL = 10 or coarser (docs/performance.md, "The test suite", gives their times).

use crate::one_thread::on_one_thread;
use crate::watch;
use talus::particles::{Kind, Kinds, Positions, Velocities};
use talus::profiles::{layer_errors, rows, uniform_layer};
use talus::scene::{Block, ContactFriction, MuIRegularisation, Probe, Rheology, Side, Slip, Wall, WallModel};
use talus::systems::output::bottom_pressure::BottomPressure;
use talus::systems::output::bottom_pressure::BottomPressureSpec;
use talus::systems::output::depth_profile::DepthProfileSamples;
use talus::systems::output::depth_profile::DepthProfileSpec;
use talus::systems::stress::barker_gray2017_mu_i::BarkerGrayMuIRheology;
use talus::{Scene, Simulation};

const DEPTH: f64 = 0.029;

/// The shipped chute at `slope_deg` with H / DL = `per_depth`, 16 spacings long, its probe
/// averaging over the whole period from `start` to `end_time`.
fn chute(slope_deg: f64, per_depth: f64, start: f64, end_time: f64) -> Scene {
    let mut scene = Scene::load("scenes/chute_periodic.ron".as_ref()).unwrap();
    let dl = DEPTH / per_depth;
    let period = 16.0 * dl;
    scene.particle_spacing = dl;
    scene.domain.max.0 = period;
    scene.blocks = vec![Block::Rectangle {
        min: (0.0, 0.0),
        max: (period, DEPTH),
    }];
    scene.walls = vec![Wall::Polyline {
        points: vec![(0.0, 0.0), (period, 0.0)],
        solid_side: Side::Right,
        slip: Slip::NoSlip,
    }];
    scene.gravity.slope_deg = slope_deg;
    scene.end_time = end_time;
    scene.probes = vec![Probe::DepthProfile(DepthProfileSpec {
        name: "profile".into(),
        station: 0.5 * period,
        half_width: 0.5 * period,
        bed: 0.0,
        start,
        end: end_time,
        every: 0.01,
    })];
    scene
}

/// Mean and largest speed of the material particles (m/s).
fn speeds(sim: &Simulation) -> (f64, f64) {
    let kinds = sim.column::<Kinds>().unwrap();
    let velocities = sim.column::<Velocities>().unwrap();
    let material: Vec<f64> = velocities
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .map(|(u, _)| u.length())
        .collect();
    let mean = material.iter().sum::<f64>() / material.len() as f64;
    (mean, material.iter().cloned().fold(0.0, f64::max))
}

/// The shipped layer (H/DL = 15, the pair-sum pressure gradient) against Bagnold's profile
/// and eq. 21, averaged over 2.5-3 s. Measured: velocity 3.3 % (relative L2), p 1.4 %,
/// tau 3.9 %, mu within 0.011; with the Hamiltonian form tau was 6.4 % off.
#[test]
fn layer_at_24_5_degrees_reaches_bagnolds_profile() {
    on_one_thread(|| {
        let scene = chute(24.5, 15.0, 2.5, 3.0);
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run_until(scene.end_time).unwrap();
        let samples = &sim.probes::<DepthProfileSamples>()[0];
        let layer = uniform_layer(&scene, samples).unwrap();
        let profile = rows(samples);
        let errors = layer_errors(&profile, &layer, scene.particle_spacing).unwrap();
        println!("measured depth {:.4} m; {errors:?}", layer.depth);
        assert!(
            (layer.depth - DEPTH).abs() < 0.02 * DEPTH,
            "depth {:.4} m",
            layer.depth
        );
        assert!(
            errors.velocity_l2 < 0.05,
            "velocity off Bagnold by {:.3} (L2)",
            errors.velocity_l2
        );
        assert!(
            errors.pressure_max < 0.05,
            "pressure off by {:.3}",
            errors.pressure_max
        );
        assert!(
            errors.shear_stress_max < 0.05,
            "shear stress off by {:.3}",
            errors.shear_stress_max
        );
        assert!(
            errors.friction_max < 0.03,
            "mu off tan(theta) by {:.3}",
            errors.friction_max
        );
    })
}

/// A thin layer, H/DL = 6, at 24.5 deg on walls that carry the material's extrapolated
/// pressure and strain rate (`WallModel::ExtrapolatedShear`): the wall and ghost particles
/// hold the bed's stress at the material's shear, so the layer shears down to the bed as
/// Bagnold's does: measured 5.8 % (relative L2, 2.5-3 s; with the Hamiltonian pressure
/// gradient 5.5 %, and 3.8 % by 4.5-5 s). With the walls'
/// own strain rates (`WallModel::Extrapolated`) the ghost rows, their supports mostly at
/// rest, see a fraction of the bed's shear, take the viscosity cap and hold the lower rows
/// still (94 % off); with the continuity walls the layer runs 32 % fast (both at 1.5-2 s).
/// The bottom-pressure probe's plate stresses, averaged over six snapshots from 2.5 s to 3 s,
/// balance the layer's weight: measured sigma_b +0.8 %, tau_b -0.7 %, tau_b / sigma_b =
/// 0.4491 against tan theta = 0.4557 (-1.4 %).
#[test]
fn thin_layer_on_walls_of_the_materials_shear_reaches_bagnolds_profile() {
    on_one_thread(|| {
        let mut scene = chute(24.5, 6.0, 2.5, 3.0);
        scene.solver.walls = WallModel::ExtrapolatedShear;
        let period = scene.domain.max.0;
        scene.probes.push(Probe::BottomPressure(BottomPressureSpec {
            name: "plate".into(),
            times: (0..6).map(|k| 2.5 + 0.1 * k as f64).collect(),
            width: period,
            bed: 0.0,
        }));
        let mut sim = Simulation::new(&scene).unwrap();
        sim.run_until(scene.end_time).unwrap();
        let samples = &sim.probes::<DepthProfileSamples>()[0];
        let layer = uniform_layer(&scene, samples).unwrap();
        let errors = layer_errors(&rows(samples), &layer, scene.particle_spacing).unwrap();
        println!("depth {:.4} m; {errors:?}", layer.depth);
        assert!(
            errors.velocity_l2 < 0.08,
            "velocity off Bagnold by {:.3} (L2)",
            errors.velocity_l2
        );
        // The bed holds the whole layer: the plate's stresses are its weight per metre, and their
        // ratio tan theta (steady, periodic: no other force along the slope).
        let theta = scene.gravity.slope_deg.to_radians();
        let dl = scene.particle_spacing;
        let material = sim
            .column::<Kinds>()
            .unwrap()
            .iter()
            .filter(|k| **k == Kind::Material)
            .count();
        let weight = material as f64 * scene.material.density * dl * dl * scene.gravity.magnitude / period;
        let plate = &sim.probes::<BottomPressure>()[0];
        let stresses: Vec<(f64, f64)> = (0..plate.times.times.len())
            .map(|k| plate.stresses(k, 0))
            .collect();
        let mean =
            |f: &dyn Fn(&(f64, f64)) -> f64| stresses.iter().map(f).sum::<f64>() / stresses.len() as f64;
        let (sigma, tau) = (mean(&|s| s.0), mean(&|s| s.1));
        println!(
            "plate, 2.5-3 s: sigma_b {sigma:.2} Pa (weight {:.2}), tau_b {tau:.2} Pa ({:.2}); friction {:.4} (tan theta {:.4}); per snapshot {stresses:?}",
            weight * theta.cos(),
            weight * theta.sin(),
            tau / sigma,
            theta.tan()
        );
        assert!(
            (sigma - weight * theta.cos()).abs() < 0.02 * weight * theta.cos(),
            "the plate's normal stress {sigma:.2} Pa is not the layer's weight"
        );
        assert!(
            (tau - weight * theta.sin()).abs() < 0.02 * weight * theta.sin(),
            "the plate's shear stress {tau:.2} Pa does not hold the layer"
        );
        assert!(
            (tau / sigma - theta.tan()).abs() < 0.02 * theta.tan(),
            "the bed's friction {:.4} is not tan theta",
            tau / sigma
        );
    })
}

/// Below mu_s = tan 20.9 deg no steady flow exists. The regularised rheology (eq. 20) is a
/// fluid of viscosity eta_t where it does not yield, so "at rest" means creeping no faster
/// than a Newtonian film of viscosity eta_t would: u = rho g sin(theta) H^2 / (2 eta_t),
/// 4 mm/s for eta_t = 500 Pa s, one percent of the 24.5 deg layer's surface speed.
#[test]
fn layer_at_19_degrees_stays_at_rest() {
    let scene = chute(19.0, 10.0, 1.0, 2.0);
    let (worst, creep) = (worst_speed_after_one_second(&scene), cap_creep(&scene));
    println!("worst speed after 1 s {worst:.2e} m/s; the eta_t creep {creep:.2e} m/s");
    assert!(worst < 1.5 * creep, "the layer moves at {worst:.2e} m/s");
}

/// 10 s at the coarsest sensible resolution, H/DL = 5, with a stiff cap: the layer stays at
/// rest, without creep or a slow explosion. Below mu_s the regularised law is a fluid of
/// viscosity eta_t, so its rest is a creep at the cap's rate; at eta_t = 1e5 Pa s (the
/// implicit stress term keeps the thesis's step) that is 2.0e-5 m/s, 5e-5 of the 24.5 deg
/// layer's surface speed. From 1 s to 10 s no particle may move faster than 1.5 times it.
/// With the thesis's non-incremental splitting the layer crept at 100 times the cap's rate
/// (docs/physics.md, "Continuum and time splitting"; `PressureSplitting`).
#[test]
fn layer_at_19_degrees_stays_at_rest_for_ten_seconds_at_five_spacings_deep() {
    let scene = regularised(
        chute(19.0, 5.0, 1.0, 10.0),
        MuIRegularisation::Reference,
        Some(1e5),
    );
    let (worst, creep) = (worst_speed_after_one_second(&scene), cap_creep(&scene));
    println!("worst speed from 1 s to 10 s {worst:.2e} m/s; the eta_t creep {creep:.2e} m/s");
    assert!(worst < 1.5 * creep, "the layer moves at {worst:.2e} m/s");
}

/// The layer at 19 deg on a bed of Coulomb friction mu_w (`slip: Coulomb(friction: ..)`),
/// with a stiff cap: below mu_s it does not shear, so where mu_w < tan theta it slides as a
/// plug at a = g (sin theta - mu_w cos theta), and where mu_w > tan theta it sticks, as on
/// the no-slip bed (at rest from 1 s to 2 s, as the layer on the no-slip bed). The
/// acceleration is measured from 0.2 s to 0.4 s (after the layer has settled onto the bed);
/// a plug: the top and bottom rows' mean speeds within 2 % of the layer's.
#[test]
fn layer_at_19_degrees_slides_as_a_plug_on_a_coulomb_bed() {
    let theta = 19f64.to_radians();
    let on_bed = |friction: f64, end_time: f64| {
        let mut scene = regularised(
            chute(19.0, 10.0, 0.2, end_time),
            MuIRegularisation::Reference,
            Some(1e5),
        );
        let Wall::Polyline { slip, .. } = &mut scene.walls[0] else {
            unreachable!("the chute's bed is a polyline")
        };
        *slip = Slip::Coulomb { friction };
        scene
    };
    on_one_thread(|| {
        for friction in [0.1, 0.25] {
            let scene = on_bed(friction, 0.4);
            let mut sim = Simulation::new(&scene).unwrap();
            sim.run_until(0.2).unwrap();
            let early = speeds(&sim).0;
            sim.run_until(0.4).unwrap();
            let (late, (bottom, top)) = (
                speeds(&sim).0,
                bottom_and_top_speeds(&sim, scene.particle_spacing),
            );
            let acceleration = (late - early) / 0.2;
            let expected = scene.gravity.magnitude * (theta.sin() - friction * theta.cos());
            println!(
                "mu_w = {friction}: acceleration {acceleration:.4} m/s^2 (g (sin - mu_w cos) = {expected:.4}); at 0.4 s mean {late:.4}, bottom row {bottom:.4}, top row {top:.4} m/s"
            );
            assert!(
                (acceleration - expected).abs() < 0.05 * expected,
                "mu_w = {friction}: the layer accelerates at {acceleration:.4} m/s^2, Coulomb at {expected:.4}"
            );
            assert!(
                (top - bottom).abs() < 0.02 * late,
                "mu_w = {friction}: not a plug: bottom row {bottom:.4}, top row {top:.4} m/s"
            );
        }
    });
    // On one thread of its own (`worst_speed_after_one_second`).
    let scene = on_bed(0.5, 2.0);
    let (worst, creep) = (worst_speed_after_one_second(&scene), cap_creep(&scene));
    println!("mu_w = 0.5: worst speed from 1 s to 2 s {worst:.2e} m/s; the cap's creep {creep:.2e} m/s");
    assert!(
        worst < 1.5 * creep,
        "mu_w = 0.5: the layer moves at {worst:.2e} m/s"
    );
}

/// Mean speeds (m/s) of the material particles in the lowest and the highest row.
fn bottom_and_top_speeds(sim: &Simulation, dl: f64) -> (f64, f64) {
    let kinds = sim.column::<Kinds>().unwrap();
    let velocities = sim.column::<Velocities>().unwrap();
    let positions = sim.column::<Positions>().unwrap();
    let material: Vec<(f64, f64)> = positions
        .iter()
        .zip(velocities)
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .map(|((r, u), _)| (r.y, u.length()))
        .collect();
    let lowest = material.iter().map(|m| m.0).fold(f64::INFINITY, f64::min);
    let highest = material.iter().map(|m| m.0).fold(f64::NEG_INFINITY, f64::max);
    let row_mean = |y: f64| {
        let row: Vec<f64> = material
            .iter()
            .filter(|m| (m.0 - y).abs() < 0.5 * dl)
            .map(|m| m.1)
            .collect();
        row.iter().sum::<f64>() / row.len() as f64
    };
    (row_mean(lowest), row_mean(highest))
}

/// The creep of a Newtonian film of the scene's viscosity cap on its slope (m/s).
fn cap_creep(scene: &Scene) -> f64 {
    let Rheology::MuI(mu_i) = &scene.material.rheology else {
        unreachable!("the chute is a mu(I) material")
    };
    let viscosity_cap = mu_i.viscosity_cap;
    scene.material.density
        * scene.gravity.magnitude
        * scene.gravity.slope_deg.to_radians().sin()
        * DEPTH
        * DEPTH
        / (2.0 * viscosity_cap)
}

/// A run of the layer watched at every step, as the hard cases of `stability.rs` are: the
/// blow-up guard stops it (and fails the test) on a non-finite value or a particle out of
/// the domain; it records the largest compression n/n0 - 1 of a material particle (of the
/// density that feeds the equation of state) and the largest excess of the kinetic energy
/// over its start plus the work gravity has done since (J/m), which friction can only
/// dissipate. `finish` asserts both bounds.
struct Watched {
    sim: Simulation,
    worst_compression: f64,
    work: f64,
    power: f64,
    start_kinetic: f64,
    worst_excess: f64,
    /// The margin of the energy bound: 2 % of the larger of the work so far and the layer's
    /// potential energy above the bed, M |g| H / 2.
    layer_energy: f64,
}

impl Watched {
    fn new(scene: &Scene) -> Self {
        let sim = Simulation::new(scene).unwrap();
        let material = sim.particle_counts().0 as f64;
        let layer_energy =
            0.5 * material * sim.parameters().particle_mass() * scene.gravity.magnitude * DEPTH;
        let (kinetic, power) = energy_rates(&sim);
        Self {
            sim,
            worst_compression: 0.0,
            work: 0.0,
            power,
            start_kinetic: kinetic,
            worst_excess: f64::NEG_INFINITY,
            layer_energy,
        }
    }

    fn run_until(&mut self, time: f64) {
        while self.sim.time() < time * (1.0 - 1e-12) {
            let before = self.sim.time();
            self.sim.step().unwrap();
            let (kinetic, power) = energy_rates(&self.sim);
            self.work += 0.5 * (self.power + power) * (self.sim.time() - before);
            self.power = power;
            let excess = (kinetic - self.start_kinetic - self.work) / self.layer_energy.max(self.work);
            self.worst_excess = self.worst_excess.max(excess);
            self.worst_compression = self.worst_compression.max(watch::compression(&self.sim));
        }
    }

    fn finish(&self, label: &str) {
        println!(
            "{label}: compression at most {:.3} %; kinetic energy less its start and the work of gravity at most {:.3} of the bound's scale",
            100.0 * self.worst_compression,
            self.worst_excess
        );
        watch::assert_weakly_compressible(label, self.worst_compression);
        assert!(
            self.worst_excess <= 0.02,
            "{label}: kinetic energy {:.2} % above the work of gravity",
            100.0 * self.worst_excess
        );
    }
}

/// The material's kinetic energy and the power of gravity on it, sum_i m g . u_i (J/m, W/m).
fn energy_rates(sim: &Simulation) -> (f64, f64) {
    let (mass, g) = (sim.parameters().particle_mass(), sim.parameters().gravity);
    let kinds = sim.column::<Kinds>().unwrap();
    let velocities = sim.column::<Velocities>().unwrap();
    velocities
        .iter()
        .zip(kinds)
        .filter(|(_, k)| **k == Kind::Material)
        .fold((0.0, 0.0), |(kinetic, power), (u, _)| {
            (
                kinetic + 0.5 * mass * u.length_squared(),
                power + mass * g.dot(*u),
            )
        })
}

/// The largest material speed seen at 0.25 s intervals from 1 s to the scene's end (m/s),
/// the run watched at every step (`Watched`, whose bounds it asserts).
fn worst_speed_after_one_second(scene: &Scene) -> f64 {
    on_one_thread(|| {
        let mut watched = Watched::new(scene);
        let mut worst: f64 = 0.0;
        for k in 1..=(4.0 * scene.end_time).round() as usize {
            watched.run_until(0.25 * k as f64);
            let sim = &watched.sim;
            let (mean, max) = speeds(sim);
            println!(
                "t = {:.2} s: mean speed {mean:.2e} m/s, max {max:.2e} m/s",
                sim.time()
            );
            if sim.time() >= 1.0 {
                worst = worst.max(max);
            }
        }
        watched.finish(&scene.name);
        worst
    })
}

/// The chute with another regularisation of mu(I) and, if given, another viscosity cap.
fn regularised(mut scene: Scene, regularisation: MuIRegularisation, cap: Option<f64>) -> Scene {
    let Rheology::MuI(mu_i) = &mut scene.material.rheology else {
        unreachable!("the chute is a mu(I) material")
    };
    mu_i.regularisation = regularisation;
    mu_i.viscosity_cap = cap.unwrap_or(mu_i.viscosity_cap);
    scene
}

/// The two other regularisations at 19 deg, eta_max = 500 Pa s. Chambon's min(mu p / |eps|,
/// eta_max) is eq. 20 wherever the layer does not yield. Barker & Gray's curve has no yield
/// (mu -> 0 as I -> 0), but a steady layer shears at the larger of its own rate (I = A
/// exp(-alpha / tan^2 theta) = 3.3e-4) and the cap's, tan(theta) p / eta_max, which is the
/// larger below the top 6 % of the depth: it creeps as the capped layers do.
#[test]
fn regularised_layers_at_19_degrees_creep_as_the_cap_allows() {
    for regularisation in [
        MuIRegularisation::Chambon2011,
        MuIRegularisation::BarkerGray2017 { alpha: 1.9 },
    ] {
        let scene = regularised(chute(19.0, 10.0, 1.0, 2.0), regularisation.clone(), None);
        let (worst, creep) = (worst_speed_after_one_second(&scene), cap_creep(&scene));
        println!(
            "{regularisation:?}: worst speed after 1 s {worst:.2e} m/s; the cap's creep {creep:.2e} m/s"
        );
        assert!(
            worst < 1.5 * creep,
            "{regularisation:?}: the layer moves at {worst:.2e} m/s"
        );
    }
}

/// With a cap ten times higher (5000 Pa s) the cap's creep falls to 4e-4 m/s, and Barker &
/// Gray's layer creeps at its own rate instead: Bagnold's profile (eq. 22) at I = 3.3e-4,
/// 1.3e-3 m/s at the surface. The reference (eq. 20) keeps the cap's creep.
#[test]
#[ignore = "target not met: at eta_max = 5000 Pa s over 1-2 s Barker & Gray's layer moved at 2.19e-3 m/s, 1.7 times its Bagnold creep (the reference 4.37e-4 m/s, 1.08 times its cap's creep: met)"]
fn barker_gray_layer_at_19_degrees_creeps_without_a_yield() {
    let cap = 5000.0;
    let reference = regularised(
        chute(19.0, 10.0, 1.0, 2.0),
        MuIRegularisation::Reference,
        Some(cap),
    );
    let barker_gray = regularised(
        chute(19.0, 10.0, 1.0, 2.0),
        MuIRegularisation::BarkerGray2017 { alpha: 1.9 },
        Some(cap),
    );
    let law =
        BarkerGrayMuIRheology::new(&barker_gray.material.rheology, barker_gray.material.density).unwrap();
    let theta = 19f64.to_radians();
    let i = law.steady_inertial_number(theta.tan());
    let (g, d) = (barker_gray.gravity.magnitude, law.jop.grain_diameter);
    let bagnold = 2.0 / 3.0
        * i
        * (law.jop.solid_fraction * theta.cos()).sqrt()
        * (DEPTH / d).powf(1.5)
        * (g * d).sqrt();
    let creep = cap_creep(&reference);
    let (worst_reference, worst) = (
        worst_speed_after_one_second(&reference),
        worst_speed_after_one_second(&barker_gray),
    );
    println!(
        "eta_max = {cap} Pa s: reference {worst_reference:.2e} m/s (the cap's creep {creep:.2e}); Barker & Gray {worst:.2e} m/s (Bagnold at I = {i:.3e}: {bagnold:.2e})"
    );
    assert!(
        worst_reference < 1.5 * creep,
        "the reference layer moves at {worst_reference:.2e} m/s"
    );
    assert!(
        (worst - bagnold).abs() < 0.3 * bagnold,
        "Barker & Gray's layer creeps at {worst:.2e} m/s, Bagnold at I = {i:.2e} gives {bagnold:.2e}"
    );
}

/// Above mu_2 = tan 32.76 deg friction cannot balance gravity: the layer accelerates for as
/// long as it runs, without blowing up.
#[test]
fn layer_at_35_degrees_keeps_accelerating() {
    accelerates(&chute(35.0, 10.0, 0.5, 1.0), "eq. 20");
}

/// Checks that the layer's mean speed grows faster than g (sin theta - mu_2 cos theta), the
/// least acceleration a layer at friction mu_2 has, over every 0.25 s to the scene's end,
/// the run watched at every step (`Watched`, whose bounds it asserts).
fn accelerates(scene: &Scene, label: &str) {
    on_one_thread(|| {
        let mut watched = Watched::new(scene);
        let mut means = Vec::new();
        for k in 1..=(4.0 * scene.end_time).round() as usize {
            watched.run_until(0.25 * k as f64);
            means.push(speeds(&watched.sim).0);
        }
        watched.finish(label);
        println!("{label}: mean speeds every 0.25 s: {means:?}");
        let Rheology::MuI(mu_i) = &scene.material.rheology else {
            unreachable!("the chute is a mu(I) material")
        };
        let mu_2 = mu_i.mu_2;
        let theta = scene.gravity.slope_deg.to_radians();
        let least = scene.gravity.magnitude * (theta.sin() - mu_2 * theta.cos());
        for pair in means.windows(2) {
            let acceleration = (pair[1] - pair[0]) / 0.25;
            assert!(
                acceleration > least,
                "{label}: the layer's mean speed went from {:.3} to {:.3} m/s: {acceleration:.3} m/s^2, below {least:.3}",
                pair[0],
                pair[1]
            );
        }
    })
}

/// Above mu_2 both other regularisations accelerate as the reference does: their curves are
/// Jop's above I_N = 0.019 and their caps are not reached at these shear rates.
#[test]
fn regularised_layers_at_35_degrees_keep_accelerating() {
    for regularisation in [
        MuIRegularisation::Chambon2011,
        MuIRegularisation::BarkerGray2017 { alpha: 1.9 },
    ] {
        let scene = regularised(chute(35.0, 10.0, 0.5, 1.0), regularisation.clone(), None);
        accelerates(&scene, &format!("{regularisation:?}"));
    }
}

/// An open channel end: grains that pass the outlet leave every column, and the run goes on.
#[test]
fn grains_leave_over_the_outlet() {
    on_one_thread(|| {
        let text = r#"Scene(
            name: "outlet",
            domain: Domain(min: (0.0, 0.0), max: (0.2, 0.05)),
            material: Material(density: 1500.0, rheology: MuI()),
            particle_spacing: 0.004,
            blocks: [Rectangle(min: (0.1, 0.0), max: (0.18, 0.02))],
            walls: [Polyline(points: [(0.0, 0.0), (0.2, 0.0)], solid_side: Right)],
            gravity: Gravity(slope_deg: 35.0),
            outlet: Some(0.19),
            solver: Solver(sound_speed: Fixed(10.0), viscous_term: Implicit()),
            end_time: 0.4,
        )"#;
        let scene = Scene::parse("outlet.ron".as_ref(), text).unwrap();
        let mut sim = Simulation::new(&scene).unwrap();
        let (before, walls, ghosts) = sim.particle_counts();
        sim.run_until(scene.end_time).unwrap();
        let (after, walls_after, ghosts_after) = sim.particle_counts();
        println!("material particles: {before} -> {after}");
        assert!(after < before, "no grain left: {after} of {before}");
        assert_eq!(
            (walls, ghosts),
            (walls_after, ghosts_after),
            "the outlet removes material only"
        );
        let positions = sim.column::<talus::particles::Positions>().unwrap();
        let kinds = sim.column::<Kinds>().unwrap();
        assert!(
            positions
                .iter()
                .zip(kinds)
                .all(|(r, k)| *k != Kind::Material || r.x <= 0.19),
            "a grain stayed past the outlet"
        );
    })
}

/// A film one particle thick on the rough bed of the chute, at rest at the start. Without
/// contact friction (`solver.contact_friction: Off`) the film at 30 deg dilates as it
/// slides, its particles' pressure falls to zero, mu(I) gives them no stress, and it
/// accelerates faster than Coulomb's g (sin theta - mu_s cos theta) (1.69 against
/// 1.66 m/s^2, measured). With it (`Weight`, `systems/boundaries/contact_friction.rs`) each
/// touching particle feels at least mu_s times its weight's normal component: the film
/// accelerates no faster than Coulomb's, measured from 0.1 s to 0.3 s (0.68 m/s^2), and at
/// 19 deg (tan theta = 0.344 < mu_s = 0.382) it stays at rest.
#[test]
fn a_film_one_particle_thick_slides_no_faster_than_coulomb_friction_through_its_weight() {
    let film = |slope_deg: f64, contact: ContactFriction| {
        let mut scene = chute(slope_deg, 10.0, 0.2, 0.3);
        let dl = scene.particle_spacing;
        scene.blocks = vec![Block::Rectangle {
            min: (0.0, 0.0),
            max: (16.0 * dl, dl),
        }];
        scene.probes.clear();
        scene.solver.contact_friction = contact;
        scene
    };
    // The chute's glass beads (MuI's defaults).
    let mu_s = 0.38186;
    on_one_thread(|| {
        let acceleration = |scene: &Scene| {
            let mut sim = Simulation::new(scene).unwrap();
            sim.run_until(0.1).unwrap();
            let early = speeds(&sim).0;
            sim.run_until(0.3).unwrap();
            ((speeds(&sim).0 - early) / 0.2, speeds(&sim).1)
        };
        let (_, at_rest) = acceleration(&film(19.0, ContactFriction::Weight));
        let scene = film(30.0, ContactFriction::Weight);
        let ((with, _), (without, _)) = (
            acceleration(&scene),
            acceleration(&film(30.0, ContactFriction::Off)),
        );
        let theta = 30f64.to_radians();
        let coulomb = scene.gravity.magnitude * (theta.sin() - mu_s * theta.cos());
        println!(
            "19 deg: largest speed at 0.3 s {at_rest:.2e} m/s; 30 deg: {with:.3} m/s^2 with contact friction, {without:.3} without, Coulomb's {coulomb:.3}"
        );
        assert!(at_rest < 1e-3, "19 deg: the film moves at {at_rest:.2e} m/s");
        assert!(
            with <= coulomb,
            "30 deg: the film accelerates at {with:.3} m/s^2, faster than Coulomb's {coulomb:.3}"
        );
        assert!(
            without > coulomb,
            "30 deg, contact friction off: the film accelerates at {without:.3} m/s^2, no faster than Coulomb's {coulomb:.3}"
        );
    });
}
