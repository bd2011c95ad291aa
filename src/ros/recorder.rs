//! Live recording: messages go over a bounded channel to a thread that owns the MCAP writer,
//! so the node's input path never waits for the disk. The thread flushes at least every
//! [`FLUSH_INTERVAL`] of wall clock, so a crash loses at most that much.
//!
//! A recording that cannot be written (the file cannot be created, the disk is full, any write
//! error) **stops** at the first error: nothing more is written or queued, the error is kept
//! ([`RecorderStats::failure`], for diagnostics) and returned by [`Recorder::finish`]. The node
//! keeps running and publishing; recording is never a reason to stop the outputs.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
use std::sync::{Arc, OnceLock};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use crate::bag::{BagError, BagWriter, schema::QosProfile};
use crate::msgs::{self, RosMessage};

/// Longest time between flushes of the file.
pub const FLUSH_INTERVAL: Duration = Duration::from_millis(100);

/// Messages that may wait for the writer thread; beyond this, messages are dropped (counted).
pub const QUEUE_CAPACITY: usize = 65_536;

enum Item {
    Topic {
        topic: String,
        type_name: &'static str,
        schema_text: &'static str,
        type_hash: &'static str,
        qos: QosProfile,
    },
    Message {
        topic: String,
        cdr: Vec<u8>,
        stamp_ns: u64,
    },
}

/// Shared counters of a recording.
#[derive(Debug, Default)]
pub struct RecorderStats {
    pub written: AtomicU64,
    pub dropped: AtomicU64,
    pub errors: AtomicU64,
    /// Set at the first error: from then on nothing is queued or written.
    stopped: AtomicBool,
    failure: OnceLock<String>,
}

impl RecorderStats {
    /// The error that stopped the recording, if any.
    pub fn failure(&self) -> Option<&str> {
        self.failure.get().map(String::as_str)
    }

    fn fail(&self, err: &BagError) {
        self.errors.fetch_add(1, Ordering::Relaxed);
        if self.failure.set(err.to_string()).is_ok() {
            tracing::error!("recording stopped: {err}");
        }
        self.stopped.store(true, Ordering::Release);
    }

    fn is_stopped(&self) -> bool {
        self.stopped.load(Ordering::Acquire)
    }
}

/// What [`Recorder::finish`] reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub written: u64,
    pub dropped: u64,
}

/// The recording thread's handle.
pub struct Recorder {
    path: PathBuf,
    sender: Option<SyncSender<Item>>,
    thread: Option<JoinHandle<Result<u64, BagError>>>,
    stats: Arc<RecorderStats>,
    /// Why the file could not be created (the recorder never ran).
    start_error: Option<BagError>,
}

/// The writer thread: writes what arrives, flushes on time, stops at the first error (then
/// only drains the channel, so senders never see it full), finishes the file at disconnect.
fn write_loop(
    mut writer: BagWriter<std::io::BufWriter<std::fs::File>>,
    receiver: &mpsc::Receiver<Item>,
    stats: &RecorderStats,
) -> Result<u64, BagError> {
    let mut last_flush = Instant::now();
    let mut first_error: Option<BagError> = None;
    loop {
        let wait = FLUSH_INTERVAL.saturating_sub(last_flush.elapsed());
        match receiver.recv_timeout(wait) {
            Ok(_) if first_error.is_some() => {}
            Ok(item) => {
                let result = match item {
                    Item::Topic {
                        topic,
                        type_name,
                        schema_text,
                        type_hash,
                        qos,
                    } => writer.add_topic_raw(
                        &topic,
                        type_name,
                        schema_text,
                        &crate::bag::schema::channel_metadata_for(type_hash, &qos),
                    ),
                    Item::Message {
                        topic,
                        cdr,
                        stamp_ns,
                    } => writer.write_cdr(&topic, &cdr, stamp_ns).map(|()| {
                        stats.written.fetch_add(1, Ordering::Relaxed);
                    }),
                };
                if let Err(err) = result {
                    stats.fail(&err);
                    first_error = Some(err);
                }
            }
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => break,
        }
        if first_error.is_none() && last_flush.elapsed() >= FLUSH_INTERVAL {
            if let Err(err) = writer.flush() {
                stats.fail(&err);
                first_error = Some(err);
            }
            last_flush = Instant::now();
        }
    }
    if let Some(err) = first_error {
        // The file stays as far as it got (`hodyn recover` salvages it); finishing it would
        // only meet the same error again.
        return Err(err);
    }
    let written = writer.messages_written();
    writer.finish().inspect_err(|err| stats.fail(err))?;
    Ok(written)
}

impl Recorder {
    /// Creates `path` and starts the writer thread. A file that cannot be created gives a
    /// recorder that is stopped from the start (see the module documentation): the error is in
    /// [`stats`](Self::stats) and [`finish`](Self::finish) returns it.
    pub fn start(path: &Path) -> Self {
        let stats = Arc::new(RecorderStats::default());
        let writer = match BagWriter::create(path) {
            Ok(writer) => writer,
            Err(err) => return Self::stopped(path, stats, err),
        };
        let (sender, receiver) = mpsc::sync_channel::<Item>(QUEUE_CAPACITY);
        let thread_stats = Arc::clone(&stats);
        let spawned = std::thread::Builder::new()
            .name("hodyn-record".into())
            .spawn(move || write_loop(writer, &receiver, &thread_stats));
        match spawned {
            Ok(thread) => Self {
                path: path.to_path_buf(),
                sender: Some(sender),
                thread: Some(thread),
                stats,
                start_error: None,
            },
            Err(source) => {
                let err = BagError::Io {
                    path: path.to_path_buf(),
                    source,
                };
                Self::stopped(path, stats, err)
            }
        }
    }

    fn stopped(path: &Path, stats: Arc<RecorderStats>, err: BagError) -> Self {
        stats.fail(&err);
        Self {
            path: path.to_path_buf(),
            sender: None,
            thread: None,
            stats,
            start_error: Some(err),
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn stats(&self) -> &Arc<RecorderStats> {
        &self.stats
    }

    /// Declares `topic` with type `T` (before its first message).
    pub fn add_topic<T: RosMessage>(&self, topic: &str, qos: QosProfile) {
        self.send(Item::Topic {
            topic: topic.to_owned(),
            type_name: T::TYPE_NAME,
            schema_text: T::SCHEMA_TEXT,
            type_hash: T::TYPE_HASH,
            qos,
        });
    }

    /// Queues `msg` on `topic` (declared before) with log time `stamp_ns`; never blocks.
    pub fn record<T: RosMessage>(&self, topic: &str, msg: &T, stamp_ns: u64) {
        if self.stats.is_stopped() {
            return;
        }
        match msgs::encode_cdr(msg) {
            Ok(cdr) => self.record_cdr(topic, cdr, stamp_ns),
            Err(err) => {
                self.stats.errors.fetch_add(1, Ordering::Relaxed);
                tracing::warn!("recording {topic}: {err}");
            }
        }
    }

    /// Queues an encoded CDR payload; never blocks.
    pub fn record_cdr(&self, topic: &str, cdr: Vec<u8>, stamp_ns: u64) {
        self.send(Item::Message {
            topic: topic.to_owned(),
            cdr,
            stamp_ns,
        });
    }

    fn send(&self, item: Item) {
        let Some(sender) = &self.sender else { return };
        if self.stats.is_stopped() {
            return;
        }
        match sender.try_send(item) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.stats.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Writes what is queued, the summary and the footer, and closes the file; a stopped
    /// recording returns the error that stopped it.
    pub fn finish(mut self) -> Result<RecordingSummary, BagError> {
        if let Some(err) = self.start_error.take() {
            return Err(err);
        }
        self.sender = None;
        let written = match self.thread.take().map(JoinHandle::join) {
            Some(Ok(result)) => result?,
            Some(Err(_)) => {
                return Err(BagError::Io {
                    path: self.path.clone(),
                    source: std::io::Error::other("the recording thread panicked"),
                });
            }
            None => 0,
        };
        Ok(RecordingSummary {
            path: self.path.clone(),
            written,
            dropped: self.stats.dropped.load(Ordering::Relaxed),
        })
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        self.sender = None;
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::BagReader;
    use crate::msgs::std_msgs::msg::String as RosString;

    #[test]
    fn records_and_finishes_a_readable_file() {
        let dir = std::env::temp_dir().join(format!("hodyn-recorder-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("r.mcap");
        let recorder = Recorder::start(&path);
        assert_eq!(recorder.stats().failure(), None);
        recorder.add_topic::<RosString>("/chatter", QosProfile::RELIABLE);
        for i in 0..100u64 {
            recorder.record(
                "/chatter",
                &RosString {
                    data: format!("m{i}"),
                },
                1_000 + i,
            );
        }
        let summary = recorder.finish().expect("finish");
        assert_eq!(summary.written, 100);
        assert_eq!(summary.dropped, 0);
        let reader = BagReader::open(&path).expect("readable");
        let texts: Vec<String> = reader
            .messages()
            .map(|m| {
                m.expect("message")
                    .decode::<RosString>()
                    .expect("decodes")
                    .data
            })
            .collect();
        assert_eq!(texts.len(), 100);
        assert_eq!(texts[99], "m99");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_file_that_cannot_be_created_stops_the_recording_not_the_caller() {
        let path = std::env::temp_dir()
            .join(format!("hodyn-recorder-missing-{}", std::process::id()))
            .join("no-such-dir")
            .join("r.mcap");
        let recorder = Recorder::start(&path);
        let failure = recorder.stats().failure().map(str::to_owned);
        let failure = failure.expect("the error is kept");
        assert!(failure.contains("no-such-dir"), "{failure}");
        // Recording into a stopped recorder is a no-op, not a queue of dropped messages.
        recorder.add_topic::<RosString>("/chatter", QosProfile::RELIABLE);
        recorder.record("/chatter", &RosString { data: "x".into() }, 1);
        assert_eq!(recorder.stats().dropped.load(Ordering::Relaxed), 0);
        assert_eq!(recorder.stats().written.load(Ordering::Relaxed), 0);
        let err = recorder.finish().expect_err("finish reports the failure");
        assert!(err.to_string().contains("no-such-dir"), "{err}");
    }

    #[test]
    fn a_write_error_stops_the_recording_at_the_first_error() {
        // /dev/full: every write fails with ENOSPC, like a full disk.
        let recorder = Recorder::start(Path::new("/dev/full"));
        recorder.add_topic::<RosString>("/chatter", QosProfile::RELIABLE);
        let deadline = Instant::now() + Duration::from_secs(5);
        while recorder.stats().failure().is_none() && Instant::now() < deadline {
            recorder.record(
                "/chatter",
                &RosString {
                    data: "x".repeat(1000),
                },
                1,
            );
            std::thread::sleep(Duration::from_millis(5));
        }
        let failure = recorder.stats().failure().map(str::to_owned);
        assert!(
            failure.is_some(),
            "no error within 5 s writing to /dev/full"
        );
        assert_eq!(recorder.stats().errors.load(Ordering::Relaxed), 1);
        assert!(recorder.finish().is_err());
    }
}
