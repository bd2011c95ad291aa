//! [`ThreadedBagWriter`]: a [`BagWriter`] on a thread of its own. The caller encodes messages
//! (CDR) into batches; the thread ([`super::writer_thread`]) owns the MCAP writer and makes
//! exactly the calls the caller would have made on a [`BagWriter`], in the same order: the
//! file is byte-identical to the synchronous path's. Batches (one byte buffer + a list of
//! records) are recycled, so once they have grown the caller allocates nothing.
//!
//! A [`Policy`] says what happens when the thread falls behind:
//! - [`Policy::Block`] (replay): at most [`BATCHES`] batches exist; the caller waits for a
//!   free one (back pressure, nothing lost). An error on the thread (I/O, mcap) stops it; the
//!   next call that hands it work, or [`finish`](ThreadedBagWriter::finish), returns that same
//!   [`BagError`] (it names the file), once; calls after that return
//!   [`BagError::WriterStopped`].
//! - [`Policy::DropAndCount`] (live recording): the caller appends to one shared batch that
//!   the thread swaps out when it fills or a flush is due; the caller never waits for the
//!   disk. Beyond [`QUEUE_RECORDS`] queued messages (or [`QUEUE_BYTES`]) a message is dropped
//!   and counted. The first write error stops the writer: it is kept in [`WriterStats`]
//!   (logged once), later messages are ignored, the caller goes on, and `finish` returns it.
//!
//! With a flush interval the thread closes the chunk and flushes the stream at least that
//! often while messages come (live: [`LIVE_FLUSH_INTERVAL`], so a kill loses at most about
//! that much); without one (replay) it never flushes early, which keeps files reproducible.
//!
//! Caller-side errors (topic conflicts, unknown topics, messages that cannot be encoded) are
//! found here, as [`BagWriter`] finds them, and returned at once under either policy.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::mpsc::{self, Receiver, SyncSender};
use std::sync::{Arc, Mutex, PoisonError};
use std::thread::JoinHandle;
use std::time::Duration;

use super::BagError;
use super::reader::ChannelInfo;
use super::schema::QosProfile;
use super::writer::{BagWriter, TopicSpec, WriteOptions};
pub use super::writer_thread::WriterStats;
pub use super::writer_thread::{BATCH_BYTES, BATCH_RECORDS};
use super::writer_thread::{Batch, Record, Thread};
use crate::msgs::{self, RosMessage};

/// Batches in existence under [`Policy::Block`] (being filled, queued, being written). Four
/// keep both threads busy while one is written and one is filled, with slack for uneven
/// message sizes.
pub const BATCHES: usize = 4;

/// Messages that may wait for the thread under [`Policy::DropAndCount`]; beyond this (or
/// [`QUEUE_BYTES`]), messages are dropped and counted.
pub const QUEUE_RECORDS: usize = 65_536;

/// Payload bytes that may wait under [`Policy::DropAndCount`] (see [`QUEUE_RECORDS`]).
pub const QUEUE_BYTES: usize = 64 << 20;

/// The live recorder's flush interval: a kill loses at most about this much of the recording.
pub const LIVE_FLUSH_INTERVAL: Duration = Duration::from_millis(100);

/// What the caller does when the writer thread falls behind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Policy {
    /// Wait for it (back pressure): nothing is lost.
    Block,
    /// Never wait: a message that finds the queue full is dropped and counted.
    DropAndCount,
}

/// How a [`ThreadedBagWriter`] writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ThreadedOptions {
    pub policy: Policy,
    /// Longest time between flushes while messages come (`None`: only at the end).
    pub flush_interval: Option<Duration>,
    /// Chunk compression and size.
    pub write: WriteOptions,
}

impl ThreadedOptions {
    /// Replay: block, never flush early, default chunks (byte-reproducible files).
    pub fn replay() -> Self {
        Self {
            policy: Policy::Block,
            flush_interval: None,
            write: WriteOptions::default(),
        }
    }

    /// Live recording: drop and count, flush every [`LIVE_FLUSH_INTERVAL`], default chunks.
    pub fn live() -> Self {
        Self {
            policy: Policy::DropAndCount,
            flush_interval: Some(LIVE_FLUSH_INTERVAL),
            write: WriteOptions::default(),
        }
    }
}

impl Default for ThreadedOptions {
    fn default() -> Self {
        Self::replay()
    }
}

/// Where the caller's messages go before the thread takes them.
enum Feed {
    /// [`Policy::Block`]: the caller's own batch, handed over full for a spare one.
    Owned {
        batch: Batch,
        to_writer: Option<SyncSender<Batch>>,
        spare: Receiver<Batch>,
    },
    /// [`Policy::DropAndCount`]: one batch shared with the thread, which swaps it out.
    Shared {
        slot: Arc<Mutex<Batch>>,
        wake: Option<SyncSender<()>>,
    },
}

/// The caller's view of a registered topic.
struct KnownTopic {
    name: String,
    type_name: String,
}

/// A [`BagWriter`] run on a thread of its own; the same methods, the same file.
pub struct ThreadedBagWriter<W: Write + Seek + Send + 'static> {
    topics: Vec<KnownTopic>,
    feed: Feed,
    thread: Option<JoinHandle<Result<W, BagError>>>,
    stats: Arc<WriterStats>,
    /// Set once the thread's error has been returned ([`Policy::Block`]).
    stopped: bool,
    messages_queued: u64,
    /// For error messages (the path).
    name: String,
}

impl ThreadedBagWriter<BufWriter<File>> {
    /// Creates (truncates) `path` and starts the writer thread ([`ThreadedOptions::replay`]).
    pub fn create(path: &Path) -> Result<Self, BagError> {
        Self::create_with(path, &ThreadedOptions::replay())
    }

    /// Creates (truncates) `path` and starts the writer thread with `options`.
    pub fn create_with(path: &Path, options: &ThreadedOptions) -> Result<Self, BagError> {
        let name = path.display().to_string();
        Self::start(BagWriter::create_with(path, &options.write)?, name, options)
    }
}

impl<W: Write + Seek + Send + 'static> ThreadedBagWriter<W> {
    /// A threaded writer onto any seekable stream (e.g. `Cursor<Vec<u8>>`), for replay.
    pub fn new(out: W) -> Result<Self, BagError> {
        Self::with_options(out, &ThreadedOptions::replay())
    }

    /// A threaded writer onto any seekable stream with `options`.
    pub fn with_options(out: W, options: &ThreadedOptions) -> Result<Self, BagError> {
        let name = "MCAP output".to_string();
        let writer = BagWriter::with_name(out, name.clone(), &options.write)?;
        Self::start(writer, name, options)
    }

    fn start(
        writer: BagWriter<W>,
        name: String,
        options: &ThreadedOptions,
    ) -> Result<Self, BagError> {
        let stats = Arc::new(WriterStats::default());
        let thread = Thread::new(writer, Arc::clone(&stats), options.flush_interval);
        let spawn = std::thread::Builder::new().name("hodyn-bag-writer".into());
        let (feed, spawned) = match options.policy {
            Policy::Block => {
                let (to_writer, from_caller) = mpsc::sync_channel::<Batch>(BATCHES);
                let (to_caller, spare) = mpsc::sync_channel::<Batch>(BATCHES);
                for _ in 1..BATCHES {
                    // (Cannot fail: the receiver is alive and the channel has room for all.)
                    let _ = to_caller.send(Batch::default());
                }
                let spawned = spawn.spawn(move || thread.run_owned(&from_caller, &to_caller));
                let feed = Feed::Owned {
                    batch: Batch::default(),
                    to_writer: Some(to_writer),
                    spare,
                };
                (feed, spawned)
            }
            Policy::DropAndCount => {
                let slot = Arc::new(Mutex::new(Batch::default()));
                let (wake, woken) = mpsc::sync_channel::<()>(1);
                let thread_slot = Arc::clone(&slot);
                let spawned = spawn.spawn(move || thread.run_shared(&thread_slot, &woken));
                (
                    Feed::Shared {
                        slot,
                        wake: Some(wake),
                    },
                    spawned,
                )
            }
        };
        let thread = spawned.map_err(|cause| BagError::Io {
            path: PathBuf::from(&name),
            cause,
        })?;
        Ok(Self {
            topics: Vec::new(),
            feed,
            thread: Some(thread),
            stats,
            stopped: false,
            messages_queued: 0,
            name,
        })
    }

    /// Counters shared with the writer thread: messages written and dropped, the error that
    /// stopped it.
    pub fn stats(&self) -> &Arc<WriterStats> {
        &self.stats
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
    /// queues its registration (never dropped: later messages need it).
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
        self.append(false, |batch| {
            batch.records.push(Record::Topic(Box::new(spec)));
            Ok(())
        })
        .map(drop)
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
        self.append_message(index, stamp_ns, |bytes| {
            let start = bytes.len();
            msgs::encode_cdr_into(msg, bytes).map_err(|cause| {
                bytes.truncate(start);
                BagError::Cdr {
                    topic: topic.to_string(),
                    cause,
                }
            })
        })
    }

    /// As [`BagWriter::write_cdr`]: copies the payload into the batch.
    pub fn write_cdr(&mut self, topic: &str, cdr: &[u8], stamp_ns: u64) -> Result<(), BagError> {
        let Some(index) = self.topic_index(topic) else {
            return Err(BagError::UnknownTopic(topic.to_string()));
        };
        self.write_cdr_numbered(index, cdr, stamp_ns)
    }

    /// The number of an added topic, for [`write_cdr_numbered`](Self::write_cdr_numbered)
    /// (numbers count topics in the order they were added, from 0).
    pub fn topic_number(&self, topic: &str) -> Option<usize> {
        self.topic_index(topic)
    }

    /// [`write_cdr`](Self::write_cdr) on the topic numbered `number` by
    /// [`topic_number`](Self::topic_number), without looking the name up per message.
    pub fn write_cdr_numbered(
        &mut self,
        number: usize,
        cdr: &[u8],
        stamp_ns: u64,
    ) -> Result<(), BagError> {
        if number >= self.topics.len() {
            return Err(BagError::UnknownTopic(format!("number {number}")));
        }
        self.append_message(number, stamp_ns, |bytes| {
            bytes.extend_from_slice(cdr);
            Ok(())
        })
    }

    /// Appends a message on topic number `index` whose payload `encode` adds to the bytes.
    fn append_message(
        &mut self,
        index: usize,
        stamp_ns: u64,
        encode: impl FnOnce(&mut Vec<u8>) -> Result<(), BagError>,
    ) -> Result<(), BagError> {
        let appended = self.append(true, |batch| {
            encode(&mut batch.bytes)?;
            // Topic numbers fit: mcap channel ids are u16.
            batch.records.push(Record::Message {
                topic: index as u32,
                stamp_ns,
                end: batch.bytes.len(),
            });
            Ok(())
        })?;
        if appended {
            self.messages_queued += 1;
        }
        Ok(())
    }

    /// Fills the batch the caller writes into; `Ok(false)` when a message is dropped (queue
    /// full) or ignored (stopped) under [`Policy::DropAndCount`].
    fn append(
        &mut self,
        message: bool,
        fill: impl FnOnce(&mut Batch) -> Result<(), BagError>,
    ) -> Result<bool, BagError> {
        match &mut self.feed {
            Feed::Owned { batch, .. } => {
                fill(batch)?;
                if batch.is_full() {
                    self.hand_over()?;
                }
                Ok(true)
            }
            Feed::Shared { slot, wake } => {
                if self.stats.is_stopped() {
                    return Ok(false);
                }
                let mut batch = slot.lock().unwrap_or_else(PoisonError::into_inner);
                let queue_full =
                    batch.records.len() >= QUEUE_RECORDS || batch.bytes.len() >= QUEUE_BYTES;
                if message && queue_full {
                    self.stats.dropped.fetch_add(1, Ordering::Relaxed);
                    return Ok(false);
                }
                fill(&mut batch)?;
                let full = batch.is_full();
                drop(batch);
                if full && let Some(wake) = wake {
                    // Full: the thread is awake already, a swap is coming.
                    let _ = wake.try_send(());
                }
                Ok(true)
            }
        }
    }

    /// Messages handed to the writer so far (written once [`finish`](Self::finish) returns;
    /// dropped ones are not counted).
    pub fn messages_written(&self) -> u64 {
        self.messages_queued
    }

    /// [`Policy::Block`]: sends the current batch to the writer thread and takes a spare one
    /// (waiting for it when all are in use: back pressure, never loss).
    fn hand_over(&mut self) -> Result<(), BagError> {
        if self.stopped {
            return Err(BagError::WriterStopped(self.name.clone()));
        }
        let Feed::Owned {
            batch,
            to_writer: Some(to_writer),
            spare,
        } = &mut self.feed
        else {
            return Err(BagError::WriterStopped(self.name.clone()));
        };
        let spare = match spare.recv() {
            Ok(spare) => spare,
            // The writer thread has ended: it failed.
            Err(_) => return Err(self.thread_error()),
        };
        let full = std::mem::replace(batch, spare);
        if to_writer.send(full).is_err() {
            return Err(self.thread_error());
        }
        Ok(())
    }

    /// The writer thread's result once it has ended early (an error).
    fn thread_error(&mut self) -> BagError {
        self.stopped = true;
        self.hang_up();
        match self.join() {
            Err(err) => err,
            Ok(_) => BagError::WriterStopped(self.name.clone()),
        }
    }

    /// Tells the thread that nothing more comes: it writes what it has and finishes the file.
    fn hang_up(&mut self) {
        match &mut self.feed {
            Feed::Owned {
                batch, to_writer, ..
            } => {
                if let Some(to_writer) = to_writer.take() {
                    // A failed send means the thread has ended with an error: join says which.
                    let _ = to_writer.send(std::mem::take(batch));
                }
            }
            Feed::Shared { wake, .. } => *wake = None,
        }
    }

    fn join(&mut self) -> Result<W, BagError> {
        match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result,
            Some(Err(_)) => Err(BagError::WriterPanicked(PathBuf::from(&self.name))),
            None => Err(BagError::WriterStopped(self.name.clone())),
        }
    }

    /// Writes what is queued, then (on the writer thread) the summary, footer and end magic;
    /// returns the stream. The first error of the writer thread, if not returned before.
    pub fn finish(mut self) -> Result<W, BagError> {
        if self.stopped {
            return Err(BagError::WriterStopped(self.name.clone()));
        }
        self.hang_up();
        self.stopped = true;
        self.join()
    }
}

impl<W: Write + Seek + Send + 'static> Drop for ThreadedBagWriter<W> {
    /// Dropped without `finish` (an error elsewhere): the thread writes what it has, finishes
    /// the file as mcap's own drop does, and is joined.
    fn drop(&mut self) {
        self.hang_up();
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}
