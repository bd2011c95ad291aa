//! The processing core as the driver and the live node use it: the pipeline in the product, a
//! stand-in in the node's transport tests.

use crate::config::HodynConfig;
use crate::dynamics::{Model, ModelConfig, ModelError};
use crate::msgs::diagnostic_msgs::msg::DiagnosticStatus;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;
use crate::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::pipeline::{Notice, Output, Pipeline, PipelineError, Rejection};

/// One decoded input sample as the core gets it: the message of the configured `input.type`.
#[derive(Clone, Copy, Debug)]
pub enum Input<'a> {
    /// `hodyn_msgs/msg/JointAccelerations`.
    Accelerations(&'a JointAccelerations),
    /// `sensor_msgs/msg/JointState`, with the time it was received or logged (ns since the
    /// epoch; `None` when unknown), used for a zero `header.stamp` only when
    /// `input.stamp_fallback` allows it.
    JointState {
        message: &'a JointState,
        receive_time_ns: Option<u64>,
    },
}

/// Why a core refused a request to change it while running.
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    #[error(transparent)]
    Pipeline(#[from] PipelineError),
    #[error("this processing core cannot change its robot model while running")]
    ModelChangeUnsupported,
}

/// The processing core: samples in, outputs out, and the services the node offers on it.
pub trait Core: Send {
    /// Processes one sample; on rejection returns the reason (the core counts it).
    fn process(&mut self, input: Input<'_>, out: &mut Vec<Output>) -> Result<(), Rejection>;
    /// Emits what is still pending at the end of the input.
    fn finish(&mut self, out: &mut Vec<Output>);
    /// Empties `out` after its outputs were encoded; a core may keep the messages for reuse.
    fn recycle(&mut self, out: &mut Vec<Output>) {
        out.clear();
    }
    fn reset(&mut self, request: &Reset_Request) -> Reset_Response;
    fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response;
    fn get_segments(&self, request: &GetSegments_Request) -> GetSegments_Response;
    /// The core's counters as a diagnostic status.
    fn diagnostic_status(&self) -> DiagnosticStatus;
    /// A new `input.max_gap` (s) while running.
    fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), CoreError>;
    /// An earlier sample's rejection that the last `process` call resolved (a held stamp that
    /// turned out an outlier; counted already), for the adapter's log.
    fn take_deferred_rejection(&mut self) -> Option<Rejection> {
        None
    }
    /// A one-time notice the last `process` call raised (e.g. joints of the input that are not
    /// tracked and ignored), for the adapter's log; counted by the core already.
    fn take_notice(&mut self) -> Option<Notice> {
        None
    }
    /// Counts an input sample that could not be decoded.
    fn reject_malformed(&mut self, _message: &str) {}
    /// A new robot model while running, applied from the next sample on; on error (e.g. other
    /// joints) the old model stays.
    fn set_model(&mut self, _model: Model) -> Result<(), CoreError> {
        Err(CoreError::ModelChangeUnsupported)
    }
}

/// Builds the core once the configuration and the robot model (if any) are known.
pub type CoreFactory =
    Box<dyn Fn(&HodynConfig, Option<Model>) -> Result<Box<dyn Core>, CoreError> + Send + Sync>;

impl Core for Pipeline {
    fn process(&mut self, input: Input<'_>, out: &mut Vec<Output>) -> Result<(), Rejection> {
        match input {
            Input::Accelerations(message) => Pipeline::process(self, message, out),
            Input::JointState {
                message,
                receive_time_ns,
            } => Pipeline::process_joint_state(self, message, receive_time_ns, out),
        }
    }

    fn take_notice(&mut self) -> Option<Notice> {
        Pipeline::take_notice(self)
    }

    fn take_deferred_rejection(&mut self) -> Option<Rejection> {
        Pipeline::take_deferred_rejection(self)
    }

    fn finish(&mut self, out: &mut Vec<Output>) {
        Pipeline::finish(self, out);
    }

    fn recycle(&mut self, out: &mut Vec<Output>) {
        Pipeline::recycle(self, out);
    }

    fn reset(&mut self, request: &Reset_Request) -> Reset_Response {
        Pipeline::reset(self, request)
    }

    fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response {
        Pipeline::evaluate(self, request)
    }

    fn get_segments(&self, request: &GetSegments_Request) -> GetSegments_Response {
        Pipeline::get_segments(self, request)
    }

    fn diagnostic_status(&self) -> DiagnosticStatus {
        Pipeline::diagnostic_status(self)
    }

    fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), CoreError> {
        Ok(Pipeline::set_max_gap(self, max_gap_s)?)
    }

    fn reject_malformed(&mut self, message: &str) {
        Pipeline::reject_malformed(self, message);
    }

    fn set_model(&mut self, model: Model) -> Result<(), CoreError> {
        Ok(Pipeline::set_model(self, model)?)
    }
}

/// The pipeline as the node's core.
pub fn pipeline_factory() -> CoreFactory {
    Box::new(|config: &HodynConfig, model: Option<Model>| {
        Ok(Box::new(Pipeline::new(config, model)?) as Box<dyn Core>)
    })
}

/// The robot model from URDF text with the configuration's joints and gravity (the node and
/// `hodyn replay` build it the same way).
pub fn model_from_urdf(urdf: &str, config: &HodynConfig) -> Result<Model, ModelError> {
    let model_config = ModelConfig {
        joints: (!config.joints.is_empty()).then(|| config.joints.clone()),
        gravity: config.gravity,
        ..ModelConfig::default()
    };
    Model::from_urdf_str(urdf, &model_config)
}
