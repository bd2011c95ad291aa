//! The linear scan of a file without a usable summary (truncated, damaged or unindexed): the
//! mcap crate's sans-io `LinearReader` walks the records (whole chunks emitted, record
//! lengths bounded); what is left here is hodyn's policy: a chunk that does not decode is
//! skipped and reported, the scan goes on; the file is read up to its cut, which is
//! described.

use mcap::McapError;
use mcap::records::{Record, op};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::chunk::{RECORD_LENGTH_LIMIT, decode_chunk};
use super::message::{Catalogue, Truncation, op_name};
use super::source::{RECORD_HEADER_LEN, Source};

/// Bytes handed to the reader per read request at most (it asks for whole records).
const READ_BLOCK: usize = 1 << 20;

/// A stretch of the data section that the scan found usable: a whole chunk (every record
/// decodes, CRC matches) or one message record outside chunks.
pub(super) struct Unit {
    /// Offset of the record.
    pub(super) offset: u64,
    /// Record length with its opcode and length fields.
    pub(super) length: u64,
    /// Smallest log time of its messages.
    pub(super) first_log_time_ns: u64,
    pub(super) chunk: bool,
}

/// What the scan found.
#[derive(Default)]
pub(super) struct Scan {
    pub(super) profile: String,
    pub(super) catalogue: Catalogue,
    pub(super) metadata: Vec<mcap::records::Metadata>,
    pub(super) units: Vec<Unit>,
    pub(super) message_count: u64,
    /// `None` when the file is complete and nothing was skipped.
    pub(super) truncation: Option<Truncation>,
}

/// Where the reading stopped, and why.
enum End {
    /// The end magic after the footer: the file is complete.
    Complete,
    /// The reader failed (out of bytes, or a record it refuses) at the current position.
    Failed(McapError),
    /// A record that does not fit hodyn's reading (described).
    Refused(String),
}

/// Scans `source` (which starts with the magic) from the start.
pub(super) fn scan(source: &Source) -> Scan {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_check_finishes_after_end_magic(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT),
    );
    let mut found = Scan::default();
    let mut damaged_chunks = Vec::new();
    let mut data_end_seen = false;
    let mut footer_seen = false;
    // Offset of the next record: the magic, then each record's header and body.
    let mut pos = mcap::MAGIC.len() as u64;
    let mut fed = 0u64;
    let end = loop {
        let Some(event) = reader.next_event() else {
            break End::Complete;
        };
        let (opcode, data) = match event {
            Err(err) => break End::Failed(err),
            Ok(LinearReadEvent::ReadRequest(n)) => {
                let buffer = reader.insert(n.min(READ_BLOCK));
                match source.read_into(fed, buffer) {
                    Ok(read) => {
                        fed += read as u64;
                        reader.notify_read(read);
                    }
                    Err(err) => break End::Refused(format!("reading the file failed: {err}")),
                }
                continue;
            }
            Ok(LinearReadEvent::Record { opcode, data }) => (opcode, data),
        };
        let record_end = pos + (RECORD_HEADER_LEN + data.len()) as u64;
        if opcode == op::CHUNK {
            let mut count = 0u64;
            let mut first = u64::MAX;
            match decode_chunk(data, &found.catalogue, |_, header, _| {
                count += 1;
                first = first.min(header.log_time);
            }) {
                Ok(catalogue) => {
                    // A chunk's definitions count only if all of it decodes.
                    found.catalogue = catalogue;
                    if count > 0 {
                        found.units.push(Unit {
                            offset: pos,
                            length: record_end - pos,
                            first_log_time_ns: first,
                            chunk: true,
                        });
                        found.message_count += count;
                    }
                }
                Err(err) => {
                    tracing::warn!("chunk at byte {pos} skipped: {err}");
                    damaged_chunks.push(format!("chunk at byte {pos} skipped ({err})"));
                }
            }
            pos = record_end;
            continue;
        }
        let record = match mcap::read::parse_record(opcode, data) {
            Ok(record) => record,
            Err(err) => {
                let err = super::error::with_sources(&err);
                break End::Refused(format!(
                    "a {} record that does not parse: {err}",
                    op_name(opcode)
                ));
            }
        };
        match record {
            Record::Header(header) => found.profile = header.profile,
            Record::Schema { header, data } => found.catalogue.add_schema(header, &data),
            Record::Channel(channel) => found.catalogue.add_channel(channel),
            Record::Message { header, .. } => {
                if !found.catalogue.channels.contains_key(&header.channel_id) {
                    break End::Refused(format!(
                        "a Message record for unknown channel {}",
                        header.channel_id
                    ));
                }
                found.units.push(Unit {
                    offset: pos,
                    length: record_end - pos,
                    first_log_time_ns: header.log_time,
                    chunk: false,
                });
                found.message_count += 1;
            }
            Record::Metadata(metadata) => found.metadata.push(metadata),
            Record::DataEnd(_) => data_end_seen = true,
            Record::Footer(_) => footer_seen = true,
            _ => {}
        }
        pos = record_end;
    };
    let cut = match end {
        End::Complete => {
            pos = source.len();
            None
        }
        End::Refused(reason) => Some(reason),
        End::Failed(err) if footer_seen => Some(end_magic_problem(source, pos, &err)),
        End::Failed(err) => Some(describe_cut(source, pos, &err)),
    };
    if cut.is_some() || !damaged_chunks.is_empty() {
        found.truncation = Some(Truncation {
            file_len: source.len(),
            complete_up_to: pos,
            cut: cut.unwrap_or_else(|| "nothing (the file is complete)".to_string()),
            data_section_complete: data_end_seen,
            damaged_chunks,
        });
    }
    found
}

/// What follows a complete footer when the end magic is not all there.
fn end_magic_problem(source: &Source, pos: u64, err: &McapError) -> String {
    let magic_len = mcap::MAGIC.len() as u64;
    match err {
        McapError::BytesAfterEndMagic => format!(
            "{} bytes after the end magic",
            source.len().saturating_sub(pos + magic_len)
        ),
        _ => format!(
            "the end magic after the footer is incomplete ({} of {magic_len} bytes)",
            source.len().saturating_sub(pos).min(magic_len)
        ),
    }
}

/// Why the record at `pos` cannot be read: the reader's error, told with the record's header.
fn describe_cut(source: &Source, pos: u64, err: &McapError) -> String {
    let remaining = source.len().saturating_sub(pos);
    if remaining == 0 {
        return "the file ends after a complete record, before the footer".to_string();
    }
    let (opcode, len) = match source.record_header_at(pos) {
        Ok(Some(header)) => header,
        Ok(None) => {
            return format!(
                "a record header needs {RECORD_HEADER_LEN} bytes, only {remaining} remain"
            );
        }
        Err(err) => return format!("reading a record header failed: {err}"),
    };
    let available = remaining - RECORD_HEADER_LEN as u64;
    if len == u64::MAX && opcode == op::CHUNK {
        return format!(
            "an unfinished Chunk record (placeholder length: the writer stopped before \
             closing it), {available} bytes"
        );
    }
    if len > available {
        return format!(
            "a {} record declares {len} bytes, only {available} remain",
            op_name(opcode)
        );
    }
    format!(
        "a {} record of {len} bytes that cannot be read: {}",
        op_name(opcode),
        super::error::with_sources(err)
    )
}
