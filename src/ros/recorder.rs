//! Live recording: a [`ThreadedBagWriter`] with [`ThreadedOptions::live`] (never blocks the
//! node's input path: a full queue drops and counts; flushes at least every
//! [`FLUSH_INTERVAL`] while messages come, so a crash loses at most about that much).
//!
//! A recording that cannot be written (the file cannot be created, the disk is full, any write
//! error) **stops** at the first error: nothing more is written or queued, the error is kept
//! ([`RecorderStats::failure`], for diagnostics) and returned by [`Recorder::finish`]. The node
//! keeps running and publishing; recording is never a reason to stop the outputs.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex, PoisonError};
use std::time::Duration;

use crate::bag::threaded::{LIVE_FLUSH_INTERVAL, QUEUE_RECORDS};
use crate::bag::{BagError, QosProfile, ThreadedBagWriter, ThreadedOptions, WriterStats};
use crate::msgs::RosMessage;

/// Longest time between flushes of the file.
pub const FLUSH_INTERVAL: Duration = LIVE_FLUSH_INTERVAL;

/// Messages that may wait for the writer thread; beyond this, messages are dropped (counted).
pub const QUEUE_CAPACITY: usize = QUEUE_RECORDS;

/// Shared counters of a recording (written, dropped, errors, the failure that stopped it).
pub type RecorderStats = WriterStats;

/// What [`Recorder::finish`] reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RecordingSummary {
    pub path: PathBuf,
    pub written: u64,
    pub dropped: u64,
}

type LiveWriter = ThreadedBagWriter<BufWriter<File>>;

/// The recording's handle: shared-reference methods (the node calls them from behind its
/// state's lock), each a short critical section on the writer's caller side.
pub struct Recorder {
    path: PathBuf,
    /// `None` when the file could not be created (the recorder never ran).
    writer: Mutex<Option<LiveWriter>>,
    stats: Arc<RecorderStats>,
    /// Why the file could not be created.
    start_error: Option<BagError>,
}

impl Recorder {
    /// Creates `path` and starts the writer thread. A file that cannot be created gives a
    /// recorder that is stopped from the start (see the module documentation): the error is in
    /// [`stats`](Self::stats) and [`finish`](Self::finish) returns it.
    pub fn start(path: &Path) -> Self {
        match ThreadedBagWriter::create_with(path, &ThreadedOptions::live()) {
            Ok(writer) => Self {
                path: path.to_path_buf(),
                stats: Arc::clone(writer.stats()),
                writer: Mutex::new(Some(writer)),
                start_error: None,
            },
            Err(err) => {
                let stats = Arc::new(RecorderStats::default());
                if stats.fail(&err) {
                    tracing::error!("recording stopped: {err}");
                }
                Self {
                    path: path.to_path_buf(),
                    writer: Mutex::new(None),
                    stats,
                    start_error: Some(err),
                }
            }
        }
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn stats(&self) -> &Arc<RecorderStats> {
        &self.stats
    }

    /// Runs `call` on the writer unless the recording has stopped; an error stops it, except
    /// a message that cannot be encoded (counted and warned: the next may be fine).
    fn with_writer(&self, topic: &str, call: impl FnOnce(&mut LiveWriter) -> Result<(), BagError>) {
        if self.stats.is_stopped() {
            return;
        }
        let mut guard = self.writer.lock().unwrap_or_else(PoisonError::into_inner);
        let Some(writer) = guard.as_mut() else { return };
        match call(writer) {
            Ok(()) => {}
            Err(err @ BagError::Cdr { .. }) => {
                self.stats.errors.fetch_add(1, Ordering::Relaxed);
                tracing::warn!("recording {topic}: {err}");
            }
            Err(err) => {
                if self.stats.fail(&err) {
                    tracing::error!("recording stopped: {err}");
                }
            }
        }
    }

    /// Declares `topic` with type `T` (before its first message).
    pub fn add_topic<T: RosMessage>(&self, topic: &str, qos: QosProfile) {
        self.with_writer(topic, |w| w.add_topic::<T>(topic, &qos));
    }

    /// Queues `msg` on `topic` with log time `stamp_ns`; never blocks.
    pub fn record<T: RosMessage>(&self, topic: &str, msg: &T, stamp_ns: u64) {
        self.with_writer(topic, |w| w.write(topic, msg, stamp_ns));
    }

    /// Queues an encoded CDR payload on a declared topic; never blocks.
    pub fn record_cdr(&self, topic: &str, cdr: Vec<u8>, stamp_ns: u64) {
        self.record_bytes(topic, &cdr, stamp_ns);
    }

    /// Queues a copy of an encoded CDR payload on a declared topic; never blocks, and
    /// allocates nothing once the writer's batches have grown.
    pub fn record_bytes(&self, topic: &str, cdr: &[u8], stamp_ns: u64) {
        self.with_writer(topic, |w| w.write_cdr(topic, cdr, stamp_ns));
    }

    /// Writes what is queued, the summary and the footer, and closes the file; a stopped
    /// recording returns the error that stopped it.
    pub fn finish(mut self) -> Result<RecordingSummary, BagError> {
        if let Some(err) = self.start_error.take() {
            return Err(err);
        }
        let writer = self
            .writer
            .get_mut()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Some(writer) = writer {
            writer.finish()?;
        }
        Ok(RecordingSummary {
            path: self.path.clone(),
            written: self.stats.written.load(Ordering::Relaxed),
            dropped: self.stats.dropped.load(Ordering::Relaxed),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bag::BagReader;
    use crate::msgs::std_msgs::msg::String as RosString;
    use std::time::Instant;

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
