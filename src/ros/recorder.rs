//! Live recording: messages go over a bounded channel to a thread that owns the MCAP writer,
//! so the node's input path never waits for the disk. The thread flushes at least every
//! [`FLUSH_INTERVAL`] of wall clock, so a crash loses at most that much.

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError, SyncSender, TrySendError};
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
}

impl Recorder {
    /// Creates `path` and starts the writer thread.
    pub fn start(path: &Path) -> Result<Self, BagError> {
        let writer = BagWriter::create(path)?;
        let (sender, receiver) = mpsc::sync_channel::<Item>(QUEUE_CAPACITY);
        let stats = Arc::new(RecorderStats::default());
        let thread_stats = Arc::clone(&stats);
        let thread = std::thread::Builder::new()
            .name("hodyn-record".into())
            .spawn(move || {
                let mut writer = writer;
                let mut last_flush = Instant::now();
                loop {
                    let wait = FLUSH_INTERVAL.saturating_sub(last_flush.elapsed());
                    match receiver.recv_timeout(wait) {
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
                                    thread_stats.written.fetch_add(1, Ordering::Relaxed);
                                }),
                            };
                            if let Err(err) = result {
                                thread_stats.errors.fetch_add(1, Ordering::Relaxed);
                                tracing::warn!("recording: {err}");
                            }
                        }
                        Err(RecvTimeoutError::Timeout) => {}
                        Err(RecvTimeoutError::Disconnected) => break,
                    }
                    if last_flush.elapsed() >= FLUSH_INTERVAL {
                        writer.flush()?;
                        last_flush = Instant::now();
                    }
                }
                let written = writer.messages_written();
                writer.finish()?;
                Ok(written)
            })
            .map_err(|source| BagError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Ok(Self {
            path: path.to_path_buf(),
            sender: Some(sender),
            thread: Some(thread),
            stats,
        })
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
        match sender.try_send(item) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => {
                self.stats.dropped.fetch_add(1, Ordering::Relaxed);
            }
        }
    }

    /// Writes what is queued, the summary and the footer, and closes the file.
    pub fn finish(mut self) -> Result<RecordingSummary, BagError> {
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
        let recorder = Recorder::start(&path).expect("start");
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
}
