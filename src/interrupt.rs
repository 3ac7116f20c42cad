//! Stopping a simulation from outside, mid-step: a request (Ctrl-C, SIGTERM) that the long
//! loops poll, so that a run ends within about a second whatever it is doing.
//!
//! Every [`crate::Simulation`] holds an [`Interrupt`] (a resource of its world), and
//! [`crate::Simulation::interrupt`] hands out a handle to it that another thread (a signal
//! handler) may [`Interrupt::request`]. Once it is requested:
//!
//! - a step not yet begun is not taken: [`crate::Simulation::step`] returns an error and the
//!   state stays that of the last complete step, which a checkpoint may save;
//! - a step under way may go on for [`GRACE`] (half a second), so that an ordinary step ends
//!   and its state can be saved; past that, every stage not yet begun is skipped (a run
//!   condition of each stage, `schedule.rs`) and the implicit viscous solve stops between two
//!   CG iterations (`systems/motion/viscous_solve.rs`). The step is then *abandoned*: its
//!   state is half updated, no frame of it is recorded, and
//!   [`crate::checkpoint::Checkpoint::capture`] refuses it. The last checkpoint written stays
//!   the one to resume from.

use bevy_ecs::prelude::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, OnceLock};
use std::time::{Duration, Instant};

/// How long a step under way may go on after a stop request before it is abandoned.
pub const GRACE: Duration = Duration::from_millis(500);

/// A request to stop, shared between a simulation and whoever may ask it to stop.
#[derive(Resource, Clone, Debug, Default)]
pub struct Interrupt(Arc<State>);

#[derive(Debug, Default)]
struct State {
    /// Set by [`Interrupt::request`].
    requested: AtomicBool,
    /// When it was first requested.
    at: OnceLock<Instant>,
    /// Set when work of the current step was skipped or cut short because of the request.
    abandoned: AtomicBool,
}

impl Interrupt {
    /// A request not yet made.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks the simulation to stop as soon as it can; returns whether it had been asked
    /// already (a second Ctrl-C). Safe to call from any thread, and from a signal handler's.
    pub fn request(&self) -> bool {
        self.0.at.get_or_init(Instant::now);
        self.0.requested.swap(true, Ordering::SeqCst)
    }

    /// Whether a stop was requested.
    pub fn requested(&self) -> bool {
        self.0.requested.load(Ordering::Relaxed)
    }

    /// For work that polls the request: whether to stop now, [`GRACE`] after the request
    /// (one atomic load while none is made). When it says so, the current step counts as
    /// abandoned: the caller leaves its work unfinished.
    pub fn stop_here(&self) -> bool {
        let stop = self.requested() && self.0.at.get().is_some_and(|at| at.elapsed() >= GRACE);
        if stop {
            self.0.abandoned.store(true, Ordering::SeqCst);
        }
        stop
    }

    /// Whether work was abandoned since the last call, which clears it.
    pub(crate) fn take_abandoned(&self) -> bool {
        self.0.abandoned.swap(false, Ordering::SeqCst)
    }
}

/// The run condition of every stage: skips the stage, abandoning the step, from [`GRACE`]
/// after a stop request on (always runs in a world without an [`Interrupt`]).
pub(crate) fn proceed(interrupt: Option<Res<Interrupt>>) -> bool {
    !interrupt.is_some_and(|interrupt| interrupt.stop_here())
}
