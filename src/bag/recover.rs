//! Salvage a truncated recording: every complete message, with the same schemas, channels
//! (ids, topics, metadata), metadata records and profile, rewritten into a complete MCAP file.

use std::fmt;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};

use mcap::records::MessageHeader;

use super::BagError;
use super::reader::{BagReader, Truncation};
use super::writer::{CHUNK_SIZE_BYTES, LIBRARY};

/// What [`recover`] did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecoverReport {
    pub messages: u64,
    pub channels: usize,
    pub schemas: usize,
    pub metadata_records: usize,
    pub input_bytes: u64,
    /// `None` when the input was complete (it is rewritten all the same).
    pub truncation: Option<Truncation>,
}

impl fmt::Display for RecoverReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "recovered {} messages on {} channels ({} schemas, {} metadata records) from {} input bytes; ",
            self.messages, self.channels, self.schemas, self.metadata_records, self.input_bytes
        )?;
        match &self.truncation {
            Some(truncation) => write!(f, "input: {truncation}"),
            None => write!(f, "the input was complete"),
        }
    }
}

/// Reads `input` (tolerating truncation) and writes a complete copy to `output`.
pub fn recover(input: &Path, output: &Path) -> Result<RecoverReport, BagError> {
    if let (Ok(a), Ok(b)) = (input.canonicalize(), output.canonicalize())
        && a == b
    {
        return Err(BagError::OutputIsInput(PathBuf::from(output)));
    }
    let bytes = std::fs::read(input).map_err(|cause| BagError::Io {
        path: PathBuf::from(input),
        cause,
    })?;
    let reader = BagReader::from_bytes(bytes, &input.display().to_string())?;
    let file = File::create(output).map_err(|cause| BagError::Io {
        path: PathBuf::from(output),
        cause,
    })?;
    let mut out = BufWriter::new(file);
    let report = rewrite(&reader, &mut out, &output.display().to_string())?;
    out.flush().map_err(|cause| BagError::Io {
        path: PathBuf::from(output),
        cause,
    })?;
    Ok(report)
}

/// [`recover`] in memory: returns the report and the new file's bytes.
pub fn recover_bytes(input: Vec<u8>, name: &str) -> Result<(RecoverReport, Vec<u8>), BagError> {
    let reader = BagReader::from_bytes(input, name)?;
    let mut out = std::io::Cursor::new(Vec::new());
    let report = rewrite(&reader, &mut out, "recovered output")?;
    Ok((report, out.into_inner()))
}

fn rewrite<W: Write + Seek>(
    reader: &BagReader,
    out: W,
    out_name: &str,
) -> Result<RecoverReport, BagError> {
    let err = |what: &str| {
        let context = format!("{out_name}: {what}");
        move |cause| BagError::Mcap { context, cause }
    };
    let mut writer = mcap::WriteOptions::new()
        .profile(reader.profile())
        .library(LIBRARY)
        .compression(Some(mcap::Compression::Zstd))
        .chunk_size(Some(CHUNK_SIZE_BYTES))
        .compression_threads(0)
        .create(out)
        .map_err(err("writing the header"))?;
    let mut schema_ids = std::collections::BTreeSet::new();
    for channel in reader.channels().values() {
        let schema_id = match &channel.schema {
            Some(schema) => {
                if schema_ids.insert(schema.id) {
                    writer
                        .add_schema_with_id(schema.id, &schema.name, &schema.encoding, &schema.data)
                        .map_err(err(&format!("adding schema {}", schema.name)))?;
                }
                schema.id
            }
            None => 0,
        };
        writer
            .add_channel_with_id(
                channel.id,
                schema_id,
                &channel.topic,
                &channel.message_encoding,
                &channel.metadata,
            )
            .map_err(err(&format!("adding channel {}", channel.topic)))?;
    }
    for metadata in reader.metadata() {
        writer
            .write_metadata(metadata)
            .map_err(err(&format!("writing metadata `{}`", metadata.name)))?;
    }
    let mut messages = 0u64;
    for message in reader.messages() {
        let message = message?;
        let header = MessageHeader {
            channel_id: message.channel.id,
            sequence: message.sequence,
            log_time: message.log_time_ns,
            publish_time: message.publish_time_ns,
        };
        writer
            .write_to_known_channel(&header, &message.data)
            .map_err(err(&format!(
                "writing a message on {}",
                message.channel.topic
            )))?;
        messages += 1;
    }
    writer.finish().map_err(err("writing the summary"))?;
    drop(writer);
    Ok(RecoverReport {
        messages,
        channels: reader.channels().len(),
        schemas: schema_ids.len(),
        metadata_records: reader.metadata().len(),
        input_bytes: reader.file_len(),
        truncation: reader.truncation().cloned(),
    })
}
