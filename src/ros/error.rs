//! Why the live node could not start or stopped with an error.

use super::{affinity, dds};
use crate::config::params_file;
use crate::driver::CoreError;
use crate::dynamics::ModelError;

/// Why the node could not start or stopped with an error. Each variant's text is complete on
/// its own (a wrapped error is not repeated in an outer message).
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error(transparent)]
    Dds(#[from] dds::DdsError),
    #[error(transparent)]
    Params(#[from] params_file::ParamsFileError),
    #[error(transparent)]
    Parameter(#[from] crate::config::ParameterError),
    #[error("robot model: {source_name}: cannot read: {cause}")]
    ModelFile {
        source_name: String,
        cause: std::io::Error,
    },
    #[error("robot model: {source_name}: {cause}")]
    Model {
        source_name: String,
        cause: ModelError,
    },
    // The wrapped errors are quoted, not chained as sources: one line says it all.
    #[error("processing core: {0}")]
    Core(CoreError),
    #[error("recording: {0}")]
    Recording(crate::bag::BagError),
    #[error("creating {what}: {message}")]
    Create { what: String, message: String },
    #[error(transparent)]
    Affinity(#[from] affinity::AffinityError),
}

/// Why a robot description from the topic was refused (the old model, if any, stays).
#[derive(Debug, thiserror::Error)]
pub enum DescriptionError {
    #[error(transparent)]
    Model(#[from] ModelError),
    #[error(transparent)]
    Core(#[from] CoreError),
    #[error(transparent)]
    Node(#[from] Box<NodeError>),
}

/// Why a parameter change was refused (the reason given to the caller).
#[derive(Debug, thiserror::Error)]
pub enum ChangeError {
    #[error("use_sim_time: {0}")]
    SimTime(String),
    #[error(transparent)]
    Core(#[from] CoreError),
    #[error("parameter `{0}` cannot be changed at run time")]
    ReadOnly(String),
}

/// A ros2-client creation error for `what`.
pub(super) fn create_err(
    what: impl Into<String>,
) -> impl FnOnce(ros2_client::CreateError) -> NodeError {
    let what = what.into();
    move |e| NodeError::Create {
        what,
        message: format!("{e:?}"),
    }
}
