//! Tolerant MCAP reader: messages in log-time order, from the index of a complete file or by a
//! linear scan of a truncated one (every complete chunk is kept; the cut is reported).
//!
//! Files are read chunk by chunk, never whole: a complete file through its chunk index (mcap's
//! indexed reader holds the chunks whose time ranges overlap the current message), a truncated one
//! by a first scan at open that checks every record and notes the usable chunks and where the file
//! is cut, then a second pass that decodes those chunks again as the messages are consumed. For a
//! recording in time order (as every recorder writes) memory stays at about one chunk (≤ 1 MiB
//! uncompressed for hodyn's files) however long the file.

use std::borrow::Cow;
use std::cmp::Reverse;
use std::collections::{BTreeMap, BinaryHeap};
use std::fmt;
use std::fs::File;
use std::io::{Read, Seek};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{self, Record};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};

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

/// Where the file's bytes are: in memory, or read on demand from an open file.
enum Source {
    Memory(Vec<u8>),
    File { file: File, len: u64 },
}

impl Source {
    fn len(&self) -> u64 {
        match self {
            Source::Memory(bytes) => bytes.len() as u64,
            Source::File { len, .. } => *len,
        }
    }

    /// `len` bytes at `offset` (callers check the range against [`len`](Self::len) first).
    fn read_at(&self, offset: u64, len: usize) -> std::io::Result<Cow<'_, [u8]>> {
        match self {
            Source::Memory(bytes) => {
                let range = usize::try_from(offset)
                    .ok()
                    .and_then(|start| Some(start..start.checked_add(len)?));
                range
                    .and_then(|range| bytes.get(range))
                    .map(Cow::Borrowed)
                    .ok_or_else(|| std::io::ErrorKind::UnexpectedEof.into())
            }
            Source::File { file, .. } => {
                let mut buffer = vec![0; len];
                file.read_exact_at(&mut buffer, offset)?;
                Ok(Cow::Owned(buffer))
            }
        }
    }

    /// The summary section through mcap's sans-io summary reader (footer, then summary).
    fn summary(&self) -> mcap::McapResult<Option<mcap::Summary>> {
        fn drive<R: Read + Seek>(mut r: R, len: u64) -> mcap::McapResult<Option<mcap::Summary>> {
            let mut reader = SummaryReader::new_with_options(
                SummaryReaderOptions::default().with_file_size(len),
            );
            while let Some(event) = reader.next_event() {
                match event? {
                    SummaryReadEvent::ReadRequest(n) => {
                        let read = r.read(reader.insert(n))?;
                        reader.notify_read(read);
                    }
                    SummaryReadEvent::SeekRequest(to) => {
                        let pos = r.seek(to)?;
                        reader.notify_seeked(pos);
                    }
                }
            }
            Ok(reader.finish())
        }
        match self {
            Source::Memory(bytes) => drive(std::io::Cursor::new(bytes.as_slice()), self.len()),
            Source::File { file, len } => drive(file, *len),
        }
    }
}

/// A stretch of a truncated file's data section that the first scan found usable: a whole
/// chunk (every record decodes, CRC matches) or one message record outside chunks.
struct Unit {
    /// Offset of the record.
    offset: u64,
    /// Record length with its opcode and length fields.
    length: u64,
    /// Smallest log time of its messages.
    first_log_time_ns: u64,
    chunk: bool,
}

enum Content {
    Indexed(Box<mcap::Summary>),
    Linear {
        units: Vec<Unit>,
        message_count: u64,
    },
}

/// An open MCAP file (or bytes in memory): its channels, metadata and truncation report, and
/// the messages on demand through [`messages`](Self::messages).
pub struct BagReader {
    source: Source,
    name: String,
    profile: String,
    channels: BTreeMap<u16, Arc<ChannelInfo>>,
    metadata: Vec<records::Metadata>,
    content: Content,
    truncation: Option<Truncation>,
}

const HEADER_LEN: usize = 9; // opcode u8 + length u64

/// What one chunk holds: schemas and channels with those defined before it, and its messages.
type ChunkContent = (
    BTreeMap<u16, Arc<SchemaInfo>>,
    BTreeMap<u16, Arc<ChannelInfo>>,
    Vec<BagMessage>,
);

impl BagReader {
    /// Opens a file: reads its header and summary (or, for a truncated file, scans it once
    /// chunk by chunk); messages are read when iterated. Fails only if it cannot be read or is
    /// not MCAP at all; a truncated or damaged file opens, with
    /// [`truncation`](Self::truncation) saying what is missing.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let io_error = |source| BagError::Io {
            path: PathBuf::from(path),
            source,
        };
        let file = File::open(path).map_err(io_error)?;
        let len = file.metadata().map_err(io_error)?.len();
        Self::from_source(Source::File { file, len }, &path.display().to_string())
    }

    /// Like [`open`](Self::open) for bytes in memory; `name` is used in messages.
    pub fn from_bytes(bytes: Vec<u8>, name: &str) -> Result<Self, BagError> {
        Self::from_source(Source::Memory(bytes), name)
    }

    fn from_source(source: Source, name: &str) -> Result<Self, BagError> {
        let magic_len = mcap::MAGIC.len();
        let len = source.len();
        let starts_with_magic = len >= magic_len as u64
            && source
                .read_at(0, magic_len)
                .is_ok_and(|magic| &*magic == mcap::MAGIC);
        if !starts_with_magic {
            return Err(BagError::NotMcap {
                source_name: name.to_string(),
                reason: format!("it does not start with the MCAP magic bytes ({len} bytes long)"),
            });
        }
        let mut reader = Self {
            source,
            name: name.to_string(),
            profile: String::new(),
            channels: BTreeMap::new(),
            metadata: Vec::new(),
            content: Content::Linear {
                units: Vec::new(),
                message_count: 0,
            },
            truncation: None,
        };
        // The index is used only when it covers the file's messages.
        let summary = match reader.source.summary() {
            Ok(Some(summary)) => {
                let message_count = summary.stats.as_ref().map(|s| s.message_count);
                let indexed = !summary.chunk_indexes.is_empty() || message_count == Some(0);
                // An index that points outside the file or not at chunk records is not used.
                let sound = summary.chunk_indexes.iter().all(|index| {
                    let end = index.chunk_start_offset.checked_add(index.chunk_length);
                    end.is_some_and(|end| end <= len)
                        && reader
                            .source
                            .read_at(index.chunk_start_offset, 1)
                            .is_ok_and(|op| op[0] == records::op::CHUNK)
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
            let metadata = self
                .metadata_record(index)
                .map_err(|reason| BagError::Corrupt {
                    source_name: self.name.clone(),
                    offset: index.offset,
                    reason: format!("metadata record `{}`: {reason}", index.name),
                })?;
            self.metadata.push(metadata);
        }
        // The Header record is the first record after the magic.
        if let Ok(Some((Record::Header(header), _))) = self.record_at(mcap::MAGIC.len() as u64) {
            self.profile = header.profile;
        }
        self.content = Content::Indexed(Box::new(summary));
        Ok(())
    }

    fn metadata_record(&self, index: &records::MetadataIndex) -> Result<records::Metadata, String> {
        match self.record_at(index.offset) {
            Ok(Some((Record::Metadata(metadata), _))) => Ok(metadata),
            Ok(Some((other, _))) => Err(format!(
                "the index points at a {} record",
                op_name(other.opcode())
            )),
            Ok(None) => Err("the index points beyond the end of the file".to_string()),
            Err(err) => Err(err),
        }
    }

    /// The record at `offset` (parsed, owning its data) and its end, `None` if it does not fit.
    fn record_at(&self, offset: u64) -> Result<Option<(Record<'static>, u64)>, String> {
        let len = self.source.len();
        if offset
            .checked_add(HEADER_LEN as u64)
            .is_none_or(|end| end > len)
        {
            return Ok(None);
        }
        let header = self
            .source
            .read_at(offset, HEADER_LEN)
            .map_err(|e| e.to_string())?;
        let opcode = header[0];
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&header[1..HEADER_LEN]);
        let body_len = u64::from_le_bytes(len_bytes);
        let body_start = offset + HEADER_LEN as u64;
        if body_len > len - body_start {
            return Ok(None);
        }
        let body = self
            .source
            .read_at(body_start, body_len as usize)
            .map_err(|e| e.to_string())?;
        let record = mcap::read::parse_record(opcode, &body).map_err(|e| e.to_string())?;
        Ok(Some((record.into_owned(), body_start + body_len)))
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

    /// Decodes one chunk record (`record`: its bytes from the opcode on) with the schemas and
    /// channels known before it; all of it or nothing (CRC checked).
    fn decode_chunk(
        record: &[u8],
        schemas: &BTreeMap<u16, Arc<SchemaInfo>>,
        channels: &BTreeMap<u16, Arc<ChannelInfo>>,
    ) -> Result<ChunkContent, String> {
        // The mcap crate validates CRCs in its flattening reader: run it over this one chunk
        // record behind a magic.
        let mut single = Vec::with_capacity(mcap::MAGIC.len() + record.len());
        single.extend_from_slice(mcap::MAGIC);
        single.extend_from_slice(record);
        let mut chunk_schemas = schemas.clone();
        let mut chunk_channels = channels.clone();
        let mut chunk_messages = Vec::new();
        let chunk = mcap::read::ChunkFlattener::new_with_options(
            &single,
            mcap::read::Options::IgnoreEndMagic | mcap::read::Options::ValidateChunkCrcs,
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
                    let channel = chunk_channels.get(&header.channel_id).ok_or_else(|| {
                        format!("message for unknown channel {}", header.channel_id)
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
        Ok((chunk_schemas, chunk_channels, chunk_messages))
    }

    /// Scans records from the start, checking every complete one, and notes where it stops and
    /// which chunks and messages are usable (decoded again when iterated).
    fn scan_linear(&mut self) {
        let file_len = self.source.len();
        let mut schemas: BTreeMap<u16, Arc<SchemaInfo>> = BTreeMap::new();
        let mut channels: BTreeMap<u16, Arc<ChannelInfo>> = BTreeMap::new();
        let mut units: Vec<Unit> = Vec::new();
        let mut message_count = 0u64;
        let mut damaged_chunks = Vec::new();
        let mut data_end_seen = false;
        let mut pos = mcap::MAGIC.len() as u64;
        let cut: Option<String> = loop {
            let remaining = file_len - pos;
            if remaining == 0 {
                break Some("the file ends after a complete record, before the footer".to_string());
            }
            if remaining < HEADER_LEN as u64 {
                break Some(format!(
                    "a record header needs {HEADER_LEN} bytes, only {remaining} remain"
                ));
            }
            let header = match self.source.read_at(pos, HEADER_LEN) {
                Ok(header) => header,
                Err(err) => break Some(format!("reading a record header failed: {err}")),
            };
            let opcode = header[0];
            let mut len_bytes = [0u8; 8];
            len_bytes.copy_from_slice(&header[1..HEADER_LEN]);
            let len = u64::from_le_bytes(len_bytes);
            let available = remaining - HEADER_LEN as u64;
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
            let record_end = pos + HEADER_LEN as u64 + len;
            // The whole record, opcode on (a chunk is decoded from these bytes).
            let record_bytes = match self.source.read_at(pos, HEADER_LEN + len as usize) {
                Ok(bytes) => bytes,
                Err(err) => {
                    break Some(format!(
                        "reading a {} record failed: {err}",
                        op_name(opcode)
                    ));
                }
            };
            let record = match mcap::read::parse_record(opcode, &record_bytes[HEADER_LEN..]) {
                Ok(record) => record,
                Err(err) => {
                    break Some(format!(
                        "a {} record that does not parse: {err}",
                        op_name(opcode)
                    ));
                }
            };
            match record {
                Record::Header(header) => self.profile = header.profile,
                Record::Schema { header, data } => Self::add_schema(&mut schemas, header, &data),
                Record::Channel(channel) => {
                    let info = Self::channel_info(&schemas, channel);
                    channels.entry(info.id).or_insert(info);
                }
                Record::Message { header, .. } => {
                    if !channels.contains_key(&header.channel_id) {
                        break Some(format!(
                            "a Message record for unknown channel {}",
                            header.channel_id
                        ));
                    }
                    units.push(Unit {
                        offset: pos,
                        length: record_end - pos,
                        first_log_time_ns: header.log_time,
                        chunk: false,
                    });
                    message_count += 1;
                }
                Record::Chunk { .. } => {
                    // Commit a chunk's records only if all of it decodes and its CRC matches.
                    match Self::decode_chunk(&record_bytes, &schemas, &channels) {
                        Ok((chunk_schemas, chunk_channels, messages)) => {
                            schemas = chunk_schemas;
                            channels = chunk_channels;
                            if let Some(first) = messages.iter().map(|m| m.log_time_ns).min() {
                                units.push(Unit {
                                    offset: pos,
                                    length: record_end - pos,
                                    first_log_time_ns: first,
                                    chunk: true,
                                });
                                message_count += messages.len() as u64;
                            }
                        }
                        Err(err) => {
                            damaged_chunks.push(format!("chunk at byte {pos} skipped ({err})"))
                        }
                    }
                }
                Record::Metadata(metadata) => self.metadata.push(metadata),
                Record::DataEnd(_) => data_end_seen = true,
                Record::Footer(_) => {
                    let tail_len = (file_len - record_end) as usize;
                    let tail = self
                        .source
                        .read_at(record_end, tail_len.min(mcap::MAGIC.len() + 1));
                    if tail.is_ok_and(|tail| &*tail == mcap::MAGIC) {
                        pos = file_len;
                        break None;
                    }
                    pos = record_end;
                    break Some(format!(
                        "the end magic after the footer is incomplete ({} of {} bytes)",
                        tail_len.min(mcap::MAGIC.len()),
                        mcap::MAGIC.len()
                    ));
                }
                _ => {}
            }
            pos = record_end;
        };
        self.channels = channels;
        self.content = Content::Linear {
            units,
            message_count,
        };
        if cut.is_some() || !damaged_chunks.is_empty() {
            self.truncation = Some(Truncation {
                file_len,
                complete_up_to: pos,
                cut: cut.unwrap_or_else(|| "nothing (the file is complete)".to_string()),
                data_section_complete: data_end_seen,
                damaged_chunks,
            });
        }
    }

    /// Size of the file in bytes.
    pub fn file_len(&self) -> u64 {
        self.source.len()
    }

    /// Indexed for a complete file, Linear otherwise.
    pub fn mode(&self) -> ReadMode {
        match self.content {
            Content::Indexed(_) => ReadMode::Indexed,
            Content::Linear { .. } => ReadMode::Linear,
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
            Content::Linear { message_count, .. } => Some(*message_count),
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
            Content::Linear { units, .. } => {
                // first_after[u]: the smallest first log time of units u.. (a unit is loaded
                // once a message no later than it is next).
                let mut first_after = vec![u64::MAX; units.len() + 1];
                for (u, unit) in units.iter().enumerate().rev() {
                    first_after[u] = first_after[u + 1].min(unit.first_log_time_ns);
                }
                MessagesInner::Linear(Box::new(LinearMessages {
                    units,
                    first_after,
                    next_unit: 0,
                    next_order: 0,
                    pending: BinaryHeap::new(),
                }))
            }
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

    /// The messages of one usable unit of a truncated file (checked by the first scan).
    fn unit_messages(&self, unit: &Unit) -> Result<Vec<BagMessage>, BagError> {
        let corrupt = |reason: String| BagError::Corrupt {
            source_name: self.name.clone(),
            offset: unit.offset,
            reason,
        };
        let bytes = self
            .source
            .read_at(unit.offset, unit.length as usize)
            .map_err(|e| corrupt(format!("reading it again failed: {e}")))?;
        if unit.chunk {
            let schemas = BTreeMap::new();
            return Self::decode_chunk(&bytes, &schemas, &self.channels)
                .map(|(_, _, messages)| messages)
                .map_err(|e| corrupt(format!("chunk no longer decodes: {e}")));
        }
        match mcap::read::parse_record(bytes[0], &bytes[HEADER_LEN..]) {
            Ok(Record::Message { header, data }) => match self.channels.get(&header.channel_id) {
                Some(channel) => Ok(vec![BagMessage {
                    channel: channel.clone(),
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    data: data.into_owned(),
                }]),
                None => Err(corrupt(format!(
                    "message for unknown channel {}",
                    header.channel_id
                ))),
            },
            _ => Err(corrupt("message record no longer parses".to_string())),
        }
    }
}

/// A message waiting in the merge, ordered by (log time, file order).
struct Pending {
    log_time_ns: u64,
    order: u64,
    message: BagMessage,
}

impl PartialEq for Pending {
    fn eq(&self, other: &Self) -> bool {
        (self.log_time_ns, self.order) == (other.log_time_ns, other.order)
    }
}
impl Eq for Pending {}
impl PartialOrd for Pending {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Pending {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (self.log_time_ns, self.order).cmp(&(other.log_time_ns, other.order))
    }
}

/// The second pass over a truncated file: units are decoded in file order as the merge needs
/// them, so only the units overlapping in time with the next message are held.
struct LinearMessages<'a> {
    units: &'a [Unit],
    first_after: Vec<u64>,
    next_unit: usize,
    next_order: u64,
    pending: BinaryHeap<Reverse<Pending>>,
}

enum MessagesInner<'a> {
    Linear(Box<LinearMessages<'a>>),
    Indexed(Box<IndexedReader>),
    Failed(Option<BagError>),
}

/// Iterator over a [`BagReader`]'s messages. After an error it ends.
pub struct Messages<'a> {
    reader: &'a BagReader,
    inner: MessagesInner<'a>,
}

impl Messages<'_> {
    fn next_linear(&mut self) -> Option<Result<BagMessage, BagError>> {
        let reader = self.reader;
        let MessagesInner::Linear(linear) = &mut self.inner else {
            return None;
        };
        loop {
            let next_pending = linear.pending.peek().map(|p| p.0.log_time_ns);
            let unit_first = linear.first_after[linear.next_unit];
            let load = linear.next_unit < linear.units.len()
                && next_pending.is_none_or(|t| unit_first <= t);
            if !load {
                return linear.pending.pop().map(|p| Ok(p.0.message));
            }
            let unit = &linear.units[linear.next_unit];
            linear.next_unit += 1;
            match reader.unit_messages(unit) {
                Ok(messages) => {
                    for message in messages {
                        linear.pending.push(Reverse(Pending {
                            log_time_ns: message.log_time_ns,
                            order: linear.next_order,
                            message,
                        }));
                        linear.next_order += 1;
                    }
                }
                Err(err) => {
                    self.inner = MessagesInner::Failed(None);
                    return Some(Err(err));
                }
            }
        }
    }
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
            MessagesInner::Linear(_) => return self.next_linear(),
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
                    let in_file = offset
                        .checked_add(length as u64)
                        .is_some_and(|end| end <= reader.source.len());
                    let chunk = match in_file.then(|| reader.source.read_at(offset, length)) {
                        Some(Ok(chunk)) => chunk,
                        Some(Err(err)) => {
                            self.inner = MessagesInner::Failed(None);
                            return Some(Err(corrupt(
                                offset,
                                format!("reading {length} chunk bytes failed: {err}"),
                            )));
                        }
                        None => {
                            self.inner = MessagesInner::Failed(None);
                            return Some(Err(corrupt(
                                offset,
                                format!(
                                    "the index points at {length} chunk bytes beyond the end of the file"
                                ),
                            )));
                        }
                    };
                    if let Err(cause) = indexed.insert_chunk_record_data(offset, &chunk) {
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
