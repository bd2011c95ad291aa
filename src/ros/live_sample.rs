//! The input thread's message, of the node's `input.type`, decoded in place by either backend's
//! input.

use crate::config::InputType;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;
use crate::msgs::sensor_msgs::msg::JointState;

/// The input thread's message, of the node's `input.type`.
pub(super) enum LiveSample {
    Accelerations(JointAccelerations),
    JointState(JointState),
}

impl LiveSample {
    pub(super) fn for_input(input_type: InputType) -> Self {
        match input_type {
            InputType::JointAccelerations => Self::Accelerations(JointAccelerations::default()),
            InputType::JointStates => Self::JointState(JointState::default()),
        }
    }
}
