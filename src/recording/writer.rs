//! Writing a recording: [`Recorder`] creates the MCAP file with the resolved scene and the
//! channels, writes a run's particle frames and scalars into zstd chunks, closes the open chunk
//! when due so that a killed run leaves a readable file, and continues the file of a resumed run.

use std::{
    borrow::Cow,
    collections::{BTreeMap, HashMap},
    fs::File,
    io::{BufWriter, Write},
    path::{Path, PathBuf},
    time::{Duration, Instant, SystemTime, UNIX_EPOCH},
};

use foxglove::{
    Encode,
    bytes::{Bytes, BytesMut},
    messages::{PointCloud, Pose, Quaternion, Timestamp, Vector3},
};
use glam::DVec2;
use mcap::{
    Attachment, Compression, McapResult, WriteOptions, Writer,
    records::{MessageHeader, Metadata, Record},
};
use serde::{Deserialize, Serialize};

use super::reader::scan;
use super::{
    BASE_FIELDS, PARTICLES_TOPIC, POINT_FIELDS, POINT_FIELDS_KEY, PointFields, RecordingError, SCALARS_TOPIC,
    SCENE_METADATA, Scalars, nanoseconds, point_fields,
};
use crate::particles::{Kind, Regime};

const SCALARS_SCHEMA: &str = "talus.Scalars";
/// Target uncompressed size of a chunk: about what a killed run loses at most.
const CHUNK_SIZE: u64 = 1 << 20;
/// Wall time after which [`Recorder::flush_when_due`] closes the open chunk.
const FLUSH_EVERY: Duration = Duration::from_secs(10);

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
