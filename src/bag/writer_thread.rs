//! The thread of a [`ThreadedBagWriter`](super::ThreadedBagWriter): it owns the [`BagWriter`]
//! and makes, batch by batch, exactly the calls the caller would have made on it, in the same
//! order (so the file is byte-identical to the synchronous path's). It stops writing at the
//! first error, which it keeps in [`WriterStats`] and returns when it ends.

use std::io::{Seek, Write};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, SyncSender};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};
use std::time::{Duration, Instant};

use super::BagError;
use super::writer::{BagWriter, TopicSpec};

/// A batch is handed over once its payload bytes reach this size (or it holds
/// [`BATCH_RECORDS`] records): large enough that the channel's cost (a few hundred ns per hand
/// over) is negligible per message, small enough to stay in cache (L2 is ≥ 1 MiB here).
pub const BATCH_BYTES: usize = 128 * 1024;

/// See [`BATCH_BYTES`].
pub const BATCH_RECORDS: usize = 1024;

pub(super) enum Record {
    Topic(Box<TopicSpec>),
    /// A message on topic number `topic` (order of registration) whose payload is
    /// `bytes[previous message's end..end]`.
    Message {
        topic: u32,
        stamp_ns: u64,
        end: usize,
    },
}

/// Encoded messages and topic registrations, in call order; recycled once written.
#[derive(Default)]
pub(super) struct Batch {
    pub(super) bytes: Vec<u8>,
    pub(super) records: Vec<Record>,
}

impl Batch {
    /// Whether it is time to hand it to the thread (see [`BATCH_BYTES`]).
    pub(super) fn is_full(&self) -> bool {
        self.bytes.len() >= BATCH_BYTES || self.records.len() >= BATCH_RECORDS
    }

    pub(super) fn clear(&mut self) {
        self.bytes.clear();
        self.records.clear();
    }
}

/// Counters of a threaded writer, shared with its thread (and with whoever reports on it).
#[derive(Debug, Default)]
pub struct WriterStats {
    /// Messages written to the file by the thread.
    pub written: AtomicU64,
    /// Messages dropped because the queue was full ([`Policy::DropAndCount`](super::threaded::Policy)).
    pub dropped: AtomicU64,
    /// Errors met: the first write error (which stops the writer) and messages that could not
    /// be encoded.
    pub errors: AtomicU64,
    /// Set at the first write error: from then on nothing is queued or written.
    stopped: AtomicBool,
    failure: OnceLock<String>,
}

impl WriterStats {
    /// The error that stopped the writer, if any.
    pub fn failure(&self) -> Option<&str> {
        self.failure.get().map(String::as_str)
    }

    /// Whether the writer stopped at an error.
    pub fn is_stopped(&self) -> bool {
        self.stopped.load(Ordering::Acquire)
    }

    /// Records the error that stops the writer (the first one only); `true` if it was the first.
    pub(crate) fn fail(&self, err: &BagError) -> bool {
        self.errors.fetch_add(1, Ordering::Relaxed);
        let first = self.failure.set(err.to_string()).is_ok();
        self.stopped.store(true, Ordering::Release);
        first
    }
}

/// The writer and what the thread knows beside it.
pub(super) struct Thread<W: Write + Seek> {
    pub(super) writer: BagWriter<W>,
    pub(super) stats: Arc<WriterStats>,
    pub(super) flush_interval: Option<Duration>,
    /// The writer's number of each topic, in the caller's order of registration (records
    /// name topics by the caller's number).
    topic_numbers: Vec<usize>,
    last_flush: Instant,
    unflushed: bool,
    first_error: Option<BagError>,
    /// Log the stopping error (when the caller is not told at once: drop-and-count).
    log_failure: bool,
}

impl<W: Write + Seek> Thread<W> {
    pub(super) fn new(
        writer: BagWriter<W>,
        stats: Arc<WriterStats>,
        flush_interval: Option<Duration>,
    ) -> Self {
        Self {
            writer,
            stats,
            flush_interval,
            topic_numbers: Vec::new(),
            last_flush: Instant::now(),
            unflushed: false,
            first_error: None,
            log_failure: false,
        }
    }

    /// Writes the batch's records in order (nothing once stopped), then empties it.
    fn write_batch(&mut self, batch: &mut Batch) {
        if self.first_error.is_none()
            && let Err(err) = self.try_write_batch(batch)
        {
            self.stop(err);
        }
        batch.clear();
    }

    fn try_write_batch(&mut self, batch: &mut Batch) -> Result<(), BagError> {
        let mut start = 0;
        for record in batch.records.drain(..) {
            match record {
                Record::Topic(spec) => {
                    let number = self.writer.register(&spec)?;
                    self.topic_numbers.push(number);
                }
                Record::Message {
                    topic,
                    stamp_ns,
                    end,
                } => {
                    // (The caller numbers only topics it has queued for registration.)
                    let number = self.topic_numbers[topic as usize];
                    self.writer
                        .write_cdr_numbered(number, &batch.bytes[start..end], stamp_ns)?;
                    self.stats.written.fetch_add(1, Ordering::Relaxed);
                    self.unflushed = true;
                    start = end;
                }
            }
        }
        Ok(())
    }

    fn stop(&mut self, err: BagError) {
        if self.stats.fail(&err) && self.log_failure {
            tracing::error!("MCAP writing stopped: {err}");
        }
        self.first_error = Some(err);
    }

    /// How long to wait for work before the next flush is due (`None`: no flushes).
    fn until_flush(&self) -> Option<Duration> {
        self.flush_interval
            .map(|interval| interval.saturating_sub(self.last_flush.elapsed()))
    }

    /// Closes the chunk and flushes the stream if the interval has passed and there is
    /// something new.
    fn flush_if_due(&mut self) {
        let Some(interval) = self.flush_interval else {
            return;
        };
        if self.last_flush.elapsed() < interval {
            return;
        }
        self.last_flush = Instant::now();
        if self.unflushed && self.first_error.is_none() {
            self.unflushed = false;
            if let Err(err) = self.writer.flush() {
                self.stop(err);
            }
        }
    }

    /// Summary, footer, end magic; or the error that stopped the writer (the file stays as
    /// far as it got: `hodyn recover` salvages it; finishing would meet the same error again).
    fn finish(mut self) -> Result<W, BagError> {
        if let Some(err) = self.first_error.take() {
            return Err(err);
        }
        let stats = Arc::clone(&self.stats);
        self.writer.finish().inspect_err(|err| {
            stats.fail(err);
        })
    }

    /// [`Policy::Block`](super::threaded::Policy): writes each batch the caller hands over,
    /// returns it for reuse, finishes the file when the caller hangs up. Returns at the first
    /// error (dropping the channels tells the caller).
    pub(super) fn run_owned(
        mut self,
        from_caller: &Receiver<Batch>,
        to_caller: &SyncSender<Batch>,
    ) -> Result<W, BagError> {
        loop {
            let received = match self.until_flush() {
                None => from_caller
                    .recv()
                    .map_err(|_| RecvTimeoutError::Disconnected),
                Some(wait) => from_caller.recv_timeout(wait),
            };
            match received {
                Ok(mut batch) => {
                    self.write_batch(&mut batch);
                    if let Some(err) = self.first_error.take() {
                        return Err(err);
                    }
                    // The caller may have finished (no more spares wanted): not an error.
                    let _ = to_caller.send(batch);
                }
                Err(RecvTimeoutError::Timeout) => {}
                Err(RecvTimeoutError::Disconnected) => break,
            }
            self.flush_if_due();
            if let Some(err) = self.first_error.take() {
                return Err(err);
            }
        }
        self.finish()
    }

    /// [`Policy::DropAndCount`](super::threaded::Policy): takes the caller's shared batch
    /// whenever it is woken (the batch filled up) or a flush is due, writes it, flushes on
    /// time; finishes the file when the caller hangs up.
    pub(super) fn run_shared(
        mut self,
        slot: &Mutex<Batch>,
        wake: &Receiver<()>,
    ) -> Result<W, BagError> {
        self.log_failure = true;
        let mut in_hand = Batch::default();
        loop {
            let woken = match self.until_flush() {
                None => wake.recv().map_err(|_| RecvTimeoutError::Disconnected),
                Some(wait) => wake.recv_timeout(wait),
            };
            // The caller holds the lock only to append: the swap waits at most for one message.
            std::mem::swap(
                &mut *slot.lock().unwrap_or_else(PoisonError::into_inner),
                &mut in_hand,
            );
            self.write_batch(&mut in_hand);
            self.flush_if_due();
            if let Err(RecvTimeoutError::Disconnected) = woken {
                break;
            }
        }
        self.finish()
    }
}
