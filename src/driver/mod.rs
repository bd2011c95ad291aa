//! One sample's way through hodyn, the same for the live node, `hodyn replay` and the
//! benchmarks (docs/design.md#one-samples-path): the input's CDR bytes are decoded under the
//! one policy of [`crate::msgs::cdr`] into a reused message, the [`Core`] (the pipeline)
//! processes it, each output is encoded once into a reused buffer and handed to a [`Sink`]
//! (publish, record, or both), and the outputs go back to the core for reuse. Live equals
//! replay by construction (docs/design.md#live-equals-replay); after warm-up the path
//! allocates nothing (tests/pipeline_driver_alloc.rs).
//!
//! No ROS and no files here: the sinks are the adapters'.

pub mod bag_sink;
pub mod core;

pub use self::core::{Core, CoreError, CoreFactory, Input, model_from_urdf, pipeline_factory};

use crate::config::InputType;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;
use crate::msgs::sensor_msgs::msg::JointState;
use crate::msgs::{self, CdrError};
use crate::pipeline::{Output, OutputKind, Rejection};

/// Where a sample's bytes and outputs go. Called in order for each sample: [`input`]
/// (if [`wants_input`]), [`processed`], [`output`] per output, [`end_sample`].
///
/// [`input`]: Sink::input
/// [`wants_input`]: Sink::wants_input
/// [`processed`]: Sink::processed
/// [`output`]: Sink::output
/// [`end_sample`]: Sink::end_sample
pub trait Sink {
    /// Whether the sink takes the input's bytes (a recording).
    fn wants_input(&self) -> bool {
        false
    }
    /// The input's CDR payload (as received or stored) and its log time.
    fn input(&mut self, _cdr: &[u8], _log_time_ns: u64) {}
    /// The core has processed the sample (before its first output: for stage timing).
    fn processed(&mut self) {}
    /// One output, encoded (encapsulation header included). The sink may take the bytes by
    /// swapping `cdr` with a buffer of its own (the driver clears it before the next encode),
    /// so publishing needs no copy.
    fn output(&mut self, kind: OutputKind, stamp_ns: i64, log_time_ns: u64, cdr: &mut Vec<u8>);
    /// Every output of the sample has been handed over.
    fn end_sample(&mut self) {}
}

/// Why a sample gave no outputs of its own.
#[derive(Debug, thiserror::Error)]
pub enum SampleError {
    /// The payload could not be decoded (counted as `malformed_cdr` by the core).
    /// (Quoted, not chained as the source: one line says it all.)
    #[error("undecodable: {0}")]
    Malformed(CdrError),
    #[error("{0}")]
    Rejected(Rejection),
}

impl From<Rejection> for SampleError {
    fn from(rejection: Rejection) -> Self {
        Self::Rejected(rejection)
    }
}

/// The loop state around the core: the decoded sample, the outputs and the encode buffers,
/// all reused from sample to sample. A driver decodes one input type (`input.type`), fixed
/// when it is made: [`Driver::new`] accelerations, [`Driver::for_input`] either.
pub struct Driver {
    input_type: InputType,
    sample: JointAccelerations,
    joint_state: JointState,
    outputs: Vec<Output>,
    encoded: Vec<u8>,
    /// The decoded sample re-encoded for a recording sink (the live input path).
    input: Vec<u8>,
    per_kind: [u64; OutputKind::ALL.len()],
    encode_errors: u64,
}

impl Default for Driver {
    fn default() -> Self {
        Self::for_input(InputType::JointAccelerations)
    }
}

impl Driver {
    /// A driver of `JointAccelerations` samples.
    pub fn new() -> Self {
        Self::default()
    }

    /// A driver of the given input type.
    pub fn for_input(input_type: InputType) -> Self {
        Self {
            input_type,
            sample: JointAccelerations::default(),
            joint_state: JointState::default(),
            outputs: Vec::with_capacity(16),
            encoded: Vec::with_capacity(4096),
            input: Vec::new(),
            per_kind: [0; OutputKind::ALL.len()],
            encode_errors: 0,
        }
    }

    /// The input type this driver decodes.
    pub fn input_type(&self) -> InputType {
        self.input_type
    }

    /// A sample as stored (replay, benchmarks): the sink gets the bytes as they are, decodable
    /// or not; an undecodable one is counted by the core.
    pub fn process_cdr<C: Core + ?Sized, S: Sink + ?Sized>(
        &mut self,
        core: &mut C,
        cdr: &[u8],
        log_time_ns: u64,
        sink: &mut S,
    ) -> Result<(), SampleError> {
        if sink.wants_input() {
            sink.input(cdr, log_time_ns);
        }
        let decoded = match self.input_type {
            InputType::JointAccelerations => msgs::decode_cdr_into(cdr, &mut self.sample),
            InputType::JointStates => msgs::decode_cdr_into(cdr, &mut self.joint_state),
        };
        if let Err(error) = decoded {
            core.reject_malformed(&error.to_string());
            sink.processed();
            sink.end_sample();
            return Err(SampleError::Malformed(error));
        }
        // A stored sample's log time stands for its receive time (the stamp fallback).
        Ok(self.run(core, log_time_ns, Some(log_time_ns), sink)?)
    }

    /// Where a transport that decodes itself (the live DDS reader, under the same policy
    /// through [`msgs::cdr::InPlaceBody`]) puts the sample before [`process_decoded`].
    ///
    /// [`process_decoded`]: Self::process_decoded
    pub fn sample_mut(&mut self) -> &mut JointAccelerations {
        &mut self.sample
    }

    /// The `JointState` counterpart of [`sample_mut`](Self::sample_mut), for a driver made with
    /// [`InputType::JointStates`].
    pub fn joint_state_mut(&mut self) -> &mut JointState {
        &mut self.joint_state
    }

    /// The sample decoded into [`sample_mut`](Self::sample_mut) or
    /// [`joint_state_mut`](Self::joint_state_mut) (by the driver's input type); log time = its
    /// header stamp (time from stamps only, so a live recording is reproducible). No receive
    /// time: a `JointState` with a zero stamp is rejected even with `input.stamp_fallback`.
    pub fn process_decoded<C: Core + ?Sized, S: Sink + ?Sized>(
        &mut self,
        core: &mut C,
        sink: &mut S,
    ) -> Result<(), Rejection> {
        self.process_decoded_at(core, None, sink)
    }

    /// [`process_decoded`](Self::process_decoded) with the time the sample was received (ns
    /// since the epoch): a `JointState` whose stamp is zero is logged (and recorded) at it, and
    /// with `input.stamp_fallback` the core uses it as the stamp, so replaying the recording
    /// gives the same outputs.
    pub fn process_decoded_at<C: Core + ?Sized, S: Sink + ?Sized>(
        &mut self,
        core: &mut C,
        receive_time_ns: Option<u64>,
        sink: &mut S,
    ) -> Result<(), Rejection> {
        let log_time_ns = match self.input_type {
            InputType::JointAccelerations => self.sample.header.stamp.as_nanos().max(0) as u64,
            InputType::JointStates => {
                let stamp = &self.joint_state.header.stamp;
                match receive_time_ns {
                    Some(received) if stamp.sec == 0 && stamp.nanosec == 0 => received,
                    _ => stamp.as_nanos().max(0) as u64,
                }
            }
        };
        if sink.wants_input() {
            self.input.clear();
            let encoded = match self.input_type {
                InputType::JointAccelerations => {
                    msgs::encode_cdr_into(&self.sample, &mut self.input)
                }
                InputType::JointStates => msgs::encode_cdr_into(&self.joint_state, &mut self.input),
            };
            match encoded {
                Ok(()) => sink.input(&self.input, log_time_ns),
                Err(_) => self.encode_errors += 1,
            }
        }
        self.run(core, log_time_ns, receive_time_ns, sink)
    }

    /// The last `JointAccelerations` sample decoded (valid after a successful decode).
    pub fn sample(&self) -> &JointAccelerations {
        &self.sample
    }

    /// The last `JointState` sample decoded (valid after a successful decode).
    pub fn joint_state(&self) -> &JointState {
        &self.joint_state
    }

    /// End of input: the core's pending outputs, with the last input's log time.
    pub fn finish<C: Core + ?Sized, S: Sink + ?Sized>(
        &mut self,
        core: &mut C,
        log_time_ns: u64,
        sink: &mut S,
    ) {
        core.recycle(&mut self.outputs);
        core.finish(&mut self.outputs);
        self.emit(log_time_ns, sink);
        core.recycle(&mut self.outputs);
        sink.end_sample();
    }

    /// Outputs handed to sinks so far, per kind ([`OutputKind::index`]).
    pub fn outputs_per_kind(&self) -> &[u64; OutputKind::ALL.len()] {
        &self.per_kind
    }

    /// Outputs (and recorded inputs) that could not be encoded (never expected: counted).
    pub fn encode_errors(&self) -> u64 {
        self.encode_errors
    }

    fn run<C: Core + ?Sized, S: Sink + ?Sized>(
        &mut self,
        core: &mut C,
        log_time_ns: u64,
        receive_time_ns: Option<u64>,
        sink: &mut S,
    ) -> Result<(), Rejection> {
        core.recycle(&mut self.outputs);
        let input = match self.input_type {
            InputType::JointAccelerations => Input::Accelerations(&self.sample),
            InputType::JointStates => Input::JointState {
                message: &self.joint_state,
                receive_time_ns,
            },
        };
        let result = core.process(input, &mut self.outputs);
        sink.processed();
        self.emit(log_time_ns, sink);
        core.recycle(&mut self.outputs);
        sink.end_sample();
        result
    }

    fn emit<S: Sink + ?Sized>(&mut self, log_time_ns: u64, sink: &mut S) {
        for output in &self.outputs {
            self.encoded.clear();
            if output.encode_cdr_into(&mut self.encoded).is_err() {
                self.encode_errors += 1;
                continue;
            }
            let kind = output.kind();
            self.per_kind[kind.index()] += 1;
            sink.output(kind, output.stamp_ns(), log_time_ns, &mut self.encoded);
        }
    }
}
