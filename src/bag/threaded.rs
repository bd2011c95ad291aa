//! [`ThreadedBagWriter`]: a [`BagWriter`] on its own thread, for replay. The caller encodes
//! messages (CDR) into batches; a thread owns the MCAP writer (records, zstd chunks,
//! single-threaded zstd as in [`BagWriter`]) and makes exactly the calls the caller would have
//! made on a [`BagWriter`], in the same order: the file is byte-identical to the synchronous
//! path's. Batches (one byte buffer + a list of records) come back on a return channel, so
//! once they have grown the hot path allocates nothing; at most [`BATCHES`] exist, which
//! bounds memory and makes the caller wait when the writer falls behind (nothing is dropped).
//!
//! The live recorder (`ros::recorder`) keeps its own thread: it must never block (it drops
//! and counts when full), flushes on a wall-clock timer and stops at the first error while
//! the node goes on, none of which a replay wants.
//!
//! Errors: conflicts and unknown topics are found on the caller's side, as [`BagWriter`]
//! finds them. An error on the writer thread (I/O, mcap) stops it; the next call that hands
//! it work, or [`finish`](ThreadedBagWriter::finish), returns that same [`BagError`] (it names
//! the file), once; calls after that return [`BagError::WriterStopped`].

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::thread::JoinHandle;

use super::BagError;
use super::reader::ChannelInfo;
use super::schema::QosProfile;
use super::writer::{BagWriter, TopicSpec};
use crate::msgs::{self, RosMessage};

/// Batches in existence (being filled, queued, being written). Four keep both threads busy
/// while one is written and one is filled, with slack for uneven message sizes.
pub const BATCHES: usize = 4;

/// A batch is handed over once its payload bytes reach this size (or it holds
/// [`BATCH_RECORDS`] records): large enough that the channel's cost (a few hundred ns per hand
/// over) is negligible per message, small enough to stay in cache (L2 is ≥ 1 MiB here).
pub const BATCH_BYTES: usize = 128 * 1024;

/// See [`BATCH_BYTES`].
pub const BATCH_RECORDS: usize = 1024;

enum Record {
    Topic(Box<TopicSpec>),
    /// A message on topic number `topic` (order of registration) whose payload is
    /// `bytes[previous message's end..end]`.
    Message {
        topic: u32,
        stamp_ns: u64,
        end: usize,
    },
}

#[derive(Default)]
struct Batch {
    bytes: Vec<u8>,
    records: Vec<Record>,
}

impl Batch {
    fn is_full(&self) -> bool {
        self.bytes.len() >= BATCH_BYTES || self.records.len() >= BATCH_RECORDS
    }

    fn clear(&mut self) {
        self.bytes.clear();
        self.records.clear();
    }
}

/// The caller's view of a registered topic.
struct KnownTopic {
    name: String,
    type_name: String,
}

/// A [`BagWriter`] run on a thread of its own; the same methods, the same file.
pub struct ThreadedBagWriter<W: Write + Seek + Send + 'static> {
    topics: Vec<KnownTopic>,
    batch: Batch,
    to_writer: Option<SyncSender<Batch>>,
    spare: Receiver<Batch>,
    thread: Option<JoinHandle<Result<W, BagError>>>,
    /// Set once the writer thread's error has been returned.
    stopped: bool,
    messages_queued: u64,
    /// For error messages (the path).
    name: String,
}

impl ThreadedBagWriter<BufWriter<File>> {
    /// Creates (truncates) `path` and starts the writer thread.
    pub fn create(path: &Path) -> Result<Self, BagError> {
        let name = path.display().to_string();
        Self::start(BagWriter::create(path)?, name)
    }
}

impl<W: Write + Seek + Send + 'static> ThreadedBagWriter<W> {
    /// A threaded writer onto any seekable stream (e.g. `Cursor<Vec<u8>>`).
    pub fn new(out: W) -> Result<Self, BagError> {
        Self::start(BagWriter::new(out)?, "MCAP output".to_string())
    }

    fn start(writer: BagWriter<W>, name: String) -> Result<Self, BagError> {
        let (to_writer, from_caller) = mpsc::sync_channel::<Batch>(BATCHES);
        let (to_caller, spare) = mpsc::sync_channel::<Batch>(BATCHES);
        for _ in 1..BATCHES {
            // (Cannot fail: the receiver is alive and the channel has room for all.)
            let _ = to_caller.send(Batch::default());
        }
        let thread = std::thread::Builder::new()
            .name("hodyn-bag-writer".into())
            .spawn(move || write_loop(writer, &from_caller, &to_caller))
            .map_err(|source| BagError::Io {
                path: PathBuf::from(&name),
                source,
            })?;
        Ok(Self {
            topics: Vec::new(),
            batch: Batch::default(),
            to_writer: Some(to_writer),
            spare,
            thread: Some(thread),
            stopped: false,
            messages_queued: 0,
            name,
        })
    }

    /// As [`BagWriter::add_topic`].
    pub fn add_topic<T: RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
    ) -> Result<(), BagError> {
        self.register(TopicSpec::of::<T>(topic, qos))
    }

    /// As [`BagWriter::add_topic_raw`].
    pub fn add_topic_raw(
        &mut self,
        topic: &str,
        type_name: &str,
        schema_text: &str,
        metadata: &BTreeMap<String, String>,
    ) -> Result<(), BagError> {
        self.register(TopicSpec::raw(topic, type_name, schema_text, metadata))
    }

    /// As [`BagWriter::add_topic_like`].
    pub fn add_topic_like(&mut self, channel: &ChannelInfo) -> Result<(), BagError> {
        self.register(TopicSpec::like(channel))
    }

    /// Checks the topic as `BagWriter::register` does (same type: no-op; another: error) and
    /// queues its registration.
    fn register(&mut self, spec: TopicSpec) -> Result<(), BagError> {
        if let Some(existing) = self.topics.iter().find(|t| t.name == spec.topic) {
            if existing.type_name == spec.type_name {
                return Ok(());
            }
            return Err(BagError::TopicTypeConflict {
                topic: spec.topic,
                registered: existing.type_name.clone(),
                requested: spec.type_name,
            });
        }
        self.topics.push(KnownTopic {
            name: spec.topic.clone(),
            type_name: spec.type_name.clone(),
        });
        self.batch.records.push(Record::Topic(Box::new(spec)));
        self.hand_over_if_full()
    }

    fn topic_index(&self, topic: &str) -> Option<usize> {
        self.topics.iter().position(|t| t.name == topic)
    }

    /// As [`BagWriter::write`]: encodes `msg` here, the writer thread writes it.
    pub fn write<T: RosMessage>(
        &mut self,
        topic: &str,
        msg: &T,
        stamp_ns: u64,
    ) -> Result<(), BagError> {
        let index = match self.topic_index(topic) {
            Some(index) => index,
            None => {
                self.add_topic::<T>(topic, &QosProfile::RELIABLE)?;
                self.topics.len() - 1
            }
        };
        let known = &self.topics[index];
        if known.type_name != T::TYPE_NAME {
            return Err(BagError::TopicTypeConflict {
                topic: topic.to_string(),
                registered: known.type_name.clone(),
                requested: T::TYPE_NAME.to_string(),
            });
        }
        let start = self.batch.bytes.len();
        if let Err(cause) = msgs::encode_cdr_into(msg, &mut self.batch.bytes) {
            self.batch.bytes.truncate(start);
            return Err(BagError::Cdr {
                topic: topic.to_string(),
                cause,
            });
        }
        self.push_message(index, stamp_ns)
    }

    /// As [`BagWriter::write_cdr`]: copies the payload into the batch.
    pub fn write_cdr(&mut self, topic: &str, cdr: &[u8], stamp_ns: u64) -> Result<(), BagError> {
        let Some(index) = self.topic_index(topic) else {
            return Err(BagError::UnknownTopic(topic.to_string()));
        };
        self.batch.bytes.extend_from_slice(cdr);
        self.push_message(index, stamp_ns)
    }

    fn push_message(&mut self, index: usize, stamp_ns: u64) -> Result<(), BagError> {
        // Topic numbers fit: mcap channel ids are u16.
        self.batch.records.push(Record::Message {
            topic: index as u32,
            stamp_ns,
            end: self.batch.bytes.len(),
        });
        self.messages_queued += 1;
        self.hand_over_if_full()
    }

    /// Messages handed to the writer so far (written once [`finish`](Self::finish) returns).
    pub fn messages_written(&self) -> u64 {
        self.messages_queued
    }

    fn hand_over_if_full(&mut self) -> Result<(), BagError> {
        if self.batch.is_full() {
            self.hand_over()?;
        }
        Ok(())
    }

    /// Sends the current batch to the writer thread and takes a spare one (waiting for it
    /// when all are in use: back pressure, never loss).
    fn hand_over(&mut self) -> Result<(), BagError> {
        if self.stopped {
            return Err(BagError::WriterStopped(self.name.clone()));
        }
        let Some(to_writer) = &self.to_writer else {
            return Err(BagError::WriterStopped(self.name.clone()));
        };
        let spare = match self.spare.recv() {
            Ok(spare) => spare,
            // The writer thread has ended: it failed.
            Err(_) => return Err(self.thread_error()),
        };
        let full = std::mem::replace(&mut self.batch, spare);
        if to_writer.send(full).is_err() {
            return Err(self.thread_error());
        }
        Ok(())
    }

    /// The writer thread's result once it has ended early (an error).
    fn thread_error(&mut self) -> BagError {
        self.stopped = true;
        self.to_writer = None;
        match self.join() {
            Err(err) => err,
            Ok(_) => BagError::WriterStopped(self.name.clone()),
        }
    }

    fn join(&mut self) -> Result<W, BagError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(BagError::Io {
                path: PathBuf::from(&self.name),
                source: std::io::Error::other("the MCAP writer thread panicked"),
            }),
            None => Err(BagError::WriterStopped(self.name.clone())),
        }
    }

    /// Writes what is queued, then (on the writer thread) the summary, footer and end magic;
    /// returns the stream. The first error of the writer thread, if not returned before.
    pub fn finish(mut self) -> Result<W, BagError> {
        if self.stopped {
            return Err(BagError::WriterStopped(self.name.clone()));
        }
        if let Some(to_writer) = self.to_writer.take() {
            let last = std::mem::take(&mut self.batch);
            // A failed send means the thread has ended with an error: join says which.
            let _ = to_writer.send(last);
        }
        self.stopped = true;
        self.join()
    }
}

impl<W: Write + Seek + Send + 'static> Drop for ThreadedBagWriter<W> {
    /// Dropped without `finish` (an error elsewhere): the thread writes what it has, finishes
    /// the file as mcap's own drop does, and is joined.
    fn drop(&mut self) {
        if let Some(to_writer) = self.to_writer.take() {
            let _ = to_writer.send(std::mem::take(&mut self.batch));
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

/// The writer thread: replays each batch's records on `writer` in order, returns the batch,
/// finishes the file when the caller hangs up. Stops at the first error (dropping the channels
/// tells the caller).
fn write_loop<W: Write + Seek>(
    mut writer: BagWriter<W>,
    from_caller: &Receiver<Batch>,
    to_caller: &SyncSender<Batch>,
) -> Result<W, BagError> {
    let mut topic_names: Vec<String> = Vec::new();
    while let Ok(mut batch) = from_caller.recv() {
        let mut start = 0;
        for record in batch.records.drain(..) {
            match record {
                Record::Topic(spec) => {
                    writer.register(&spec)?;
                    topic_names.push(spec.topic);
                }
                Record::Message {
                    topic,
                    stamp_ns,
                    end,
                } => {
                    let name = &topic_names[topic as usize];
                    writer.write_cdr(name, &batch.bytes[start..end], stamp_ns)?;
                    start = end;
                }
            }
        }
        batch.clear();
        // The caller may have finished (no more spares wanted): not an error.
        let _ = to_caller.send(batch);
    }
    writer.finish()
}
