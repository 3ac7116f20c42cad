//! The plane channel that `viscous.rs` (Newtonian) and `yield_stress.rs` (Bingham,
//! Herschel-Bulkley) drive: walls on y = 0 and y = h, periodic in x, a fluid driven from rest
//! by the along-channel component of gravity.

use talus::particles::{Kind, Kinds, Positions, Velocities};
use talus::{Scene, Simulation};

/// Channel width h between the wall lines (m).
pub const HEIGHT: f64 = 0.02;
pub const DENSITY: f64 = 1000.0;
/// c0 (m/s): the flows' peak speeds are at most 0.05 m/s.
pub const SOUND_SPEED: f64 = 1.0;
/// |g| and the slope: g_x = 15.0 m/s^2 along the channel; the schema refuses 90 degrees,
/// and the g_y = -0.026 m/s^2 left compresses the fluid by 5e-4 at most.
pub const GRAVITY: f64 = 15.0;
pub const SLOPE_DEG: f64 = 89.9;
/// Particles across the periodic length: the least the schema allows is 3 (r_e + DL / 2).
pub const COLUMNS: usize = 16;

/// The channel filled with `rheology` (RON), `rows` particle rows across it, with the
/// `solver` fields (RON, inside `Solver(..)`), run to `end_time`.
pub fn channel(rows: usize, rheology: &str, solver: &str, end_time: f64) -> Scene {
    let dl = HEIGHT / rows as f64;
    let width = COLUMNS as f64 * dl;
    let text = format!(
        r#"Scene(
            name: "channel",
            domain: Domain(min: (0.0, 0.0), max: ({width}, {HEIGHT})),
            material: Material(density: {DENSITY}, rheology: {rheology}),
            particle_spacing: {dl},
            blocks: [Rectangle(min: (0.0, 0.0), max: ({width}, {HEIGHT}))],
            walls: [
                Polyline(points: [(0.0, 0.0), ({width}, 0.0)], solid_side: Right),
                Polyline(points: [(0.0, {HEIGHT}), ({width}, {HEIGHT})], solid_side: Left),
            ],
            gravity: Gravity(magnitude: {GRAVITY}, slope_deg: {SLOPE_DEG}),
            periodic_x: true,
            solver: Solver(sound_speed: Fixed({SOUND_SPEED}), {solver}),
            end_time: {end_time},
        )"#
    );
    Scene::parse("channel.ron".as_ref(), &text).unwrap()
}

/// g_x, the driving acceleration along the channel (m/s^2).
pub fn gravity_x() -> f64 {
    GRAVITY * SLOPE_DEG.to_radians().sin()
}

/// Relative L2 distance of the material particles' u_x from `profile(i, y)`.
pub fn l2_error(sim: &Simulation, profile: impl Fn(usize, f64) -> f64) -> f64 {
    let (positions, velocities, kinds) = (
        sim.column::<Positions>().unwrap(),
        sim.column::<Velocities>().unwrap(),
        sim.column::<Kinds>().unwrap(),
    );
    let (mut error, mut norm) = (0.0, 0.0);
    for i in 0..kinds.len() {
        if kinds[i] == Kind::Material {
            let expected = profile(i, positions[i].y);
            error += (velocities[i].x - expected).powi(2);
            norm += expected * expected;
        }
    }
    (error / norm).sqrt()
}
