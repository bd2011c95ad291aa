//! A latched `robot_description` on Zenoh (TRANSIENT_LOCAL, docs/zenoh.md): a peer publishes
//! the description once, before the node exists; `hodyn serve`, started afterwards with no
//! description file or parameter, still gets it (from the publisher's cache, queried by the
//! node's subscription when it detects the publisher) and computes torques from its first
//! sample. A VOLATILE subscription on the same topic gets nothing from before it existed. The
//! router listens on 127.0.0.1 only; every session connects to it alone, with multicast and
//! gossip scouting off (the network rule, docs/testing.md).

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use crate::ros_support::*;
use crate::zenoh_support::*;
use hodyn::msgs::hodyn_msgs::msg::{HigherOrderTorques, JointAccelerations};
use hodyn::msgs::std_msgs::msg::String as RosString;
use hodyn::ros::dds;
use ros2_client::Name;

/// `hodyn serve` on Zenoh as `spawn_zenoh_node` starts it, but with no robot description
/// file: its model can only come from the `robot_description` topic.
fn spawn_node_without_model(ns: &str, domain: u16, endpoint: &str) -> std::process::Child {
    let overrides = format!(
        "connect/endpoints=[\"{endpoint}\"];listen/endpoints=[\"tcp/127.0.0.1:0\"];\
         scouting/multicast/enabled=false;scouting/gossip/enabled=false"
    );
    Command::new(node_binary())
        .args(["serve", "--ros-args", "-r", &format!("__ns:={ns}")])
        .args(["-p", "input.qos:=reliable"])
        .env("RMW_IMPLEMENTATION", "rmw_zenoh_cpp")
        .env("ZENOH_CONFIG_OVERRIDE", overrides)
        .env("ZENOH_ROUTER_CHECK_ATTEMPTS", "10")
        .env("ROS_DOMAIN_ID", domain.to_string())
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("hodyn serve starts")
}

#[test]
fn a_description_published_before_the_node_started_reaches_it() {
    let (_router, endpoint) = loopback_router();
    let domain = loopback_env(64).domain_id;
    let ns = "/latched";
    let (_context, peer) = zenoh_peer(&endpoint, domain, "description_publisher");
    let description_topic = peer.create_topic(
        &Name::parse(&format!("{ns}/robot_description")).expect("name"),
        crate::zenoh_support::type_name::<RosString>(),
        &dds::latched_qos(),
    );
    let description = peer
        .create_publisher::<RosString>(&description_topic, Some(dds::latched_qos()))
        .expect("description publisher");
    let urdf = std::fs::read_to_string(URDF).expect("the arm's URDF");
    description
        .publish(RosString { data: urdf })
        .expect("publish the description");
    // Published once, to nobody: only the publisher's cache can hand it to a later subscriber.
    std::thread::sleep(Duration::from_millis(300));

    // A VOLATILE subscription that joins now gets no history: what the node gets below is the
    // cache's doing, not a re-delivery any subscription would see.
    let (_volatile_context, volatile_peer) = zenoh_peer(&endpoint, domain, "volatile_reader");
    let volatile_topic = volatile_peer.create_topic(
        &Name::parse(&format!("{ns}/robot_description")).expect("name"),
        crate::zenoh_support::type_name::<RosString>(),
        &dds::reliable_qos(),
    );
    let volatile = volatile_peer
        .create_subscription::<RosString>(&volatile_topic, Some(dds::reliable_qos()))
        .expect("volatile subscription");

    let torques =
        zenoh_subscription::<HigherOrderTorques>(&peer, &format!("{ns}/higher_order_torques"));
    let input = zenoh_publisher::<JointAccelerations>(&peer, &format!("{ns}/joint_accelerations"));
    let node = spawn_node_without_model(ns, domain, &endpoint);
    let names = joint_names();
    let period_ns = 10_000_000;
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut k = 0;
    let mut first_torques = None;
    while first_torques.is_none() && Instant::now() < deadline {
        input
            .publish(sample(k, period_ns, &names))
            .expect("publish");
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
        if let Ok(Some((msg, _))) = torques.try_take() {
            first_torques = Some(msg);
        }
    }
    let volatile_got = volatile.try_take().ok().flatten().is_some();
    let report = stop_node(node);
    remove_node_binary_copy();
    let first = first_torques.unwrap_or_else(|| {
        panic!("no torques after {k} samples: the node has no model\n{report:?}")
    });
    assert_eq!(first.name, names);
    assert!(
        first.effort.iter().all(|v| v.is_finite()),
        "{:?}",
        first.effort
    );
    assert!(!volatile_got, "a VOLATILE subscription got history");
    assert!(report.exited_cleanly, "{report:?}");
}
