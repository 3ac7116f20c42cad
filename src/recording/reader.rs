//! Reading a recording's messages back: the scalars, the particle frames (whole, one field, or
//! one frame at a time), the frame times and the stored scene, from a finished file or, up to
//! its last complete record, from the file a killed run left. `scan`, the stream of a file's
//! records, also serves the writer's resume and the summary.

use std::{
    fs::File,
    io::{BufReader, Read},
    path::Path,
};

use foxglove::{Decode, messages::PointCloud};
use mcap::{
    McapError,
    records::Record,
    sans_io::{LinearReadEvent, LinearReader, LinearReaderOptions},
};

use super::{
    BoxedError, PARTICLES_TOPIC, Point, PointFields, RecordingError, SCALARS_TOPIC, SCENE_METADATA, Scalars,
    point_fields, seconds,
};

/// Longest record a reader accepts even in a shorter file: inside a compressed chunk, a frame's
/// message may be longer than the whole file (4M particles of 9 fields are 144 MB).
const RECORD_LENGTH_LIMIT: u64 = 1 << 30;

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
pub(super) fn scan(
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
