//! DDS plumbing for ros2-client: the participant (domain id and discovery range from the ROS
//! environment variables), QoS profiles, topic-name resolution with remaps, and the
//! `ros2_client::Message` marker for hodyn's generated types.

use std::net::{IpAddr, Ipv4Addr};

use ros2_client::{
    Context, Message, Name, NodeName, QosProfile,
    qos::{Durability, History, Reliability, WhenFull},
};
use rustdds::DomainParticipantBuilder;

use crate::msgs;

/// Where discovery may look for peers (ROS_AUTOMATIC_DISCOVERY_RANGE).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// `SUBNET` or unset: RustDDS's defaults (multicast on the real interfaces).
    Subnet,
    /// `LOCALHOST`: only 127.0.0.1, unicast (no multicast anywhere).
    Localhost,
    /// `OFF`: no discovery at all.
    Off,
}

/// The participant settings taken from the environment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DdsEnvironment {
    pub domain_id: u16,
    pub discovery: DiscoveryRange,
}

/// A bad ROS environment variable or a participant that could not be created.
#[derive(Debug, thiserror::Error)]
pub enum DdsError {
    #[error("ROS_DOMAIN_ID={value:?}: expected an integer 0..=232")]
    DomainId { value: String },
    #[error(
        "ROS_AUTOMATIC_DISCOVERY_RANGE={value:?}: expected SUBNET, LOCALHOST, OFF or SYSTEM_DEFAULT"
    )]
    DiscoveryRange { value: String },
    #[error("creating the DDS participant on domain {domain_id}: {message}")]
    Participant { domain_id: u16, message: String },
    #[error("name `{name}`: {message}")]
    Name { name: String, message: String },
    #[error("creating {what}: {message}")]
    Create { what: String, message: String },
}

impl DdsEnvironment {
    /// Reads ROS_DOMAIN_ID (default 0), ROS_AUTOMATIC_DISCOVERY_RANGE (default SUBNET) and the
    /// older ROS_LOCALHOST_ONLY=1 (which means LOCALHOST).
    pub fn from_env() -> Result<Self, DdsError> {
        Self::from_vars(|name| std::env::var(name).ok())
    }

    /// As [`from_env`](Self::from_env), with the variables looked up by `var`.
    pub fn from_vars(var: impl Fn(&str) -> Option<String>) -> Result<Self, DdsError> {
        let domain_id = match var("ROS_DOMAIN_ID").filter(|v| !v.trim().is_empty()) {
            None => 0,
            Some(value) => value
                .trim()
                .parse::<u16>()
                .ok()
                .filter(|d| *d <= 232)
                .ok_or(DdsError::DomainId { value })?,
        };
        let localhost_only = var("ROS_LOCALHOST_ONLY").is_some_and(|v| v.trim() == "1");
        let discovery = match var("ROS_AUTOMATIC_DISCOVERY_RANGE")
            .map(|v| v.trim().to_ascii_uppercase())
            .as_deref()
        {
            None | Some("") | Some("SYSTEM_DEFAULT") | Some("SUBNET") if localhost_only => {
                DiscoveryRange::Localhost
            }
            None | Some("") | Some("SYSTEM_DEFAULT") | Some("SUBNET") => DiscoveryRange::Subnet,
            Some("LOCALHOST") => DiscoveryRange::Localhost,
            Some("OFF") => DiscoveryRange::Off,
            Some(_) => {
                return Err(DdsError::DiscoveryRange {
                    value: var("ROS_AUTOMATIC_DISCOVERY_RANGE").unwrap_or_default(),
                });
            }
        };
        Ok(Self {
            domain_id,
            discovery,
        })
    }

    /// A new ros2-client Context on its own DDS participant. One per node: a node's own
    /// publisher does not reach its own subscription through one Context without multicast.
    pub fn new_context(&self) -> Result<Context, DdsError> {
        let loopback = [IpAddr::V4(Ipv4Addr::LOCALHOST)];
        let builder = DomainParticipantBuilder::new(self.domain_id);
        let builder = match self.discovery {
            DiscoveryRange::Subnet => builder,
            DiscoveryRange::Localhost => builder.with_only_networks(loopback),
            DiscoveryRange::Off => builder
                .with_only_networks(Vec::<IpAddr>::new())
                .same_host_loopback(false),
        };
        let participant = builder.build().map_err(|e| DdsError::Participant {
            domain_id: self.domain_id,
            message: e.to_string(),
        })?;
        Context::from_domain_participant(participant).map_err(|e| DdsError::Participant {
            domain_id: self.domain_id,
            message: e.to_string(),
        })
    }
}

/// Outputs and services: reliable, volatile, keep last 10 (the ROS default profile; ros2-client
/// has no constant for it). Publishing never waits for a slow reader.
pub fn reliable_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .history(History::KeepLast { depth: 10 })
}

/// The reader history of `input.qos: reliable`: 3000 samples, 0.3 s at 10 kHz (3 s at 1 kHz).
/// A keep-last reliable reader still overwrites its oldest unread samples when the node stalls
/// for longer than the history lasts (depth 1000 = 0.1 s at 10 kHz lost 238 of 600 000 in a
/// 60 s run while receive/wake p99 reached 2–3 ms). The depth costs memory all the time:
/// RustDDS keeps that many samples in the topic cache even once taken, ~470 B each for the
/// 7-joint sample (measured with tests/ros_load.rs: depth 10 000 lost nothing but raised the
/// steady RSS from 28 to 33 MB, over the 30 MB goal). KEEP_ALL is no alternative: RustDDS then
/// bounds the cache by the resource limits (default 64 samples), not by the history.
pub const RELIABLE_INPUT_DEPTH: usize = 3000;

/// rclcpp's SensorDataQoS: best effort, volatile, keep last 5.
pub fn sensor_data_qos() -> QosProfile {
    QosProfile::subscription_default()
        .reliability_best_effort()
        .history(History::KeepLast { depth: 5 })
}

/// Latched topics such as `robot_description`: reliable, transient local, keep last 1.
pub fn latched_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Fail,
        })
        .durability(Durability::TransientLocal)
        .history(History::KeepLast { depth: 1 })
}

/// `/clock`: best effort keep last 1 as rclcpp's clock subscription.
pub fn clock_qos() -> QosProfile {
    QosProfile::subscription_default()
}

/// Resolves topic and service names as rcl does: `~/x` → `<node fqn>/x`, relative `x` →
/// `<namespace>/x`, absolute unchanged; then the first matching remap rule applies (rules may
/// name the topic as written or as resolved).
#[derive(Clone, Debug)]
pub struct NameResolver {
    namespace: String,
    node_name: String,
    remaps: Vec<(String, String)>,
}

impl NameResolver {
    pub fn new(namespace: &str, node_name: &str, remaps: &[(String, String)]) -> Self {
        let namespace = format!("/{}", namespace.trim_matches('/'));
        Self {
            namespace,
            node_name: node_name.to_owned(),
            remaps: remaps.to_vec(),
        }
    }

    pub fn namespace(&self) -> &str {
        &self.namespace
    }

    pub fn node_name(&self) -> &str {
        &self.node_name
    }

    /// `/ns/node`.
    pub fn node_fqn(&self) -> String {
        format!(
            "{}/{}",
            self.namespace.trim_end_matches('/'),
            self.node_name
        )
    }

    fn expand(&self, name: &str) -> String {
        if let Some(private) = name.strip_prefix("~/") {
            let ns = self.namespace.trim_end_matches('/');
            format!("{ns}/{}/{private}", self.node_name)
        } else if name.starts_with('/') {
            name.to_owned()
        } else {
            let ns = self.namespace.trim_end_matches('/');
            format!("{ns}/{name}")
        }
    }

    /// The absolute name `name` resolves to.
    pub fn resolve(&self, name: &str) -> String {
        let expanded = self.expand(name);
        for (from, to) in &self.remaps {
            if from == name || self.expand(from) == expanded {
                return self.expand(to);
            }
        }
        expanded
    }

    /// The resolved name as a ros2-client [`Name`].
    pub fn ros_name(&self, name: &str) -> Result<Name, DdsError> {
        let resolved = self.resolve(name);
        Name::parse(&resolved).map_err(|e| DdsError::Name {
            name: resolved.clone(),
            message: format!("{e:?}"),
        })
    }

    /// The node's ros2-client [`NodeName`].
    pub fn ros_node_name(&self) -> Result<NodeName, DdsError> {
        NodeName::new(&self.namespace, &self.node_name).map_err(|e| DdsError::Name {
            name: format!("{}/{}", self.namespace, self.node_name),
            message: format!("{e:?}"),
        })
    }
}

macro_rules! ros_messages {
    ($($t:ty),* $(,)?) => { $(impl Message for $t {})* };
}

ros_messages!(
    msgs::builtin_interfaces::msg::Time,
    msgs::std_msgs::msg::Header,
    msgs::std_msgs::msg::String,
    msgs::sensor_msgs::msg::JointState,
    msgs::diagnostic_msgs::msg::DiagnosticArray,
    msgs::diagnostic_msgs::msg::DiagnosticStatus,
    msgs::diagnostic_msgs::msg::KeyValue,
    msgs::hodyn_msgs::msg::JointAccelerations,
    msgs::hodyn_msgs::msg::JointHigherDerivatives,
    msgs::hodyn_msgs::msg::AccelerationEnergies,
    msgs::hodyn_msgs::msg::HigherOrderTorques,
    msgs::hodyn_msgs::msg::Segment,
    msgs::hodyn_msgs::msg::SegmentArray,
    msgs::hodyn_msgs::srv::Evaluate_Request,
    msgs::hodyn_msgs::srv::Evaluate_Response,
    msgs::hodyn_msgs::srv::GetSegments_Request,
    msgs::hodyn_msgs::srv::GetSegments_Response,
    msgs::hodyn_msgs::srv::Reset_Request,
    msgs::hodyn_msgs::srv::Reset_Response,
);

/// A message encoded once as CDR (little endian, 4-byte encapsulation header included, as
/// [`msgs::encode_cdr`] writes it), published as those bytes: RustDDS's serializer writes the
/// body verbatim, so the wire payload equals that of publishing the message itself, and the
/// same bytes can go to the recorder. Shared so the caller gets its buffer back for the next
/// message once `publish` returned.
#[derive(Clone, Debug, Default)]
pub struct EncodedCdr(pub std::sync::Arc<Vec<u8>>);

impl serde::Serialize for EncodedCdr {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        use serde::ser::SerializeTuple;
        let body = self.0.get(msgs::CDR_LE_HEADER.len()..).unwrap_or_default();
        // 8-byte words at offsets that are multiples of 8 from the body's start, so the CDR
        // serializer adds no padding: the bytes come out as they went in, 8 per call.
        let words = body.chunks_exact(8);
        let tail = words.remainder();
        let mut tuple = serializer.serialize_tuple(words.len() + tail.len())?;
        for word in words {
            let mut w = [0u8; 8];
            w.copy_from_slice(word);
            tuple.serialize_element(&u64::from_le_bytes(w))?;
        }
        for byte in tail {
            tuple.serialize_element(byte)?;
        }
        tuple.end()
    }
}

/// `pkg/msg/Type` → ros2-client's MessageTypeName.
pub fn message_type_name<T: msgs::RosMessage>() -> ros2_client::MessageTypeName {
    let mut parts = T::TYPE_NAME.split('/');
    let package = parts.next().unwrap_or_default();
    let name = parts.next_back().unwrap_or_default();
    ros2_client::MessageTypeName::new(package, name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn encoded_cdr_is_published_as_the_message_itself() {
        use crate::msgs::hodyn_msgs::msg::JointHigherDerivatives;
        use rustdds::no_key::SerializerAdapter;
        use rustdds::serialization::CDRSerializerAdapter;
        // Odd lengths (a 3-letter frame id, 3 joints) so padding and the byte tail both occur.
        let msg = JointHigherDerivatives {
            header: crate::msgs::std_msgs::msg::Header {
                stamp: crate::msgs::builtin_interfaces::msg::Time::from_nanos(1_234_567_891),
                frame_id: "abc".into(),
            },
            name: vec!["j1".into(), "joint_2".into(), "j".into()],
            jerk: vec![1.0, -2.5, 3.25],
            snap: vec![0.5; 3],
            ..Default::default()
        };
        let direct =
            CDRSerializerAdapter::<JointHigherDerivatives>::to_bytes(&msg).expect("direct");
        let encoded = crate::msgs::encode_cdr(&msg).expect("encode");
        let raw = CDRSerializerAdapter::<EncodedCdr>::to_bytes(&EncodedCdr(std::sync::Arc::new(
            encoded.clone(),
        )))
        .expect("raw");
        assert_eq!(raw, direct);
        assert_eq!(&encoded[4..], &direct[..]);
    }

    #[test]
    fn names_resolve_like_rcl() {
        let remaps = vec![
            ("joint_accelerations".to_owned(), "/imu/acc".to_owned()),
            ("/arm/segments".to_owned(), "segs".to_owned()),
        ];
        let r = NameResolver::new("/arm", "hodyn", &remaps);
        assert_eq!(r.resolve("joint_accelerations"), "/imu/acc");
        assert_eq!(r.resolve("segments"), "/arm/segs");
        assert_eq!(r.resolve("~/evaluate"), "/arm/hodyn/evaluate");
        assert_eq!(r.resolve("/diagnostics"), "/diagnostics");
        assert_eq!(r.node_fqn(), "/arm/hodyn");
        let root = NameResolver::new("/", "hodyn", &[]);
        assert_eq!(root.resolve("segments"), "/segments");
        assert_eq!(root.resolve("~/reset"), "/hodyn/reset");
        assert_eq!(root.node_fqn(), "/hodyn");
    }

    #[test]
    fn robot_description_follows_the_namespace_and_remaps() {
        use crate::ros::node::topics::ROBOT_DESCRIPTION;
        // As robot_state_publisher in the same namespace publishes it: no cross-talk between
        // two namespaced robots.
        let arm1 = NameResolver::new("/arm1", "hodyn", &[]);
        let arm2 = NameResolver::new("/arm2", "hodyn", &[]);
        assert_eq!(arm1.resolve(ROBOT_DESCRIPTION), "/arm1/robot_description");
        assert_eq!(arm2.resolve(ROBOT_DESCRIPTION), "/arm2/robot_description");
        let root = NameResolver::new("/", "hodyn", &[]);
        assert_eq!(root.resolve(ROBOT_DESCRIPTION), "/robot_description");
        let remapped = NameResolver::new(
            "/arm1",
            "hodyn",
            &[("robot_description".to_owned(), "/shared/urdf".to_owned())],
        );
        assert_eq!(remapped.resolve(ROBOT_DESCRIPTION), "/shared/urdf");
    }

    #[test]
    fn environment_is_checked() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |name: &str| {
                pairs
                    .iter()
                    .find(|(k, _)| *k == name)
                    .map(|(_, v)| v.to_string())
            }
        };
        let e = DdsEnvironment::from_vars(env(&[
            ("ROS_DOMAIN_ID", "42"),
            ("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST"),
        ]))
        .expect("valid");
        assert_eq!(e.domain_id, 42);
        assert_eq!(e.discovery, DiscoveryRange::Localhost);
        let e = DdsEnvironment::from_vars(env(&[])).expect("valid");
        assert_eq!((e.domain_id, e.discovery), (0, DiscoveryRange::Subnet));
        let e = DdsEnvironment::from_vars(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "off")]))
            .expect("valid");
        assert_eq!(e.discovery, DiscoveryRange::Off);
        let e = DdsEnvironment::from_vars(env(&[("ROS_LOCALHOST_ONLY", "1")])).expect("valid");
        assert_eq!(e.discovery, DiscoveryRange::Localhost);
        assert!(DdsEnvironment::from_vars(env(&[("ROS_DOMAIN_ID", "300")])).is_err());
        assert!(
            DdsEnvironment::from_vars(env(&[("ROS_AUTOMATIC_DISCOVERY_RANGE", "LAN")])).is_err()
        );
    }
}
