//! Shared by the Zenoh tests: a router inside the test process and a ros2-client Zenoh peer
//! and a `hodyn serve` on it, all on 127.0.0.1 with multicast and gossip scouting off (the
//! network rule, docs/testing.md).
#![allow(dead_code)]

use std::process::Child;

use hodyn::ros::dds::{self, DdsEnvironment};
use hodyn::ros::zenoh_node::start_router;
use ros2_client::zenoh::{Context, ContextOptions, Node};
use ros2_client::{MessageTypeName, NodeName, NodeOptions};

use crate::ros_support::spawn_node_with_env;

/// A router on a free loopback port (open while the session lives) and its endpoint.
pub fn loopback_router() -> (zenoh::Session, String) {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port");
    let endpoint = format!("tcp/127.0.0.1:{port}");
    let router = start_router(&endpoint).expect("router");
    (router, endpoint)
}

/// A client session on the router only: no listening, no scouting.
fn client_config(endpoint: &str) -> zenoh::Config {
    let mut config = zenoh::Config::default();
    for (key, value) in [
        ("mode", "\"client\"".to_owned()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("scouting/gossip/enabled", "false".to_owned()),
    ] {
        config.insert_json5(key, &value).expect("config key");
    }
    config
}

/// A peer node `name` in domain `domain` on the router at `endpoint`; the context must live as
/// long as the node.
pub fn zenoh_peer(endpoint: &str, domain: u16, name: &str) -> (Context, Node) {
    // The peer speaks hodyn's types too: with their real hashes its keys match the node's.
    hodyn::ros::zenoh_node::register_type_hashes().expect("type hashes");
    let context = Context::with_options(
        ContextOptions::new()
            .domain_id(domain)
            .zenoh_config(client_config(endpoint)),
    )
    .expect("peer session");
    let node = context
        .new_node(
            NodeName::new("/", name).expect("name"),
            NodeOptions::new()
                .enable_rosout(false)
                .start_parameter_services(false),
        )
        .expect("peer node");
    (context, node)
}

pub fn type_name<T: hodyn::msgs::RosMessage>() -> MessageTypeName {
    dds::message_type_name::<T>()
}

fn reliable_topic<T: hodyn::msgs::RosMessage>(
    peer: &Node,
    name: &str,
) -> ros2_client::zenoh::Topic {
    let name = ros2_client::Name::parse(name).expect("topic name");
    peer.create_topic(&name, type_name::<T>(), &dds::reliable_qos())
}

/// The peer's reliable subscription to topic `name` (fully qualified).
pub fn zenoh_subscription<T: hodyn::msgs::RosMessage + serde::de::DeserializeOwned>(
    peer: &Node,
    name: &str,
) -> ros2_client::zenoh::Subscription<T> {
    let topic = reliable_topic::<T>(peer, name);
    peer.create_subscription::<T>(&topic, Some(dds::reliable_qos()))
        .expect("subscription")
}

/// The peer's reliable publisher on topic `name` (fully qualified).
pub fn zenoh_publisher<T: hodyn::msgs::RosMessage + serde::Serialize>(
    peer: &Node,
    name: &str,
) -> ros2_client::zenoh::Publisher<T> {
    let topic = reliable_topic::<T>(peer, name);
    peer.create_publisher::<T>(&topic, Some(dds::reliable_qos()))
        .expect("publisher")
}

/// `hodyn serve` in namespace `ns` on Zenoh through the router at `endpoint` only.
pub fn spawn_zenoh_node(dds: &DdsEnvironment, ns: &str, endpoint: &str) -> Child {
    let overrides = format!(
        "connect/endpoints=[\"{endpoint}\"];listen/endpoints=[\"tcp/127.0.0.1:0\"];\
         scouting/multicast/enabled=false;scouting/gossip/enabled=false"
    );
    spawn_node_with_env(
        dds,
        ns,
        None,
        &[
            ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp"),
            ("ZENOH_CONFIG_OVERRIDE", &overrides),
            ("ZENOH_ROUTER_CHECK_ATTEMPTS", "10"),
        ],
    )
}
