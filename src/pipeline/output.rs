//! The pipeline's output messages and the one table of output kinds: topic, message type and
//! QoS of each. The live node (its publishers and recording), `hodyn replay` (its OUT topics
//! and `--expect`) and the plots read this table; nothing else lists the output topics.

use crate::msgs::diagnostic_msgs::msg::DiagnosticArray;
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use crate::msgs::sensor_msgs::msg::JointState;
use crate::msgs::{self, CdrError, TypeInfo};

/// The input topic, relative to the node's namespace (docs/interfaces.md).
pub const INPUT_TOPIC: &str = "joint_accelerations";

/// The input's message type.
pub const INPUT_TYPE: TypeInfo = TypeInfo::of::<JointAccelerations>();

/// The robot description topic, relative as robot_state_publisher publishes it:
/// `/arm1/robot_description` in namespace `/arm1` (remappable).
pub const ROBOT_DESCRIPTION_TOPIC: &str = "robot_description";

/// One output message of the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub enum Output {
    Derivatives(JointHigherDerivatives),
    Energies(AccelerationEnergies),
    Torques(HigherOrderTorques),
    JointState(JointState),
    Segments(SegmentArray),
    Diagnostics(DiagnosticArray),
}

/// The kind of an [`Output`], in the order of [`OUTPUT_KINDS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum OutputKind {
    Derivatives,
    Energies,
    Torques,
    JointState,
    Segments,
    Diagnostics,
}

/// How an output topic is offered. Every output is reliable, volatile, keep last 10 (the ROS
/// default profile) today; the adapters map this to their own QoS types.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum OutputQos {
    Reliable,
}

/// One row of the output table.
#[derive(Clone, Copy, Debug)]
pub struct OutputSpec {
    pub kind: OutputKind,
    /// Relative to the node's namespace; `/diagnostics` is absolute.
    pub topic: &'static str,
    pub type_info: TypeInfo,
    pub qos: OutputQos,
    /// Compared by `hodyn replay --expect`: not `/diagnostics`, whose live messages carry
    /// wall-clock figures a replay cannot reproduce.
    pub compared: bool,
}

/// Every output kind, indexed by [`OutputKind::index`].
pub const OUTPUT_KINDS: [OutputSpec; 6] = [
    spec::<JointHigherDerivatives>(OutputKind::Derivatives, "joint_higher_derivatives", true),
    spec::<AccelerationEnergies>(OutputKind::Energies, "acceleration_energies", true),
    spec::<HigherOrderTorques>(OutputKind::Torques, "higher_order_torques", true),
    spec::<JointState>(OutputKind::JointState, "estimated_joint_states", true),
    spec::<SegmentArray>(OutputKind::Segments, "segments", true),
    spec::<DiagnosticArray>(OutputKind::Diagnostics, "/diagnostics", false),
];

const fn spec<T: msgs::RosMessage>(
    kind: OutputKind,
    topic: &'static str,
    compared: bool,
) -> OutputSpec {
    OutputSpec {
        kind,
        topic,
        type_info: TypeInfo::of::<T>(),
        qos: OutputQos::Reliable,
        compared,
    }
}

impl OutputKind {
    /// Every kind, in table order.
    pub const ALL: [OutputKind; 6] = [
        OutputKind::Derivatives,
        OutputKind::Energies,
        OutputKind::Torques,
        OutputKind::JointState,
        OutputKind::Segments,
        OutputKind::Diagnostics,
    ];

    /// Position in [`OUTPUT_KINDS`] (and in per-kind arrays).
    pub const fn index(self) -> usize {
        self as usize
    }

    pub const fn spec(self) -> &'static OutputSpec {
        &OUTPUT_KINDS[self.index()]
    }

    /// The topic relative to the node's namespace, `/diagnostics` absolute.
    pub const fn topic(self) -> &'static str {
        self.spec().topic
    }

    /// The topic in a recording: `/<topic>` whatever the node's namespace, as `hodyn replay`
    /// writes its outputs, so live and replayed recordings compare like with like.
    pub fn recorded_topic(self) -> &'static str {
        RECORDED_TOPICS[self.index()]
    }

    pub const fn type_name(self) -> &'static str {
        self.spec().type_info.type_name
    }
}

/// `/<topic>` of each row (derived from the table; checked by a test below).
const RECORDED_TOPICS: [&str; 6] = [
    "/joint_higher_derivatives",
    "/acceleration_energies",
    "/higher_order_torques",
    "/estimated_joint_states",
    "/segments",
    "/diagnostics",
];

impl Output {
    pub fn kind(&self) -> OutputKind {
        match self {
            Output::Derivatives(_) => OutputKind::Derivatives,
            Output::Energies(_) => OutputKind::Energies,
            Output::Torques(_) => OutputKind::Torques,
            Output::JointState(_) => OutputKind::JointState,
            Output::Segments(_) => OutputKind::Segments,
            Output::Diagnostics(_) => OutputKind::Diagnostics,
        }
    }

    /// The topic, relative to the node's namespace, `/diagnostics` absolute.
    pub fn topic(&self) -> &'static str {
        self.kind().topic()
    }

    /// The header stamp, ns.
    pub fn stamp_ns(&self) -> i64 {
        let header = match self {
            Output::Derivatives(m) => &m.header,
            Output::Energies(m) => &m.header,
            Output::Torques(m) => &m.header,
            Output::JointState(m) => &m.header,
            Output::Segments(m) => &m.header,
            Output::Diagnostics(m) => &m.header,
        };
        header.stamp.as_nanos()
    }

    /// Appends the message's CDR payload (encapsulation header included) to `out`.
    pub fn encode_cdr_into(&self, out: &mut Vec<u8>) -> Result<(), CdrError> {
        match self {
            Output::Derivatives(m) => msgs::encode_cdr_into(m, out),
            Output::Energies(m) => msgs::encode_cdr_into(m, out),
            Output::Torques(m) => msgs::encode_cdr_into(m, out),
            Output::JointState(m) => msgs::encode_cdr_into(m, out),
            Output::Segments(m) => msgs::encode_cdr_into(m, out),
            Output::Diagnostics(m) => msgs::encode_cdr_into(m, out),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_in_kind_order_and_recorded_topics_follow_it() {
        for (i, kind) in OutputKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            assert_eq!(OUTPUT_KINDS[i].kind, kind);
            assert_eq!(
                kind.recorded_topic(),
                format!("/{}", kind.topic().trim_start_matches('/'))
            );
        }
        assert_eq!(
            OutputKind::Diagnostics.type_name(),
            "diagnostic_msgs/msg/DiagnosticArray"
        );
    }
}
