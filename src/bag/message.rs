//! What a reader hands out: schemas, channels, messages, and the report on a damaged file.

use std::collections::BTreeMap;
use std::fmt;
use std::sync::Arc;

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

/// Schemas and channels by id, as far as a reading has seen them.
#[derive(Debug, Clone, Default)]
pub(super) struct Catalogue {
    pub(super) schemas: BTreeMap<u16, Arc<SchemaInfo>>,
    pub(super) channels: BTreeMap<u16, Arc<ChannelInfo>>,
}

impl Catalogue {
    /// Adds a schema record unless its id is known (the first definition stays).
    pub(super) fn add_schema(&mut self, header: mcap::records::SchemaHeader, data: &[u8]) {
        self.schemas.entry(header.id).or_insert_with(|| {
            Arc::new(SchemaInfo {
                id: header.id,
                name: header.name,
                encoding: header.encoding,
                data: data.to_vec(),
            })
        });
    }

    /// Adds a channel record, linked to its schema if known, unless its id is known.
    pub(super) fn add_channel(&mut self, channel: mcap::records::Channel) {
        let schema = self.schemas.get(&channel.schema_id).cloned();
        self.channels.entry(channel.id).or_insert_with(|| {
            Arc::new(ChannelInfo {
                id: channel.id,
                schema,
                topic: channel.topic,
                message_encoding: channel.message_encoding,
                metadata: channel.metadata,
            })
        });
    }
}

/// A record's name for messages, from its opcode.
pub(super) fn op_name(opcode: u8) -> String {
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
