//! `hodyn serve` on Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`, docs/zenoh.md) against a
//! ros2-client Zenoh peer, through a router inside this test: the input reaches the node, every
//! sample's outputs come back on the output topics, `~/evaluate` answers and `/rosout` carries
//! the node's log. The router listens on 127.0.0.1 only; every session connects to it alone,
//! with multicast and gossip scouting off (the network rule, docs/testing.md).

use std::time::{Duration, Instant};

use crate::ros_support::*;
use crate::zenoh_support::*;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, Evaluate_Response};
use hodyn::ros::dds;
use ros2_client::{Log, MessageTypeName, Name, ServiceTypeName};

#[test]
fn the_node_serves_over_zenoh() {
    let (_router, endpoint) = loopback_router();
    let domain = loopback_env(60).domain_id;
    let ns = "/zn";
    let (_context, peer) = zenoh_peer(&endpoint, domain, "zpeer");
    let qos = dds::reliable_qos();
    let name = |n: &str| Name::parse(&format!("{ns}/{n}")).expect("name");
    let outputs = zenoh_subscription::<JointHigherDerivatives>(
        &peer,
        &format!("{ns}/joint_higher_derivatives"),
    );
    let rosout_topic = peer.create_topic(
        &Name::parse("/rosout").expect("name"),
        MessageTypeName::new("rcl_interfaces", "Log"),
        &qos,
    );
    let rosout = peer
        .create_subscription::<Log>(&rosout_topic, Some(qos.clone()))
        .expect("rosout");
    let input = zenoh_publisher::<JointAccelerations>(&peer, &format!("{ns}/joint_accelerations"));
    let node = spawn_zenoh_node(&loopback_env(60), ns, &endpoint);
    let names = joint_names();
    let period_ns = 10_000_000;

    // Samples until the first output comes back (the node's subscription is declared once its
    // session is up), then 100 more: each one's outputs arrive.
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut k = 0;
    let mut first = None;
    while first.is_none() && Instant::now() < deadline {
        input
            .publish(sample(k, period_ns, &names))
            .expect("publish");
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
        while let Ok(Some((msg, _))) = outputs.try_take() {
            first.get_or_insert(index_of(msg.header.stamp.as_nanos(), period_ns));
        }
    }
    assert!(first.is_some(), "no output over Zenoh after {k} samples");
    let measured_from = k;
    for i in measured_from..measured_from + 100 {
        input
            .publish(sample(i, period_ns, &names))
            .expect("publish");
    }
    let mut seen = std::collections::BTreeSet::new();
    let deadline = Instant::now() + Duration::from_secs(10);
    while Instant::now() < deadline && seen.len() < 99 {
        match outputs.try_take() {
            Ok(Some((msg, _))) => {
                let i = index_of(msg.header.stamp.as_nanos(), period_ns);
                assert_eq!(msg.name, names);
                assert!(msg.jerk.iter().all(|v| v.is_finite()));
                if i >= measured_from {
                    seen.insert(i);
                }
            }
            _ => std::thread::sleep(Duration::from_millis(5)),
        }
    }
    // Outputs lag the input by one sample (spline.lag_samples 1): all but the last come back.
    let want: std::collections::BTreeSet<i64> = (measured_from..measured_from + 99).collect();
    assert_eq!(seen, want);

    // ~/evaluate over a Zenoh query.
    let client = peer
        .create_client::<Evaluate_Request, Evaluate_Response>(
            &name("hodyn/evaluate"),
            &ServiceTypeName::new("hodyn_msgs", "Evaluate"),
        )
        .expect("client");
    let stamp = sample(measured_from + 10, period_ns, &names).header.stamp;
    let response = client
        .call(Evaluate_Request {
            stamps: vec![stamp.clone()],
        })
        .expect("~/evaluate answers");
    assert!(response.success, "{}", response.message);
    assert_eq!(response.derivatives.len(), 1);
    assert_eq!(response.derivatives[0].header.stamp, stamp);

    // The node's log on /rosout.
    let mut ready = false;
    while let Ok(Some((log, _))) = rosout.try_take() {
        ready |= log.name == "hodyn" && log.msg.contains("ready on Zenoh");
    }
    let report = stop_node(node);
    assert!(report.exited_cleanly, "{report:?}");
    assert!(ready, "no 'ready on Zenoh' on /rosout");
    remove_node_binary_copy();
}
