//! MCAP recording and reading in rosbag2's `ros2` profile.
//!
//! - [`BagWriter`]: schemas/channels as rosbag2 writes them ([`schema`]), chunks (zstd by
//!   default; lz4 or none, and the chunk size, by [`WriteOptions`]) written single-threaded and
//!   closed by [`BagWriter::flush`], message indexes, statistics, summary. It never reads the
//!   clock: the same calls give byte-identical files.
//! - [`ThreadedBagWriter`]: the same writer on a thread of its own, fed batches of encoded
//!   messages, with a [`Policy`]: block (replay: the MCAP write overlaps the pipeline; the same
//!   bytes come out) or drop-and-count with a flush interval (live recording: never waits).
//! - [`BagReader`]: messages in log-time order, from the summary's index when the file is
//!   complete, otherwise by a linear scan (mcap's sans-io `LinearReader`) that skips damaged
//!   chunks, keeps every complete one and reports where and how the file was cut
//!   ([`Truncation`]). Its parts: `source` (the bytes), `scan` (the linear scan), `chunk`
//!   (one chunk, all or nothing), `messages` (the log-time merge).
//! - [`recover()`]: rewrite what a truncated recording still holds into a complete file.

mod chunk;
pub mod error;
pub mod message;
mod messages;
pub mod reader;
pub mod recover;
mod scan;
pub mod schema;
mod source;
pub mod threaded;
pub mod writer;
mod writer_thread;

pub use error::{BagError, ChunkDamage, Damage, RecordError};
pub use messages::Messages;
pub use reader::{BagMessage, BagReader, ChannelInfo, ReadMode, SchemaInfo, Truncation};
pub use recover::{RecoverReport, recover, recover_bytes};
pub use schema::{Durability, QosProfile, Reliability};
pub use threaded::{Policy, ThreadedBagWriter, ThreadedOptions, WriterStats};
pub use writer::{BagWriter, Compression, UnknownCompression, WriteOptions};
