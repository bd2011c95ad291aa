//! The live node's transport against ros2-client peers in the same process (each its own
//! participant, loopback only, a private domain): topics, the three services, the parameter
//! services and the recording, with a stand-in core whose outputs are a known function of the
//! input. The real pipeline is tested through rclpy in tests/interop/.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::pin::Pin;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use ros_support::wait_matched;

use futures::StreamExt;
use hodyn::bag::BagReader;
use hodyn::config::HodynConfig;
use hodyn::driver::{Core, CoreError, Input};
use hodyn::dynamics::Model;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus};
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::{Output as Published, Rejection};
use hodyn::ros::dds::{self, DdsEnvironment, DiscoveryRange};
use hodyn::ros::node::{self, NodeOptionsHodyn};
use hodyn::ros::params::to_raw;
use hodyn::ros::ros_args::RosArgs;
use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces as rcl;
use ros2_client::{Name, NodeName, NodeOptions, ServiceMapping, ServiceTypeName};

/// Derivatives whose jerk is the input acceleration times 2 (a function the test can check);
/// ~/evaluate answers one derivative per stamp with jerk = stamp seconds.
struct StandIn {
    max_gap: Arc<Mutex<f64>>,
    processed: u64,
}

impl Core for StandIn {
    fn process(&mut self, input: Input<'_>, out: &mut Vec<Published>) -> Result<(), Rejection> {
        let Input::Accelerations(input) = input else {
            return Err(Rejection::WrongInputType {
                expected: "hodyn_msgs/msg/JointAccelerations",
                found: "sensor_msgs/msg/JointState",
            });
        };
        if let Some((joint, value)) = input
            .name
            .iter()
            .zip(&input.acceleration)
            .find(|(_, a)| !a.is_finite())
        {
            return Err(Rejection::NonFinite {
                joint: joint.clone(),
                value: *value,
            });
        }
        self.processed += 1;
        out.push(Published::Derivatives(JointHigherDerivatives {
            header: input.header.clone(),
            name: input.name.clone(),
            jerk: input.acceleration.iter().map(|a| 2.0 * a).collect(),
            ..Default::default()
        }));
        Ok(())
    }
    fn finish(&mut self, _out: &mut Vec<Published>) {}
    fn reset(&mut self, request: &Reset_Request) -> Reset_Response {
        Reset_Response {
            success: request.name.len() == request.position.len(),
            message: format!("reset {} joints", request.name.len()),
        }
    }
    fn evaluate(&self, request: &Evaluate_Request) -> Evaluate_Response {
        Evaluate_Response {
            success: true,
            message: String::new(),
            derivatives: request
                .stamps
                .iter()
                .map(|t| JointHigherDerivatives {
                    header: Header {
                        stamp: t.clone(),
                        frame_id: String::new(),
                    },
                    jerk: vec![t.as_nanos() as f64 * 1e-9],
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        }
    }
    fn get_segments(&self, _request: &GetSegments_Request) -> GetSegments_Response {
        GetSegments_Response {
            success: false,
            message: "stand-in has no segments".into(),
            segments: vec![],
        }
    }
    fn diagnostic_status(&self) -> DiagnosticStatus {
        DiagnosticStatus {
            name: "stand-in".into(),
            message: format!("{} processed", self.processed),
            ..Default::default()
        }
    }
    fn set_max_gap(&mut self, max_gap_s: f64) -> Result<(), CoreError> {
        if let Ok(mut max_gap) = self.max_gap.lock() {
            *max_gap = max_gap_s;
        }
        Ok(())
    }
}

fn loopback(domain_id: u16) -> DdsEnvironment {
    DdsEnvironment {
        domain_id,
        discovery: DiscoveryRange::Localhost,
    }
}

/// Calls a service until it answers (the first request after discovery may be lost).
async fn call_with_retry<
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
>(
    client: &ros2_client::Client<Req, Resp>,
    request: Req,
) -> Resp {
    for _ in 0..40 {
        match tokio::time::timeout(
            Duration::from_millis(500),
            client.async_call_service(request.clone()),
        )
        .await
        {
            Ok(Ok(resp)) => return resp,
            _ => continue,
        }
    }
    panic!("service did not answer within 20 s");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn topics_services_parameters_and_recording() {
    let domain_id = 150 + (std::process::id() % 80) as u16;
    let dir = std::env::temp_dir().join(format!("hodyn-ros-node-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("live.mcap");

    let max_gap = Arc::new(Mutex::new(0.0));
    let factory_gap = Arc::clone(&max_gap);
    let factory: node::CoreFactory = Box::new(move |config: &HodynConfig, model: Option<Model>| {
        assert!(model.is_none(), "no model was configured");
        if let Ok(mut max_gap) = factory_gap.lock() {
            *max_gap = config.input_max_gap_s;
        }
        Ok(Box::new(StandIn {
            max_gap: Arc::clone(&factory_gap),
            processed: 0,
        }) as Box<dyn Core>)
    });
    let (ros_args, rest) = RosArgs::parse(
        &[
            "--ros-args",
            "-r",
            "__ns:=/robot1",
            "-p",
            "input.qos:=reliable",
            "-p",
            &format!("record.path:={}", record.display()),
        ]
        .map(String::from),
    )
    .expect("ros args");
    assert!(rest.is_empty());
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let shutdown: Pin<Box<dyn std::future::Future<Output = ()> + Send>> = Box::pin(async move {
        let _ = stop_rx.await;
    });
    let node_task = tokio::spawn(node::run(
        NodeOptionsHodyn {
            ros_args,
            config_files: vec![],
            dds: loopback(domain_id),
            extra_parameters: vec![],
        },
        factory,
        shutdown,
    ));

    // The peer: its own participant.
    let context = loopback(domain_id).new_context().expect("peer context");
    let mut peer = context
        .new_node(
            NodeName::new("/", "peer").expect("name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("peer node");
    let spinner = peer.spinner().expect("spinner");
    tokio::spawn(spinner.spin());
    let reliable = dds::reliable_qos();
    let input_topic = peer
        .create_topic(
            &Name::parse("/robot1/joint_accelerations").expect("name"),
            dds::message_type_name::<JointAccelerations>(),
            &reliable,
        )
        .expect("topic");
    let publisher = peer
        .create_publisher::<JointAccelerations>(&input_topic, Some(reliable.clone()))
        .expect("publisher");
    let out_topic = peer
        .create_topic(
            &Name::parse("/robot1/joint_higher_derivatives").expect("name"),
            dds::message_type_name::<JointHigherDerivatives>(),
            &reliable,
        )
        .expect("topic");
    let outputs = peer
        .create_subscription::<JointHigherDerivatives>(&out_topic, Some(reliable.clone()))
        .expect("subscription");
    let diag_topic = peer
        .create_topic(
            &Name::parse("/diagnostics").expect("name"),
            dds::message_type_name::<DiagnosticArray>(),
            &reliable,
        )
        .expect("topic");
    let diagnostics = peer
        .create_subscription::<DiagnosticArray>(&diag_topic, Some(reliable.clone()))
        .expect("subscription");

    // Wait until the node's subscription and publisher are matched, then send 20 samples.
    // Polled match counts, not ros2-client's wait futures (they can lose their wake-up:
    // tests/ros_discovery.rs).
    let deadline = Instant::now() + Duration::from_secs(15);
    assert!(
        wait_matched(deadline, || publisher.get_subscription_count(&peer) > 0).await,
        "node subscribes to /robot1/joint_accelerations"
    );
    assert!(
        wait_matched(deadline, || outputs.get_publisher_count(&peer) > 0).await,
        "node publishes /robot1/joint_higher_derivatives"
    );
    let sample = |i: i64| JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(1_000_000_000 + i * 10_000_000),
            frame_id: String::new(),
        },
        name: vec!["a".into(), "b".into()],
        acceleration: vec![i as f64, -(i as f64)],
    };
    for i in 0..20 {
        publisher.publish(sample(i)).expect("publish");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
    let mut stream = Box::pin(outputs.async_stream());
    let mut got = Vec::new();
    while got.len() < 20 {
        let next = tokio::time::timeout(Duration::from_secs(10), stream.next())
            .await
            .expect("outputs arrive (reliable, 20 samples)");
        let (msg, _) = next.expect("stream open").expect("decodes");
        got.push(msg);
    }
    for (i, msg) in got.iter().enumerate() {
        // Reliable QoS on both sides: every sample, in order, with the stand-in's function.
        assert_eq!(msg.header.stamp, sample(i as i64).header.stamp);
        assert_eq!(msg.jerk, vec![2.0 * i as f64, -2.0 * i as f64]);
        assert_eq!(msg.name, vec!["a".to_owned(), "b".to_owned()]);
    }

    // Services (Enhanced mapping: the default without RMW_IMPLEMENTATION).
    let mapping = ServiceMapping::Enhanced;
    let evaluate = peer
        .create_client::<Evaluate_Request, Evaluate_Response>(
            mapping,
            &Name::parse("/robot1/hodyn/evaluate").expect("name"),
            &ServiceTypeName::new("hodyn_msgs", "Evaluate"),
            reliable.clone(),
            reliable.clone(),
        )
        .expect("client");
    let resp = call_with_retry(
        &evaluate,
        Evaluate_Request {
            stamps: vec![
                Time::from_nanos(1_500_000_000),
                Time::from_nanos(2_000_000_000),
            ],
        },
    )
    .await;
    assert!(resp.success);
    assert_eq!(resp.derivatives.len(), 2);
    assert_eq!(resp.derivatives[1].jerk, vec![2.0]);
    let reset = peer
        .create_client::<Reset_Request, Reset_Response>(
            mapping,
            &Name::parse("/robot1/hodyn/reset").expect("name"),
            &ServiceTypeName::new("hodyn_msgs", "Reset"),
            reliable.clone(),
            reliable.clone(),
        )
        .expect("client");
    let resp = call_with_retry(
        &reset,
        Reset_Request {
            name: vec!["a".into()],
            position: vec![0.5],
            velocity: vec![0.0],
        },
    )
    .await;
    assert!(resp.success, "{}", resp.message);

    // Parameters.
    let set = peer
        .create_client::<rcl::SetParametersRequest, rcl::SetParametersResponse>(
            mapping,
            &Name::parse("/robot1/hodyn/set_parameters").expect("name"),
            &ServiceTypeName::new("rcl_interfaces", "SetParameters"),
            reliable.clone(),
            reliable.clone(),
        )
        .expect("client");
    let resp = call_with_retry(
        &set,
        rcl::SetParametersRequest {
            parameter: vec![
                raw::Parameter {
                    name: "input.max_gap".into(),
                    value: to_raw(Some(&hodyn::config::ParameterValue::Double(0.125))),
                },
                raw::Parameter {
                    name: "spline.window".into(),
                    value: to_raw(Some(&hodyn::config::ParameterValue::Integer(8))),
                },
            ],
        },
    )
    .await;
    assert!(resp.results[0].successful, "{:?}", resp.results);
    assert!(!resp.results[1].successful);
    assert!(
        resp.results[1].reason.contains("read-only"),
        "{:?}",
        resp.results
    );
    assert_eq!(
        *max_gap.lock().expect("lock"),
        0.125,
        "the core got the new max gap"
    );
    let get = peer
        .create_client::<rcl::GetParametersRequest, rcl::GetParametersResponse>(
            mapping,
            &Name::parse("/robot1/hodyn/get_parameters").expect("name"),
            &ServiceTypeName::new("rcl_interfaces", "GetParameters"),
            reliable.clone(),
            reliable.clone(),
        )
        .expect("client");
    let resp = call_with_retry(
        &get,
        rcl::GetParametersRequest {
            names: vec!["input.max_gap".into(), "input.qos".into(), "nope".into()],
        },
    )
    .await;
    assert_eq!(resp.values[0].double_value, 0.125);
    assert_eq!(resp.values[1].string_value, "reliable");
    assert_eq!(resp.values[2].ptype, raw::ParameterType::NOT_SET);

    // /diagnostics at 1 Hz: the node's status and the core's.
    let mut diag_stream = Box::pin(diagnostics.async_stream());
    let (array, _) = tokio::time::timeout(Duration::from_secs(5), diag_stream.next())
        .await
        .expect("diagnostics within 5 s")
        .expect("open")
        .expect("decodes");
    assert!(array.status.iter().any(|s| s.name == "stand-in"));
    let node_status = array
        .status
        .iter()
        .find(|s| s.name.starts_with("hodyn: node /robot1/hodyn"))
        .expect("node status");
    for key in [
        "input_rate_hz",
        "processing_p50_us",
        "processing_p99_us",
        "recording",
    ] {
        assert!(node_status.values.iter().any(|kv| kv.key == key), "{key}");
    }

    // Stop: the recording is a complete file with every input and output.
    stop_tx.send(()).expect("node still running");
    let summary = tokio::time::timeout(Duration::from_secs(10), node_task)
        .await
        .expect("node stops")
        .expect("no panic")
        .expect("runs cleanly");
    assert_eq!(summary.received, 20);
    let recording = summary.recording.expect("recorded");
    assert_eq!(recording.dropped, 0);
    let reader = BagReader::open(&record).expect("complete MCAP");
    let mut inputs = 0;
    let mut derivs = 0;
    for m in reader.messages() {
        let m = m.expect("message");
        match m.topic() {
            "/robot1/joint_accelerations" => inputs += 1,
            // Outputs are recorded at `/<topic>` as hodyn replay writes them.
            "/joint_higher_derivatives" => derivs += 1,
            other => panic!("unexpected topic {other}"),
        }
    }
    assert_eq!((inputs, derivs), (20, 20));
    let _ = std::fs::remove_dir_all(&dir);
}
