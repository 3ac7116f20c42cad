//! Granular columns collapsing onto a horizontal plate (docs/physics.md, "The three thesis cases",
//! 2 and 3): a coarse column of glass beads (mu(I), implicit viscous term), L_0 = 0.04 m long
//! against a back wall, DL = 2.5 mm, released at t = 0 by removing its gate, as the 2D
//! experiments of Lube et al. 2005 and Lajeunesse et al. 2005 (a = H_0 / L_0) and the mu(I)
//! continuum simulations of Lagree, Staron & Popinet 2011 are set up. The Runout probe gives
//! the fronts, heights and energies.

use crate::one_thread::on_one_thread;
use talus::analytical::{DepositBounds, steepest_slope_at_rest};
use talus::plot::{LinePanel, Series, line_panels};
use talus::scene::{Rheology, Slip, WallModel};
use talus::systems::output::runout::Runout;
use talus::systems::output::runout::{RunoutSummary, runout_summary};
use talus::systems::stress::jop2006_mu_i::MuIRheology;
use talus::{Scene, Simulation};

const LENGTH: f64 = 0.04;
const SPACING: f64 = 0.0025;
const DENSITY: f64 = 2500.0;
const GRAVITY: f64 = 9.81;
/// Two grain diameters (m): the depth of the deposit at the fronts the probe also measures.
const THICK: f64 = 0.004;
/// One grain diameter (m): the depth of the deposit at the fronts of the runout table too.
const GRAIN: f64 = 0.002;

// Measured on this code at a = 1 (`mechanical_energy_of_a_coarse_collapse` prints them),
// with the incremental pressure splitting (since 2026-12-17; the non-incremental one gave
// 0.06439, 0.32841 and 0.32834).
const PEAK_KINETIC: f64 = 0.06341;
const PEAK_TIME: f64 = 0.06;
const RELEASED: f64 = 0.32740;
const DISSIPATED: f64 = 0.32735;

/// The plate's length (m), its far end an outlet (a grain reaching it leaves instead of
/// stopping the run): the runout table's, whose a = 6 column runs 0.3 m.
const PLATE: f64 = 0.5;
/// The plate of the columns of a <= 2, whose grains stop within 0.21 m (the a = 2 column's
/// extreme particle, 4.0 L_0 beyond the gate): the still wall and ghost particles of the
/// long plate's far end were a third of these runs' time.
const SHORT_PLATE: f64 = 0.3;

/// The column of aspect ratio `a` against a no-slip back wall, on a plate `plate` m long, run
/// to `end_time`.
fn column(a: f64, end_time: f64, plate: f64) -> Scene {
    column_at(a, end_time, Slip::NoSlip, SPACING, plate)
}

/// As [`column`], with the back wall's `slip` (the floor holds the grains), at the particle
/// spacing `spacing` (m).
fn column_at(a: f64, end_time: f64, back_wall: Slip, spacing: f64, plate: f64) -> Scene {
    let height = a * LENGTH;
    let outlet = plate - 0.01;
    let top = ((height + 0.04) / spacing).round() * spacing;
    let walls = match back_wall {
        Slip::NoSlip => {
            format!("Polyline(points: [(0.0, {top}), (0.0, 0.0), ({plate}, 0.0)], solid_side: Right)")
        }
        slip => {
            let slip = match slip {
                Slip::Coulomb { friction } => format!("Coulomb(friction: {friction})"),
                other => format!("{other:?}"),
            };
            format!(
                "Polyline(points: [(0.0, 0.0), ({plate}, 0.0)], solid_side: Right), \
                 Polyline(points: [(0.0, {top}), (0.0, 0.0)], solid_side: Right, slip: {slip})"
            )
        }
    };
    let text = format!(
        r#"Scene(
    name: "column_a{a}",
    domain: Domain(min: (0.0, 0.0), max: ({plate}, {top})),
    material: Material(density: {DENSITY}, rheology: MuI()),
    particle_spacing: {spacing},
    blocks: [Rectangle(min: (0.0, 0.0), max: ({LENGTH}, {height}))],
    walls: [{walls}],
    gates: [Gate(
        wall: Polyline(points: [({LENGTH}, 0.0), ({LENGTH}, {height})], solid_side: Right),
        release: Remove(at: 0.0),
    )],
    outlet: Some({outlet}),
    solver: Solver(
        sound_speed: Fixed(10.0),
        viscous_term: Implicit(),
        density: Continuity(),
        walls: Extrapolated,
    ),
    end_time: {end_time},
    probes: [Runout(name: "runout", every: 0.01, front_depth: Some({THICK}))],
)"#
    );
    Scene::parse("column.ron".as_ref(), &text).unwrap()
}

/// Runs `scene` to its end and returns its runout probe's key numbers and the probe itself
/// (its rows' energies, the final deposit), and how many grains left over the outlet.
fn run(scene: &Scene) -> (RunoutSummary, Runout, usize) {
    on_one_thread(|| {
        let mut sim = Simulation::new(scene).unwrap();
        let grains = sim.particle_counts().0;
        sim.run_until(scene.end_time).unwrap();
        let probe = sim.probes::<Runout>()[0].clone();
        let departed = grains - sim.particle_counts().0;
        (runout_summary(&probe).unwrap(), probe, departed)
    })
}

/// As [`run`], for a column on the short plate, which must hold the whole deposit.
fn run_on_short_plate(scene: &Scene) -> (RunoutSummary, Runout) {
    let (summary, probe, departed) = run(scene);
    assert_eq!(
        departed, 0,
        "{}: grains reached the short plate's outlet",
        scene.name
    );
    (summary, probe)
}

/// Kinetic, potential and dissipated energy of the a = 1 column over its first 0.3 s: the
/// collapse, the spreading and the rest (by 0.3 s nearly all the released energy is
/// dissipated). E_p(0) is the lattice's exactly (the cell centres'
/// mean height is H / 2). The regression values are this code's (bit-identical on any thread
/// count). The 1 % bands catch a change of the physics: mu_s 5 % higher (0.40095) lowers the
/// peak kinetic energy and the energy dissipated by 0.3 s by 2.7 % each, and the thesis's
/// non-incremental pressure splitting raises them by 1.5 % and 0.3 % (measured with the
/// walls of `WallModel::Extrapolated`; with the continuity walls a plate 0.26 m long instead
/// of 0.5 m, another particle order, moved the kinetic energy by 0.003 %).
#[test]
fn mechanical_energy_of_a_coarse_collapse() {
    let scene = column(1.0, 0.3, PLATE);
    let (summary, probe, _) = run(&scene);
    let energies: Vec<(f64, f64, f64)> = probe
        .rows
        .iter()
        .map(|r| (r.time, r.kinetic, r.potential))
        .collect();
    let height = LENGTH;
    let initial_potential = DENSITY * GRAVITY * LENGTH * height * height / 2.0;
    let (_, k0, p0) = energies[0];
    assert_eq!(k0, 0.0);
    assert!(
        (p0 - initial_potential).abs() < 1e-9 * initial_potential,
        "E_p(0) = {p0} J/m, the column's {initial_potential} J/m"
    );
    // No energy is created: the dissipated energy E_p(0) - E_k - E_p never falls by more
    // than 1 % of E_p(0) (the elastic energy of the weak compressibility is not counted).
    let dissipated: Vec<f64> = energies.iter().map(|&(_, k, p)| p0 - k - p).collect();
    let mut most: f64 = 0.0;
    for (&(t, _, _), &d) in energies.iter().zip(&dissipated) {
        assert!(
            d > most - 0.01 * p0,
            "the dissipated energy fell from {most:.4e} to {d:.4e} J/m at t = {t} s"
        );
        most = most.max(d);
    }
    let released = (p0 - energies.last().unwrap().2) / p0;
    let (peak, peak_time) = (summary.peak_kinetic / p0, summary.peak_time);
    let lost = summary.dissipated / p0;
    println!(
        "E_p(0) = {p0:.5} J/m; peak E_k = {peak:.5} E_p(0) at t = {peak_time:.3} s; at 0.3 s: E_p released {released:.5}, dissipated {lost:.5} E_p(0), front {:.4} m",
        summary.final_fronts.1
    );
    let within = |value: f64, expected: f64, what: &str| {
        assert!(
            (value - expected).abs() <= 0.01 * expected,
            "{what} = {value:.5}, expected {expected:.5} within 1 %"
        );
    };
    within(peak, PEAK_KINETIC, "peak E_k / E_p(0)");
    assert!(
        (peak_time - PEAK_TIME).abs() <= 0.0101,
        "the peak at t = {peak_time} s, expected {PEAK_TIME} s within one sample (0.01 s)"
    );
    within(released, RELEASED, "E_p released / E_p(0) at 0.3 s");
    within(lost, DISSIPATED, "dissipated / E_p(0) at 0.3 s");
}

/// Lube et al. 2005 (2D, one-sided columns): (L_inf - L_0) / L_0 = 1.2 a for a < 2.3 and
/// 1.9 a^(2/3) above.
fn lube_runout(a: f64) -> f64 {
    if a < 2.3 { 1.2 * a } else { 1.9 * a.powf(2.0 / 3.0) }
}

/// Deposit regimes (docs/physics.md; Lajeunesse et al. 2004, Lube et al. 2005): below a = 0.7 a
/// flat top of the initial height remains (a truncated cone); at a = 2 the top falls (a
/// cone). At 0.4 s, 4.4 tau_c = 4.4 sqrt(H_0 / g) of the a = 2 column: the columns of these
/// experiments stop within about 3 tau_c.
#[test]
fn deposits_follow_the_aspect_ratio_regimes() {
    let (low, _) = run_on_short_plate(&column(0.5, 0.4, SHORT_PLATE));
    let (high, _) = run_on_short_plate(&column(2.0, 0.4, SHORT_PLATE));
    println!(
        "a = 0.5: H_inf / H_0 = {:.3}, at rest at {:?} s; a = 2: {:.3}, at rest at {:?} s",
        low.final_height / low.initial_height,
        low.stop_time,
        high.final_height / high.initial_height,
        high.stop_time
    );
    // A flat top of the initial height remains, to a spacing.
    assert!(
        low.final_height > low.initial_height - SPACING,
        "a = 0.5: final height {:.4} m, initial {:.4} m",
        low.final_height,
        low.initial_height
    );
    // Lube et al. 2005: H_inf / L_0 = a^(2/5) above a = 1.15, 0.66 H_0 at a = 2; below 0.9 H_0
    // the top has fallen by four spacings.
    assert!(
        high.final_height < 0.9 * high.initial_height,
        "a = 2: final height {:.4} m, initial {:.4} m",
        high.final_height,
        high.initial_height
    );
    for (a, s) in [(0.5, low), (2.0, high)] {
        assert!(s.stop_time.is_some(), "a = {a}: still flowing at 0.4 s");
        // The front where the deposit is 2 d deep: past L_0, and at most a surface bin
        // (2 DL) beyond the extreme particle's.
        let (deep, extreme) = (s.deep_fronts.unwrap().1, s.final_fronts.1);
        assert!(
            LENGTH < deep && deep <= extreme + 2.0 * SPACING,
            "a = {a}: front {deep:.4} m where 2 d deep, {extreme:.4} m at the extreme particle"
        );
    }
}

/// The steepest surface a deposit of glass beads (the columns' material) holds at rest.
fn glass_beads_slope_at_rest() -> f64 {
    let mu_s = MuIRheology::new(&Rheology::glass_beads(), DENSITY).unwrap().mu_s;
    steepest_slope_at_rest(mu_s)
}

/// The face's mean slope of a deposit: least squares of the free surface against x over
/// the bins whose depth is between `low` and `high` (m), positive where it falls outwards.
fn face_slope(probe: &Runout, low: f64, high: f64) -> f64 {
    let points: Vec<(f64, f64)> = (probe.surface.iter().enumerate())
        .map(|(k, h)| (probe.left + (k as f64 + 0.5) * probe.bin, h - probe.bed))
        .filter(|&(_, depth)| low <= depth && depth <= high)
        .collect();
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p.0 / n, y + p.1 / n));
    let (cov, var) = points.iter().fold((0.0, 0.0), |(c, v), p| {
        (c + (p.0 - mx) * (p.1 - my), v + (p.0 - mx) * (p.0 - mx))
    });
    -cov / var
}

/// A deposit at rest holds no surface steeper than its material can (`steepest_slope_at_rest`:
/// sin theta = mu_s, 22.45 deg for glass beads), so against a back wall that carries no
/// shear (free-slip: the symmetry plane of a two-sided column), on the walls of the
/// material's shear, the a = 0.5 column's face at L_0 / DL = 32 stands at most at that slope
/// and its runout is at least the truncated cone's of that face (0.605 L_0, `DepositBounds`),
/// and the a = 2 column at L_0 / DL = 16 is no taller than the triangle of that slope (1.286
/// L_0) and runs at least as far (2.111). Run to 5 tau_c, each at rest by then. Measured
/// (2026-12-20): a = 0.5 face 0.4078, runout 0.750 (extreme particle), H 0.494 L_0; a = 2 face
/// 0.302, runout 4.013, H 0.996 L_0. A bed that holds the grains by the viscosity cap instead
/// of their friction breaks these bounds: on `WallModel::Extrapolated` at L_0 / DL = 16,
/// against a free-slip back wall, the runouts at 3 tau_c were 0.26 (a = 0.5) and 0.88
/// (a = 1), short of 0.605 and 1.200.
#[test]
fn a_low_deposit_at_rest_is_no_steeper_than_its_friction_holds() {
    deposit_at_rest_within_its_bounds(0.5, 0.5 * SPACING);
}

/// As the low column's, for the a = 2 column at L_0 / DL = 16.
#[test]
fn a_tall_deposit_at_rest_is_no_steeper_than_its_friction_holds() {
    deposit_at_rest_within_its_bounds(2.0, SPACING);
}

/// The column of aspect ratio `a` at the spacing `spacing` (m), against a free-slip back wall
/// on the walls of the material's shear, to 5 tau_c: at rest, its face no steeper than the
/// glass beads' slope at rest, its runout and height within `DepositBounds`.
fn deposit_at_rest_within_its_bounds(a: f64, spacing: f64) {
    let slope = glass_beads_slope_at_rest();
    let end = 5.0 * (a * LENGTH / GRAVITY).sqrt();
    let mut scene = column_at(a, end, Slip::FreeSlip, spacing, SHORT_PLATE);
    scene.solver.walls = WallModel::ExtrapolatedShear;
    let (s, probe) = run_on_short_plate(&scene);
    let bounds = DepositBounds::new(a, slope);
    let (runout, height) = (s.runout.1.unwrap(), s.final_height / LENGTH);
    let face = face_slope(&probe, 0.3 * s.final_height, 0.8 * s.final_height);
    println!(
        "a = {a}, L_0 / DL = {}: face {face:.4} (at most {slope:.4}), runout {runout:.3} (at least {:.3}), H / L_0 {height:.3} (at most {:.3}), at rest at {:?} s",
        LENGTH / spacing,
        bounds.shortest_runout,
        bounds.tallest,
        s.stop_time
    );
    assert!(s.stop_time.is_some(), "a = {a}: still flowing at {end:.3} s");
    assert!(face <= slope, "a = {a}: face {face:.4} steeper than {slope:.4}");
    assert!(
        runout >= bounds.shortest_runout,
        "a = {a}: runout {runout:.3}, shorter than any deposit at rest ({:.3})",
        bounds.shortest_runout
    );
    assert!(
        height <= bounds.tallest,
        "a = {a}: H / L_0 = {height:.3}, taller than any deposit at rest ({:.3})",
        bounds.tallest
    );
}

/// The runout table: (L - L_0) / L_0 and H / L_0 at 5 tau_c, tau_c = sqrt(H_0 / g), against
/// the final values of Lube et al. 2005, for a = 0.5 to 6, at L_0 / DL = 32 (within 0.06 L_0
/// of the 64 spacings' 2 d fronts at a = 0.5 to 2) on the walls of the material's shear
/// (`WallModel::ExtrapolatedShear`, whose bed holds mu(I) of the basal shear: the
/// bottom-pressure probe), against a no-slip back wall and one of Coulomb friction
/// mu_w = 0.2; the runout of the extreme particle and where the deposit is 1 d and 2 d deep (an
/// experiment sees the front where the deposit is a grain or a few grains deep). And its
/// plot, scenes/images/runout_against_aspect_ratio.png, with the bounds of any deposit at
/// rest of glass beads (`DepositBounds`).
#[test]
#[ignore = "measurement: about 32 minutes on 2 cores; prints the tables, draws scenes/images/runout_against_aspect_ratio.png"]
fn runout_against_aspect_ratio() {
    let lube_height = |a: f64| if a < 1.15 { a } else { a.powf(0.4) };
    let (mut runouts, mut heights) = (Vec::new(), Vec::new());
    let mut grain_fronts = None;
    for (back_wall, label) in [
        (Slip::NoSlip, "no-slip back wall"),
        (Slip::Coulomb { friction: 0.2 }, "back wall of friction 0.2"),
    ] {
        println!("Talus, {label}:");
        println!(
            "| a | 5 tau_c (s) | (L - L_0) / L_0: extreme particle | where 1 d deep | where 2 d deep | Lube 2005 | H / L_0 | Lube 2005 | at rest from (s) |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        let (mut grain_points, mut deep_points, mut height_points) = (Vec::new(), Vec::new(), Vec::new());
        for a in [0.5, 1.0, 2.0, 3.0, 4.0, 6.0] {
            let end = 5.0 * (a * LENGTH / GRAVITY).sqrt();
            let mut scene = column_at(a, end, back_wall, 0.5 * SPACING, PLATE);
            scene.solver.walls = WallModel::ExtrapolatedShear;
            let (s, probe, _) = run(&scene);
            let deep = s.deep_runout.1.unwrap();
            let grain = probe.fronts_deeper_than(GRAIN).1 / LENGTH - 1.0;
            println!(
                "| {a} | {end:.3} | {:.3} | {grain:.3} | {deep:.3} | {:.2} | {:.3} | {:.3} | {} |",
                s.runout.1.unwrap(),
                lube_runout(a),
                s.final_height / LENGTH,
                lube_height(a),
                s.stop_time.map_or("moving".into(), |t| format!("{t:.2}")),
            );
            grain_points.push((a, grain));
            deep_points.push((a, deep));
            height_points.push((a, s.final_height / LENGTH));
        }
        if back_wall == Slip::NoSlip {
            grain_fronts = Some(Series {
                label: format!("Talus, {label}, where 1 d deep"),
                points: grain_points,
            });
        }
        runouts.push(Series {
            label: format!("Talus, {label}"),
            points: deep_points,
        });
        heights.push(Series {
            label: format!("Talus, {label}"),
            points: height_points,
        });
    }
    let curve = |label: &str, law: &dyn Fn(f64) -> f64| Series {
        label: label.into(),
        points: (0..=110)
            .map(|k| 0.5 + 0.05 * k as f64)
            .map(|a| (a, law(a)))
            .collect(),
    };
    runouts.push(curve("Lube et al. 2005", &lube_runout));
    heights.push(curve("Lube et al. 2005", &lube_height));
    // What any deposit at rest of glass beads can be against a back wall that carries no
    // shear (its surface no steeper than 22.45 deg).
    let slope = glass_beads_slope_at_rest();
    let at_rest = |a: f64| DepositBounds::new(a, slope);
    runouts.push(curve(
        "glass beads at rest, free-slip back wall: shortest",
        &|a| at_rest(a).shortest_runout,
    ));
    heights.push(curve("glass beads at rest, free-slip back wall: tallest", &|a| {
        at_rest(a).tallest
    }));
    // Last, so that the series both panels share keep their colours.
    runouts.extend(grain_fronts);
    line_panels(
        "scenes/images/runout_against_aspect_ratio.png".as_ref(),
        "Column collapse against a back wall, L_0 / DL = 32: runout and final height",
        &[
            LinePanel {
                horizontal: "a = H_0 / L_0",
                vertical: "(L - L_0) / L_0 where 2 d deep (and 1 d)",
                series: runouts,
            },
            LinePanel {
                horizontal: "a = H_0 / L_0",
                vertical: "H / L_0",
                series: heights,
            },
        ],
    )
    .unwrap();
}

/// The runout against the particle spacing, free-slip back wall, at 5 tau_c (every column at
/// rest by then). The front of the probe, the extreme particle + DL / 2, is not converged:
/// at finer spacings a tail one particle thick runs further. Where the deposit is at least
/// two grains (`THICK`) deep (the probe's `front_depth`), its front must converge: at a = 0.5 and 1 the change from
/// DL = 1.25 to 0.625 mm must be smaller than from 2.5 to 1.25 mm. a = 2 is printed beside
/// them at two spacings (the third would take 15 minutes on its own).
#[test]
#[ignore = "measurement, and not met since the incremental pressure splitting: at a = 1 the 2 d front moved 0.06, then 0.16 L_0 (19 minutes on 2 cores)"]
fn runout_against_resolution() {
    println!(
        "| a | DL (mm) | L_0 / DL | extreme particle: (L - L_0) / L_0 | where h >= 2 d | Lube 2005 | H / L_0 | stops at (s) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (a, spacings) in [
        (0.5, &[0.0025, 0.00125, 0.000625][..]),
        (1.0, &[0.0025, 0.00125, 0.000625][..]),
        (2.0, &[0.0025, 0.00125][..]),
    ] {
        let mut thick_runouts = Vec::new();
        for &dl in spacings {
            let scene = column_at(a, 5.0 * (a * LENGTH / GRAVITY).sqrt(), Slip::FreeSlip, dl, PLATE);
            let (s, _, _) = run(&scene);
            let thick = s.deep_runout.1.unwrap();
            println!(
                "| {a} | {:.3} | {:.0} | {:.3} | {thick:.3} | {:.2} | {:.3} | {} |",
                1e3 * dl,
                LENGTH / dl,
                s.runout.1.unwrap(),
                lube_runout(a),
                s.final_height / LENGTH,
                s.stop_time.map_or("-".into(), |t| format!("{t:.2}")),
            );
            thick_runouts.push(thick);
        }
        if let [coarse, middle, fine] = thick_runouts[..] {
            assert!(
                (fine - middle).abs() < (middle - coarse).abs(),
                "a = {a}: the front where h >= 2 d does not converge: {thick_runouts:?}"
            );
        }
    }
}
