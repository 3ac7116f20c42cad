//! A simulation: the ECS world holding the particle columns and resources, and the step
//! schedule built from the scene (see `schedule.rs` for the stage list).

use crate::interrupt::Interrupt;
use crate::parameters::{Halt, SimClock, SolverParameters, Warnings};
use crate::particles::{Column, ColumnRegistry, FrictionFactors, Kind, Kinds, Positions};
use crate::recording::{PointFields, Recorder};
use crate::scene::{Leave, Scene, TimeStep};
use crate::schedule::{Assembly, Stage, StageTimings, StepSchedule};
use crate::setup::{SetupError, generate};
use crate::state::StateRegistry;
use crate::systems::boundaries::BoundarySettings;
use crate::systems::motion::viscous_solve::ViscousSolveStats;
use crate::systems::output::{ProbeRegistry, ProbeState, Probes};
use crate::systems::{boundaries, motion, neighbours, output, output::record, pressure, time};
use bevy_ecs::prelude::*;
use bevy_ecs::system::RunSystemOnce;

/// One system's share of a run's time.
#[derive(Clone, Debug)]
pub struct ProfileRow {
    pub stage: Stage,
    pub system: &'static str,
    /// Steps timed (a system skipped by its run condition still counts the step).
    pub steps: u64,
    /// Wall time spent in the system (s).
    pub seconds: f64,
    /// Fraction of the time of all systems.
    pub share: f64,
    /// Wall time per particle and step (ns).
    pub ns_per_particle_step: f64,
}

pub struct Simulation {
    pub world: World,
    step: StepSchedule,
    /// Times (s), ascending, at which a recording gets a frame besides its interval's: the
    /// `Fields` probes', whose images are drawn from these frames.
    probe_frame_times: Vec<f64>,
    /// The time at which the step that a stop request abandoned began (`interrupt.rs`): the
    /// state is half updated from then on, and is neither stepped, recorded nor saved again.
    abandoned_at: Option<f64>,
}

impl Simulation {
    /// Builds the particles, columns and schedule of `scene`, without recording: each stage
    /// installs what the scene's settings call for, in the step's order.
    pub fn new(scene: &Scene) -> Result<Self, SetupError> {
        let params = SolverParameters::from_scene(scene);
        check_fixed_time_step(scene, &params)?;
        let mut initial = generate(scene)?;
        let mut world = World::new();
        let mut step = StepSchedule::default();
        let n = initial.positions.len();
        ColumnRegistry::insert(&mut world, Positions(std::mem::take(&mut initial.positions)));
        ColumnRegistry::insert(&mut world, Kinds(std::mem::take(&mut initial.kinds)));
        world.insert_resource(SimClock {
            stop_at: scene.end_time,
            ..Default::default()
        });
        world.insert_resource(Warnings(scene.suspect_values(params.sound_speed)));
        world.insert_resource(StageTimings::default());
        world.insert_resource(Halt::default());
        world.insert_resource(Interrupt::new());

        let solver = &scene.solver;
        let a = &mut Assembly {
            world: &mut world,
            schedule: &mut step,
            params: &params,
            particles: n,
            initial,
        };
        neighbours::install(a, solver.reorder_every, scene.ghost_layers());
        scene.material.rheology.install(a);
        boundaries::wall_friction::install(a);
        boundaries::contact_friction::install(a, &scene.material.rheology, solver.contact_friction);
        time::install(a);
        motion::install_predictor(a, &solver.viscous_term, solver.pressure_splitting);
        pressure::install(a, &solver.density, solver.walls);
        motion::install_corrector(a, solver.collision.as_ref(), solver.settling.as_ref());
        boundaries::install(
            a,
            BoundarySettings {
                gates: scene.gates.iter().map(|gate| gate.release.clone()).collect(),
                outlet: scene.outlet,
                walls: (!scene.walls.is_empty()).then(|| scene.wall_lines()),
                remove_departed: scene.domain.leave == Leave::Remove,
            },
        );
        output::install(a, &scene.probes);
        world.insert_resource(params);

        let mut probe_frame_times: Vec<f64> = (scene.probes.iter())
            .flat_map(|probe| probe.spec().frame_times())
            .copied()
            .collect();
        probe_frame_times.sort_by(f64::total_cmp);
        probe_frame_times.dedup();
        let mut sim = Self {
            world,
            step,
            probe_frame_times,
            abandoned_at: None,
        };
        sim.evaluate_initial_state();
        Ok(sim)
    }

    /// Number density, free surface and pressure of the initial state, so that the first
    /// frame and the first step see consistent fields.
    fn evaluate_initial_state(&mut self) {
        let world = &mut self.world;
        world
            .run_system_once(neighbours::grid::build_neighbour_grid)
            .and_then(|()| world.run_system_once(pressure::density::number_density))
            .and_then(|()| world.run_system_once(pressure::free_surface::tag_free_surface))
            .and_then(|()| world.run_system_once(pressure::equation_of_state::pressure))
            .expect("initial-state systems have their resources");
        // The probes that take it see the initial state as their t = 0 sample.
        ProbeRegistry::sample_initial_state(world);
    }

    /// The point fields of this simulation's frames: with the mu(I) columns when the
    /// rheology writes them.
    pub fn point_fields(&self) -> PointFields {
        if self.world.contains_resource::<FrictionFactors>() {
            PointFields::Granular
        } else {
            PointFields::Base
        }
    }

    /// Records the current state into `recorder`, and from now on a frame every `interval`
    /// of simulated time (s) and at each time of the scene's `Fields` probes.
    ///
    /// # Panics
    ///
    /// If `recorder` was created for other point fields than [`Simulation::point_fields`].
    pub fn start_recording(&mut self, recorder: Recorder, interval: f64) {
        assert_eq!(
            recorder.fields(),
            self.point_fields(),
            "the recorder is created with the simulation's point fields"
        );
        let output = record::OutputClock::new(interval, self.time(), self.probe_frame_times.clone());
        StateRegistry::insert(&mut self.world, output);
        self.attach_recorder(recorder);
        self.world
            .run_system_once(record::record_frame)
            .expect("recording resources exist");
    }

    /// Goes on recording into `recorder` after [`crate::checkpoint::Checkpoint::restore`], on
    /// the checkpoint's output clock; no frame is written now: the recording has it already.
    pub fn resume_recording(&mut self, recorder: Recorder) -> Result<(), String> {
        if !self.world.contains_resource::<record::OutputClock>() {
            return Err("the checkpoint's run was not recorded".into());
        }
        if recorder.fields() != self.point_fields() {
            return Err("the recording's point fields are not the scene's".into());
        }
        self.attach_recorder(recorder);
        Ok(())
    }

    fn attach_recorder(&mut self, recorder: Recorder) {
        self.world.insert_resource(record::Recording(recorder));
        self.step.add(Stage::Output, "record frame", record::record_frame);
    }

    /// Records the current state unless a frame of this time is already written: the last
    /// frame of a run that stopped early. Does nothing without a recording.
    pub fn record_final_frame(&mut self) {
        if self.abandoned_at.is_some() {
            return;
        }
        let time = self.time();
        let recording = self.world.contains_resource::<record::Recording>();
        if let Some(mut output) = self.world.get_resource_mut::<record::OutputClock>()
            && output.last != Some(time)
            && recording
        {
            output.next = time;
            self.world
                .run_system_once(record::record_frame)
                .expect("recording resources exist");
        }
    }

    /// Takes one time step; returns why the run must stop, if a system said so, or if a stop
    /// was requested ([`Simulation::interrupt`]): before the step (which is then not taken), or
    /// during it, when the step is abandoned ([`Simulation::abandoned_step`]).
    pub fn step(&mut self) -> Result<(), String> {
        if let Some(t) = self.abandoned_at {
            return Err(format!("interrupted: the step from t = {t} s was abandoned"));
        }
        if self.world.resource::<Interrupt>().requested() {
            return Err("interrupted".into());
        }
        let start = self.time();
        // The step runs on a worker of the thread pool: the passes' parallel loops then split
        // their work within the pool, where from an outside thread each of a step's twenty
        // loops would hand its work over and wait for it (a futex round trip each).
        let (schedule, world) = (&mut self.step.schedule, &mut self.world);
        rayon::scope(|_| schedule.run(world));
        // A `resource_scope` (the reorders' columns) sends a removal message that, uncleared,
        // queues up for ever: the queue grew (and allocated) at every doubling.
        self.world.clear_trackers();
        if self.world.resource::<Interrupt>().take_abandoned() {
            self.abandoned_at = Some(start);
            return Err(format!("interrupted: the step from t = {start} s was abandoned"));
        }
        match self.world.resource_mut::<Halt>().0.take() {
            Some(reason) => Err(reason),
            None => Ok(()),
        }
    }

    /// Steps until the simulated time reaches `t` or a system halts the run; returns the
    /// reason for a halt.
    pub fn run_until(&mut self, t: f64) -> Result<(), String> {
        self.world.resource_mut::<SimClock>().stop_at = t;
        while self.time() < t * (1.0 - 1e-12) {
            self.step()?;
        }
        Ok(())
    }

    /// A handle on this simulation's stop request: [`Interrupt::request`] (from any thread,
    /// e.g. a signal handler's) lets the step under way end if it can within half a second
    /// and abandons it otherwise, within a CG iteration or a stage; no further step is taken
    /// (`interrupt.rs`).
    pub fn interrupt(&self) -> Interrupt {
        self.world.resource::<Interrupt>().clone()
    }

    /// The time at which the step abandoned on a stop request began, if one was: the state
    /// since is half updated, not recorded, and refused by checkpoints.
    pub fn abandoned_step(&self) -> Option<f64> {
        self.abandoned_at
    }

    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.world.resource::<SimClock>().time
    }

    /// The clock (time, step, dt and its limit).
    pub fn clock(&self) -> &SimClock {
        self.world.resource::<SimClock>()
    }

    /// The resolved solver constants.
    pub fn parameters(&self) -> &SolverParameters {
        self.world.resource::<SolverParameters>()
    }

    /// A column's values, if the scene's systems use it.
    pub fn column<C: Column>(&self) -> Option<&[C::Item]> {
        self.world.get_resource::<C>().map(|c| c.values().as_slice())
    }

    /// The scheduled systems, in order, as "stage: system".
    pub fn schedule(&self) -> Vec<String> {
        self.step.describe()
    }

    /// What each scheduled system reads and writes, in the order of [`Simulation::schedule`],
    /// from bevy's access metadata.
    pub fn data_access(&mut self) -> Vec<crate::schedule::DataAccess> {
        self.step.data_access(&mut self.world)
    }

    /// Where the time of the steps so far went: one row per scheduled system, in the order
    /// they run.
    pub fn profile(&self) -> Vec<ProfileRow> {
        let timings = self.world.resource::<StageTimings>();
        let total: f64 = timings.totals.iter().map(|d| d.as_secs_f64()).sum();
        (self.step.run_order().into_iter())
            .map(|k| {
                let (stage, system) = self.step.systems[k];
                let seconds = timings.totals.get(k).map_or(0.0, |d| d.as_secs_f64());
                ProfileRow {
                    stage,
                    system,
                    steps: timings.steps,
                    seconds,
                    share: if total > 0.0 { seconds / total } else { 0.0 },
                    ns_per_particle_step: 1e9 * seconds / timings.particle_steps.max(1) as f64,
                }
            })
            .collect()
    }

    /// Warnings raised since the last call.
    pub fn take_warnings(&mut self) -> Vec<String> {
        std::mem::take(&mut self.world.resource_mut::<Warnings>().0)
    }

    /// Finishes the recording, if any.
    pub fn finish_recording(&mut self) -> Result<(), crate::recording::RecordingError> {
        match self.world.get_resource_mut::<record::Recording>() {
            Some(mut recording) => recording.0.finish(),
            None => Ok(()),
        }
    }

    /// The states of the scene's probes of one kind, in the scene's order (empty without
    /// such probes).
    pub fn probes<T: ProbeState>(&self) -> &[T] {
        self.world
            .get_resource::<Probes<T>>()
            .map_or(&[], |p| p.0.as_slice())
    }

    /// The implicit viscous solves' statistics (none with an explicit viscous term).
    pub fn viscous_solve_stats(&self) -> Option<&ViscousSolveStats> {
        self.world.get_resource()
    }

    /// Material particles removed so far for leaving the domain (0 with `domain.leave: Stop`).
    pub fn lost_particles(&self) -> u64 {
        self.departures().map_or(0, |d| d.count)
    }

    /// The count and the first departure, with `domain.leave: Remove`.
    pub fn departures(&self) -> Option<&boundaries::departures::Departures> {
        self.world.get_resource()
    }

    /// Number of particles of each kind: (material, wall, ghost).
    pub fn particle_counts(&self) -> (usize, usize, usize) {
        let kinds = &self.world.resource::<Kinds>().0;
        let count = |k| kinds.iter().filter(|&&x| x == k).count();
        (count(Kind::Material), count(Kind::Wall), count(Kind::Ghost))
    }
}

/// Refuses a fixed time step above the stability limit of the scene's start.
fn check_fixed_time_step(scene: &Scene, params: &SolverParameters) -> Result<(), SetupError> {
    if let TimeStep::Fixed(dt) = scene.solver.time_step {
        let eta = scene.material.rheology.initial_viscosity();
        let (stable, limit) = time::time_step::stable_time_step(params, 0.0, eta);
        if dt > stable {
            return Err(SetupError {
                field: "solver.time_step".into(),
                message: format!(
                    "the fixed time step {dt:.3e} s breaks the {limit} limit of {stable:.3e} s: use a smaller step or `Adaptive`"
                ),
            });
        }
    }
    Ok(())
}
