//! rosbag2-compatible MCAP writer.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;

use super::BagError;
use super::reader::ChannelInfo;
use super::schema::{self, QosProfile};
use crate::msgs::{self, RosMessage};

/// Target uncompressed chunk size. mcap closes a chunk before the message that would start
/// beyond the target, so chunks stay ≤ 768 KiB + one message: ≤ 1 MiB for messages < 256 KiB.
pub const CHUNK_SIZE_BYTES: u64 = 768 * 1024;

/// zstd level of the chunks: −5, the level MCAP's C++ writer uses for `CompressionLevel::Fastest`
/// (what rosbag2's `zstd_fast` storage preset asks for). Replay output is mostly f64 arrays, which
/// compress poorly at any level: on the 7-joint replay bench 690 B/sample at zstd's default 3,
/// 834 B/sample at −5, ~1.35 KB uncompressed, while compression takes ~3× less time at −5 than
/// at 3 (perf: 37 % → 12 % of the replay). Chunk sizes are unaffected (counted uncompressed).
pub const ZSTD_LEVEL: i32 = -5;

/// Upper bound of the memory (heap, and RSS) the mcap writer keeps per chunk written, until
/// [`BagWriter::finish`] writes the summary: the chunk's `records::ChunkIndex`, which
/// rosbag2-compatible readers need to seek (it cannot be dropped), so a writer grows by
/// chunks × this: ~2 000 chunks per million 7-joint replay samples (768 KiB chunks). By
/// analysis (glibc malloc, 64-bit): the index inline in the writer's `Vec`, counted 4×
/// (the Vec's capacity is ≤ 2× its length; the copies left behind by earlier reallocations sum
/// to less than the capacity and may stay resident when malloc cannot return them), plus its
/// `message_index_offsets: BTreeMap<u16, u64>` (one entry per channel in the chunk: one leaf
/// node for ≤ 11 channels, 8 + 11·2 + 11·8 + 4 = 122 → 128 B, a 144 B malloc chunk), plus its
/// `compression` String ("zstd", the 32 B minimum malloc chunk). tests/bag_index_memory.rs
/// measures the heap figure with a counting allocator and checks it against this bound.
pub const SUMMARY_BYTES_PER_CHUNK_BOUND: usize =
    4 * std::mem::size_of::<mcap::records::ChunkIndex>() + 144 + 32;

/// The Header record's `library`: fixed, so files do not depend on anything but their content.
pub const LIBRARY: &str = concat!("hodyn ", env!("CARGO_PKG_VERSION"), " (mcap-rust)");

/// How chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compression {
    /// zstd at `level` (negative levels are zstd's fast levels).
    Zstd { level: i32 },
    /// LZ4 frames at the library's default (fast) level.
    Lz4,
    /// Uncompressed chunks.
    None,
}

impl Compression {
    /// The default: zstd at [`ZSTD_LEVEL`].
    pub const DEFAULT: Self = Self::Zstd { level: ZSTD_LEVEL };
}

impl std::fmt::Display for Compression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::Zstd { .. } => f.write_str("zstd"),
            Self::Lz4 => f.write_str("lz4"),
            Self::None => f.write_str("none"),
        }
    }
}

/// zstd's fastest and strongest levels (`ZSTD_minCLevel()`, `ZSTD_maxCLevel()` of zstd 1.5).
pub const ZSTD_LEVELS: std::ops::RangeInclusive<i32> = -(1 << 17)..=22;

/// A compression name that is not `zstd`, `zstd:LEVEL`, `lz4` or `none`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown compression `{0}`: expected zstd, zstd:LEVEL (an integer from -131072 to 22), \
     lz4 or none"
)]
pub struct UnknownCompression(pub String);

impl std::str::FromStr for Compression {
    type Err = UnknownCompression;

    /// `zstd` (at [`ZSTD_LEVEL`]), `zstd:LEVEL` (any of [`ZSTD_LEVELS`]), `lz4` or `none`.
    fn from_str(text: &str) -> Result<Self, Self::Err> {
        match text {
            "zstd" => Ok(Self::DEFAULT),
            "lz4" => Ok(Self::Lz4),
            "none" => Ok(Self::None),
            other => other
                .strip_prefix("zstd:")
                .and_then(|level| level.parse::<i32>().ok())
                .filter(|level| ZSTD_LEVELS.contains(level))
                .map(|level| Self::Zstd { level })
                .ok_or_else(|| UnknownCompression(other.to_string())),
        }
    }
}

/// Chunk compression and size of a written file. The default is what every writer here used
/// before these options existed (zstd at [`ZSTD_LEVEL`], [`CHUNK_SIZE_BYTES`]): the same calls
/// give the same bytes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct WriteOptions {
    pub compression: Compression,
    /// Target uncompressed chunk size (see [`CHUNK_SIZE_BYTES`]).
    pub chunk_size_bytes: u64,
}

impl Default for WriteOptions {
    fn default() -> Self {
        Self {
            compression: Compression::DEFAULT,
            chunk_size_bytes: CHUNK_SIZE_BYTES,
        }
    }
}

impl WriteOptions {
    /// The mcap crate's options for a file of `profile`.
    pub(super) fn mcap_options(&self, profile: &str) -> mcap::WriteOptions {
        let (compression, level) = match self.compression {
            // mcap takes the level as u32 and hands it to zstd `as i32`: the cast round-trips.
            Compression::Zstd { level } => (Some(mcap::Compression::Zstd), level as u32),
            // 0: lz4's default (fast) level.
            Compression::Lz4 => (Some(mcap::Compression::Lz4), 0),
            Compression::None => (None, 0),
        };
        mcap::WriteOptions::new()
            .profile(profile)
            .library(LIBRARY)
            .compression(compression)
            .chunk_size(Some(self.chunk_size_bytes))
            // Multi-threaded zstd keeps the open chunk inside the worker threads, so a kill
            // would lose it even after flush(); single-threaded streams it to the file.
            .compression_threads(0)
            .compression_level(level)
    }
}

struct Topic {
    /// For error messages.
    name: String,
    channel_id: u16,
    type_name: String,
    next_sequence: u32,
}

/// Writes a `ros2`-profile MCAP file. Create, add topics (or let [`write`](Self::write) add them
/// with [`QosProfile::RELIABLE`]), write, [`flush`](Self::flush) periodically if the process may
/// be killed, and [`finish`](Self::finish).
pub struct BagWriter<W: Write + Seek> {
    mcap: mcap::Writer<W>,
    /// Topics in order of registration (the writer thread names them by this number).
    topics: Vec<Topic>,
    /// Topic name → its number in `topics`.
    topic_numbers: BTreeMap<String, usize>,
    /// Reused CDR buffer: writing a message allocates nothing once it has grown.
    payload: Vec<u8>,
    messages_written: u64,
    /// For error messages.
    name: String,
}

/// The file buffer of [`BagWriter::create`]: a compressed chunk (≤ 1 MiB uncompressed) goes to
/// the file in one or two `write` calls instead of a hundred of `BufWriter`'s default 8 KiB.
/// The bytes written do not depend on it.
pub const FILE_BUFFER_BYTES: usize = 1 << 20;

impl BagWriter<BufWriter<File>> {
    /// Creates (truncates) `path`.
    pub fn create(path: &Path) -> Result<Self, BagError> {
        Self::create_with(path, &WriteOptions::default())
    }

    /// Creates (truncates) `path`, writing with `options`.
    pub fn create_with(path: &Path, options: &WriteOptions) -> Result<Self, BagError> {
        let file = File::create(path).map_err(|cause| BagError::Io {
            path: PathBuf::from(path),
            cause,
        })?;
        Self::with_name(
            BufWriter::with_capacity(FILE_BUFFER_BYTES, file),
            path.display().to_string(),
            options,
        )
    }
}

impl<W: Write + Seek> BagWriter<W> {
    /// A writer onto any seekable stream (e.g. `Cursor<Vec<u8>>`).
    pub fn new(out: W) -> Result<Self, BagError> {
        Self::with_name(out, "MCAP output".to_string(), &WriteOptions::default())
    }

    /// A writer onto any seekable stream with the given chunk compression and size.
    pub fn with_options(out: W, options: &WriteOptions) -> Result<Self, BagError> {
        Self::with_name(out, "MCAP output".to_string(), options)
    }

    pub(super) fn with_name(
        out: W,
        name: String,
        options: &WriteOptions,
    ) -> Result<Self, BagError> {
        let options = options.mcap_options(schema::PROFILE);
        let mcap = options.create(out).map_err(|cause| BagError::Mcap {
            context: format!("{name}: writing the MCAP header"),
            cause,
        })?;
        Ok(Self {
            mcap,
            topics: Vec::new(),
            topic_numbers: BTreeMap::new(),
            payload: Vec::with_capacity(256),
            messages_written: 0,
            name,
        })
    }

    fn mcap_error(&self, what: String) -> impl FnOnce(mcap::McapError) -> BagError + use<W> {
        let context = format!("{}: {what}", self.name);
        move |cause| BagError::Mcap { context, cause }
    }

    /// Adds `topic` carrying messages of type `T`, offered with `qos`. Adding the same topic
    /// again with the same type is a no-op; with another type it is an error.
    pub fn add_topic<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<(), BagError> {
        self.register(&TopicSpec::of::<T>(topic, qos)).map(drop)
    }

    /// Adds a topic whose type is known only by name, schema text and channel metadata (e.g.
    /// copied from another recording). Messages for it are written with [`write_cdr`](Self::write_cdr).
    pub fn add_topic_raw(
        &mut self,
        topic: &str,
        type_name: &str,
        schema_text: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), BagError> {
        self.register(&TopicSpec::raw(topic, type_name, schema_text, metadata))
            .map(drop)
    }

    /// Adds a topic with the schema, encodings and metadata of a channel read from another
    /// file (e.g. to copy a recording's inputs into a replay's output).
    pub fn add_topic_like(&mut self, channel: &ChannelInfo) -> Result<(), BagError> {
        self.register(&TopicSpec::like(channel)).map(drop)
    }

    /// Adds schema and channel unless the topic exists; returns the topic's number for
    /// [`write_cdr_numbered`](Self::write_cdr_numbered). (Also called by the writer thread of
    /// [`super::threaded`].)
    pub(super) fn register(&mut self, spec: &TopicSpec) -> Result<usize, BagError> {
        let TopicSpec {
            topic,
            type_name,
            schema,
            message_encoding,
            metadata,
        } = spec;
        let (topic, type_name) = (topic.as_str(), type_name.as_str());
        let schema = schema.as_ref().map(|(e, d)| (e.as_str(), d.as_slice()));
        if let Some(&number) = self.topic_numbers.get(topic) {
            let existing = &self.topics[number];
            if existing.type_name == type_name {
                return Ok(number);
            }
            return Err(BagError::TopicTypeConflict {
                topic: topic.to_string(),
                registered: existing.type_name.clone(),
                requested: type_name.to_string(),
            });
        }
        let schema_id = match schema {
            Some((encoding, data)) => self
                .mcap
                .add_schema(type_name, encoding, data)
                .map_err(self.mcap_error(format!("adding the schema of {type_name}")))?,
            None => 0,
        };
        let channel_id = self
            .mcap
            .add_channel(schema_id, topic, message_encoding, metadata)
            .map_err(self.mcap_error(format!("adding topic {topic}")))?;
        let number = self.topics.len();
        self.topics.push(Topic {
            name: topic.to_string(),
            channel_id,
            type_name: type_name.to_string(),
            next_sequence: 1,
        });
        self.topic_numbers.insert(topic.to_string(), number);
        Ok(number)
    }

    /// Writes `msg` on `topic` with log time = publish time = `stamp_ns` (nanoseconds since
    /// the epoch, normally the message's header stamp). Adds the topic with the reliable
    /// profile if it is new.
    pub fn write<T: RosMessage>(
        &mut self,
        topic: &str,
        msg: &T,
        stamp_ns: u64,
    ) -> Result<(), BagError> {
        // One map lookup per message on the hot path (the topic exists after its first one).
        let Some(&number) = self.topic_numbers.get(topic) else {
            self.add_topic::<T>(topic, &QosProfile::RELIABLE)?;
            return self.write(topic, msg, stamp_ns);
        };
        let entry = &mut self.topics[number];
        if entry.type_name != T::TYPE_NAME {
            return Err(BagError::TopicTypeConflict {
                topic: topic.to_string(),
                registered: entry.type_name.clone(),
                requested: T::TYPE_NAME.to_string(),
            });
        }
        self.payload.clear();
        msgs::encode_cdr_into(msg, &mut self.payload).map_err(|cause| BagError::Cdr {
            topic: topic.to_string(),
            cause,
        })?;
        write_message(&mut self.mcap, &self.name, entry, &self.payload, stamp_ns)?;
        self.messages_written += 1;
        Ok(())
    }

    /// Writes an already encoded CDR payload (encapsulation header included) on an added topic.
    pub fn write_cdr(&mut self, topic: &str, cdr: &[u8], stamp_ns: u64) -> Result<(), BagError> {
        let Some(&number) = self.topic_numbers.get(topic) else {
            return Err(BagError::UnknownTopic(topic.to_string()));
        };
        self.write_cdr_numbered(number, cdr, stamp_ns)
    }

    /// [`write_cdr`](Self::write_cdr) on the topic numbered `number` by
    /// [`register`](Self::register): the writer thread's path, without a lookup by name.
    pub(super) fn write_cdr_numbered(
        &mut self,
        number: usize,
        cdr: &[u8],
        stamp_ns: u64,
    ) -> Result<(), BagError> {
        let Some(entry) = self.topics.get_mut(number) else {
            return Err(BagError::UnknownTopic(format!("number {number}")));
        };
        write_message(&mut self.mcap, &self.name, entry, cdr, stamp_ns)?;
        self.messages_written += 1;
        Ok(())
    }

    /// Closes the current chunk (with its message indexes) and flushes the stream, so a crash
    /// after this loses only messages written later. Never called by the writer itself: the
    /// live node calls it on a timer, replay never does, which keeps replays deterministic.
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.mcap
            .flush()
            .map_err(self.mcap_error("flushing".to_string()))
    }

    /// Messages written so far.
    pub fn messages_written(&self) -> u64 {
        self.messages_written
    }

    /// Writes the summary (schemas, channels, statistics, chunk indexes), footer and end magic,
    /// flushes, and returns the stream.
    pub fn finish(mut self) -> Result<W, BagError> {
        self.mcap
            .finish()
            .map_err(self.mcap_error("writing the summary".to_string()))?;
        let mut out = self.mcap.into_inner();
        let name = std::mem::take(&mut self.name);
        out.flush().map_err(|cause| BagError::Mcap {
            context: format!("{name}: flushing"),
            cause: cause.into(),
        })?;
        Ok(out)
    }
}

/// One message record on `entry`'s channel, log time = publish time = `stamp_ns`.
fn write_message<W: Write + Seek>(
    mcap: &mut mcap::Writer<W>,
    name: &str,
    entry: &mut Topic,
    cdr: &[u8],
    stamp_ns: u64,
) -> Result<(), BagError> {
    let header = MessageHeader {
        channel_id: entry.channel_id,
        sequence: entry.next_sequence,
        log_time: stamp_ns,
        publish_time: stamp_ns,
    };
    entry.next_sequence = entry.next_sequence.wrapping_add(1);
    mcap.write_to_known_channel(&header, cdr)
        .map_err(|cause| BagError::Mcap {
            // (Formatted only on failure: the path is hot.)
            context: format!("{name}: writing a message on {}", entry.name),
            cause,
        })
}

/// A topic to register, as `add_topic`, `add_topic_raw` and `add_topic_like` of both writers
/// describe it (the threaded writer sends it to its thread).
pub(super) struct TopicSpec {
    pub(super) topic: String,
    pub(super) type_name: String,
    /// (encoding, data).
    pub(super) schema: Option<(String, Vec<u8>)>,
    pub(super) message_encoding: String,
    pub(super) metadata: BTreeMap<String, String>,
}

impl TopicSpec {
    /// Messages of type `T` (its schema text, ROS 2 CDR), offered with `qos`.
    pub(super) fn of<T: RosMessage>(topic: &str, qos: &QosProfile) -> Self {
        Self::raw(
            topic,
            T::TYPE_NAME,
            T::SCHEMA_TEXT,
            &schema::channel_metadata::<T>(qos),
        )
    }

    /// A ROS 2 CDR type known by name, schema text and channel metadata.
    pub(super) fn raw(
        topic: &str,
        type_name: &str,
        schema_text: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Self {
        Self {
            topic: topic.to_string(),
            type_name: type_name.to_string(),
            schema: Some((
                schema::SCHEMA_ENCODING.to_string(),
                schema_text.as_bytes().to_vec(),
            )),
            message_encoding: schema::MESSAGE_ENCODING.to_string(),
            metadata: metadata.clone(),
        }
    }

    /// The schema, encodings and metadata of a channel read from another file.
    pub(super) fn like(channel: &ChannelInfo) -> Self {
        Self {
            topic: channel.topic.clone(),
            type_name: channel.schema_name().to_string(),
            schema: channel
                .schema
                .as_ref()
                .map(|s| (s.encoding.clone(), s.data.clone())),
            message_encoding: channel.message_encoding.clone(),
            metadata: channel.metadata.clone(),
        }
    }
}
