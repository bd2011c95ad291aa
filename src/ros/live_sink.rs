//! The live node's [`Sink`]: each output is published the moment it is encoded (the encoded
//! buffer is swapped into the publisher's, no copy), and with a recording the input and the
//! outputs are queued to the recorder once the sample's outputs are on their way.

use std::sync::Arc;
use std::time::Instant;

use super::dds::EncodedCdr;
use super::recorder::Recorder;
use super::transport::OutputWriter;
use crate::driver::Sink;
use crate::pipeline::{Output, OutputKind};

/// The output publishers ([`OutputKind::index`] order) and the optional recording.
pub(super) struct LiveSink {
    pub(super) writers: [OutputWriter; 6],
    /// The buffer published last; unique again once `publish` returned (RustDDS copies the
    /// bytes, and so does the Zenoh backend), so it is reused.
    scratch: Arc<Vec<u8>>,
    pub(super) recorder: Option<Recorder>,
    /// The input's topic in the recording (the resolved name).
    input_topic: String,
    /// Recording: the sample's input and outputs, queued after publishing.
    input: Option<(Vec<u8>, u64)>,
    to_record: Vec<(OutputKind, Vec<u8>, u64)>,
    pub(super) published: u64,
    pub(super) errors: u64,
    /// When the core had processed the current sample and when its outputs were published.
    pub(super) processed_at: Option<Instant>,
    pub(super) published_at: Option<Instant>,
}

impl LiveSink {
    pub(super) fn new(
        writers: [OutputWriter; 6],
        recorder: Option<Recorder>,
        input_topic: String,
    ) -> Self {
        Self {
            writers,
            scratch: Arc::new(Vec::with_capacity(4096)),
            recorder,
            input_topic,
            input: None,
            to_record: Vec::with_capacity(16),
            published: 0,
            errors: 0,
            processed_at: None,
            published_at: None,
        }
    }

    /// Publishes a message that is not recorded (the node's wall-clock diagnostics).
    pub(super) fn publish_unrecorded(&mut self, output: &Output) {
        let buffer = Arc::make_mut(&mut self.scratch);
        buffer.clear();
        self.published += 1;
        if output.encode_cdr_into(buffer).is_err() {
            self.errors += 1;
            return;
        }
        self.publish(output.kind());
    }

    fn publish(&mut self, kind: OutputKind) {
        let payload = EncodedCdr(Arc::clone(&self.scratch));
        if self.writers[kind.index()].publish(payload).is_err() {
            self.errors += 1;
        }
    }
}

impl Sink for LiveSink {
    fn wants_input(&self) -> bool {
        self.recorder
            .as_ref()
            .is_some_and(|r| r.stats().failure().is_none())
    }

    fn input(&mut self, cdr: &[u8], log_time_ns: u64) {
        self.input = Some((cdr.to_vec(), log_time_ns));
    }

    fn processed(&mut self) {
        self.processed_at = Some(Instant::now());
    }

    fn output(&mut self, kind: OutputKind, _stamp_ns: i64, log_time_ns: u64, cdr: &mut Vec<u8>) {
        std::mem::swap(Arc::make_mut(&mut self.scratch), cdr);
        self.published += 1;
        self.publish(kind);
        if self.recorder.is_some() {
            self.to_record
                .push((kind, self.scratch.as_ref().clone(), log_time_ns));
        }
    }

    fn end_sample(&mut self) {
        self.published_at = Some(Instant::now());
        let Some(recorder) = &self.recorder else {
            return;
        };
        if let Some((cdr, log_time_ns)) = self.input.take() {
            recorder.record_cdr(&self.input_topic, cdr, log_time_ns);
        }
        for (kind, cdr, log_time_ns) in self.to_record.drain(..) {
            recorder.record_cdr(kind.recorded_topic(), cdr, log_time_ns);
        }
    }
}
