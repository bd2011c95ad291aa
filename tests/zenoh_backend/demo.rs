//! `hodyn demo` on Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp`, docs/zenoh.md): with no router
//! answering it starts its own on the endpoint its session connects to, runs the whole demo
//! through it and its recording replays to the same outputs; with a router answering it uses
//! that one, where another peer sees the demo's outputs. Every endpoint is on 127.0.0.1, with
//! multicast and gossip scouting off (the network rule, docs/testing.md).

use std::sync::Mutex;
use std::time::{Duration, Instant};

use crate::demo_support::{replay_as_the_demo_says, run_demo_with_env, summary_numbers};
use crate::ros_support::loopback_env;
use crate::zenoh_support::{loopback_router, zenoh_peer, zenoh_subscription};
use hodyn::msgs::hodyn_msgs::msg::JointHigherDerivatives;

/// One demo at a time (as in tests/ros_demo.rs).
static ONE_DEMO_AT_A_TIME: Mutex<()> = Mutex::new(());

fn free_loopback_endpoint() -> String {
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .map(|a| a.port())
        .expect("a free loopback port");
    format!("tcp/127.0.0.1:{port}")
}

/// The demo's session settings: connect to `endpoint` alone, listen on loopback, no scouting.
fn zenoh_env(endpoint: &str) -> Vec<(&'static str, String)> {
    vec![
        ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp".to_owned()),
        (
            "ZENOH_CONFIG_OVERRIDE",
            format!(
                "connect/endpoints=[\"{endpoint}\"];listen/endpoints=[\"tcp/127.0.0.1:0\"];\
                 scouting/multicast/enabled=false;scouting/gossip/enabled=false"
            ),
        ),
    ]
}

fn as_refs<'a>(env: &'a [(&'static str, String)]) -> Vec<(&'static str, &'a str)> {
    env.iter().map(|(k, v)| (*k, v.as_str())).collect()
}

/// Every sample the sensor published reached the node: on Zenoh the sensor starts once the
/// router has the node's subscription (declared before its liveliness token, which the sensor
/// waits for), and TCP loses nothing on loopback at the demo's rate.
fn assert_all_received(stdout: &str, at_least: f64) -> f64 {
    let samples = summary_numbers(stdout, "samples:");
    let (sent, received, rejected) = (samples[0], samples[1], samples[2]);
    assert!(sent >= at_least, "{stdout}");
    assert_eq!(received, sent, "{stdout}");
    assert_eq!(rejected, 0.0, "{stdout}");
    let outputs = summary_numbers(stdout, "outputs:");
    assert!(outputs[0] >= sent, "{stdout}");
    sent
}

#[test]
fn demo_on_zenoh_starts_its_own_router_and_replays_identically() {
    let _one = ONE_DEMO_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let endpoint = free_loopback_endpoint();
    let env = zenoh_env(&endpoint);
    let (dir, record, stdout) = run_demo_with_env(
        "hodyn-zenoh-demo",
        &["--robot", "two-tr", "--seconds", "2"],
        &as_refs(&env),
    );
    assert!(
        stdout.contains(&format!("its own Zenoh router on {endpoint}")),
        "{stdout}"
    );
    // 2 s at 50 Hz.
    assert_all_received(&stdout, 90.0);
    replay_as_the_demo_says(&stdout, &record, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn demo_on_zenoh_uses_the_router_that_answers() {
    let _one = ONE_DEMO_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (_router, endpoint) = loopback_router();
    let domain = loopback_env(70).domain_id;
    let (_context, peer) = zenoh_peer(&endpoint, domain, "demo_watcher");
    let outputs = zenoh_subscription::<JointHigherDerivatives>(&peer, "/joint_higher_derivatives");
    let mut env = zenoh_env(&endpoint);
    env.push(("ROS_DOMAIN_ID", domain.to_string()));
    let (dir, _record, stdout) = run_demo_with_env(
        "hodyn-zenoh-demo-router",
        &["--seconds", "1.5"],
        &as_refs(&env),
    );
    assert!(
        stdout.contains(&format!("through the Zenoh router at {endpoint}")),
        "{stdout}"
    );
    // 1.5 s at the Fanuc scenario's 30 Hz: 45 ticks.
    let sent = assert_all_received(&stdout, 40.0);
    // The demo's outputs went through this router, to this peer too.
    let deadline = Instant::now() + Duration::from_secs(2);
    let mut seen = 0;
    while Instant::now() < deadline {
        match outputs.try_take() {
            Ok(Some((msg, _))) => {
                assert_eq!(msg.name, ["j3"]);
                seen += 1;
            }
            _ if seen > 0 => break,
            _ => std::thread::sleep(Duration::from_millis(10)),
        }
    }
    // One derivatives message per sample once the spline has its first segment.
    assert!(
        seen as f64 >= sent - 2.0,
        "the peer on the router saw {seen} of {sent} samples' outputs\n{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
