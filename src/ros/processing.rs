//! Everything a sample touches, shared by the input thread (one sample at a time) and the
//! node's task (services, parameters, model changes, diagnostics) under one lock: a service
//! call or a new model lands between two samples, never inside one.

use std::sync::Mutex;
use std::time::Instant;

use ros2_client::log::LogLevel;

use super::error::{DescriptionError, NodeError};
use super::live_sample::LiveSample;
use super::live_sink::LiveSink;
use super::startup::{ModelText, build_core};
use super::timing::Stages;
use crate::config::{HodynConfig, InputType};
use crate::driver::{Core, CoreFactory, Driver, model_from_urdf};

/// What the input path tells the node's task.
pub(super) enum FromInput {
    /// A line for `/rosout` (rejections, the spline-only notice).
    Log(LogLevel, String),
    /// The input path stopped on an error; the node stops with it.
    Failed(NodeError),
}

/// The shared state: see the module documentation.
pub(super) struct Processing {
    pub(super) core: Option<Box<dyn Core>>,
    /// The configuration a core is built from (`input.max_gap` may change before it exists).
    pub(super) config: HodynConfig,
    /// The model in use, if any.
    pub(super) model_text: Option<ModelText>,
    pub(super) factory: CoreFactory,
    pub(super) driver: Driver,
    pub(super) sink: LiveSink,
    pub(super) stages: Stages,
    pub(super) received: u64,
    /// Samples the input thread took while it was polling (`input.wait: spin`, or inside an
    /// `adaptive` window), not woken by the reader.
    pub(super) taken_while_polling: u64,
    pub(super) rejected: u64,
    /// Held samples later rejected as stamp outliers (counted by the core), for the log's
    /// rate limit.
    deferred_rejections: u64,
    said_spline_only: bool,
    /// The last sample's receive time, ns (a zero-stamped `JointState` is logged at it).
    last_received_ns: u64,
    input_topic_name: String,
    to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
}

/// Locks the node's processing state; a panic elsewhere while it was held does not stop the
/// node (the state is plain data, consistent between samples).
pub(super) fn lock(state: &Mutex<Processing>) -> std::sync::MutexGuard<'_, Processing> {
    state
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl Processing {
    pub(super) fn new(
        core: Option<Box<dyn Core>>,
        config: HodynConfig,
        model_text: Option<ModelText>,
        factory: CoreFactory,
        sink: LiveSink,
        input_topic_name: String,
        to_node: tokio::sync::mpsc::UnboundedSender<FromInput>,
    ) -> Self {
        let driver = Driver::for_input(config.input_type);
        Self {
            core,
            config,
            model_text,
            factory,
            driver,
            sink,
            stages: Stages::new(),
            received: 0,
            taken_while_polling: 0,
            rejected: 0,
            deferred_rejections: 0,
            said_spline_only: false,
            last_received_ns: 0,
            input_topic_name,
            to_node,
        }
    }

    fn log(&self, level: LogLevel, text: String) {
        // The node's task is gone only while shutting down; the line is then not needed.
        let _ = self.to_node.send(FromInput::Log(level, text));
    }

    /// The last input's log time in the recording, ns: its header stamp (a zero-stamped
    /// `JointState`: its receive time, as the driver logs it).
    pub(super) fn last_input_log_ns(&self) -> u64 {
        let stamp = match self.driver.input_type() {
            InputType::JointAccelerations => &self.driver.sample().header.stamp,
            InputType::JointStates => &self.driver.joint_state().header.stamp,
        };
        if stamp.sec == 0
            && stamp.nanosec == 0
            && self.driver.input_type() == InputType::JointStates
        {
            self.last_received_ns
        } else {
            stamp.as_nanos().max(0) as u64
        }
    }

    /// The core, built on first use (spline-only when no model has arrived by then; a
    /// service request before the first sample builds it too).
    pub(super) fn ensure_core(&mut self) -> Result<&mut dyn Core, NodeError> {
        let core = match self.core.take() {
            Some(core) => core,
            None => {
                if self.model_text.is_none() && !self.said_spline_only {
                    self.said_spline_only = true;
                    self.log(
                        LogLevel::Info,
                        "no robot model (robot_description_file, robot_description or the \
                         robot_description topic): spline-only, no torques or energies"
                            .into(),
                    );
                }
                build_core(&self.factory, &self.config, self.model_text.as_ref())?
            }
        };
        Ok(self.core.insert(core).as_mut())
    }

    /// A robot description from the topic: builds the core if there is none yet, else
    /// replaces the running core's model (from its next sample on). On error the core and
    /// its model are unchanged.
    pub(super) fn apply_description(&mut self, text: &ModelText) -> Result<(), DescriptionError> {
        match &mut self.core {
            None => {
                let core = build_core(&self.factory, &self.config, Some(text)).map_err(Box::new)?;
                self.core = Some(core);
            }
            Some(core) => core.set_model(model_from_urdf(&text.urdf, &self.config)?)?,
        }
        Ok(())
    }

    fn count_rejection(&mut self, reason: &dyn std::fmt::Display) {
        self.rejected += 1;
        if self.rejected <= 5 || self.rejected.is_power_of_two() {
            let text = format!(
                "{}: sample rejected ({} so far): {reason}",
                self.input_topic_name, self.rejected
            );
            self.log(LogLevel::Warn, text);
        }
    }

    /// An input sample that could not be decoded (truncated, wrong encapsulation): counted
    /// as malformed_cdr and warned like any rejection (rate-limited).
    pub(super) fn handle_undecodable(&mut self, error: &str) {
        self.received += 1;
        if let Some(c) = self.core.as_mut() {
            c.reject_malformed(error);
        }
        self.count_rejection(&format_args!("undecodable: {error}"));
    }

    /// One input sample, decoded into `sample` (swapped with the driver's, so both buffers
    /// are reused): the core, its outputs published, then recording and bookkeeping. Its
    /// receive time (DDS's, else the input thread's clock when it took the sample) stands in
    /// for a zero `JointState` stamp when `input.stamp_fallback` allows it.
    pub(super) fn handle_sample(
        &mut self,
        sample: &mut LiveSample,
        info: &ros2_client::MessageInfo,
        started: Instant,
        started_wall_ns: i64,
    ) -> Result<(), NodeError> {
        self.received += 1;
        self.ensure_core()?;
        let Some(core) = self.core.as_mut() else {
            return Ok(());
        };
        match sample {
            LiveSample::Accelerations(m) => std::mem::swap(self.driver.sample_mut(), m),
            LiveSample::JointState(m) => std::mem::swap(self.driver.joint_state_mut(), m),
        }
        let received_ns = info
            .received_timestamp()
            .map(|t| t.to_nanos())
            .filter(|&ns| ns > 0)
            .unwrap_or(started_wall_ns)
            .max(0) as u64;
        self.last_received_ns = received_ns;
        let processed =
            self.driver
                .process_decoded_at(core.as_mut(), Some(received_ns), &mut self.sink);
        let deferred = core.take_deferred_rejection();
        let notice = core.take_notice();
        let processed_at = self.sink.processed_at.take().unwrap_or(started);
        let published_at = self.sink.published_at.take().unwrap_or(processed_at);
        let ns = |from: Instant, to: Instant| to.saturating_duration_since(from).as_nanos() as u64;
        if let (Some(source), Some(stored)) = (info.source_timestamp(), info.received_timestamp()) {
            let (source, stored) = (source.to_nanos(), stored.to_nanos());
            self.stages.rings[Stages::DDS_RECEIVE]
                .push(stored.saturating_sub(source).max(0) as u64);
            self.stages.rings[Stages::WAKE]
                .push(started_wall_ns.saturating_sub(stored).max(0) as u64);
        }
        self.stages.rings[Stages::PROCESS].push(ns(started, processed_at));
        self.stages.rings[Stages::PUBLISH].push(ns(processed_at, published_at));
        if let Err(reason) = processed {
            self.count_rejection(&reason);
        }
        // One-time notices (untracked joints ignored, the stamp fallback used, ...).
        if let Some(notice) = notice {
            let text = format!("{}: {notice}", self.input_topic_name);
            self.log(LogLevel::Warn, text);
        }
        if let Some(deferred) = deferred {
            self.deferred_rejections += 1;
            let n = self.deferred_rejections;
            if n <= 5 || n.is_power_of_two() {
                let text = format!(
                    "{}: an earlier sample was rejected ({n} {} so far): {deferred}",
                    self.input_topic_name,
                    deferred.reason()
                );
                self.log(LogLevel::Warn, text);
            }
        }
        Ok(())
    }

    /// After the input path stopped: the core's pending outputs (log time: the last input's).
    pub(super) fn finish_core(&mut self) {
        let log_time_ns = self.last_input_log_ns();
        if let Some(core) = self.core.as_mut() {
            self.driver
                .finish(core.as_mut(), log_time_ns, &mut self.sink);
        }
    }
}
