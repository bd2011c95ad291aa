//! Tolerant MCAP reader: messages in log-time order, from the index of a complete file or by a
//! linear scan of a truncated one (every complete chunk is kept; the cut is reported).

use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{self, Record};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader};

use super::BagError;
use super::schema::MESSAGE_ENCODING;
use crate::msgs::{self, RosMessage};

/// A schema record.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SchemaInfo {
    pub id: u16,
    pub name: String,
    pub encoding: String,
    pub data: Vec<u8>,
}

/// A channel record with its schema.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub message_encoding: String,
    pub metadata: BTreeMap<String, String>,
    pub schema: Option<Arc<SchemaInfo>>,
}

impl ChannelInfo {
    /// The schema name (`pkg/msg/Type` in ros2 files), or "" without schema.
    pub fn schema_name(&self) -> &str {
        self.schema.as_ref().map_or("", |s| s.name.as_str())
    }
}

/// One message as stored: raw CDR payload and its channel.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    pub channel: Arc<ChannelInfo>,
    pub sequence: u32,
    pub log_time_ns: u64,
    pub publish_time_ns: u64,
    /// The payload as stored (CDR with its encapsulation header in ros2 files).
    pub data: Vec<u8>,
}

impl BagMessage {
    pub fn topic(&self) -> &str {
        &self.channel.topic
    }

    pub fn schema_name(&self) -> &str {
        self.channel.schema_name()
    }

    /// Decodes the payload as `T`, checking the schema name and the message encoding first.
    /// Errors name the topic and type.
    pub fn decode<T: RosMessage>(&self) -> Result<T, BagError> {
        if self.schema_name() != T::TYPE_NAME {
            return Err(BagError::TypeMismatch {
                topic: self.channel.topic.clone(),
                expected: T::TYPE_NAME.to_string(),
                found: self.schema_name().to_string(),
            });
        }
        if self.channel.message_encoding != MESSAGE_ENCODING {
            return Err(BagError::NotCdr {
                topic: self.channel.topic.clone(),
                found: self.channel.message_encoding.clone(),
            });
        }
        msgs::decode_cdr(&self.data).map_err(|cause| BagError::Cdr {
            topic: self.channel.topic.clone(),
            cause,
        })
    }
}

/// How the messages are read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReadMode {
    /// Through the summary's chunk indexes (complete files).
    Indexed,
    /// By scanning the file from the start (no usable summary: truncated or unindexed files).
    Linear,
}

/// Where and how a file ends early (or is damaged).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Truncation {
    pub file_len: u64,
    /// End of the last complete record: everything before is usable.
    pub complete_up_to: u64,
    /// What was found at `complete_up_to`.
    pub cut: String,
    /// Whether the data section ended (DataEnd record seen) before the cut, i.e. no message
    /// record was lost; only (part of) the summary or footer is missing.
    pub data_section_complete: bool,
    /// Complete chunks that could not be decoded (e.g. CRC mismatch), with their offsets.
    pub damaged_chunks: Vec<String>,
}

impl fmt::Display for Truncation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "file of {} bytes is incomplete: records complete up to byte {} ({} bytes unusable): {}; {}",
            self.file_len,
            self.complete_up_to,
            self.file_len - self.complete_up_to,
            self.cut,
            if self.data_section_complete {
                "the data section is complete (summary/footer missing)"
            } else {
                "the data section ends early (summary and footer missing)"
            }
        )?;
        for damage in &self.damaged_chunks {
            write!(f, "; {damage}")?;
        }
        Ok(())
    }
}

fn op_name(opcode: u8) -> String {
    use mcap::records::op;
    match opcode {
        op::HEADER => "Header",
        op::FOOTER => "Footer",
        op::SCHEMA => "Schema",
        op::CHANNEL => "Channel",
        op::MESSAGE => "Message",
        op::CHUNK => "Chunk",
        op::MESSAGE_INDEX => "MessageIndex",
        op::CHUNK_INDEX => "ChunkIndex",
        op::ATTACHMENT => "Attachment",
        op::ATTACHMENT_INDEX => "AttachmentIndex",
        op::STATISTICS => "Statistics",
        op::METADATA => "Metadata",
        op::METADATA_INDEX => "MetadataIndex",
        op::SUMMARY_OFFSET => "SummaryOffset",
        op::DATA_END => "DataEnd",
        other => return format!("opcode {other:#04x}"),
    }
    .to_string()
}

enum Content {
    Indexed(Box<mcap::Summary>),
    Linear(Vec<BagMessage>),
}

/// An MCAP file loaded into memory.
pub struct BagReader {
    bytes: Vec<u8>,
    name: String,
    profile: String,
    channels: BTreeMap<u16, Arc<ChannelInfo>>,
    metadata: Vec<records::Metadata>,
    content: Content,
    truncation: Option<Truncation>,
}

const HEADER_LEN: usize = 9; // opcode u8 + length u64

impl BagReader {
    /// Reads the whole file. Fails only if it cannot be read or is not MCAP at all; a truncated
    /// or damaged file opens, with [`truncation`](Self::truncation) saying what is missing.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let bytes = std::fs::read(path).map_err(|source| BagError::Io {
            path: PathBuf::from(path),
            source,
        })?;
        Self::from_bytes(bytes, &path.display().to_string())
    }

    /// Like [`open`](Self::open) for bytes in memory; `name` is used in messages.
    pub fn from_bytes(bytes: Vec<u8>, name: &str) -> Result<Self, BagError> {
        if bytes.len() < mcap::MAGIC.len() || &bytes[..mcap::MAGIC.len()] != mcap::MAGIC {
            return Err(BagError::NotMcap {
                source_name: name.to_string(),
                reason: format!(
                    "it does not start with the MCAP magic bytes ({} bytes long)",
                    bytes.len()
                ),
            });
        }
        let mut reader = Self {
            bytes,
            name: name.to_string(),
            profile: String::new(),
            channels: BTreeMap::new(),
            metadata: Vec::new(),
            content: Content::Linear(Vec::new()),
            truncation: None,
        };
        // The index is used only when it covers the file's messages.
        let summary = match mcap::Summary::read(&reader.bytes) {
            Ok(Some(summary)) => {
                let message_count = summary.stats.as_ref().map(|s| s.message_count);
                let indexed = !summary.chunk_indexes.is_empty() || message_count == Some(0);
                // An index that points outside the file or not at chunk records is not used.
                let sound = summary.chunk_indexes.iter().all(|index| {
                    let start = usize::try_from(index.chunk_start_offset).ok();
                    let end = index
                        .chunk_start_offset
                        .checked_add(index.chunk_length)
                        .and_then(|end| usize::try_from(end).ok());
                    matches!((start, end), (Some(start), Some(end))
                        if end <= reader.bytes.len() && reader.bytes.get(start) == Some(&records::op::CHUNK))
                });
                (indexed && sound).then_some(summary)
            }
            _ => None,
        };
        match summary {
            Some(summary) => reader.load_indexed(summary)?,
            None => reader.scan_linear(),
        }
        Ok(reader)
    }

    fn load_indexed(&mut self, summary: mcap::Summary) -> Result<(), BagError> {
        let mut schemas: BTreeMap<u16, Arc<SchemaInfo>> = BTreeMap::new();
        for (id, schema) in &summary.schemas {
            schemas.insert(
                *id,
                Arc::new(SchemaInfo {
                    id: *id,
                    name: schema.name.clone(),
                    encoding: schema.encoding.clone(),
                    data: schema.data.to_vec(),
                }),
            );
        }
        for (id, channel) in &summary.channels {
            let schema = channel
                .schema
                .as_ref()
                .and_then(|s| schemas.get(&s.id).cloned());
            self.channels.insert(
                *id,
                Arc::new(ChannelInfo {
                    id: *id,
                    topic: channel.topic.clone(),
                    message_encoding: channel.message_encoding.clone(),
                    metadata: channel.metadata.clone(),
                    schema,
                }),
            );
        }
        for index in &summary.metadata_indexes {
            let metadata =
                mcap::read::metadata(&self.bytes, index).map_err(|cause| BagError::Mcap {
                    context: format!("{}: reading metadata record `{}`", self.name, index.name),
                    cause,
                })?;
            self.metadata.push(metadata);
        }
        // The Header record is the first record after the magic.
        if let Some(Ok(Record::Header(header))) = mcap::read::LinearReader::new(&self.bytes)
            .ok()
            .and_then(|mut r| r.next())
        {
            self.profile = header.profile;
        }
        self.content = Content::Indexed(Box::new(summary));
        Ok(())
    }

    fn add_schema(
        schemas: &mut BTreeMap<u16, Arc<SchemaInfo>>,
        header: records::SchemaHeader,
        data: &[u8],
    ) {
        schemas.entry(header.id).or_insert_with(|| {
            Arc::new(SchemaInfo {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.to_vec(),
            })
        });
    }

    fn channel_info(
        schemas: &BTreeMap<u16, Arc<SchemaInfo>>,
        channel: records::Channel,
    ) -> Arc<ChannelInfo> {
        Arc::new(ChannelInfo {
            id: channel.id,
            schema: schemas.get(&channel.schema_id).cloned(),
            topic: channel.topic,
            message_encoding: channel.message_encoding,
            metadata: channel.metadata,
        })
    }

    /// Scans records from the start, keeping every complete one, and notes where it stops.
    fn scan_linear(&mut self) {
        let bytes = &self.bytes;
        let file_len = bytes.len() as u64;
        let mut schemas: BTreeMap<u16, Arc<SchemaInfo>> = BTreeMap::new();
        let mut channels: BTreeMap<u16, Arc<ChannelInfo>> = BTreeMap::new();
        let mut messages: Vec<BagMessage> = Vec::new();
        let mut damaged_chunks = Vec::new();
        let mut data_end_seen = false;
        let mut pos = mcap::MAGIC.len();
        let cut: Option<String> = loop {
            let remaining = bytes.len() - pos;
            if remaining == 0 {
                break Some("the file ends after a complete record, before the footer".to_string());
            }
            if remaining < HEADER_LEN {
                break Some(format!(
                    "a record header needs {HEADER_LEN} bytes, only {remaining} remain"
                ));
            }
            let opcode = bytes[pos];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&bytes[pos + 1..pos + HEADER_LEN]);
            let len = u64::from_le_bytes(len_bytes);
            let available = (remaining - HEADER_LEN) as u64;
            if len == u64::MAX && opcode == records::op::CHUNK {
                break Some(format!(
                    "an unfinished Chunk record (placeholder length: the writer stopped before \
                     closing it), {available} bytes"
                ));
            }
            if len > available {
                break Some(format!(
                    "a {} record declares {len} bytes, only {available} remain",
                    op_name(opcode)
                ));
            }
            let body_start = pos + HEADER_LEN;
            let body = &bytes[body_start..body_start + len as usize];
            let record = match mcap::read::parse_record(opcode, body) {
                Ok(record) => record,
                Err(err) => {
                    break Some(format!(
                        "a {} record that does not parse: {err}",
                        op_name(opcode)
                    ));
                }
            };
            let record_end = body_start + len as usize;
            match record {
                Record::Header(header) => self.profile = header.profile,
                Record::Schema { header, data } => Self::add_schema(&mut schemas, header, &data),
                Record::Channel(channel) => {
                    let info = Self::channel_info(&schemas, channel);
                    channels.entry(info.id).or_insert(info);
                }
                Record::Message { header, data } => match channels.get(&header.channel_id) {
                    Some(channel) => messages.push(BagMessage {
                        channel: channel.clone(),
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.into_owned(),
                    }),
                    None => {
                        break Some(format!(
                            "a Message record for unknown channel {}",
                            header.channel_id
                        ));
                    }
                },
                Record::Chunk { .. } => {
                    // Commit a chunk's records only if all of it decodes and its CRC matches.
                    // The mcap crate validates CRCs in its flattening reader: run it over this
                    // one chunk record behind a magic.
                    let mut single = Vec::with_capacity(mcap::MAGIC.len() + record_end - pos);
                    single.extend_from_slice(mcap::MAGIC);
                    single.extend_from_slice(&bytes[pos..record_end]);
                    let mut chunk_schemas = schemas.clone();
                    let mut chunk_channels = channels.clone();
                    let mut chunk_messages = Vec::new();
                    let outcome: Result<(), String> = (|| {
                        let chunk = mcap::read::ChunkFlattener::new_with_options(
                            &single,
                            mcap::read::Options::IgnoreEndMagic
                                | mcap::read::Options::ValidateChunkCrcs,
                        )
                        .map_err(|e| e.to_string())?;
                        for inner in chunk {
                            match inner.map_err(|e| e.to_string())? {
                                Record::Schema { header, data } => {
                                    Self::add_schema(&mut chunk_schemas, header, &data)
                                }
                                Record::Channel(channel) => {
                                    let info = Self::channel_info(&chunk_schemas, channel);
                                    chunk_channels.entry(info.id).or_insert(info);
                                }
                                Record::Message { header, data } => {
                                    let channel = chunk_channels
                                        .get(&header.channel_id)
                                        .ok_or_else(|| {
                                            format!(
                                                "message for unknown channel {}",
                                                header.channel_id
                                            )
                                        })?;
                                    chunk_messages.push(BagMessage {
                                        channel: channel.clone(),
                                        sequence: header.sequence,
                                        log_time_ns: header.log_time,
                                        publish_time_ns: header.publish_time,
                                        data: data.into_owned(),
                                    });
                                }
                                _ => {}
                            }
                        }
                        Ok(())
                    })();
                    match outcome {
                        Ok(()) => {
                            schemas = chunk_schemas;
                            channels = chunk_channels;
                            messages.append(&mut chunk_messages);
                        }
                        Err(err) => {
                            damaged_chunks.push(format!("chunk at byte {pos} skipped ({err})"))
                        }
                    }
                }
                Record::Metadata(metadata) => self.metadata.push(metadata),
                Record::DataEnd(_) => data_end_seen = true,
                Record::Footer(_) => {
                    let tail = &bytes[record_end..];
                    if tail == mcap::MAGIC {
                        pos = bytes.len();
                        break None;
                    }
                    pos = record_end;
                    break Some(format!(
                        "the end magic after the footer is incomplete ({} of {} bytes)",
                        tail.len().min(mcap::MAGIC.len()),
                        mcap::MAGIC.len()
                    ));
                }
                _ => {}
            }
            pos = record_end;
        };
        // Log-time order; a stable sort keeps file order among equal times.
        messages.sort_by_key(|m| m.log_time_ns);
        self.channels = channels;
        self.content = Content::Linear(messages);
        if cut.is_some() || !damaged_chunks.is_empty() {
            self.truncation = Some(Truncation {
                file_len,
                complete_up_to: pos as u64,
                cut: cut.unwrap_or_else(|| "nothing (the file is complete)".to_string()),
                data_section_complete: data_end_seen,
                damaged_chunks,
            });
        }
    }

    /// Size of the file in bytes.
    pub fn file_len(&self) -> u64 {
        self.bytes.len() as u64
    }

    /// Indexed for a complete file, Linear otherwise.
    pub fn mode(&self) -> ReadMode {
        match self.content {
            Content::Indexed(_) => ReadMode::Indexed,
            Content::Linear(_) => ReadMode::Linear,
        }
    }

    /// What is missing or damaged, if anything.
    pub fn truncation(&self) -> Option<&Truncation> {
        self.truncation.as_ref()
    }

    /// The Header record's profile (`ros2` for rosbag2 files).
    pub fn profile(&self) -> &str {
        &self.profile
    }

    /// Channels by id.
    pub fn channels(&self) -> &BTreeMap<u16, Arc<ChannelInfo>> {
        &self.channels
    }

    /// Metadata records (rosbag2 writes one named `rosbag2`).
    pub fn metadata(&self) -> &[records::Metadata] {
        &self.metadata
    }

    /// Number of messages: from the statistics of an indexed file, counted otherwise.
    pub fn message_count(&self) -> Option<u64> {
        match &self.content {
            Content::Indexed(summary) => summary.stats.as_ref().map(|s| s.message_count),
            Content::Linear(messages) => Some(messages.len() as u64),
        }
    }

    /// The messages whose schema is `T` (on any topic), decoded, in log-time order.
    pub fn messages_of<T: RosMessage>(
        &self,
    ) -> impl Iterator<Item = Result<(BagMessage, T), BagError>> + '_ {
        self.messages().filter_map(|message| match message {
            Err(err) => Some(Err(err)),
            Ok(message) if message.schema_name() == T::TYPE_NAME => {
                Some(message.decode::<T>().map(|decoded| (message, decoded)))
            }
            Ok(_) => None,
        })
    }

    /// Every message in log-time order (file order among equal log times).
    pub fn messages(&self) -> Messages<'_> {
        let inner = match &self.content {
            Content::Linear(messages) => MessagesInner::Linear(messages.iter()),
            Content::Indexed(summary) => match IndexedReader::new(summary) {
                Ok(reader) => MessagesInner::Indexed(Box::new(reader)),
                Err(cause) => MessagesInner::Failed(Some(BagError::Mcap {
                    context: format!("{}: reading the chunk index", self.name),
                    cause,
                })),
            },
        };
        Messages {
            reader: self,
            inner,
        }
    }
}

enum MessagesInner<'a> {
    Linear(std::slice::Iter<'a, BagMessage>),
    Indexed(Box<IndexedReader>),
    Failed(Option<BagError>),
}

/// Iterator over a [`BagReader`]'s messages. After an error it ends.
pub struct Messages<'a> {
    reader: &'a BagReader,
    inner: MessagesInner<'a>,
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        let reader = self.reader;
        let corrupt = |offset: u64, reason: String| BagError::Corrupt {
            source_name: reader.name.clone(),
            offset,
            reason,
        };
        let indexed = match &mut self.inner {
            MessagesInner::Linear(iter) => return iter.next().cloned().map(Ok),
            MessagesInner::Failed(err) => return err.take().map(Err),
            MessagesInner::Indexed(indexed) => indexed,
        };
        loop {
            let event = match indexed.next_event()? {
                Ok(event) => event,
                Err(cause) => {
                    let err = BagError::Mcap {
                        context: format!("{}: reading indexed messages", reader.name),
                        cause,
                    };
                    self.inner = MessagesInner::Failed(None);
                    return Some(Err(err));
                }
            };
            match event {
                IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    let start = usize::try_from(offset).unwrap_or(usize::MAX);
                    let Some(chunk) = start
                        .checked_add(length)
                        .and_then(|end| reader.bytes.get(start..end))
                    else {
                        self.inner = MessagesInner::Failed(None);
                        return Some(Err(corrupt(
                            offset,
                            format!(
                                "the index points at {length} chunk bytes beyond the end of the file"
                            ),
                        )));
                    };
                    if let Err(cause) = indexed.insert_chunk_record_data(offset, chunk) {
                        self.inner = MessagesInner::Failed(None);
                        return Some(Err(BagError::Mcap {
                            context: format!("{}: chunk at byte {offset}", reader.name),
                            cause,
                        }));
                    }
                }
                IndexedReadEvent::Message { header, data } => {
                    let Some(channel) = reader.channels.get(&header.channel_id) else {
                        let err = corrupt(
                            0,
                            format!("message for unknown channel {}", header.channel_id),
                        );
                        self.inner = MessagesInner::Failed(None);
                        return Some(Err(err));
                    };
                    return Some(Ok(BagMessage {
                        channel: channel.clone(),
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.to_vec(),
                    }));
                }
            }
        }
    }
}
