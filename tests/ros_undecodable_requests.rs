//! A service request the node cannot decode (here: three bytes where an `Evaluate` request's
//! stamp sequence should be, written straight onto the DDS request topic) is counted and
//! warned about — `undecodable_requests` in /diagnostics and the closing summary — and the node
//! keeps serving: a valid `~/evaluate` request right after is answered. Before, such requests
//! were dropped without a trace. The real `hodyn serve`, loopback only, private domain
//! (docs/testing.md, the network rule), bounded: ~3 s.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::sync::Arc;
use std::time::Duration;

use hodyn::msgs::CDR_LE_HEADER;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, Evaluate_Response};
use hodyn::ros::dds::{self, EncodedCdr};
use hodyn::ros::qos::service_request_qos;
use ros_support::*;
use ros2_client::{Name, ServiceMapping, ServiceTypeName};
use rustdds::serialization::CDRSerializerAdapter;
use rustdds::{QosPolicies, TopicKind};

const NS: &str = "/undecodable";

#[test]
fn an_undecodable_request_is_counted_and_the_node_keeps_serving() {
    run_with_node(run());
}

async fn run() {
    let dds = loopback_env(20);
    let node = spawn_node(&dds, NS, None);
    let (context, mut peer) = peer(&dds, "undecodable_peer");

    // A writer on the request topic as an rmw_fastrtps client's (Enhanced mapping), whose
    // payload is 3 bytes: not even a sequence length.
    let request_qos: QosPolicies = (&service_request_qos()).into();
    let participant = context.domain_participant();
    let topic = participant
        .create_topic(
            format!("rq{NS}/hodyn/evaluateRequest"),
            "hodyn_msgs::srv::dds_::Evaluate_Request_".to_owned(),
            &request_qos,
            TopicKind::NoKey,
        )
        .expect("request topic");
    let garbage_writer = participant
        .create_publisher(&request_qos)
        .expect("publisher")
        .create_datawriter_no_key::<EncodedCdr, CDRSerializerAdapter<EncodedCdr>>(&topic, None)
        .expect("writer");
    let reliable = dds::reliable_qos();
    let evaluate = peer
        .create_client::<Evaluate_Request, Evaluate_Response>(
            ServiceMapping::Enhanced,
            &Name::parse(&format!("{NS}/hodyn/evaluate")).expect("name"),
            &ServiceTypeName::new("hodyn_msgs", "Evaluate"),
            reliable.clone(),
            reliable,
        )
        .expect("client");
    let request = Evaluate_Request {
        stamps: vec![Time::from_nanos(1_000_000_000)],
    };

    // An answer means this participant knows the node's request reader, so the garbage
    // writer on the same topic has matched it too (a writer matches a discovered reader for
    // every local writer of its topic at once).
    let before = call(&evaluate, &request).await;
    assert!(before.message.contains("no fit yet"), "{}", before.message);
    let mut bytes = CDR_LE_HEADER.to_vec();
    bytes.extend_from_slice(&[1, 2, 3]);
    garbage_writer
        .write(EncodedCdr(Arc::new(bytes)), None)
        .expect("write the undecodable request");
    let acknowledged = tokio::task::block_in_place(|| {
        garbage_writer.wait_for_acknowledgments(Duration::from_secs(10))
    });
    assert!(
        matches!(acknowledged, Ok(true)),
        "the node's reader did not acknowledge the request: {acknowledged:?}"
    );

    // Still serving: the same valid request is answered the same way.
    let after = call(&evaluate, &request).await;
    assert_eq!(
        (after.success, &after.message),
        (before.success, &before.message)
    );

    let report = stop_node(node);
    assert!(report.exited_cleanly, "node exit: {}", report.summary);
    assert!(
        report.summary.ends_with(", 1 undecodable service requests"),
        "{}",
        report.summary
    );
}

/// Calls `~/evaluate` until it answers (the first request after discovery may be lost).
async fn call(
    client: &ros2_client::Client<Evaluate_Request, Evaluate_Response>,
    request: &Evaluate_Request,
) -> Evaluate_Response {
    for _ in 0..40 {
        if let Ok(Ok(resp)) = tokio::time::timeout(
            Duration::from_millis(500),
            client.async_call_service(request.clone()),
        )
        .await
        {
            return resp;
        }
    }
    panic!("~/evaluate did not answer within 20 s");
}
