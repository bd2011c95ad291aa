//! The iterator over a [`BagReader`]'s messages, in log-time order: through mcap's sans-io
//! indexed reader for a complete file, by a merge over the usable units the scan found for a
//! truncated one.

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use mcap::records::Record;
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader};

use super::chunk::decode_chunk;
use super::error::{BagError, Damage};
use super::message::BagMessage;
use super::reader::{BagReader, Content};
use super::scan::Unit;
use super::source::RECORD_HEADER_LEN;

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
pub(super) struct LinearMessages<'a> {
    units: &'a [Unit],
    /// first_after[u]: the smallest first log time of units u.. (a unit is loaded once a
    /// message no later than it is next).
    first_after: Vec<u64>,
    next_unit: usize,
    next_order: u64,
    pending: BinaryHeap<Reverse<Pending>>,
}

impl<'a> LinearMessages<'a> {
    pub(super) fn new(units: &'a [Unit]) -> Self {
        let mut first_after = vec![u64::MAX; units.len() + 1];
        for (u, unit) in units.iter().enumerate().rev() {
            first_after[u] = first_after[u + 1].min(unit.first_log_time_ns);
        }
        Self {
            units,
            first_after,
            next_unit: 0,
            next_order: 0,
            pending: BinaryHeap::new(),
        }
    }
}

pub(super) enum MessagesInner<'a> {
    Linear(Box<LinearMessages<'a>>),
    Indexed(Box<IndexedReader>),
    Failed(Option<BagError>),
}

/// Iterator over a [`BagReader`]'s messages. After an error it ends.
pub struct Messages<'a> {
    pub(super) reader: &'a BagReader,
    pub(super) inner: MessagesInner<'a>,
}

impl BagReader {
    /// Every message in log-time order (file order among equal log times).
    pub fn messages(&self) -> Messages<'_> {
        let inner = match &self.content {
            Content::Linear { units, .. } => {
                MessagesInner::Linear(Box::new(LinearMessages::new(units)))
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

    fn corrupt(&self, offset: u64, damage: Damage) -> BagError {
        BagError::Corrupt {
            source_name: self.name.clone(),
            offset,
            damage,
        }
    }

    /// The messages of one usable unit of a truncated file (checked by the scan).
    fn unit_messages(&self, unit: &Unit) -> Result<Vec<BagMessage>, BagError> {
        let corrupt = |damage| self.corrupt(unit.offset, damage);
        let bytes = self
            .source
            .read_at(unit.offset, unit.length as usize)
            .map_err(|e| corrupt(Damage::Reread(e)))?;
        let body = &bytes[RECORD_HEADER_LEN..];
        if unit.chunk {
            let mut messages = Vec::new();
            decode_chunk(body, &self.catalogue, |channel, header, data| {
                messages.push(BagMessage {
                    channel: channel.clone(),
                    sequence: header.sequence,
                    log_time_ns: header.log_time,
                    publish_time_ns: header.publish_time,
                    data: data.to_vec(),
                });
            })
            .map_err(|e| corrupt(Damage::ChunkNoLongerDecodes(e)))?;
            return Ok(messages);
        }
        match mcap::read::parse_record(bytes[0], body) {
            Ok(Record::Message { header, data }) => {
                match self.catalogue.channels.get(&header.channel_id) {
                    Some(channel) => Ok(vec![BagMessage {
                        channel: channel.clone(),
                        sequence: header.sequence,
                        log_time_ns: header.log_time,
                        publish_time_ns: header.publish_time,
                        data: data.into_owned(),
                    }]),
                    None => Err(corrupt(Damage::UnknownChannel(header.channel_id))),
                }
            }
            _ => Err(corrupt(Damage::MessageNoLongerParses)),
        }
    }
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

    fn next_indexed(&mut self) -> Option<Result<BagMessage, BagError>> {
        let reader = self.reader;
        let MessagesInner::Indexed(indexed) = &mut self.inner else {
            return None;
        };
        loop {
            let event = match indexed.next_event()? {
                Ok(event) => event,
                Err(cause) => {
                    return self.fail(BagError::Mcap {
                        context: format!("{}: reading indexed messages", reader.name),
                        cause,
                    });
                }
            };
            match event {
                IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    let in_file = offset
                        .checked_add(length as u64)
                        .is_some_and(|end| end <= reader.source.len());
                    let chunk = match in_file.then(|| reader.source.read_at(offset, length)) {
                        Some(Ok(chunk)) => chunk,
                        Some(Err(cause)) => {
                            let damage = Damage::ChunkRead { length, cause };
                            return self.fail(reader.corrupt(offset, damage));
                        }
                        None => {
                            let damage = Damage::ChunkOutside(length);
                            return self.fail(reader.corrupt(offset, damage));
                        }
                    };
                    if let Err(cause) = indexed.insert_chunk_record_data(offset, &chunk) {
                        return self.fail(BagError::Mcap {
                            context: format!("{}: chunk at byte {offset}", reader.name),
                            cause,
                        });
                    }
                }
                IndexedReadEvent::Message { header, data } => {
                    let Some(channel) = reader.catalogue.channels.get(&header.channel_id) else {
                        let damage = Damage::UnknownChannel(header.channel_id);
                        return self.fail(reader.corrupt(0, damage));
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

    /// Returns `err` and ends the iteration.
    fn fail(&mut self, err: BagError) -> Option<Result<BagMessage, BagError>> {
        self.inner = MessagesInner::Failed(None);
        Some(Err(err))
    }
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        match &mut self.inner {
            MessagesInner::Linear(_) => self.next_linear(),
            MessagesInner::Indexed(_) => self.next_indexed(),
            MessagesInner::Failed(err) => err.take().map(Err),
        }
    }
}
