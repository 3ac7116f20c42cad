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

use std::{
    borrow::Cow,
    collections::{BTreeMap, HashMap},
    error::Error,
    fmt,
    fs::File,
    io::{self, BufReader, BufWriter, Read, Seek, SeekFrom, Write},
    path::{Path, PathBuf},
    time::{Duration, Instant, SystemTime, UNIX_EPOCH},
};

use foxglove::{
    Decode, Encode,
    bytes::{Bytes, BytesMut},
    messages::{
        PackedElementField, PointCloud, Pose, Quaternion, Timestamp, Vector3,
        packed_element_field::NumericType,
    },
};
use glam::DVec2;
use mcap::{
    Attachment, Compression, McapError, McapResult, WriteOptions, Writer,
    records::{MessageHeader, Metadata, MetadataIndex, Record, op},
    sans_io::{
        LinearReadEvent, LinearReader, LinearReaderOptions, SummaryReadEvent, SummaryReader,
        SummaryReaderOptions,
    },
};
use serde::{Deserialize, Serialize};

use crate::particles::{Kind, Regime};

const PARTICLES_TOPIC: &str = "/particles";
const SCALARS_TOPIC: &str = "/scalars";
const SCALARS_SCHEMA: &str = "talus.Scalars";
const SCENE_METADATA: &str = "scene";
/// Target uncompressed size of a chunk: about what a killed run loses at most.
const CHUNK_SIZE: u64 = 1 << 20;
/// Wall time after which [`Recorder::flush_when_due`] closes the open chunk.
const FLUSH_EVERY: Duration = Duration::from_secs(10);
/// Longest record a reader accepts even in a shorter file: inside a compressed chunk, a frame's
/// message may be longer than the whole file (4M particles of 9 fields are 144 MB).
const RECORD_LENGTH_LIMIT: u64 = 1 << 30;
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

/// One output frame of the particles (borrowed columns, all of equal length).
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Simulated time, s.
    pub time: f64,
    /// m.
    pub positions: &'a [DVec2],
    /// m/s.
    pub velocities: &'a [DVec2],
    /// Pa.
    pub pressures: &'a [f64],
    pub kinds: &'a [Kind],
    /// The mu(I) columns, for a recorder of [`PointFields::Granular`]; `None` otherwise.
    pub granular: Option<GranularColumns<'a>>,
}

/// The columns of the mu(I) rheology in a [`Frame`] (of the frame's length).
#[derive(Clone, Copy, Debug)]
pub struct GranularColumns<'a> {
    /// mu = |tau| / p.
    pub friction_factors: &'a [f64],
    /// I, +infinity where p <= 0 and the particle shears.
    pub inertial_numbers: &'a [f64],
    pub regimes: &'a [Regime],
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

/// Writes a recording. Finishes the file when dropped, if [`Recorder::finish`] was not called.
pub struct Recorder {
    path: PathBuf,
    /// `None` once finished.
    writer: Option<Writer<BufWriter<File>>>,
    fields: PointFields,
    particles_channel: u16,
    scalars_channel: u16,
    particles_sequence: u32,
    scalars_sequence: u32,
    /// The message of every frame; only its timestamp and data change.
    cloud: PointCloud,
    /// Buffer of the point data, lent to `cloud.data` while a frame is encoded.
    points: BytesMut,
    /// Encoded message, reused for every message.
    message: Vec<u8>,
    /// When the open chunk was last closed by [`Recorder::flush`]; `None` before the first
    /// flush after the header.
    flushed: Option<Instant>,
    /// Wall time after which [`Recorder::flush_when_due`] flushes again.
    flush_every: Duration,
}

impl Recorder {
    /// Creates the file and writes the header, the resolved scene (as MCAP metadata named "scene"
    /// with keys "name", "ron" and "talus_version", and as an attachment "scene.ron") and the
    /// channel definitions, flushed to disk so that even a run killed before its first full chunk
    /// leaves a readable file. Every frame will carry `fields` (a simulation says which it has:
    /// `Simulation::point_fields`).
    pub fn create(
        path: &Path,
        scene_name: &str,
        resolved_scene_ron: &str,
        fields: PointFields,
    ) -> Result<Recorder, RecordingError> {
        let file = File::create(path).map_err(RecordingError::io(path))?;
        let (writer, particles_channel, scalars_channel) =
            start(BufWriter::new(file), scene_name, resolved_scene_ron, fields)
                .map_err(RecordingError::mcap(path))?;
        Ok(Recorder {
            path: path.to_owned(),
            writer: Some(writer),
            fields,
            particles_channel,
            scalars_channel,
            particles_sequence: 0,
            scalars_sequence: 0,
            cloud: PointCloud {
                timestamp: None,
                frame_id: "world".into(),
                pose: Some(Pose {
                    position: Some(Vector3 {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                    }),
                    orientation: Some(Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 1.0,
                    }),
                }),
                point_stride: fields.stride() as u32,
                fields: point_fields(fields),
                data: Bytes::new(),
            },
            points: BytesMut::new(),
            message: Vec::new(),
            flushed: None,
            flush_every: FLUSH_EVERY,
        })
    }

    /// Continues the recording `path` of a resumed run: a new file starts like
    /// [`Recorder::create`], takes the first `written.particles` frames and `written.scalars`
    /// scalar messages of the old one (those a checkpoint had seen written), and then replaces
    /// it, so that it holds the frames of the interrupted run up to the checkpoint and, after
    /// them, those of the resumed run. Until the replacement the old file is left untouched.
    pub fn resume(
        path: &Path,
        scene_name: &str,
        resolved_scene_ron: &str,
        fields: PointFields,
        written: WrittenMessages,
    ) -> Result<Recorder, RecordingError> {
        let partial = path.with_extension("mcap.resuming");
        let recorder = Recorder::create(&partial, scene_name, resolved_scene_ron, fields)
            .and_then(|recorder| recorder.continue_from(path, written));
        if recorder.is_err() {
            let _ = std::fs::remove_file(&partial);
        }
        recorder
    }

    /// [`Recorder::resume`] once the new file is created: copies the old file's messages and
    /// replaces it.
    fn continue_from(mut self, path: &Path, written: WrittenMessages) -> Result<Recorder, RecordingError> {
        let recorder = &mut self;
        let mut channels = HashMap::new();
        let mut copied = WrittenMessages::default();
        scan(path, |record| {
            match record {
                Record::Channel(channel) if channel.topic == PARTICLES_TOPIC => {
                    channels.insert(channel.id, PARTICLES_TOPIC);
                }
                Record::Channel(channel) if channel.topic == SCALARS_TOPIC => {
                    channels.insert(channel.id, SCALARS_TOPIC);
                }
                Record::Message { header, data } => {
                    let (count, limit, channel) = match channels.get(&header.channel_id) {
                        Some(&PARTICLES_TOPIC) => (
                            &mut copied.particles,
                            written.particles,
                            recorder.particles_channel,
                        ),
                        Some(_) => (&mut copied.scalars, written.scalars, recorder.scalars_channel),
                        None => return Ok(()),
                    };
                    if *count < limit {
                        *count += 1;
                        recorder.message.clear();
                        recorder.message.extend_from_slice(&data);
                        recorder.write_message(channel, header.sequence, header.log_time)?;
                    }
                }
                _ => {}
            }
            Ok(())
        })?;
        if copied != written {
            return Err(RecordingError::Incomplete {
                path: path.to_owned(),
                written,
                found: copied,
            });
        }
        (recorder.particles_sequence, recorder.scalars_sequence) = (written.particles, written.scalars);
        recorder.flush()?;
        std::fs::rename(&recorder.path, path).map_err(RecordingError::io(path))?;
        recorder.path = path.to_owned();
        Ok(self)
    }

    /// The point fields this recorder writes.
    pub fn fields(&self) -> PointFields {
        self.fields
    }

    /// How many messages each channel has received.
    pub fn written(&self) -> WrittenMessages {
        WrittenMessages {
            particles: self.particles_sequence,
            scalars: self.scalars_sequence,
        }
    }

    /// Closes the open chunk and hands everything written so far to the operating system, so
    /// that it survives the process being killed.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        let writer = self.writer.as_mut().expect("the recording is already finished");
        writer.flush().map_err(RecordingError::mcap(&self.path))?;
        self.flushed = Some(Instant::now());
        Ok(())
    }

    /// [`Recorder::flush`] if nothing was flushed since the header, or if `flush_every` (10 s
    /// unless [`Recorder::set_flush_every`] says otherwise) of wall time has passed since the
    /// last flush. Called after each frame's messages (one clock reading a frame, no system
    /// call unless it flushes): a process killed at any time after the first frame leaves it
    /// readable, and loses at most the frames of the last `flush_every` or 1 MiB.
    pub fn flush_when_due(&mut self) -> Result<(), RecordingError> {
        match self.flushed {
            Some(at) if at.elapsed() < self.flush_every => Ok(()),
            _ => self.flush(),
        }
    }

    /// Sets the wall time after which [`Recorder::flush_when_due`] flushes again (10 s).
    pub fn set_flush_every(&mut self, every: Duration) {
        self.flush_every = every;
    }

    /// Writes one particle frame on "/particles" as a `foxglove.PointCloud` in frame "world":
    /// per point the recorder's [`PointFields`], all `f32`. Ghost particles are left out: they
    /// only fill the kernel support behind walls.
    ///
    /// # Panics
    ///
    /// If the columns of `frame` differ in length, if `frame` has the mu(I) columns and the
    /// recorder does not write them or the other way round, or after [`Recorder::finish`].
    pub fn write_frame(&mut self, frame: &Frame) -> Result<(), RecordingError> {
        let count = frame.positions.len();
        assert!(
            frame.velocities.len() == count && frame.pressures.len() == count && frame.kinds.len() == count,
            "the columns of a frame differ in length"
        );
        assert_eq!(
            frame.granular.is_some(),
            self.fields == PointFields::Granular,
            "a frame has the mu(I) columns exactly when its recorder writes them"
        );
        if let Some(granular) = &frame.granular {
            assert!(
                granular.friction_factors.len() == count
                    && granular.inertial_numbers.len() == count
                    && granular.regimes.len() == count,
                "the columns of a frame differ in length"
            );
        }
        // Reclaims the buffer of the previous frame, whose `Bytes` is gone: no allocation unless
        // the frame outgrows it.
        let width = self.fields.names().len();
        self.points.reserve(count * self.fields.stride());
        for i in 0..count {
            let kind = frame.kinds[i];
            if kind == Kind::Ghost {
                continue;
            }
            let mut point = [0.0_f32; POINT_FIELDS.len()];
            point[..BASE_FIELDS].copy_from_slice(&[
                frame.positions[i].x as f32,
                frame.positions[i].y as f32,
                0.0,
                frame.velocities[i].length() as f32,
                frame.pressures[i] as f32,
                f32::from(kind as u8),
            ]);
            if let Some(granular) = &frame.granular {
                // An infinite I stays infinite: IEEE f32, read as inf by numpy.
                point[BASE_FIELDS..].copy_from_slice(&[
                    granular.friction_factors[i] as f32,
                    granular.inertial_numbers[i] as f32,
                    f32::from(granular.regimes[i] as u8),
                ]);
            }
            for value in &point[..width] {
                self.points.extend_from_slice(&value.to_le_bytes());
            }
        }

        let time = nanoseconds(frame.time);
        self.cloud.timestamp = Some(Timestamp::new(
            (time / 1_000_000_000) as u32,
            (time % 1_000_000_000) as u32,
        ));
        // `split` hands the point data to a `Bytes` that shares the buffer, without a copy or an
        // allocation (after the first frame); dropping it after encoding lets the next frame
        // reclaim the buffer.
        self.cloud.data = self.points.split().freeze();
        self.message.clear();
        let encoded = self.cloud.encode(&mut self.message);
        self.cloud.data = Bytes::new();
        encoded.map_err(RecordingError::encode(&self.path))?;

        let sequence = self.particles_sequence;
        self.particles_sequence = sequence.wrapping_add(1);
        self.write_message(self.particles_channel, sequence, time)
    }

    /// Writes one [`Scalars`] message on "/scalars", JSON encoded (schema "talus.Scalars").
    ///
    /// # Panics
    ///
    /// After [`Recorder::finish`].
    pub fn write_scalars(&mut self, scalars: &Scalars) -> Result<(), RecordingError> {
        self.message.clear();
        serde_json::to_writer(&mut self.message, scalars).map_err(RecordingError::encode(&self.path))?;
        let sequence = self.scalars_sequence;
        self.scalars_sequence = sequence.wrapping_add(1);
        self.write_message(self.scalars_channel, sequence, nanoseconds(scalars.time))
    }

    /// Finishes the file (summary section, footer) and flushes it. Does nothing when called again.
    pub fn finish(&mut self) -> Result<(), RecordingError> {
        let Some(mut writer) = self.writer.take() else {
            return Ok(());
        };
        writer.finish().map_err(RecordingError::mcap(&self.path))?;
        writer
            .into_inner()
            .flush()
            .map_err(RecordingError::io(&self.path))
    }

    /// Writes `self.message` on a channel; log and publish time are the simulated time.
    fn write_message(&mut self, channel_id: u16, sequence: u32, time: u64) -> Result<(), RecordingError> {
        let header = MessageHeader {
            channel_id,
            sequence,
            log_time: time,
            publish_time: time,
        };
        self.writer
            .as_mut()
            .expect("the recording is already finished")
            .write_to_known_channel(&header, &self.message)
            .map_err(RecordingError::mcap(&self.path))
    }
}

/// Messages written on each channel of a recording.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct WrittenMessages {
    /// Particle frames on "/particles".
    pub particles: u32,
    /// Scalar messages on "/scalars".
    pub scalars: u32,
}

impl Drop for Recorder {
    fn drop(&mut self) {
        let _ = self.finish();
    }
}

/// Starts an MCAP file: returns its writer and the ids of the particles and scalars channels.
fn start(
    out: BufWriter<File>,
    scene_name: &str,
    resolved_scene_ron: &str,
    fields: PointFields,
) -> McapResult<(Writer<BufWriter<File>>, u16, u16)> {
    let mut writer = WriteOptions::new()
        .library(concat!("talus ", env!("CARGO_PKG_VERSION")))
        .compression(Some(Compression::Zstd))
        .chunk_size(Some(CHUNK_SIZE))
        // The simulation keeps every core busy, and a chunk is too small for threads to help.
        .compression_threads(0)
        .create(out)?;
    writer.write_metadata(&Metadata {
        name: SCENE_METADATA.into(),
        metadata: BTreeMap::from([
            ("name".into(), scene_name.into()),
            ("ron".into(), resolved_scene_ron.into()),
            ("talus_version".into(), env!("CARGO_PKG_VERSION").into()),
            ("git_commit".into(), env!("TALUS_GIT_COMMIT").into()),
        ]),
    })?;
    let now = SystemTime::now().duration_since(UNIX_EPOCH);
    writer.attach(&Attachment {
        log_time: 0,
        create_time: now.map_or(0, |since_epoch| since_epoch.as_nanos() as u64),
        name: "scene.ron".into(),
        media_type: "text/plain".into(),
        data: Cow::Borrowed(resolved_scene_ron.as_bytes()),
    })?;

    let schema = PointCloud::get_schema().expect("foxglove.PointCloud has a schema");
    let schema_id = writer.add_schema(&schema.name, &schema.encoding, &schema.data)?;
    let particles_channel = writer.add_channel(
        schema_id,
        PARTICLES_TOPIC,
        &PointCloud::get_message_encoding(),
        &BTreeMap::from([(POINT_FIELDS_KEY.into(), fields.names().join(","))]),
    )?;
    let schema_id = writer.add_schema(SCALARS_SCHEMA, "jsonschema", &scalars_json_schema())?;
    let scalars_channel = writer.add_channel(schema_id, SCALARS_TOPIC, "json", &BTreeMap::new())?;
    // Closes the chunk that holds the channel definitions and writes everything out.
    writer.flush()?;
    Ok((writer, particles_channel, scalars_channel))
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

/// The JSON schema of [`Scalars`].
fn scalars_json_schema() -> Vec<u8> {
    let number = |description: &str| serde_json::json!({"type": "number", "description": description});
    let integer = |description: &str| serde_json::json!({"type": "integer", "description": description});
    let schema = serde_json::json!({
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "title": SCALARS_SCHEMA,
        "description": "Scalar time series of a talus run, one message per output frame",
        "type": "object",
        "properties": {
            "time": number("simulated time, s"),
            "step": integer("time step index"),
            "dt": number("time step, s"),
            "kinetic_energy": number("kinetic energy, J per metre of depth"),
            "max_speed": number("largest particle speed, m/s"),
            "max_density_error": number("max (n/n0 - 1) over material particles, n the number density of the equation of state: the compression"),
            "material_particles": integer("number of material particles"),
            "wall_particles": integer("number of wall particles"),
            "ghost_particles": integer("number of ghost particles"),
            "lost_particles": integer("material particles removed so far for leaving the domain; absent while 0"),
        },
        "required": [
            "time", "step", "dt", "kinetic_energy", "max_speed", "max_density_error",
            "material_particles", "wall_particles", "ghost_particles",
        ],
    });
    serde_json::to_vec(&schema).expect("a JSON value serializes")
}

/// Simulated time in MCAP nanoseconds (a negative time becomes 0).
fn nanoseconds(seconds: f64) -> u64 {
    (seconds * 1e9).round() as u64
}

/// MCAP nanoseconds in seconds.
fn seconds(nanoseconds: u64) -> f64 {
    nanoseconds as f64 / 1e9
}

/// What a recording holds, for `talus inspect`.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// In the order of their ids.
    pub channels: Vec<ChannelSummary>,
    /// Log time of the first message, s (0 without messages).
    pub start_time: f64,
    /// Log time of the last message, s (0 without messages).
    pub end_time: f64,
    /// The "name" of the "scene" metadata.
    pub scene_name: Option<String>,
    /// The talus version and git commit that wrote the file, from the "scene" metadata.
    pub written_by: Option<String>,
    /// Names of the metadata records, in file order.
    pub metadata_names: Vec<String>,
    /// Names of the attachments, in file order.
    pub attachment_names: Vec<String>,
    /// Whether the file was finished, with summary and footer. An unfinished file (a killed
    /// run) is summarized from its records up to the last complete one.
    pub complete: bool,
}

/// One channel of a recording.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelSummary {
    pub topic: String,
    /// Schema name, empty for a channel without schema.
    pub schema: String,
    pub message_encoding: String,
    /// Number of messages (complete ones, in an unfinished file).
    pub messages: u64,
    /// The point fields of a particle channel, from its metadata; empty for other channels.
    pub point_fields: Vec<String>,
}

impl ChannelSummary {
    /// The names listed under "point_fields" in a channel's `metadata`.
    fn point_fields(metadata: &BTreeMap<String, String>) -> Vec<String> {
        metadata
            .get(POINT_FIELDS_KEY)
            .map(|names| names.split(',').map(str::to_owned).collect())
            .unwrap_or_default()
    }
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let or_none = |names: &[String]| match names {
            [] => "(none)".to_owned(),
            names => names.join(", "),
        };
        writeln!(
            f,
            "scene:       {}",
            self.scene_name.as_deref().unwrap_or("(unknown)")
        )?;
        writeln!(
            f,
            "written by:  {}",
            self.written_by.as_deref().unwrap_or("(unknown)")
        )?;
        if self.complete {
            writeln!(f, "file:        complete")?;
        } else {
            writeln!(
                f,
                "file:        not finished (no summary or footer), read up to its last complete record"
            )?;
        }
        writeln!(f, "time span:   {} s to {} s", self.start_time, self.end_time)?;
        writeln!(f, "channels:")?;
        for channel in &self.channels {
            writeln!(
                f,
                "  {:<12} {:>8} messages  {} ({})",
                channel.topic, channel.messages, channel.schema, channel.message_encoding
            )?;
            if !channel.point_fields.is_empty() {
                writeln!(
                    f,
                    "  {:<12} point fields: {}",
                    "",
                    channel.point_fields.join(", ")
                )?;
            }
        }
        writeln!(f, "metadata:    {}", or_none(&self.metadata_names))?;
        write!(f, "attachments: {}", or_none(&self.attachment_names))
    }
}

/// Reads the summary of a recording: from its summary section when the file was finished,
/// otherwise by streaming its records up to the last complete one.
pub fn inspect(path: &Path) -> Result<Summary, RecordingError> {
    // Any failure to read a summary section means that the file was not finished; the
    // streaming read then reports real damage.
    if let Some((summary, file)) = read_summary_section(path)
        && let Some(summary) = summary_from_section(path, summary, file)?
    {
        return Ok(summary);
    }
    summary_from_records(path)
}

/// Reads back every [`Scalars`] message in the recording, in order; an unfinished file is read
/// up to its last complete record.
pub fn read_scalars(path: &Path) -> Result<Vec<Scalars>, RecordingError> {
    let mut scalars = Vec::new();
    read_messages(path, SCALARS_TOPIC, |_, data| {
        scalars.push(serde_json::from_slice(data)?);
        Ok(())
    })?;
    Ok(scalars)
}

/// Reads back the particle frames as (time, points of x, y, z, speed, pressure, kind), in order,
/// whichever [`PointFields`] they carry; an unfinished file is read up to its last complete
/// record.
pub fn read_frames(path: &Path) -> Result<Vec<(f64, Vec<Point>)>, RecordingError> {
    let mut frames = Vec::new();
    read_messages(path, PARTICLES_TOPIC, |time, data| {
        let (cloud, _) = decode_cloud(data)?;
        let points = cloud
            .data
            .chunks_exact(cloud.point_stride as usize)
            .map(|point| std::array::from_fn(|field| point_value(point, 4 * field)));
        frames.push((seconds(time), points.collect()));
        Ok(())
    })?;
    Ok(frames)
}

/// Reads back one point field (a name of [`PointFields::names`], e.g. "regime") of every
/// particle frame as (time, value of each point), in order; an unfinished file is read up to
/// its last complete record. A frame without the field is an error.
pub fn read_field(path: &Path, name: &str) -> Result<Vec<(f64, Vec<f32>)>, RecordingError> {
    let mut frames = Vec::new();
    read_messages(path, PARTICLES_TOPIC, |time, data| {
        let (cloud, _) = decode_cloud(data)?;
        let Some(field) = cloud.fields.iter().find(|field| field.name == name) else {
            let names: Vec<_> = cloud.fields.iter().map(|field| field.name.as_str()).collect();
            return Err(format!("no point field `{name}`; the frames have {}", names.join(", ")).into());
        };
        let offset = field.offset as usize;
        let values = cloud
            .data
            .chunks_exact(cloud.point_stride as usize)
            .map(|point| point_value(point, offset));
        frames.push((seconds(time), values.collect()));
        Ok(())
    })?;
    Ok(frames)
}

/// One particle frame with every point field it carries, as read back by
/// [`visit_point_frames`].
#[derive(Clone, Debug, PartialEq)]
pub struct PointFrame {
    /// Simulated time, s.
    pub time: f64,
    /// The fields of each point, in the order of [`PointFields::names`].
    pub fields: PointFields,
    /// The points one after the other, each its fields in order (`f32`, as recorded).
    pub values: Vec<f32>,
}

impl PointFrame {
    /// Number of points.
    pub fn len(&self) -> usize {
        self.values.len() / self.fields.names().len()
    }

    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The points, each a slice of its field values.
    pub fn points(&self) -> impl ExactSizeIterator<Item = &[f32]> {
        self.values.chunks_exact(self.fields.names().len())
    }

    /// The values of the field `name` over the points; `None` if the frame lacks that field.
    pub fn column(&self, name: &str) -> Option<impl ExactSizeIterator<Item = f32> + '_> {
        let index = self.fields.names().iter().position(|field| *field == name)?;
        Some(self.points().map(move |point| point[index]))
    }
}

/// Hands every particle frame, with all its point fields, to `visit`, in order, one at a time
/// (a long recording need not fit in memory); an unfinished file is read up to its last
/// complete record. The first error of `visit` stops the reading and is returned inside `Ok`.
pub fn visit_point_frames<E>(
    path: &Path,
    mut visit: impl FnMut(PointFrame) -> Result<(), E>,
) -> Result<Result<(), E>, RecordingError> {
    let mut stopped = None;
    let read = read_messages(path, PARTICLES_TOPIC, |time, data| {
        let (cloud, fields) = decode_cloud(data)?;
        let values = cloud
            .data
            .chunks_exact(4)
            .map(|value| point_value(value, 0))
            .collect();
        visit(PointFrame {
            time: seconds(time),
            fields,
            values,
        })
        .map_err(|error| {
            stopped = Some(error);
            BoxedError::from("stopped by the reader")
        })
    });
    match (stopped, read) {
        (Some(error), _) => Ok(Err(error)),
        (None, read) => read.map(Ok),
    }
}

/// The times of the particle frames (s), in order, without decoding them.
pub fn frame_times(path: &Path) -> Result<Vec<f64>, RecordingError> {
    let mut times = Vec::new();
    read_messages(path, PARTICLES_TOPIC, |time, _| {
        times.push(seconds(time));
        Ok(())
    })?;
    Ok(times)
}

/// The resolved scene (RON) stored in the recording's "scene" metadata; `None` if it has none.
pub fn read_scene_ron(path: &Path) -> Result<Option<String>, RecordingError> {
    let mut ron = None;
    scan(path, |record| {
        if let Record::Metadata(mut metadata) = record
            && metadata.name == SCENE_METADATA
        {
            ron = metadata.metadata.remove("ron");
        }
        Ok(())
    })?;
    Ok(ron)
}

/// Decodes a particle frame, checked to be what talus writes: whole points of the consecutive
/// `f32` fields of one of the [`PointFields`], which it returns beside the cloud.
fn decode_cloud(data: &[u8]) -> Result<(PointCloud, PointFields), BoxedError> {
    let cloud = PointCloud::decode(data)?;
    let fields: Vec<_> = cloud.fields.iter().map(|field| field.name.as_str()).collect();
    let layout = [PointFields::Base, PointFields::Granular]
        .into_iter()
        .find(|layout| layout.names() == fields);
    match layout {
        Some(layout)
            if cloud.fields == point_fields(layout)
                && cloud.point_stride as usize == layout.stride()
                && cloud.data.len() % layout.stride() == 0 =>
        {
            Ok((cloud, layout))
        }
        _ => Err(format!(
            "a point cloud with the fields {} (stride {}) that talus does not write",
            fields.join(", "),
            cloud.point_stride
        )
        .into()),
    }
}

/// The `f32` at byte `offset` of a point.
fn point_value(point: &[u8], offset: usize) -> f32 {
    f32::from_le_bytes(point[offset..offset + 4].try_into().expect("4 bytes"))
}

/// The error of encoding or decoding a message, before the path is added to it.
type BoxedError = Box<dyn Error + Send + Sync>;

/// Hands (log time, data) of every message on `topic` to `on_message`, in file order.
fn read_messages(
    path: &Path,
    topic: &str,
    mut on_message: impl FnMut(u64, &[u8]) -> Result<(), BoxedError>,
) -> Result<(), RecordingError> {
    let mut channel = None;
    scan(path, |record| {
        match record {
            Record::Channel(record) if record.topic == topic => channel = Some(record.id),
            Record::Message { header, data } if Some(header.channel_id) == channel => {
                on_message(header.log_time, &data)?;
            }
            _ => {}
        }
        Ok(())
    })?;
    Ok(())
}

/// Streams the records of a recording in file order, the records inside chunks included, and
/// hands each to `visit`. Returns whether the file ended properly, with footer and end magic.
///
/// A file that ends early (a killed run) is read up to its last complete record. The writer
/// writes a chunk with a placeholder header and fills it in once the chunk is complete, so an
/// unfinished chunk is refused from its header (`UnexpectedEoc`) before any of its content is
/// read; a file cut anywhere else ends inside a record (`UnexpectedEof`). Both end the stream
/// without error. Chunk CRCs are checked, so damaged data is an error, not wrong values, and no
/// record may be longer than the larger of the file and [`RECORD_LENGTH_LIMIT`] (inside a
/// compressed chunk a record may be longer than the file), so a damaged length does not
/// exhaust memory.
fn scan(
    path: &Path,
    mut visit: impl FnMut(Record<'_>) -> Result<(), BoxedError>,
) -> Result<bool, RecordingError> {
    let file = File::open(path).map_err(RecordingError::io(path))?;
    let length = file.metadata().map_err(RecordingError::io(path))?.len();
    let mut file = BufReader::new(file);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_validate_chunk_crcs(true)
            .with_record_length_limit(usize::try_from(length.max(RECORD_LENGTH_LIMIT)).unwrap_or(usize::MAX)),
    );
    while let Some(event) = reader.next_event() {
        match event {
            Ok(LinearReadEvent::ReadRequest(wanted)) => {
                let read = file
                    .read(reader.insert(wanted))
                    .map_err(RecordingError::io(path))?;
                reader.notify_read(read);
            }
            Ok(LinearReadEvent::Record { opcode, data }) => {
                let record = mcap::parse_record(opcode, data).map_err(RecordingError::mcap(path))?;
                visit(record).map_err(RecordingError::decode(path))?;
            }
            Err(McapError::UnexpectedEof | McapError::UnexpectedEoc) => return Ok(false),
            Err(error) => return Err(RecordingError::mcap(path)(error)),
        }
    }
    Ok(true)
}

/// Reads the summary section of a finished file; `None` for a file that was not finished.
fn read_summary_section(path: &Path) -> Option<(mcap::Summary, File)> {
    let mut file = File::open(path).ok()?;
    let length = file.metadata().ok()?.len();
    let mut reader = SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(length));
    while let Some(event) = reader.next_event() {
        match event.ok()? {
            SummaryReadEvent::ReadRequest(wanted) => {
                let read = file.read(reader.insert(wanted)).ok()?;
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => reader.notify_seeked(file.seek(to).ok()?),
        }
    }
    Some((reader.finish()?, file))
}

/// The [`Summary`] of a finished file from its summary section; `None` if that section lacks
/// the statistics.
fn summary_from_section(
    path: &Path,
    section: mcap::Summary,
    mut file: File,
) -> Result<Option<Summary>, RecordingError> {
    let Some(stats) = &section.stats else {
        return Ok(None);
    };
    let mut channels: Vec<_> = section.channels.values().collect();
    channels.sort_by_key(|channel| channel.id);
    let channels = channels
        .into_iter()
        .map(|channel| ChannelSummary {
            topic: channel.topic.clone(),
            schema: channel
                .schema
                .as_ref()
                .map(|schema| schema.name.clone())
                .unwrap_or_default(),
            message_encoding: channel.message_encoding.clone(),
            messages: stats
                .channel_message_counts
                .get(&channel.id)
                .copied()
                .unwrap_or(0),
            point_fields: ChannelSummary::point_fields(&channel.metadata),
        })
        .collect();
    let scene = match section
        .metadata_indexes
        .iter()
        .find(|index| index.name == SCENE_METADATA)
    {
        Some(index) => {
            let metadata = read_metadata(&mut file, index).map_err(RecordingError::mcap(path))?;
            SceneMetadata::from(metadata.metadata)
        }
        None => SceneMetadata::default(),
    };
    Ok(Some(Summary {
        channels,
        start_time: seconds(stats.message_start_time),
        end_time: seconds(stats.message_end_time),
        scene_name: scene.name,
        written_by: scene.written_by,
        metadata_names: section
            .metadata_indexes
            .iter()
            .map(|index| index.name.clone())
            .collect(),
        attachment_names: section
            .attachment_indexes
            .iter()
            .map(|index| index.name.clone())
            .collect(),
        complete: true,
    }))
}

/// What [`Summary`] shows of the "scene" metadata.
#[derive(Default)]
struct SceneMetadata {
    name: Option<String>,
    written_by: Option<String>,
}

impl From<BTreeMap<String, String>> for SceneMetadata {
    fn from(mut metadata: BTreeMap<String, String>) -> Self {
        let written_by = metadata.remove("talus_version").map(|version| {
            let commit = metadata.remove("git_commit").unwrap_or_else(|| "unknown".into());
            format!("talus {version}, commit {commit}")
        });
        SceneMetadata {
            name: metadata.remove("name"),
            written_by,
        }
    }
}

/// Reads the metadata record that `index` points to.
fn read_metadata(file: &mut File, index: &MetadataIndex) -> McapResult<Metadata> {
    file.seek(SeekFrom::Start(index.offset))?;
    let mut record = Vec::new();
    file.take(index.length).read_to_end(&mut record)?;
    // A record is its opcode, its length (u64) and its body.
    match (record.first(), record.get(9..)) {
        (Some(&op::METADATA), Some(body)) => match mcap::parse_record(op::METADATA, body)? {
            Record::Metadata(metadata) => Ok(metadata),
            _ => Err(McapError::BadIndex),
        },
        _ => Err(McapError::BadIndex),
    }
}

/// The [`Summary`] of a file from its records, for a file that was not finished.
fn summary_from_records(path: &Path) -> Result<Summary, RecordingError> {
    let mut schemas = HashMap::new();
    let mut channels = BTreeMap::new();
    let mut times: Option<(u64, u64)> = None;
    let mut scene = SceneMetadata::default();
    let mut metadata_names = Vec::new();
    let mut attachment_names = Vec::new();
    let complete = scan(path, |record| {
        match record {
            Record::Schema { header, .. } => {
                schemas.insert(header.id, header.name);
            }
            Record::Channel(channel) => {
                channels.entry(channel.id).or_insert_with(|| ChannelSummary {
                    topic: channel.topic,
                    schema: schemas.get(&channel.schema_id).cloned().unwrap_or_default(),
                    message_encoding: channel.message_encoding,
                    messages: 0,
                    point_fields: ChannelSummary::point_fields(&channel.metadata),
                });
            }
            Record::Message { header, .. } => {
                let channel = channels
                    .get_mut(&header.channel_id)
                    .ok_or_else(|| format!("a message on unknown channel {}", header.channel_id))?;
                channel.messages += 1;
                let time = header.log_time;
                times = Some(times.map_or((time, time), |(start, end)| (start.min(time), end.max(time))));
            }
            Record::Metadata(metadata) => {
                if metadata.name == SCENE_METADATA {
                    scene = SceneMetadata::from(metadata.metadata);
                }
                metadata_names.push(metadata.name);
            }
            Record::Attachment { header, .. } => attachment_names.push(header.name),
            _ => {}
        }
        Ok(())
    })?;
    let (start, end) = times.unwrap_or((0, 0));
    Ok(Summary {
        channels: channels.into_values().collect(),
        start_time: seconds(start),
        end_time: seconds(end),
        scene_name: scene.name,
        written_by: scene.written_by,
        metadata_names,
        attachment_names,
        complete,
    })
}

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
