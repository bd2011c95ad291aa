//! The input subscription on either backend, and its thread once started: the one place the
//! node's input path depends on the transport.

use std::sync::Arc;

use super::error::NodeError;

/// The input subscription.
// Made at start-up and kept for the run (a handful per node): boxing the larger backend's
// handle would save nothing.
#[allow(clippy::large_enum_variant)]
pub(super) enum Input {
    Dds(super::input::InputSubscription, crate::config::InputType),
    #[cfg(feature = "zenoh")]
    ZenohAccelerations(
        ros2_client::zenoh::Subscription<crate::msgs::hodyn_msgs::msg::JointAccelerations>,
    ),
    #[cfg(feature = "zenoh")]
    ZenohJointStates(ros2_client::zenoh::Subscription<crate::msgs::sensor_msgs::msg::JointState>),
}

/// The input thread, running.
pub(super) enum RunningInput {
    Dds(super::input::InputHandle),
    #[cfg(feature = "zenoh")]
    Zenoh(super::zenoh_input::ZenohInput),
}

impl Input {
    /// Starts the input thread: each sample is processed and published there.
    pub(super) fn start(
        self,
        path: super::input::InputPath,
        state: Arc<std::sync::Mutex<super::processing::Processing>>,
        to_node: tokio::sync::mpsc::UnboundedSender<super::processing::FromInput>,
    ) -> Result<RunningInput, NodeError> {
        #[cfg(feature = "zenoh")]
        use super::live_sample::LiveSample;
        match self {
            Self::Dds(input, input_type) => {
                super::input::InputHandle::start(path, input_type, input, state, to_node)
                    .map(RunningInput::Dds)
            }
            #[cfg(feature = "zenoh")]
            Self::ZenohAccelerations(input) => super::zenoh_input::ZenohInput::start(
                input,
                LiveSample::Accelerations,
                state,
                to_node,
            )
            .map(RunningInput::Zenoh),
            #[cfg(feature = "zenoh")]
            Self::ZenohJointStates(input) => {
                super::zenoh_input::ZenohInput::start(input, LiveSample::JointState, state, to_node)
                    .map(RunningInput::Zenoh)
            }
        }
    }
}

impl RunningInput {
    /// Ends the input thread after the sample in hand.
    pub(super) fn stop(self) {
        match self {
            Self::Dds(handle) => handle.stop(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(handle) => handle.stop(),
        }
    }
}
