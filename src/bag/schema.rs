//! The rosbag2 conventions for schemas and channels in a `ros2`-profile MCAP file.
//!
//! Schema: name `pkg/msg/Type`, encoding `ros2msg`, data = the rosbag2 schema text
//! ([`RosMessage::SCHEMA_TEXT`], generated with the message types). Channel: message encoding
//! `cdr`, metadata `offered_qos_profiles` (the YAML rosbag2_storage writes, see
//! [`QosProfile::to_rosbag2_yaml`]) and `topic_type_hash` ([`RosMessage::TYPE_HASH`], RIHS01).

use std::collections::BTreeMap;

use crate::msgs::RosMessage;

/// MCAP profile of rosbag2 files.
pub const PROFILE: &str = "ros2";
/// Schema encoding of `.msg` based schemas.
pub const SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of CDR payloads.
pub const MESSAGE_ENCODING: &str = "cdr";
/// Channel metadata key of the YAML list of offered QoS profiles.
pub const QOS_METADATA_KEY: &str = "offered_qos_profiles";
/// Channel metadata key of the RIHS01 type hash.
pub const TYPE_HASH_METADATA_KEY: &str = "topic_type_hash";

/// The QoS reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    Reliable,
    BestEffort,
}

/// The QoS durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    Volatile,
    TransientLocal,
}

/// The QoS profile a recorded publisher offered (history is always keep-last here; deadline,
/// lifespan and liveliness lease are the ROS defaults: infinite, liveliness automatic).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QosProfile {
    pub depth: u32,
    pub reliability: Reliability,
    pub durability: Durability,
}

impl QosProfile {
    /// The ROS default for publishers: reliable, volatile, keep last 10.
    pub const RELIABLE: Self = Self {
        depth: 10,
        reliability: Reliability::Reliable,
        durability: Durability::Volatile,
    };
    /// `rclcpp::SensorDataQoS`: best effort, volatile, keep last 5.
    pub const SENSOR_DATA: Self = Self {
        depth: 5,
        reliability: Reliability::BestEffort,
        durability: Durability::Volatile,
    };

    /// The `offered_qos_profiles` YAML as rosbag2_storage (Jazzy, metadata version ≥ 9)
    /// writes it: yaml-cpp block style, policy names from `rmw_qos_*_to_str`, durations as
    /// `sec`/`nsec` with `RMW_DURATION_INFINITE` = {9223372036, 854775807}, no final newline.
    pub fn to_rosbag2_yaml(&self) -> String {
        let reliability = match self.reliability {
            Reliability::Reliable => "reliable",
            Reliability::BestEffort => "best_effort",
        };
        let durability = match self.durability {
            Durability::Volatile => "volatile",
            Durability::TransientLocal => "transient_local",
        };
        const INFINITE: &str = "\n    sec: 9223372036\n    nsec: 854775807";
        format!(
            "- history: keep_last\n  depth: {depth}\n  reliability: {reliability}\n  \
             durability: {durability}\n  deadline:{INFINITE}\n  lifespan:{INFINITE}\n  \
             liveliness: automatic\n  liveliness_lease_duration:{INFINITE}\n  \
             avoid_ros_namespace_conventions: false",
            depth = self.depth
        )
    }
}

/// The channel metadata rosbag2 writes for a topic of type `T`.
pub fn channel_metadata<T: RosMessage>(qos: &QosProfile) -> BTreeMap<String, String> {
    channel_metadata_for(T::TYPE_HASH, qos)
}

/// The channel metadata for a type given by its RIHS01 hash.
pub fn channel_metadata_for(type_hash: &str, qos: &QosProfile) -> BTreeMap<String, String> {
    BTreeMap::from([
        (QOS_METADATA_KEY.to_string(), qos.to_rosbag2_yaml()),
        (TYPE_HASH_METADATA_KEY.to_string(), type_hash.to_string()),
    ])
}
