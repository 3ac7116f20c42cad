//! A run saved to a checkpoint and resumed gives results bit-identical to an uninterrupted
//! run: the same columns, the same probe sums and the same recording, frame for frame.

use std::path::{Path, PathBuf};
use talus::checkpoint::Checkpoint;
use talus::particles::{ContinuityDensities, Positions, Pressures, Velocities};
use talus::recording::{self, Recorder};
use talus::systems::output::BinnedMeans;
use talus::systems::output::bottom_pressure::BottomPressure;
use talus::systems::output::depth_profile::DepthProfileSamples;
use talus::systems::output::pressure_sensor::PressureSensor;
use talus::systems::output::runout::Runout;
use talus::systems::output::surface_profile::SurfaceProfile;
use talus::systems::output::vertical_section::VerticalSection;
use talus::{Scene, Simulation};

/// Glass beads (mu(I), implicit viscous term, continuity density) released by a gate that is
/// lifted out and removed at about t = 0.033 s, with a probe of each kind: every resource a
/// checkpoint holds, and a particle count that changes before the checkpoint.
const SCENE: &str = include_str!("data/granular_gate.ron");

const CHECKPOINT_AT: f64 = 0.04;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("talus-checkpoint-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("recording.mcap")
}

fn scene() -> Scene {
    Scene::parse("checkpoint.ron".as_ref(), SCENE).unwrap()
}

fn recorded(scene: &Scene, path: &Path) -> Simulation {
    let mut sim = Simulation::new(scene).unwrap();
    let recorder = Recorder::create(path, &scene.name, SCENE, sim.point_fields()).unwrap();
    sim.start_recording(recorder, scene.output_interval);
    sim
}

/// The bits of the state a later step depends on, and of the probe's sums.
fn state_bits(sim: &Simulation) -> Vec<u64> {
    let mut bits = Vec::new();
    for r in sim.column::<Positions>().unwrap() {
        bits.extend([r.x.to_bits(), r.y.to_bits()]);
    }
    for u in sim.column::<Velocities>().unwrap() {
        bits.extend([u.x.to_bits(), u.y.to_bits()]);
    }
    bits.extend(sim.column::<Pressures>().unwrap().iter().map(|p| p.to_bits()));
    bits.extend(
        sim.column::<ContinuityDensities>()
            .unwrap()
            .iter()
            .map(|n| n.to_bits()),
    );
    for probe in sim.probes::<DepthProfileSamples>() {
        bits.push(probe.samples);
        bits.push(probe.depth_sum.to_bits());
        for bin in &probe.bins {
            bits.extend(bin.sums.iter().map(|s| s.to_bits()));
            bits.extend(&bin.counts);
        }
    }
    for probe in sim.probes::<VerticalSection>() {
        bits.extend(probe.times.taken.iter().map(|t| t.to_bits()));
        probe.snapshots.iter().for_each(|s| binned_bits(s, &mut bits));
    }
    for probe in sim.probes::<BottomPressure>() {
        bits.extend(probe.times.taken.iter().map(|t| t.to_bits()));
        probe.snapshots.iter().for_each(|s| binned_bits(s, &mut bits));
    }
    for probe in sim.probes::<SurfaceProfile>() {
        bits.extend(probe.times.taken.iter().map(|t| t.to_bits()));
        bits.extend(probe.heights.iter().flatten().map(|h| h.to_bits()));
    }
    for probe in sim.probes::<Runout>() {
        for r in &probe.rows {
            bits.extend([r.time, r.left, r.right, r.height, r.kinetic, r.potential].map(f64::to_bits));
        }
        bits.extend(probe.surface.iter().map(|h| h.to_bits()));
    }
    for sensor in sim.probes::<PressureSensor>() {
        bits.push(sensor.rows.len() as u64);
        for r in &sensor.rows {
            bits.extend([r.time, r.pressure].map(f64::to_bits));
        }
    }
    bits
}

/// The means and counts of every bin and quantity of a snapshot.
fn binned_bits(snapshot: &BinnedMeans, bits: &mut Vec<u64>) {
    for b in 0..snapshot.bins() {
        for q in 0..snapshot.quantities() {
            bits.push(snapshot.mean(b, q).map_or(u64::MAX, f64::to_bits));
            bits.push(snapshot.count(b, q));
        }
    }
}

#[test]
fn a_resumed_run_is_bit_identical_to_an_uninterrupted_one() {
    let scene = scene();
    let whole_path = scratch("whole");
    let mut whole = recorded(&scene, &whole_path);
    whole.run_until(scene.end_time).unwrap();
    whole.finish_recording().unwrap();

    // The interrupted run saves a checkpoint, goes on past it (frames the resumed run must
    // drop and write again), and is then abandoned without finishing its recording.
    let cut_path = scratch("cut");
    let mut cut = recorded(&scene, &cut_path);
    cut.run_until(CHECKPOINT_AT).unwrap();
    let (_, walls_at_checkpoint, _) = cut.particle_counts();
    let checkpoint_path = cut_path.with_file_name("checkpoint.talus");
    Checkpoint::capture(&mut cut, SCENE, scene.end_time, None)
        .unwrap()
        .write(&checkpoint_path)
        .unwrap();
    cut.run_until(CHECKPOINT_AT + 0.012).unwrap();
    std::mem::forget(cut);

    let checkpoint = Checkpoint::read(&checkpoint_path).unwrap();
    assert!(
        (checkpoint.time() - CHECKPOINT_AT).abs() < 1e-12 && checkpoint.steps() > 100,
        "checkpoint at t = {} after {} steps",
        checkpoint.time(),
        checkpoint.steps()
    );
    let saved_scene = Scene::parse("checkpoint.ron".as_ref(), &checkpoint.scene_ron).unwrap();
    let mut resumed = Simulation::new(&saved_scene).unwrap();
    let (_, walls_at_start, _) = resumed.particle_counts();
    assert!(
        walls_at_checkpoint < walls_at_start,
        "the gate must be removed before the checkpoint ({walls_at_checkpoint} wall particles then, {walls_at_start} at the start)"
    );
    checkpoint.restore(&mut resumed).unwrap();
    let recorder = Recorder::resume(
        &cut_path,
        &saved_scene.name,
        SCENE,
        resumed.point_fields(),
        checkpoint.recorded().unwrap(),
    )
    .unwrap();
    resumed.resume_recording(recorder).unwrap();
    resumed.run_until(scene.end_time).unwrap();
    resumed.finish_recording().unwrap();

    assert_eq!(resumed.clock().step, whole.clock().step);
    let (a, b) = (state_bits(&whole), state_bits(&resumed));
    assert_eq!(a.len(), b.len());
    let differing = a.iter().zip(&b).filter(|(x, y)| x != y).count();
    assert_eq!(
        differing,
        0,
        "{differing} of {} values differ after resuming",
        a.len()
    );

    let frames = recording::read_frames(&whole_path).unwrap();
    assert_eq!(
        frames.len(),
        17,
        "frames every 5 ms from 0 to 70 ms and at the fields probe's 12.3 and 45.6 ms"
    );
    assert!(
        recording::read_frames(&cut_path).unwrap() == frames,
        "the resumed recording's frames differ"
    );
    let scalars = recording::read_scalars(&whole_path).unwrap();
    assert!(recording::read_scalars(&cut_path).unwrap() == scalars);
}

#[test]
fn a_damaged_or_foreign_checkpoint_is_refused() {
    let scene = scene();
    let mut sim = Simulation::new(&scene).unwrap();
    sim.run_until(0.002).unwrap();
    let bytes = Checkpoint::capture(&mut sim, SCENE, scene.end_time, Some(0.01))
        .unwrap()
        .to_bytes()
        .unwrap();
    let decoded = Checkpoint::from_bytes(&bytes).unwrap();
    assert_eq!(decoded.checkpoint_every, Some(0.01));
    assert_eq!(decoded.end_time, scene.end_time);

    let mut flipped = bytes.clone();
    *flipped.last_mut().unwrap() ^= 1;
    let error = Checkpoint::from_bytes(&flipped).err().unwrap();
    assert!(error.contains("CRC"), "{error}");

    let mut newer = bytes.clone();
    newer[8] += 1;
    let error = Checkpoint::from_bytes(&newer).err().unwrap();
    assert!(
        error.contains(&format!("reads format {}", talus::checkpoint::FORMAT_VERSION)),
        "{error}"
    );

    let error = Checkpoint::from_bytes(b"not a checkpoint at all").err().unwrap();
    assert!(error.contains("not a talus checkpoint"), "{error}");
    for cut in [0, 10, bytes.len() / 2] {
        assert!(Checkpoint::from_bytes(&bytes[..cut]).is_err());
    }

    // Restored into a simulation of another scene: refused with what differs.
    let water = SCENE.replace("rheology: MuI()", "rheology: Newtonian(viscosity: 1.0e-3)");
    let water = Scene::parse("water.ron".as_ref(), &water).unwrap();
    let mut other = Simulation::new(&water).unwrap();
    let error = decoded.restore(&mut other).err().unwrap();
    assert!(
        error.contains("does not match its scene") && error.contains("FrictionFactors"),
        "{error}"
    );
}

#[test]
fn a_resume_after_particles_left_the_domain_keeps_their_count_bit_identical() {
    // A block with no floor falls out through the bottom of the domain between t = 0.106
    // and 0.136 s (`domain.leave: Remove`); the checkpoint at 0.12 s is in the middle of it.
    let text = r#"Scene(
        name: "falling",
        domain: Domain(min: (0.0, 0.0), max: (0.1, 0.1)),
        material: Material(density: 1000.0, rheology: Inviscid),
        particle_spacing: 0.005,
        blocks: [Rectangle(min: (0.03, 0.05), max: (0.07, 0.09))],
        end_time: 0.2,
    )"#;
    let scene = Scene::parse("falling.ron".as_ref(), text).unwrap();
    let mut whole = Simulation::new(&scene).unwrap();
    whole.run_until(scene.end_time).unwrap();

    let mut cut = Simulation::new(&scene).unwrap();
    cut.run_until(0.12).unwrap();
    let lost_at_checkpoint = cut.lost_particles();
    assert!(
        lost_at_checkpoint > 0 && lost_at_checkpoint < 64,
        "{lost_at_checkpoint} of 64 lost at the checkpoint"
    );
    let bytes = Checkpoint::capture(&mut cut, text, scene.end_time, None)
        .unwrap()
        .to_bytes()
        .unwrap();
    let mut resumed = Simulation::new(&scene).unwrap();
    Checkpoint::from_bytes(&bytes)
        .unwrap()
        .restore(&mut resumed)
        .unwrap();
    assert_eq!(resumed.lost_particles(), lost_at_checkpoint);
    assert_eq!(resumed.departures(), cut.departures());
    cut.run_until(0.15).unwrap();
    resumed.run_until(scene.end_time).unwrap();

    assert_eq!(resumed.clock().step, whole.clock().step);
    assert_eq!(whole.lost_particles(), 64);
    assert_eq!(resumed.departures(), whole.departures());
    // The resumed run raises no second warning: its first departure is the checkpoint's.
    assert!(
        resumed
            .take_warnings()
            .iter()
            .all(|w| !w.contains("left the domain"))
    );
    for k in 0..whole.particle_counts().0 {
        let (a, b) = (
            whole.column::<Positions>().unwrap(),
            resumed.column::<Positions>().unwrap(),
        );
        assert_eq!(
            (a[k].x.to_bits(), a[k].y.to_bits()),
            (b[k].x.to_bits(), b[k].y.to_bits())
        );
    }
}
