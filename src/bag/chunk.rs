//! One chunk record decoded by the mcap crate's sans-io `LinearReader`, all or nothing: its
//! CRC is checked before any record inside it is used (`prevalidate_chunk_crcs`) and no
//! record may claim more than [`RECORD_LENGTH_LIMIT`] bytes.

use std::sync::Arc;

use mcap::records::{MessageHeader, Record, op};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use super::error::ChunkDamage;
use super::message::{Catalogue, ChannelInfo};
use super::source::RECORD_HEADER_LEN;

/// The most bytes one record (a chunk: compressed and uncompressed) may claim. Far above any
/// chunk a recorder writes (hodyn: ≤ 1 MiB; rosbag2: its chunk size plus one message), it
/// bounds what a damaged length field can make the reader allocate.
pub(super) const RECORD_LENGTH_LIMIT: usize = 1 << 30;

/// Decodes the chunk whose record body is `body`, with the schemas and channels of
/// `catalogue` (those defined before it). Calls `on_message` for each message in file order;
/// returns the catalogue with the chunk's own definitions added. Nothing of a chunk that
/// fails is kept by the caller, so `on_message` may have seen part of it.
pub(super) fn decode_chunk(
    body: &[u8],
    catalogue: &Catalogue,
    mut on_message: impl FnMut(&Arc<ChannelInfo>, MessageHeader, &[u8]),
) -> Result<Catalogue, ChunkDamage> {
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_skip_start_magic(true)
            .with_skip_end_magic(true)
            .with_prevalidate_chunk_crcs(true)
            .with_record_length_limit(RECORD_LENGTH_LIMIT),
    );
    let total = RECORD_HEADER_LEN + body.len();
    let buffer = reader.insert(total);
    buffer[0] = op::CHUNK;
    buffer[1..RECORD_HEADER_LEN].copy_from_slice(&(body.len() as u64).to_le_bytes());
    buffer[RECORD_HEADER_LEN..].copy_from_slice(body);
    reader.notify_read(total);
    let mut catalogue = catalogue.clone();
    while let Some(event) = reader.next_event() {
        match event.map_err(ChunkDamage::Mcap)? {
            // Everything is in: a request for more means the chunk is over.
            LinearReadEvent::ReadRequest(_) => reader.notify_read(0),
            LinearReadEvent::Record { opcode, data } => {
                match mcap::read::parse_record(opcode, data).map_err(ChunkDamage::Mcap)? {
                    Record::Schema { header, data } => catalogue.add_schema(header, &data),
                    Record::Channel(channel) => catalogue.add_channel(channel),
                    Record::Message { header, data } => {
                        let channel = catalogue
                            .channels
                            .get(&header.channel_id)
                            .ok_or(ChunkDamage::UnknownChannel(header.channel_id))?;
                        on_message(channel, header, &data);
                    }
                    _ => {}
                }
            }
        }
    }
    Ok(catalogue)
}
