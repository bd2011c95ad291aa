//! Tolerant MCAP reader: messages in log-time order, from the index of a complete file or by a
//! linear scan of a truncated one (every complete chunk is kept; the cut is reported).
//!
//! Files are read chunk by chunk, never whole: a complete file through its chunk index (mcap's
//! indexed reader holds the chunks whose time ranges overlap the current message), a truncated
//! one by a scan at open ([`super::scan`]) that checks every record and notes the usable chunks
//! and where the file is cut, then a second pass that decodes those chunks again as the
//! messages are consumed. For a recording in time order (as every recorder writes) memory stays
//! at about one chunk (≤ 1 MiB uncompressed for hodyn's files) however long the file.

use std::collections::BTreeMap;
use std::fs::File;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use mcap::records::{self, Record};

use super::error::{BagError, Damage};
pub use super::message::{BagMessage, ChannelInfo, ReadMode, SchemaInfo, Truncation};
use super::message::{Catalogue, op_name};
use super::scan::{self, Unit};
use super::source::Source;
use crate::msgs::RosMessage;

pub(super) enum Content {
    Indexed(Box<mcap::Summary>),
    Linear {
        units: Vec<Unit>,
        message_count: u64,
    },
}

/// An open MCAP file (or bytes in memory): its channels, metadata and truncation report, and
/// the messages on demand through [`messages`](Self::messages).
pub struct BagReader {
    pub(super) source: Source,
    pub(super) name: String,
    profile: String,
    pub(super) catalogue: Catalogue,
    metadata: Vec<records::Metadata>,
    pub(super) content: Content,
    truncation: Option<Truncation>,
}

impl BagReader {
    /// Opens a file: reads its header and summary (or, for a truncated file, scans it once
    /// chunk by chunk); messages are read when iterated. Fails only if it cannot be read or is
    /// not MCAP at all; a truncated or damaged file opens, with
    /// [`truncation`](Self::truncation) saying what is missing.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let io_error = |cause| BagError::Io {
            path: PathBuf::from(path),
            cause,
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
                file_len: len,
            });
        }
        let mut reader = Self {
            source,
            name: name.to_string(),
            profile: String::new(),
            catalogue: Catalogue::default(),
            metadata: Vec::new(),
            content: Content::Linear {
                units: Vec::new(),
                message_count: 0,
            },
            truncation: None,
        };
        match reader.usable_summary() {
            Some(summary) => reader.load_indexed(summary)?,
            None => {
                let found = scan::scan(&reader.source);
                reader.profile = found.profile;
                reader.catalogue = found.catalogue;
                reader.metadata = found.metadata;
                reader.truncation = found.truncation;
                reader.content = Content::Linear {
                    units: found.units,
                    message_count: found.message_count,
                };
            }
        }
        Ok(reader)
    }

    /// The summary, if it indexes the file's messages and its chunk indexes point at chunk
    /// records inside the file.
    fn usable_summary(&self) -> Option<mcap::Summary> {
        let summary = self.source.summary().ok()??;
        let message_count = summary.stats.as_ref().map(|s| s.message_count);
        let indexed = !summary.chunk_indexes.is_empty() || message_count == Some(0);
        let sound = summary.chunk_indexes.iter().all(|index| {
            let end = index.chunk_start_offset.checked_add(index.chunk_length);
            end.is_some_and(|end| end <= self.source.len())
                && self.source.is_chunk_at(index.chunk_start_offset)
        });
        (indexed && sound).then_some(summary)
    }

    fn load_indexed(&mut self, summary: mcap::Summary) -> Result<(), BagError> {
        for (id, schema) in &summary.schemas {
            self.catalogue.schemas.insert(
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
                .and_then(|s| self.catalogue.schemas.get(&s.id).cloned());
            self.catalogue.channels.insert(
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
                .map_err(|damage| BagError::Corrupt {
                    source_name: self.name.clone(),
                    offset: index.offset,
                    damage,
                })?;
            self.metadata.push(metadata);
        }
        // The Header record is the first record after the magic.
        if let Ok(Some((Record::Header(header), _))) =
            self.source.record_at(mcap::MAGIC.len() as u64)
        {
            self.profile = header.profile;
        }
        self.content = Content::Indexed(Box::new(summary));
        Ok(())
    }

    fn metadata_record(&self, index: &records::MetadataIndex) -> Result<records::Metadata, Damage> {
        match self.source.record_at(index.offset) {
            Ok(Some((Record::Metadata(metadata), _))) => Ok(metadata),
            Ok(Some((other, _))) => Err(Damage::MetadataIndexMismatch {
                name: index.name.clone(),
                found: op_name(other.opcode()),
            }),
            Ok(None) => Err(Damage::MetadataIndexOutside(index.name.clone())),
            Err(cause) => Err(Damage::MetadataRecord {
                name: index.name.clone(),
                cause,
            }),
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
        &self.catalogue.channels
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
}
