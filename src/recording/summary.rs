//! The summary of a recording for `talus inspect` ([`inspect`]): its channels and their message
//! counts, the time span, the scene and the talus build that wrote it, and whether the file was
//! finished. It comes from the summary section of a finished file, or from the records of a
//! file a killed run left.

use std::{
    collections::{BTreeMap, HashMap},
    fmt,
    fs::File,
    io::{Read, Seek, SeekFrom},
    path::Path,
};

use mcap::{
    McapError, McapResult,
    records::{Metadata, MetadataIndex, Record, op},
    sans_io::{SummaryReadEvent, SummaryReader, SummaryReaderOptions},
};

use super::reader::scan;
use super::{POINT_FIELDS_KEY, RecordingError, SCENE_METADATA, seconds};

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
