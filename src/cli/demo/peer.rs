//! The demo's own ROS 2 node, which carries the simulated sensor and the status watch, on the
//! node's middleware: its own DDS participant, or a Zenoh session through the demo's router
//! (docs/zenoh.md).

use std::time::Duration;

use anyhow::anyhow;
use hodyn::ros::dds::DdsEnvironment;
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};

const PEER_NAME: &str = "hodyn_demo_sensor";

/// The sensor-and-watch node.
// One per demo, kept for the run: boxing the larger backend's handle would save nothing.
#[allow(clippy::large_enum_variant)]
pub(super) enum DemoPeer {
    Dds {
        node: ros2_client::Node,
        spinner: tokio::task::JoinHandle<ros2_client::CreateResult<()>>,
    },
    #[cfg(feature = "zenoh")]
    Zenoh {
        node: ros2_client::zenoh::Node,
        // The session lives as long as the node.
        _context: ros2_client::zenoh::Context,
    },
}

pub(super) enum PeerPublisher<M: ros2_client::Message> {
    Dds(ros2_client::Publisher<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Publisher<M>),
}

// A few per demo, kept for the run (as `DemoPeer`).
#[allow(clippy::large_enum_variant)]
pub(super) enum PeerSubscription<M> {
    Dds(ros2_client::Subscription<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Subscription<M>),
}

fn peer_name() -> anyhow::Result<NodeName> {
    NodeName::new("/", PEER_NAME).map_err(|e| anyhow!("{e:?}"))
}

fn parse_name(topic: &str) -> anyhow::Result<Name> {
    Name::parse(topic).map_err(|e| anyhow!("topic name {topic}: {e:?}"))
}

impl DemoPeer {
    /// A DDS participant of its own in `dds`'s domain, with its spinner running.
    pub(super) fn dds(dds: &DdsEnvironment) -> anyhow::Result<Self> {
        let context = dds.new_context()?;
        let mut node = context
            .new_node(peer_name()?, NodeOptions::new().enable_rosout(false))
            .map_err(|e| anyhow!("creating the sensor node: {e:?}"))?;
        let spinner = node
            .spinner()
            .map_err(|e| anyhow!("the sensor node's spinner: {e:?}"))?;
        Ok(Self::Dds {
            node,
            spinner: tokio::spawn(spinner.spin()),
        })
    }

    /// A Zenoh session configured by `config` (the node's own settings) but in client mode,
    /// keys in `domain_id`. A client talks through the router alone, as `ros2 topic echo`
    /// would: two peers would need gossip (or multicast) to find each other, which a config
    /// may have turned off.
    #[cfg(feature = "zenoh")]
    pub(super) fn zenoh(domain_id: u16, mut config: zenoh::Config) -> anyhow::Result<Self> {
        for (key, value) in [("mode", "\"client\""), ("listen/endpoints", "[]")] {
            config
                .insert_json5(key, value)
                .map_err(|e| anyhow!("the sensor's Zenoh session config ({key}): {e}"))?;
        }
        let context = ros2_client::zenoh::Context::with_options(
            ros2_client::zenoh::ContextOptions::new()
                .domain_id(domain_id)
                .zenoh_config(config),
        )
        .map_err(|e| anyhow!("the sensor's Zenoh session: {e:?}"))?;
        let node = context
            .new_node(
                peer_name()?,
                NodeOptions::new()
                    .enable_rosout(false)
                    .start_parameter_services(false),
            )
            .map_err(|e| anyhow!("creating the sensor node: {e:?}"))?;
        Ok(Self::Zenoh {
            node,
            _context: context,
        })
    }

    pub(super) fn publisher<M: ros2_client::Message>(
        &mut self,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> anyhow::Result<PeerPublisher<M>> {
        let name = parse_name(topic)?;
        let failed = |e| anyhow!("the sensor's publisher on {topic}: {e:?}");
        match self {
            Self::Dds { node, .. } => {
                let topic = node
                    .create_topic(&name, type_name, qos)
                    .map_err(|e| anyhow!("topic {topic}: {e:?}"))?;
                node.create_publisher(&topic, Some(qos.clone()))
                    .map(PeerPublisher::Dds)
                    .map_err(failed)
            }
            #[cfg(feature = "zenoh")]
            Self::Zenoh { node, .. } => {
                let topic = node.create_topic(&name, type_name, qos);
                node.create_publisher(&topic, Some(qos.clone()))
                    .map(PeerPublisher::Zenoh)
                    .map_err(failed)
            }
        }
    }

    pub(super) fn subscription<M: ros2_client::Message + 'static>(
        &mut self,
        topic: &str,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> anyhow::Result<PeerSubscription<M>> {
        let name = parse_name(topic)?;
        let failed = |e| anyhow!("subscribing to {topic}: {e:?}");
        match self {
            Self::Dds { node, .. } => {
                let topic = node
                    .create_topic(&name, type_name, qos)
                    .map_err(|e| anyhow!("topic {topic}: {e:?}"))?;
                node.create_subscription(&topic, Some(qos.clone()))
                    .map(PeerSubscription::Dds)
                    .map_err(failed)
            }
            #[cfg(feature = "zenoh")]
            Self::Zenoh { node, .. } => {
                let topic = node.create_topic(&name, type_name, qos);
                node.create_subscription(&topic, Some(qos.clone()))
                    .map(PeerSubscription::Zenoh)
                    .map_err(failed)
            }
        }
    }

    /// Whether a subscription matched `publisher` within `timeout`.
    pub(super) async fn wait_for_subscription<M: ros2_client::Message>(
        &self,
        publisher: &PeerPublisher<M>,
        timeout: Duration,
    ) -> bool {
        match (self, publisher) {
            (Self::Dds { node, .. }, PeerPublisher::Dds(p)) => {
                tokio::time::timeout(timeout, p.wait_for_subscription(node))
                    .await
                    .is_ok()
            }
            #[cfg(feature = "zenoh")]
            (Self::Zenoh { node, .. }, PeerPublisher::Zenoh(p)) => {
                tokio::time::timeout(timeout, p.wait_for_subscription(node))
                    .await
                    .is_ok()
            }
            #[cfg(feature = "zenoh")]
            _ => false,
        }
    }

    /// Closes the node (on DDS, lets its spinner end).
    pub(super) async fn stop(self) {
        match self {
            Self::Dds { node, spinner } => {
                drop(node);
                let _ = tokio::time::timeout(Duration::from_millis(500), spinner).await;
            }
            #[cfg(feature = "zenoh")]
            Self::Zenoh { .. } => {}
        }
    }
}

impl<M: ros2_client::Message> PeerPublisher<M> {
    /// Whether `message` went out.
    pub(super) fn publish(&self, message: M) -> bool {
        match self {
            Self::Dds(p) => p.publish(message).is_ok(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(p) => p.publish(message).is_ok(),
        }
    }
}

impl<M: ros2_client::Message + 'static> PeerSubscription<M> {
    /// The next message that arrived, if any; `None` also on a message that cannot be
    /// decoded (the next update goes on after it).
    pub(super) fn take(&self) -> Option<M> {
        match self {
            Self::Dds(s) => s.take().ok().flatten().map(|(m, _)| m),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => s.try_take().ok().flatten().map(|(m, _)| m),
        }
    }
}
