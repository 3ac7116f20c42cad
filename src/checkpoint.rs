//! Checkpoints: everything a run needs to go on as if it had never stopped, so that a resumed
//! run is bit-identical to an uninterrupted one, its recording included.
//!
//! A checkpoint holds the resolved scene, the clock, every particle column the scene's systems
//! use (through [`ColumnRegistry`]), every other resource that changes during a run (through
//! [`StateRegistry`]: the gates, the departures, the probes' samples, the implicit solver's
//! statistics, the output clock) and how many messages the recording had received. Everything
//! else (the neighbour grid, scratch buffers, the solver's constants) is rebuilt from the
//! scene or recomputed by the next step.
//!
//! The file is `MAGIC`, the format version and a CRC-32 of the payload (little-endian `u32`
//! each), then the payload in postcard (compact, and exact for `f64`). It is written to a
//! temporary file and renamed over the previous checkpoint, so a crash while writing leaves
//! the previous one valid.

use crate::particles::ColumnRegistry;
use crate::recording::WrittenMessages;
use crate::simulation::Simulation;
use crate::state::{StateRegistry, state_name};
use crate::systems::output::record::{OutputClock, Recording};
use serde::{Deserialize, Serialize};
use std::io::Write as _;
use std::path::Path;

/// Raised whenever what a checkpoint holds changes; a checkpoint of another format is refused.
pub const FORMAT_VERSION: u32 = 9;
const MAGIC: &[u8; 8] = b"TALUSCKP";
/// Magic, format version and CRC.
const HEADER_LEN: usize = MAGIC.len() + 8;

/// A saved run.
#[derive(Serialize, Deserialize)]
pub struct Checkpoint {
    /// The version of talus that wrote it.
    pub talus_version: String,
    /// The resolved scene of the run (what `talus run` writes to scene.ron).
    pub scene_ron: String,
    /// The time the run was to reach (s): the scene's end_time, or the run's `--until`.
    pub end_time: f64,
    /// The run's checkpoint interval (s of simulated time), which a resumed run keeps.
    pub checkpoint_every: Option<f64>,
    state: State,
}

/// The evolving state of a simulation.
#[derive(Serialize, Deserialize)]
struct State {
    clock: crate::parameters::SimClock,
    /// (column name, encoded values), in registration order.
    columns: Vec<(String, Vec<u8>)>,
    /// (state name, encoded value) of every registered state, in registration order.
    states: Vec<(String, Vec<u8>)>,
    recorded: Option<WrittenMessages>,
}

impl Checkpoint {
    /// Saves the state of `sim` after its last step (refused after a step abandoned on a stop
    /// request: `Simulation::abandoned_step`). The recording, if any, is flushed first,
    /// so that every message the checkpoint counts is in the file even if the process is
    /// killed right after.
    pub fn capture(
        sim: &mut Simulation,
        scene_ron: &str,
        end_time: f64,
        checkpoint_every: Option<f64>,
    ) -> Result<Checkpoint, String> {
        if let Some(t) = sim.abandoned_step() {
            return Err(format!(
                "no checkpoint of a half step: the step from t = {t} s was abandoned on a stop request"
            ));
        }
        let world = &mut sim.world;
        let recorded = match world.get_resource_mut::<Recording>() {
            Some(mut recording) => {
                recording.0.flush().map_err(|e| e.to_string())?;
                Some(recording.0.written())
            }
            None => None,
        };
        let columns =
            ColumnRegistry::save_all(world).map_err(|e| format!("cannot encode the columns: {e}"))?;
        let states = StateRegistry::save_all(world).map_err(|e| format!("cannot encode the state: {e}"))?;
        Ok(Checkpoint {
            talus_version: env!("CARGO_PKG_VERSION").into(),
            scene_ron: scene_ron.into(),
            end_time,
            checkpoint_every,
            state: State {
                clock: world.resource::<crate::parameters::SimClock>().clone(),
                columns,
                states,
                recorded,
            },
        })
    }

    /// Simulated time of the checkpoint (s).
    pub fn time(&self) -> f64 {
        self.state.clock.time
    }

    /// Steps taken up to the checkpoint.
    pub fn steps(&self) -> u64 {
        self.state.clock.step
    }

    /// The messages the recording had received, if the run was recorded.
    pub fn recorded(&self) -> Option<WrittenMessages> {
        self.state.recorded
    }

    /// Puts the saved state into `sim`, a simulation freshly built from the checkpoint's
    /// scene. Its clock keeps the end time `sim` was built with. An error says what does not
    /// match.
    pub fn restore(&self, sim: &mut Simulation) -> Result<(), String> {
        let world = &mut sim.world;
        let mismatch = |what: &str| format!("the checkpoint does not match its scene: {what}");
        ColumnRegistry::load_all(world, &self.state.columns).map_err(|e| mismatch(&e))?;
        // A simulation is built without a recording: a recorded run's output clock is
        // registered here (last, as it was in the saved run), its value loaded with the rest.
        let output = state_name::<OutputClock>();
        if self.state.states.iter().any(|(name, _)| *name == output) {
            StateRegistry::insert(world, OutputClock::default());
        }
        StateRegistry::load_all(world, &self.state.states).map_err(|e| mismatch(&e))?;
        let mut clock = world.resource_mut::<crate::parameters::SimClock>();
        let stop_at = clock.stop_at;
        *clock = self.state.clock.clone();
        clock.stop_at = stop_at;
        Ok(())
    }

    /// The file's bytes: header and payload.
    pub fn to_bytes(&self) -> Result<Vec<u8>, String> {
        let payload = postcard::to_stdvec(self).map_err(|e| format!("cannot encode a checkpoint: {e}"))?;
        let mut bytes = Vec::with_capacity(HEADER_LEN + payload.len());
        bytes.extend_from_slice(MAGIC);
        bytes.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        bytes.extend_from_slice(&crc32fast::hash(&payload).to_le_bytes());
        bytes.extend_from_slice(&payload);
        Ok(bytes)
    }

    /// Decodes a checkpoint file's bytes, refusing another format or damaged data.
    pub fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, String> {
        if bytes.len() < HEADER_LEN || &bytes[..MAGIC.len()] != MAGIC {
            return Err("not a talus checkpoint".into());
        }
        let word = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes"));
        let version = word(MAGIC.len());
        if version != FORMAT_VERSION {
            return Err(format!(
                "a checkpoint of format {version}; this talus ({}) reads format {FORMAT_VERSION}",
                env!("CARGO_PKG_VERSION")
            ));
        }
        let payload = &bytes[HEADER_LEN..];
        if crc32fast::hash(payload) != word(MAGIC.len() + 4) {
            return Err("the checkpoint is damaged (CRC mismatch)".into());
        }
        postcard::from_bytes(payload).map_err(|e| format!("the checkpoint is damaged: {e}"))
    }

    /// Writes the checkpoint to `path` atomically: to a temporary file beside it, synced, then
    /// renamed over `path`.
    pub fn write(&self, path: &Path) -> Result<(), String> {
        let bytes = self.to_bytes()?;
        let partial = path.with_extension("partial");
        let fail = |e: std::io::Error| format!("cannot write the checkpoint {}: {e}", path.display());
        let mut file = std::fs::File::create(&partial).map_err(fail)?;
        file.write_all(&bytes)
            .and_then(|()| file.sync_all())
            .map_err(fail)?;
        std::fs::rename(&partial, path).map_err(fail)?;
        // The rename itself survives a power loss once the folder is synced.
        if let Some(folder) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
            std::fs::File::open(folder)
                .and_then(|f| f.sync_all())
                .map_err(fail)?;
        }
        Ok(())
    }

    /// Reads a checkpoint file.
    pub fn read(path: &Path) -> Result<Checkpoint, String> {
        let bytes =
            std::fs::read(path).map_err(|e| format!("cannot read the checkpoint {}: {e}", path.display()))?;
        Checkpoint::from_bytes(&bytes).map_err(|e| format!("{}: {e}", path.display()))
    }
}
