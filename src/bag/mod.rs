//! MCAP recording and reading in rosbag2's `ros2` profile.
//!
//! - [`BagWriter`]: schemas/channels as rosbag2 writes them ([`schema`]), zstd chunks written
//!   single-threaded and closed by [`BagWriter::flush`], message indexes, statistics, summary.
//!   It never reads the clock: the same calls give byte-identical files.
//! - [`BagReader`]: messages in log-time order, from the summary's index when the file is
//!   complete, otherwise by a linear scan that keeps every complete chunk and reports where
//!   and how the file was cut ([`Truncation`]).
//! - [`ThreadedBagWriter`]: the same writer on a thread of its own, fed batches of encoded
//!   messages (replay: the MCAP write overlaps the pipeline; the same bytes come out).
//! - [`recover()`]: rewrite what a truncated recording still holds into a complete file.

pub mod reader;
pub mod recover;
pub mod schema;
pub mod threaded;
pub mod writer;

use std::path::PathBuf;

pub use reader::{BagMessage, BagReader, ChannelInfo, ReadMode, SchemaInfo, Truncation};
pub use recover::{RecoverReport, recover, recover_bytes};
pub use schema::{Durability, QosProfile, Reliability};
pub use threaded::ThreadedBagWriter;
pub use writer::BagWriter;

use crate::msgs::CdrError;

/// An error and its chain of sources on one line (mcap's I/O variant hides the io::Error in
/// its source). Errors here keep their causes in the message rather than as `source()`, so a
/// chain-printing caller (anyhow's `{:#}`) does not repeat them.
fn with_sources(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

/// Errors of the bag module; each names the file, topic or record concerned.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// (`source` is both in the message and the error source: print with `{}` or flatten before
    /// chaining, as `hodyn recover` does, to avoid seeing it twice.)
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{source_name}: not an MCAP file: {reason}")]
    NotMcap { source_name: String, reason: String },
    #[error("{context}: {}", with_sources(cause))]
    Mcap {
        context: String,
        cause: mcap::McapError,
    },
    #[error("{source_name}: damaged at byte {offset}: {reason}")]
    Corrupt {
        source_name: String,
        offset: u64,
        reason: String,
    },
    #[error("topic {topic}: {cause}")]
    Cdr { topic: String, cause: CdrError },
    #[error("topic {topic}: messages are {found}, not {expected}")]
    TypeMismatch {
        topic: String,
        expected: String,
        found: String,
    },
    #[error("topic {topic}: message encoding is `{found}`, not `cdr`")]
    NotCdr { topic: String, found: String },
    #[error("topic {topic} was added as {registered}, cannot write {requested} to it")]
    TopicTypeConflict {
        topic: String,
        registered: String,
        requested: String,
    },
    #[error("topic {0} was not added to the writer")]
    UnknownTopic(String),
    #[error("{0}: not written: the writer thread stopped at an earlier error (reported before)")]
    WriterStopped(String),
    #[error("refusing to overwrite the input {0}: give a different output path")]
    OutputIsInput(PathBuf),
}
