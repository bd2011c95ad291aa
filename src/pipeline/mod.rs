//! Samples in, output messages out. Time comes from message stamps only, never from the wall
//! clock, so live and replayed runs give identical outputs.
//!
//! [`Pipeline::process`] takes one `JointAccelerations` sample and appends every output message
//! it causes (docs/design.md#output-timing):
//!
//! - **Per sample** (`output.rate_hz` = 0): each accepted sample eventually yields exactly one
//!   `JointHigherDerivatives` (+ `AccelerationEnergies` and `HigherOrderTorques` with a robot
//!   model) and one `sensor_msgs/JointState` (position, velocity, effort = Q with a model), stamped
//!   at its own knot and emitted when `spline.lag_samples` newer samples have arrived; the last
//!   `lag` of a fit are emitted when it ends (gap, reset, [`finish`](Pipeline::finish)).
//! - **On a grid** (`output.rate_hz` > 0): the same messages at every multiple of the period
//!   (1e9 / rate_hz ns, rounded to whole ns) in absolute stamp time, each emitted once, as soon as
//!   it is ≤ the knot `lag` behind the newest, by evaluating the spline between knots.
//! - `SegmentArray`: after a sample (or the end of a fit) that settled segments, those segments
//!   (one `Segment` per joint per interval, local basis); header stamp = end of the newest one.
//! - `DiagnosticArray`: whenever an accepted sample's stamp reaches the next whole second of
//!   stamp time (so at most once per second of data), the [`Counters`]; stamped with that sample.
//!
//! Output headers copy the `frame_id` of the latest accepted input.
//!
//! # Validation and gaps
//! A sample is rejected (and counted by [`Rejection::reason`]) if its stamp is invalid, its joints
//! do not map onto the tracked ones ([`validate::map_joints`]; another order is fine), a value is
//! beyond `input.max_abs_acceleration` (`out_of_range`) or
//! not finite, or its stamp is not after the previous accepted one. A rejected sample changes
//! nothing else: the outputs equal those of the stream without it.
//!
//! A stamp more than `input.max_gap` after the previous one is **held** (one sample, no output):
//! - the next valid sample continues from it (later, within max_gap) → the jump was real: the old
//!   fit is finished (its held-back outputs emitted), a new fit starts at the held sample carrying
//!   q and q' of the old fit's last knot, and `gap_restarts` counts it;
//! - the next valid sample continues the old stream (within max_gap of the previous accepted
//!   stamp) → the held stamp was an outlier: rejected as `stamp_outlier` (reported by
//!   [`Pipeline::take_deferred_rejection`], since `process` returns the current sample's result);
//! - neither → the jump is accepted as a gap restart and the sample is judged after it.
//!
//! At [`finish`](Pipeline::finish) a held sample is accepted as a gap restart.
//!
//! # Smoothing
//! With `spline.smoothing` ≠ off, q'' is the streaming Reinsch smoothing spline
//! ([`crate::spline::SmoothedStream`], natural at both ends). λ per joint is chosen once per run by
//! the batch rule (`auto`: σ estimated from high-order differences, or the configured σ, then the
//! discrepancy principle; `gcv`) on the first [`fit::SMOOTHING_BLOCK_SAMPLES`] accepted samples,
//! which are held (no output) until the block is full — or the fit ends earlier, when λ comes from
//! the samples so far (λ = 0, i.e. natural interpolation, if they are too few to estimate).

pub mod diagnostics;
mod emit;
pub mod fit;
pub mod joint_state;
mod messages;
pub mod output;
mod position;
mod position_gate;
mod position_path;
mod position_query;
mod position_sample;
mod position_start;
mod sequence;
mod services;
pub mod validate;

use std::collections::VecDeque;

pub use diagnostics::Counters;
pub use output::{OUTPUT_KINDS, Output, OutputKind, OutputQos, OutputSpec};
pub use services::{MAX_REPLY_BYTES, ReplyLimits};
pub use validate::{Notice, Rejection};

use crate::config::HodynConfig;
use crate::dynamics::Model;
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::spline::Derivatives;
use crate::spline::cubic::AccelerationSpline;
use crate::spline::smoothing::{Smoothing, lambda_from_initial_block};
use fit::Fit;
use messages::Robot;

/// Why a pipeline cannot be built from a configuration.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PipelineError {
    #[error("spline parameters: {0}")]
    Spline(String),
    #[error("parameter `spline.smoothing`: {0}")]
    Smoothing(String),
    #[error(
        "parameter `joints` {joints:?} does not match the robot model's movable joints {model:?} \
         (same names, any order)"
    )]
    JointsMismatch {
        joints: Vec<String>,
        model: Vec<String>,
    },
    #[error("parameter `{name}` has {found} values but {expected} joints are tracked")]
    InitialLength {
        name: &'static str,
        expected: usize,
        found: usize,
    },
    #[error(
        "parameters `initial.position`/`initial.velocity` need the joint order: set `joints` or give a robot model"
    )]
    InitialWithoutJoints,
    #[error("parameter `input.max_gap` must be positive and finite, got {0}")]
    MaxGap(f64),
    #[error(
        "the new robot model's movable joints {model:?} do not match the tracked joints \
         {tracked:?} (same names, any order)"
    )]
    ModelJoints {
        tracked: Vec<String>,
        model: Vec<String>,
    },
}

/// A sample held back because its stamp jumped further than `input.max_gap`.
struct Held {
    stamp_ns: i64,
    accelerations: Vec<f64>,
    frame_id: String,
}

const NS_PER_S: i64 = 1_000_000_000;

/// Spent output messages handed back through [`Pipeline::recycle`]: the builders overwrite them
/// instead of allocating names and arrays for every output.
#[derive(Default)]
struct Spares {
    derivatives: Vec<JointHigherDerivatives>,
    energies: Vec<AccelerationEnergies>,
    torques: Vec<HigherOrderTorques>,
    joint_states: Vec<JointState>,
    segments: Vec<SegmentArray>,
}

impl Spares {
    /// Spares kept per type: more than one sample's outputs (a grid rate above the sample rate
    /// or the end of a fit emit several), bounded so a caller recycling much at once cannot
    /// grow memory.
    const MAX_PER_TYPE: usize = 64;

    fn keep<T>(pool: &mut Vec<T>, message: T) {
        if pool.len() < Self::MAX_PER_TYPE {
            pool.push(message);
        }
    }
}

/// The deterministic core of hodyn: see the module documentation.
pub struct Pipeline {
    config: HodynConfig,
    smoothing: Smoothing,
    /// λ per joint once chosen (smoothing only).
    lambdas: Option<Vec<f64>>,
    robot: Option<Robot>,
    joints: Vec<String>,
    fit: Option<Fit>,
    /// Smoothing: samples of the initial block (stamp, accelerations in tracked order).
    block: Vec<(i64, Vec<f64>)>,
    /// q, q' at the first knot of the next fit.
    start_position: Vec<f64>,
    start_velocity: Vec<f64>,
    max_gap_ns: i64,
    grid_period_ns: i64,
    last_stamp_ns: Option<i64>,
    held: Option<Held>,
    deferred: Option<Rejection>,
    /// The position path (`input.type: joint_states`).
    position: Option<position::PositionPath>,
    /// One-time notices not yet taken by the adapter.
    notices: VecDeque<Notice>,
    frame_id: String,
    /// Per sample: stamps of the current fit's knots not yet output. Grid: the newest lag + 1.
    knot_stamps: VecDeque<i64>,
    next_grid_ns: Option<i64>,
    next_diagnostics_ns: Option<i64>,
    rejected_at_last_report: u64,
    counters: Counters,
    /// Outputs of a reset, emitted with the next process/finish.
    pending: Vec<Output>,
    order: Vec<usize>,
    accelerations: Vec<f64>,
    derivatives: Vec<Derivatives>,
    spares: Spares,
}

impl Pipeline {
    /// `model`: `None` = spline-only (no energies/torques, JointState without effort). Joints:
    /// `config.joints`, else the model's joint order, else the first valid message's (then fixed).
    pub fn new(config: &HodynConfig, model: Option<Model>) -> Result<Self, PipelineError> {
        let smoothing: Smoothing = config.spline_smoothing.parse().map_err(
            |e: crate::spline::smoothing::SmoothingError| PipelineError::Smoothing(e.to_string()),
        )?;
        let joints = if !config.joints.is_empty() {
            config.joints.clone()
        } else if let Some(model) = &model {
            model.joint_names().to_vec()
        } else {
            Vec::new()
        };
        let robot = match model {
            Some(model) => Some(
                Robot::new(model, &joints)
                    .map_err(|(joints, model)| PipelineError::JointsMismatch { joints, model })?,
            ),
            None => None,
        };
        let start = |name: &'static str, values: &[f64]| {
            if values.is_empty() {
                return Ok(vec![0.0; joints.len()]);
            }
            if joints.is_empty() {
                return Err(PipelineError::InitialWithoutJoints);
            }
            if values.len() != joints.len() {
                return Err(PipelineError::InitialLength {
                    name,
                    expected: joints.len(),
                    found: values.len(),
                });
            }
            Ok(values.to_vec())
        };
        let start_position = start("initial.position", &config.initial_position)?;
        let start_velocity = start("initial.velocity", &config.initial_velocity)?;
        // Check the spline settings now rather than at the first sample.
        let probe = fit::stream_config(config, smoothing, &[0.0], &[0.0]);
        fit::new_fit(probe, None).map_err(PipelineError::Spline)?;
        let grid_period_ns = if config.output_rate_hz > 0.0 {
            ((1e9 / config.output_rate_hz).round() as i64).max(1)
        } else {
            0
        };
        let mut pipeline = Self {
            config: config.clone(),
            smoothing,
            lambdas: None,
            robot,
            joints: Vec::new(),
            fit: None,
            block: Vec::new(),
            start_position,
            start_velocity,
            max_gap_ns: (config.input_max_gap_s * 1e9).min(i64::MAX as f64) as i64,
            grid_period_ns,
            last_stamp_ns: None,
            held: None,
            deferred: None,
            position: (config.input_type == crate::config::InputType::JointStates)
                .then(position::PositionPath::new),
            notices: VecDeque::new(),
            frame_id: String::new(),
            knot_stamps: VecDeque::new(),
            next_grid_ns: None,
            next_diagnostics_ns: None,
            rejected_at_last_report: 0,
            counters: Counters::default(),
            pending: Vec::new(),
            order: Vec::new(),
            accelerations: Vec::new(),
            derivatives: Vec::new(),
            spares: Spares::default(),
        };
        if !joints.is_empty() {
            pipeline.adopt_joints(joints);
        }
        Ok(pipeline)
    }

    fn adopt_joints(&mut self, joints: Vec<String>) {
        let n = joints.len();
        self.start_position.resize(n, 0.0);
        self.start_velocity.resize(n, 0.0);
        self.derivatives = vec![[0.0; 6]; n];
        self.accelerations = Vec::with_capacity(n);
        self.order = Vec::with_capacity(n);
        self.joints = joints;
    }

    /// The tracked joints, in output order (empty until known).
    pub fn joint_names(&self) -> &[String] {
        &self.joints
    }

    /// The counters (also published in the diagnostics).
    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    /// Whether a robot model is loaded (else spline-only).
    pub fn has_model(&self) -> bool {
        self.robot.is_some()
    }

    /// Replaces the robot model while running (a new robot description): every output built
    /// after this call — including those of the knots still held back by the lag — uses the new
    /// model; the spline fit (kinematics only) is untouched. The model must have exactly the
    /// tracked joints (any order); otherwise nothing changes. Before the joints are known the
    /// model's joints become the tracked ones.
    pub fn set_model(&mut self, model: Model) -> Result<(), PipelineError> {
        let tracked = if self.joints.is_empty() {
            model.joint_names().to_vec()
        } else {
            self.joints.clone()
        };
        let robot = Robot::new(model, &tracked)
            .map_err(|(tracked, model)| PipelineError::ModelJoints { tracked, model })?;
        if self.joints.is_empty() {
            self.adopt_joints(tracked);
        }
        self.robot = Some(robot);
        Ok(())
    }

    /// Changes `input.max_gap` (the one parameter the live node may change while running); it
    /// applies from the next sample (a held stamp jump is judged by the new value).
    pub fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), PipelineError> {
        if !(max_gap_s > 0.0 && max_gap_s.is_finite()) {
            return Err(PipelineError::MaxGap(max_gap_s));
        }
        self.config.input_max_gap_s = max_gap_s;
        self.max_gap_ns = (max_gap_s * 1e9).min(i64::MAX as f64) as i64;
        Ok(())
    }

    /// The configuration the pipeline runs with.
    pub fn config(&self) -> &HodynConfig {
        &self.config
    }

    /// One input sample; appends every output it causes to `out`. An invalid sample returns
    /// `Err(Rejection)`, is counted by reason and changes nothing else.
    pub fn process(
        &mut self,
        input: &JointAccelerations,
        out: &mut Vec<Output>,
    ) -> Result<(), Rejection> {
        out.append(&mut self.pending);
        let before = out.len();
        let result = if self.config.input_type == crate::config::InputType::JointStates {
            Err(Rejection::WrongInputType {
                expected: self.config.input_type.message_type(),
                found: crate::config::InputType::JointAccelerations.message_type(),
            })
        } else {
            self.process_valid(input, out)
        };
        if let Err(rejection) = &result {
            self.count_rejection(rejection);
        }
        self.counters.outputs += (out.len() - before) as u64;
        result
    }

    /// Empties `outputs`, keeping its messages for reuse by later outputs (instead of
    /// `outputs.clear()`): the per-sample path then allocates nothing for names and arrays.
    /// Optional; the outputs' values are the same either way.
    pub fn recycle(&mut self, outputs: &mut Vec<Output>) {
        let spares = &mut self.spares;
        for output in outputs.drain(..) {
            match output {
                Output::Derivatives(m) => Spares::keep(&mut spares.derivatives, m),
                Output::Energies(m) => Spares::keep(&mut spares.energies, m),
                Output::Torques(m) => Spares::keep(&mut spares.torques, m),
                Output::JointState(m) => Spares::keep(&mut spares.joint_states, m),
                Output::Segments(m) => Spares::keep(&mut spares.segments, m),
                Output::Diagnostics(_) => {}
            }
        }
    }

    /// Counts an input the adapter could not decode (reason `malformed_cdr`) and returns the
    /// rejection for its log line.
    pub fn reject_malformed(&mut self, message: impl Into<String>) -> Rejection {
        let rejection = Rejection::MalformedCdr {
            message: message.into(),
        };
        self.count_rejection(&rejection);
        rejection
    }

    /// The `stamp_outlier` rejection of an earlier, held sample that the last `process` call
    /// resolved (counted already), for the adapter's log.
    pub fn take_deferred_rejection(&mut self) -> Option<Rejection> {
        self.deferred.take()
    }

    fn count_rejection(&mut self, rejection: &Rejection) {
        self.counters.rejected[rejection.reason_index()] += 1;
    }

    /// End of input (replay end, node shutdown): emits the outputs still held back by the lag
    /// (a held stamp jump is accepted as a gap restart first). Samples after this start a new fit.
    pub fn finish(&mut self, out: &mut Vec<Output>) {
        out.append(&mut self.pending);
        let before = out.len();
        if self.position.is_some() {
            self.position_finish(out);
            self.counters.outputs += (out.len() - before) as u64;
            return;
        }
        if let Some(held) = self.held.take()
            && let Err(rejection) = self.accept_jump(held, out)
        {
            self.count_rejection(&rejection);
        }
        self.end_fit(out);
        self.counters.outputs += (out.len() - before) as u64;
    }
}
