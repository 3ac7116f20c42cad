//! The step: an ordered chain of stages, built from the scene so that only the systems the
//! scene needs are scheduled. In order:
//!
//!  1. `Neighbours`   reorder particles by cell (every few steps), build the neighbour grid
//!  2. `StrainRate`   strain-rate tensor (rheologies that need it)
//!  3. `Stress`       the rheology: effective viscosity (the stress slot)
//!  4. `TimeStep`     dt from the acoustic, advection, viscous and body-force limits
//!  5. `Predictor`    u*, r* from the stress divergence and gravity
//!  6. `Density`      the neighbour grid rebuilt at r*; number density n* at r*, or the
//!     continuity density (its pass also sums the material particles' n*)
//!  7. `FreeSurface`  n* < beta n0
//!  8. `Pressure`     Tait equation of state, zero on the surface, ghosts copy walls
//!  9. `Corrector`    u^{k+1}, r^{k+1} from the pressure gradient; settling damping
//! 10. `Boundaries`   gates move, and are removed when open; the outlet, the periodic wrap,
//!     the wall guard; material that left the domain through an open side is removed
//! 11. `Clock`        t += dt
//! 12. `Output`       blow-up guard; frames and scalars at output times
//!
//! Every system is followed by a lap of the [`StageTimings`] clock (one `Instant::now` a
//! system a step), so every run knows where its time went (`talus run --profile`). Every
//! stage runs only while no stop is requested (`interrupt.rs`): one check a stage a step.
//! What each system reads and writes is bevy's own access metadata ([`DataAccess`],
//! `talus check`).

use bevy_ecs::component::Components;
use bevy_ecs::prelude::*;
use bevy_ecs::query::InvertibleComponentIdSet;
use bevy_ecs::schedule::{ScheduleConfigs, SingleThreadedExecutor, SystemKey};
use bevy_ecs::system::{ScheduleSystem, SystemAccess};
use std::collections::HashMap;
use std::time::{Duration, Instant};

use crate::parameters::SolverParameters;
use crate::particles::{InitialParticles, Kinds};

/// The stages of a step, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Stage {
    Neighbours,
    StrainRate,
    Stress,
    TimeStep,
    Predictor,
    Density,
    FreeSurface,
    Pressure,
    Corrector,
    Boundaries,
    Clock,
    Output,
}

const ORDER: [Stage; 12] = [
    Stage::Neighbours,
    Stage::StrainRate,
    Stage::Stress,
    Stage::TimeStep,
    Stage::Predictor,
    Stage::Density,
    Stage::FreeSurface,
    Stage::Pressure,
    Stage::Corrector,
    Stage::Boundaries,
    Stage::Clock,
    Stage::Output,
];

/// The step's schedule and the list of the systems it holds, in order.
pub struct StepSchedule {
    pub schedule: Schedule,
    /// (stage, system name), in the order they run.
    pub systems: Vec<(Stage, &'static str)>,
    /// The set of each of `systems`, which holds it alone.
    system_sets: Vec<StageTail>,
    /// Entries (systems and laps) added to each stage so far, for ordering within a stage.
    entries: Vec<(Stage, usize)>,
}

/// What a scheduled system reads and writes, from bevy's access metadata.
#[derive(Clone, Debug, PartialEq)]
pub struct DataAccess {
    pub stage: Stage,
    pub system: &'static str,
    /// The resources it reads and does not write.
    pub reads: Resources,
    pub writes: Resources,
}

/// Some of the world's resources.
#[derive(Clone, Debug, PartialEq)]
pub enum Resources {
    /// Every one: a system that takes the whole world.
    All,
    /// These, by their short type names (`Positions`), sorted.
    Named(Vec<String>),
}

/// Wall time spent in each scheduled system, in the order of `StepSchedule::systems`.
#[derive(Resource, Default, Debug)]
pub struct StageTimings {
    /// Total time per system.
    pub totals: Vec<Duration>,
    /// Steps timed.
    pub steps: u64,
    /// Sum over the timed steps of the particle count.
    pub particle_steps: u64,
    last: Option<Instant>,
}

impl StageTimings {
    fn lap(&mut self, system: usize) {
        let now = Instant::now();
        if let Some(last) = self.last {
            if self.totals.len() <= system {
                self.totals.resize(system + 1, Duration::ZERO);
            }
            self.totals[system] += now - last;
        }
        self.last = Some(now);
    }
}

/// Starts the step's clock: the first entry of the schedule.
fn start_timing(mut timings: ResMut<StageTimings>, kinds: Res<Kinds>) {
    timings.steps += 1;
    timings.particle_steps += kinds.len() as u64;
    timings.last = Some(Instant::now());
}

impl Default for StepSchedule {
    fn default() -> Self {
        let mut schedule = Schedule::default();
        schedule.set_executor(SingleThreadedExecutor::new());
        schedule.configure_sets(
            (
                ORDER[0], ORDER[1], ORDER[2], ORDER[3], ORDER[4], ORDER[5], ORDER[6], ORDER[7], ORDER[8],
                ORDER[9], ORDER[10], ORDER[11],
            )
                .chain(),
        );
        for stage in ORDER {
            schedule.configure_sets(stage.run_if(crate::interrupt::proceed));
        }
        let mut step = Self {
            schedule,
            systems: Vec::new(),
            system_sets: Vec::new(),
            entries: Vec::new(),
        };
        step.push(ORDER[0], start_timing.into_configs());
        step
    }
}

impl StepSchedule {
    /// Appends `system` to `stage`, after the systems already in that stage, followed by
    /// its timing lap.
    pub fn add<M>(
        &mut self,
        stage: Stage,
        name: &'static str,
        system: impl IntoScheduleConfigs<ScheduleSystem, M>,
    ) {
        let index = self.systems.len();
        let set = self.push(stage, system.into_configs());
        let lap = move |mut timings: ResMut<StageTimings>| timings.lap(index);
        self.push(stage, lap.into_configs());
        self.systems.push((stage, name));
        self.system_sets.push(set);
    }

    /// Adds an entry to `stage`, after the stage's previous entry; returns the entry's set.
    fn push(&mut self, stage: Stage, config: ScheduleConfigs<ScheduleSystem>) -> StageTail {
        let position = self.entries.iter().filter(|(s, _)| *s == stage).count();
        let set = StageTail(stage, position);
        let mut config = config.in_set(stage).in_set(set);
        if position > 0 {
            config = config.after(StageTail(stage, position - 1));
        }
        self.schedule.add_systems(config);
        self.entries.push((stage, position));
        set
    }

    /// The indices into `systems` in the order the systems run: by stage, and within a stage
    /// as they were added.
    pub fn run_order(&self) -> Vec<usize> {
        let mut order: Vec<usize> = (0..self.systems.len()).collect();
        order.sort_by_key(|&k| ORDER.iter().position(|&stage| stage == self.systems[k].0));
        order
    }

    /// The schedule as lines "stage: system", in order.
    pub fn describe(&self) -> Vec<String> {
        (self.run_order().into_iter())
            .map(|k| format!("{:?}: {}", self.systems[k].0, self.systems[k].1))
            .collect()
    }

    /// What each system reads and writes, in the order of [`StepSchedule::describe`], as
    /// bevy records it when it initialises the schedule in `world` (done here if not yet).
    pub fn data_access(&mut self, world: &mut World) -> Vec<DataAccess> {
        self.schedule
            .initialize(world)
            .unwrap_or_else(|e| panic!("the step's schedule does not build: {e}"));
        let access: HashMap<SystemKey, &SystemAccess> = self
            .schedule
            .systems_with_access()
            .expect("the schedule is initialised")
            .map(|(key, system)| (key, system.access()))
            .collect();
        let graph = self.schedule.graph();
        let components = world.components();
        let mut data = Vec::new();
        for k in self.run_order() {
            let ((stage, system), set) = (self.systems[k], self.system_sets[k]);
            let key = graph
                .systems_in_set(set.intern())
                .ok()
                .and_then(|keys| keys.first())
                .expect("every system is in its own set");
            let (reads, writes) = match access[key] {
                SystemAccess::None => (Resources::Named(Vec::new()), Resources::Named(Vec::new())),
                SystemAccess::Exclusive => (Resources::All, Resources::All),
                SystemAccess::Shared(set) => {
                    let access = set.combined_access();
                    let nothing = InvertibleComponentIdSet::default();
                    (
                        short_names(components, access.reads(), access.writes()),
                        short_names(components, access.writes(), &nothing),
                    )
                }
            };
            data.push(DataAccess {
                stage,
                system,
                reads,
                writes,
            });
        }
        data
    }
}

/// What a stage's `install` builds on: the world it fills with columns and resources, the
/// step it adds systems to, the resolved constants, and the initial particles, whose
/// columns a stage takes (`std::mem::take`) when it is the one that uses them.
pub struct Assembly<'a> {
    pub world: &'a mut World,
    pub schedule: &'a mut StepSchedule,
    pub params: &'a SolverParameters,
    /// Particles of every kind: the length of each column.
    pub particles: usize,
    pub initial: InitialParticles,
}

/// The short type names of the resources `ids` holds and `leaving_out` does not.
fn short_names(
    components: &Components,
    ids: &InvertibleComponentIdSet,
    leaving_out: &InvertibleComponentIdSet,
) -> Resources {
    let Some(ids) = ids.as_finite_set() else {
        return Resources::All;
    };
    let mut names: Vec<String> = ids
        .iter()
        .filter(|&id| !leaving_out.contains(id))
        .map(|id| {
            components
                .get_name(id)
                .map_or_else(|| format!("{id:?}"), |name| name.shortname().to_string())
        })
        .collect();
    names.sort();
    Resources::Named(names)
}

/// The k-th system of a stage, so that systems added to one stage keep their order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
struct StageTail(Stage, usize);
