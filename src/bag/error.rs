//! The errors of the bag module. Each names the file, topic or record concerned, and carries
//! its cause in its own message rather than as `source()`, so a caller that prints the chain
//! (anyhow's `{:#}`) or only the top error (`{}`) sees every cause exactly once.

use std::path::PathBuf;

use crate::msgs::CdrError;

/// An error and its chain of sources on one line (mcap's I/O variant hides the io::Error in
/// its source).
pub(crate) fn with_sources(err: &dyn std::error::Error) -> String {
    let mut text = err.to_string();
    let mut source = err.source();
    while let Some(cause) = source {
        text.push_str(": ");
        text.push_str(&cause.to_string());
        source = cause.source();
    }
    text
}

/// Errors of the bag module.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{path}: {cause}")]
    Io {
        path: PathBuf,
        cause: std::io::Error,
    },
    #[error(
        "{source_name}: not an MCAP file: it does not start with the MCAP magic bytes \
         ({file_len} bytes long)"
    )]
    NotMcap { source_name: String, file_len: u64 },
    #[error("{context}: {}", with_sources(cause))]
    Mcap {
        context: String,
        cause: mcap::McapError,
    },
    #[error("{source_name}: damaged at byte {offset}: {damage}")]
    Corrupt {
        source_name: String,
        offset: u64,
        damage: Damage,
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
    #[error("{0}: the MCAP writer thread panicked")]
    WriterPanicked(PathBuf),
    #[error("refusing to overwrite the input {0}: give a different output path")]
    OutputIsInput(PathBuf),
}

/// What is wrong at a damaged place of a file ([`BagError::Corrupt`]).
#[derive(Debug, thiserror::Error)]
pub enum Damage {
    #[error("metadata record `{name}`: the index points at a {found} record")]
    MetadataIndexMismatch { name: String, found: String },
    #[error("metadata record `{0}`: the index points beyond the end of the file")]
    MetadataIndexOutside(String),
    #[error("metadata record `{name}`: {cause}")]
    MetadataRecord { name: String, cause: RecordError },
    #[error("reading it again failed: {0}")]
    Reread(std::io::Error),
    #[error("chunk no longer decodes: {0}")]
    ChunkNoLongerDecodes(ChunkDamage),
    #[error("message record no longer parses")]
    MessageNoLongerParses,
    #[error("message for unknown channel {0}")]
    UnknownChannel(u16),
    #[error("reading {length} chunk bytes failed: {cause}")]
    ChunkRead {
        length: usize,
        cause: std::io::Error,
    },
    #[error("the index points at {0} chunk bytes beyond the end of the file")]
    ChunkOutside(usize),
}

/// Why one record could not be read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    #[error("{0}")]
    Io(std::io::Error),
    #[error("{}", with_sources(.0))]
    Parse(mcap::McapError),
}

/// Why a chunk was skipped: it does not decompress, its CRC does not match, a record inside
/// does not parse, or a message names a channel defined nowhere before it.
#[derive(Debug, thiserror::Error)]
pub enum ChunkDamage {
    #[error("{}", with_sources(.0))]
    Mcap(mcap::McapError),
    #[error("message for unknown channel {0}")]
    UnknownChannel(u16),
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error as _;

    /// Each cause is in the message once and not again as a source, so a chain printer
    /// (`a: b: c`) cannot repeat it.
    #[test]
    fn causes_are_told_once() {
        let io = BagError::Io {
            path: PathBuf::from("/x/out.mcap"),
            cause: std::io::Error::other("disk full"),
        };
        let mcap = BagError::Mcap {
            context: "/x/out.mcap: flushing".into(),
            cause: mcap::McapError::Io(std::io::Error::other("disk full")),
        };
        let chunk = BagError::Corrupt {
            source_name: "in.mcap".into(),
            offset: 42,
            damage: Damage::ChunkNoLongerDecodes(ChunkDamage::UnknownChannel(3)),
        };
        for err in [io, mcap, chunk] {
            let text = err.to_string();
            assert!(err.source().is_none(), "{text}");
            let cause = if text.contains("channel") {
                "unknown channel 3"
            } else {
                "disk full"
            };
            assert_eq!(text.matches(cause).count(), 1, "{text}");
        }
    }
}
