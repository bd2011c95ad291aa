//! The node's own `/diagnostics` status at 1 Hz wall clock: a snapshot of the shared counters
//! is taken under the lock the input thread uses (copies only), and every string is formatted
//! after the lock is released.

use std::sync::{Arc, Mutex};
use std::time::Instant;

use ros2_client::{log::LogLevel, rosout};

use super::processing::{Processing, lock};
use super::recorder::RecorderStats;
use super::timing::{Stages, TimingRing};
use super::transport::RosNode;
use crate::msgs::builtin_interfaces::msg::Time;
use crate::msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue};
use crate::msgs::std_msgs::msg::Header;
use crate::pipeline::Output;

/// The shared state's figures at one moment.
pub(super) struct Snapshot {
    received: u64,
    rejected: u64,
    published: u64,
    publish_errors: u64,
    /// Processing times (ns) of the recent samples, unsorted.
    process_ns: Vec<u64>,
    core_status: Option<DiagnosticStatus>,
    core_built: bool,
    model_source: Option<String>,
    recording: Option<(String, Arc<RecorderStats>)>,
}

impl Snapshot {
    /// Copies the figures; `process_ns` is reused for the processing times.
    pub(super) fn take(st: &Processing, mut process_ns: Vec<u64>) -> Self {
        st.stages.rings[Stages::PROCESS].copy_into(&mut process_ns);
        Self {
            received: st.received,
            rejected: st.rejected,
            published: st.sink.published,
            publish_errors: st.sink.errors + st.driver.encode_errors(),
            process_ns,
            core_status: st.core.as_ref().map(|c| c.diagnostic_status()),
            core_built: st.core.is_some(),
            model_source: st.model_text.as_ref().map(|t| t.source.clone()),
            recording: st
                .sink
                .recorder
                .as_ref()
                .map(|r| (r.path().display().to_string(), Arc::clone(r.stats()))),
        }
    }
}

/// What the node's task keeps between reports.
pub(super) struct Reporter {
    pub(super) input_topic: String,
    pub(super) node_fqn: String,
    received_at_last_report: u64,
    last_report: Instant,
    /// Said once: the recording stopped on an error.
    pub(super) said_recording_failure: bool,
    /// Reused for the processing times of the next snapshot.
    pub(super) scratch: Vec<u64>,
}

/// Node-level figures the task itself counts.
pub(super) struct TaskFigures<'a> {
    pub(super) undecodable_requests: u64,
    pub(super) model_changes: u64,
    pub(super) model_rejection: Option<&'a str>,
}

fn kv(key: &str, value: impl ToString) -> KeyValue {
    KeyValue {
        key: key.to_owned(),
        value: value.to_string(),
    }
}

impl Reporter {
    pub(super) fn new(input_topic: String, node_fqn: String, said_recording_failure: bool) -> Self {
        Self {
            input_topic,
            node_fqn,
            received_at_last_report: 0,
            last_report: Instant::now(),
            said_recording_failure,
            scratch: Vec::with_capacity(TimingRing::CAPACITY),
        }
    }

    /// The diagnostics message of `snap`, stamped `now_ns`, and the recording failure if it
    /// is new (to be logged once).
    pub(super) fn report(
        &mut self,
        mut snap: Snapshot,
        task: &TaskFigures,
        now_ns: i64,
    ) -> (DiagnosticArray, Option<String>) {
        let elapsed = self.last_report.elapsed().as_secs_f64();
        let rate = if elapsed > 0.0 {
            snap.received.saturating_sub(self.received_at_last_report) as f64 / elapsed
        } else {
            0.0
        };
        self.received_at_last_report = snap.received;
        self.last_report = Instant::now();
        let (p50, p99) = TimingRing::percentiles_us(&mut snap.process_ns);
        let model = match (snap.core_built, &snap.model_source) {
            (false, _) => "pending",
            (true, Some(_)) => "loaded",
            (true, None) => "spline-only",
        };
        let mut values = vec![
            kv("input_topic", &self.input_topic),
            kv("input_rate_hz", format!("{rate:.1}")),
            kv("received", snap.received),
            kv("rejected", snap.rejected),
            kv("processing_p50_us", format!("{p50:.1}")),
            kv("processing_p99_us", format!("{p99:.1}")),
            kv("published", snap.published),
            kv("publish_errors", snap.publish_errors),
            kv("undecodable_requests", task.undecodable_requests),
            kv("model", model),
        ];
        if let Some(source) = &snap.model_source {
            values.push(kv("model_source", source));
        }
        values.push(kv("model_changes", task.model_changes));
        if let Some(reason) = task.model_rejection {
            values.push(kv("model_rejected", reason));
        }
        let mut recording_failure = None;
        let mut new_failure = None;
        match &snap.recording {
            Some((path, stats)) => {
                use std::sync::atomic::Ordering::Relaxed;
                values.push(kv("recording", path));
                values.push(kv("recorded", stats.written.load(Relaxed)));
                values.push(kv("recording_dropped", stats.dropped.load(Relaxed)));
                if let Some(failure) = stats.failure() {
                    values.push(kv("recording_error", failure));
                    if !self.said_recording_failure {
                        self.said_recording_failure = true;
                        new_failure = Some(failure.to_owned());
                    }
                    recording_failure = Some(failure.to_owned());
                }
            }
            None => values.push(kv("recording", "off")),
        }
        let state_text = if snap.received == 0 {
            "waiting for samples"
        } else {
            "running"
        };
        let mut status = Vec::with_capacity(2);
        status.extend(snap.core_status.take());
        status.push(DiagnosticStatus {
            // ERROR while the recording is stopped by an error (the outputs still flow).
            level: if recording_failure.is_some() { 2 } else { 0 },
            name: format!("hodyn: node {}", self.node_fqn),
            message: match &recording_failure {
                Some(failure) => format!("{state_text}; recording stopped: {failure}"),
                None => state_text.into(),
            },
            hardware_id: String::new(),
            values,
        });
        self.scratch = std::mem::take(&mut snap.process_ns);
        let array = DiagnosticArray {
            header: Header {
                stamp: Time::from_nanos(now_ns),
                frame_id: String::new(),
            },
            status,
        };
        (array, new_failure)
    }
}

/// One diagnostics tick: the counters taken under the lock (into the reporter's reused
/// scratch), the strings formatted outside it, the array published (wall-clock status: not
/// recorded, replays cannot reproduce it); a recording failure seen for the first time is
/// logged.
pub(super) fn publish_diagnostics(
    node: &RosNode,
    state: &Mutex<Processing>,
    reporter: &mut Reporter,
    task: &TaskFigures<'_>,
) {
    let scratch = std::mem::take(&mut reporter.scratch);
    let snap = Snapshot::take(&lock(state), scratch);
    let (array, new_failure) = reporter.report(snap, task, node.time_now_ns());
    if let Some(failure) = new_failure {
        rosout!(
            *node,
            LogLevel::Error,
            "recording stopped, outputs continue: {failure}"
        );
    }
    lock(state)
        .sink
        .publish_unrecorded(&Output::Diagnostics(array));
}
