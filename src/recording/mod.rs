//! Recording of a run to an MCAP file, to replay it in Foxglove and to post-process it.
//!
//! A recording holds the resolved scene (metadata "scene" and attachment "scene.ron"), so that
//! the run can be reproduced from its own file, the particles of every output frame on
//! "/particles" as `foxglove.PointCloud`, and the scalar time series on "/scalars" as JSON.
//! The point fields of the frames are fixed when the recording is created ([`PointFields`]):
//! every scene writes x, y, z, speed, pressure and kind, and a mu(I) scene also its friction
//! factor, inertial number and regime. The "/particles" channel lists them in its metadata
//! ("point_fields"), so that [`inspect`] shows them without decoding a frame.
//! Messages go into zstd-compressed chunks of about 1 MiB: a run killed mid-way leaves a file
//! that [`inspect`], [`read_scalars`] and [`read_frames`] read up to its last complete chunk.
//! A simulation's recording also closes its chunk after the first frame and then at the first
//! frame after every 10 s of wall time ([`Recorder::flush_when_due`]), so that a slow run
//! killed at any time after its first frame leaves that frame, and all but the last 10 s of
//! the others, readable.
//!
//! This module holds what the writer and the readers share: the topics, the layout of a point
//! ([`PointFields`]), the [`Scalars`] and [`RecordingError`]. `writer.rs` writes a recording
//! ([`Recorder`]), `reader.rs` reads its messages back and `summary.rs` summarizes it for
//! `talus inspect` ([`inspect`]).

mod reader;
mod summary;
mod writer;

pub use reader::{
    PointFrame, frame_times, read_field, read_frames, read_scalars, read_scene_ron, visit_point_frames,
};
pub use summary::{ChannelSummary, Summary, inspect};
pub use writer::{Frame, GranularColumns, Recorder, WrittenMessages};

use std::{
    error::Error,
    fmt, io,
    path::{Path, PathBuf},
};

use foxglove::messages::{PackedElementField, packed_element_field::NumericType};
use mcap::McapError;
use serde::{Deserialize, Serialize};

const PARTICLES_TOPIC: &str = "/particles";
const SCALARS_TOPIC: &str = "/scalars";
const SCENE_METADATA: &str = "scene";
/// Key of the "/particles" channel's metadata that lists the point fields, comma-separated.
const POINT_FIELDS_KEY: &str = "point_fields";
/// The `f32` fields of a point, in their order in the point data: those of every scene, then
/// those of a mu(I) scene.
const POINT_FIELDS: [&str; 9] = [
    "x",
    "y",
    "z",
    "speed",
    "pressure",
    "kind",
    "mu",
    "inertial_number",
    "regime",
];
/// Number of the fields that every scene writes.
const BASE_FIELDS: usize = 6;

/// Which fields the points of a recording's particle frames carry, all `f32`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PointFields {
    /// x, y, z (= 0) in m, speed (m/s), pressure (Pa) and kind (0 material, 1 wall).
    Base,
    /// The base fields, then the mu(I) rheology's friction factor `mu` = |tau| / p, inertial
    /// number `inertial_number` (+infinity where p <= 0 and the particle shears) and `regime`
    /// (0 quasi-static, 1 dense, 2 gaseous). Wall particles carry 0, 0, 0.
    Granular,
}

impl PointFields {
    /// The field names, in their order in a point.
    pub fn names(self) -> &'static [&'static str] {
        match self {
            PointFields::Base => &POINT_FIELDS[..BASE_FIELDS],
            PointFields::Granular => &POINT_FIELDS,
        }
    }

    /// Bytes per point.
    fn stride(self) -> usize {
        4 * self.names().len()
    }
}

/// A particle as written in a frame, the base fields only: x, y, z (= 0), speed, pressure and
/// kind (0, 1 or 2).
pub type Point = [f32; BASE_FIELDS];

/// Scalar time series written once per output frame.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scalars {
    /// Simulated time, s.
    pub time: f64,
    /// Index of the time step.
    pub step: u64,
    /// Time step, s.
    pub dt: f64,
    /// J per metre of depth.
    pub kinetic_energy: f64,
    /// m/s.
    pub max_speed: f64,
    /// Max (n/n0 - 1) over material particles, n the number density of the equation of
    /// state (n*, or the continuity density): the largest compression.
    pub max_density_error: f64,
    /// Number of particles of each kind.
    pub material_particles: u64,
    pub wall_particles: u64,
    pub ghost_particles: u64,
    /// CG iterations of the last step's implicit viscous solve; absent with the explicit one.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_iterations: Option<u32>,
    /// Final relative residual of that solve.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_residual: Option<f64>,
    /// Material particles removed so far for leaving the domain (`domain.leave: Remove`);
    /// written from the first one on, absent while it is 0, so that a run in which nothing
    /// leaves records what it recorded before the count existed.
    #[serde(default, skip_serializing_if = "is_zero")]
    pub lost_particles: u64,
}

fn is_zero(n: &u64) -> bool {
    *n == 0
}

/// The point fields of a particle frame: `fields` as consecutive `f32`.
fn point_fields(fields: PointFields) -> Vec<PackedElementField> {
    fields
        .names()
        .iter()
        .zip(0..)
        .map(|(name, index)| PackedElementField {
            name: (*name).into(),
            offset: 4 * index,
            r#type: NumericType::Float32.into(),
        })
        .collect()
}

/// Simulated time in MCAP nanoseconds (a negative time becomes 0).
fn nanoseconds(seconds: f64) -> u64 {
    (seconds * 1e9).round() as u64
}

/// MCAP nanoseconds in seconds.
fn seconds(nanoseconds: u64) -> f64 {
    nanoseconds as f64 / 1e9
}

/// The error of encoding or decoding a message, before the path is added to it.
type BoxedError = Box<dyn Error + Send + Sync>;

/// An error while writing or reading a recording, with the path of the file.
#[derive(Debug)]
pub enum RecordingError {
    /// The file could not be created, written or read.
    Io { path: PathBuf, source: io::Error },
    /// The MCAP writer or reader failed, or the file is damaged.
    Mcap { path: PathBuf, source: McapError },
    /// A message could not be encoded.
    Encode { path: PathBuf, source: BoxedError },
    /// A message read back is not what talus writes.
    Decode { path: PathBuf, source: BoxedError },
    /// A recording to resume holds fewer messages than its checkpoint saw written.
    Incomplete {
        path: PathBuf,
        written: WrittenMessages,
        found: WrittenMessages,
    },
}

impl RecordingError {
    fn io(path: &Path) -> impl FnOnce(io::Error) -> Self {
        move |source| Self::Io {
            path: path.to_owned(),
            source,
        }
    }

    fn mcap(path: &Path) -> impl FnOnce(McapError) -> Self {
        move |source| Self::Mcap {
            path: path.to_owned(),
            source,
        }
    }

    fn encode<E: Error + Send + Sync + 'static>(path: &Path) -> impl FnOnce(E) -> Self {
        move |source| Self::Encode {
            path: path.to_owned(),
            source: Box::new(source),
        }
    }

    fn decode(path: &Path) -> impl FnOnce(BoxedError) -> Self {
        move |source| Self::Decode {
            path: path.to_owned(),
            source,
        }
    }
}

impl fmt::Display for RecordingError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Io { path, source } => write!(f, "recording {}: {source}", path.display()),
            Self::Mcap { path, source } => {
                write!(f, "recording {}: MCAP: {source}", path.display())
            }
            Self::Encode { path, source } => {
                write!(
                    f,
                    "recording {}: cannot encode a message: {source}",
                    path.display()
                )
            }
            Self::Decode { path, source } => {
                write!(f, "recording {}: unexpected message: {source}", path.display())
            }
            Self::Incomplete { path, written, found } => write!(
                f,
                "recording {}: holds {} frames and {} scalar messages, but its checkpoint saw {} and {} written",
                path.display(),
                found.particles,
                found.scalars,
                written.particles,
                written.scalars
            ),
        }
    }
}

impl Error for RecordingError {
    fn source(&self) -> Option<&(dyn Error + 'static)> {
        match self {
            Self::Io { source, .. } => Some(source),
            Self::Mcap { source, .. } => Some(source),
            Self::Encode { source, .. } | Self::Decode { source, .. } => Some(source.as_ref()),
            Self::Incomplete { .. } => None,
        }
    }
}
