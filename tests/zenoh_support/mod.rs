//! Shared by the Zenoh tests: a router inside the test process and a ros2-client Zenoh peer
//! and a `hodyn serve` on it, all on 127.0.0.1 with multicast and gossip scouting off (the
//! network rule, docs/testing.md).
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::ops::Range;
use std::process::Child;
use std::time::{Duration, Instant};

use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};
use hodyn::ros::dds::{self, DdsEnvironment};
use hodyn::ros::zenoh_node::start_router;
use ros2_client::zenoh::{Client, Context, ContextOptions, Node, Publisher, Subscription};
use ros2_client::{MessageTypeName, NodeName, NodeOptions};

use crate::ros_support::{
    NodeReport, START_NS, index_of, joint_names, loopback_env, remove_node_binary_copy, sample,
    spawn_node_with, stop_node,
};
use zenoh::Wait;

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
    hodyn::ros::zenoh_router::client_config(endpoint).expect("client config")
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
    spawn_zenoh_node_with(dds, ns, endpoint, &[])
}

/// As [`spawn_zenoh_node`], with extra `-p name:=value` parameters.
pub fn spawn_zenoh_node_with(
    dds: &DdsEnvironment,
    ns: &str,
    endpoint: &str,
    parameters: &[&str],
) -> Child {
    let overrides = format!(
        "connect/endpoints=[\"{endpoint}\"];listen/endpoints=[\"tcp/127.0.0.1:0\"];\
         scouting/multicast/enabled=false;scouting/gossip/enabled=false"
    );
    spawn_node_with(
        dds,
        ns,
        None,
        &[
            ("RMW_IMPLEMENTATION", "rmw_zenoh_cpp"),
            ("ZENOH_CONFIG_OVERRIDE", &overrides),
            ("ZENOH_ROUTER_CHECK_ATTEMPTS", "10"),
        ],
        parameters,
    )
}

/// A raw Zenoh client session on the router at `endpoint` only (no listening, no scouting):
/// for payloads no ROS publisher would send.
pub fn raw_session(endpoint: &str) -> zenoh::Session {
    zenoh::open(client_config(endpoint))
        .wait()
        .expect("raw session")
}

/// Stamp spacing of the live tests' samples (100 Hz).
pub const PERIOD_NS: i64 = 10_000_000;

/// The stamp of measured sample `i`.
pub fn stamp(i: i64) -> Time {
    Time::from_nanos(START_NS + i * PERIOD_NS)
}

/// Warm-up sample `k`: every joint at zero acceleration, 10 s before the measured stream
/// (`START_NS`), 10 ms apart. Whatever part of it a node receives leaves its fit at rest (zero
/// in, exactly zero out), and the measured stream then starts a new fit after the gap.
pub fn warmup_sample(k: i64, names: &[String]) -> JointAccelerations {
    let mut msg = sample(k, PERIOD_NS, names);
    msg.header.stamp = Time::from_nanos(START_NS - 10_000_000_000 + k * PERIOD_NS);
    msg.acceleration.iter_mut().for_each(|a| *a = 0.0);
    msg
}

/// Publishes measured samples `range` of the smooth motion, each acceleration times `scale`.
pub fn send(input: &Publisher<JointAccelerations>, range: Range<i64>, scale: f64) {
    let names = joint_names();
    for i in range {
        let mut msg = sample(i, PERIOD_NS, &names);
        msg.acceleration.iter_mut().for_each(|a| *a *= scale);
        input.publish(msg).expect("publish");
    }
}

/// Calls `publish(k)`, k = 0, 1, …, every 20 ms until each of `outputs` has delivered a message
/// (so every declaration the stream needs has reached the router), at most 20 s; returns how
/// many were published.
pub fn prime(
    mut publish: impl FnMut(i64),
    outputs: &[Subscription<JointHigherDerivatives>],
) -> i64 {
    let deadline = Instant::now() + Duration::from_secs(20);
    let mut seen = vec![false; outputs.len()];
    let mut k = 0;
    while seen.iter().any(|s| !s) {
        assert!(
            Instant::now() < deadline,
            "no output after {k} warm-up samples"
        );
        publish(k);
        k += 1;
        std::thread::sleep(Duration::from_millis(20));
        for (seen, sub) in seen.iter_mut().zip(outputs) {
            while let Ok(Some(_)) = sub.try_take() {
                *seen = true;
            }
        }
    }
    k
}

/// Derivatives by measured sample index.
pub type Outputs = BTreeMap<i64, JointHigherDerivatives>;

/// Derivatives of measured samples (index ≥ 0; warm-up outputs left out) taken from `outputs`
/// into `got` until `done(got)` or `timeout`; true if done. An index seen twice fails the test
/// (each accepted sample has exactly one output).
pub fn collect(
    outputs: &Subscription<JointHigherDerivatives>,
    got: &mut Outputs,
    timeout: Duration,
    done: impl Fn(&Outputs) -> bool,
) -> bool {
    let deadline = Instant::now() + timeout;
    loop {
        while let Ok(Some((msg, _))) = outputs.try_take() {
            let i = index_of(msg.header.stamp.as_nanos(), PERIOD_NS);
            if i >= 0 {
                assert!(got.insert(i, msg).is_none(), "sample {i}: two outputs");
            }
        }
        if done(got) {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Collects (≤ 10 s) until `got` has as many outputs as `want`, then checks it holds exactly
/// the indices `want`.
pub fn expect_outputs(
    outputs: &Subscription<JointHigherDerivatives>,
    got: &mut Outputs,
    want: impl IntoIterator<Item = i64>,
) {
    let want: Vec<i64> = want.into_iter().collect();
    collect(outputs, got, Duration::from_secs(10), |g| {
        g.len() >= want.len()
    });
    assert_eq!(
        got.keys().copied().collect::<Vec<_>>(),
        want,
        "outputs by sample index"
    );
}

/// A service call, retried for 20 s (a query sent before the node's queryable reached the
/// router has no reply).
pub fn call<Req: serde::Serialize + Clone, Resp: serde::de::DeserializeOwned>(
    client: &Client<Req, Resp>,
    request: &Req,
) -> Resp {
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        match client.call(request.clone()) {
            Ok(response) => return response,
            Err(e) if Instant::now() >= deadline => panic!("no reply within 20 s: {e:?}"),
            Err(_) => std::thread::sleep(Duration::from_millis(100)),
        }
    }
}

/// The peer's client of the service `name` of the node in namespace `ns`
/// (`<ns>/hodyn/<name>`), of type `package/srv/type_name`.
pub fn node_client<Req: serde::Serialize, Resp: serde::de::DeserializeOwned>(
    peer: &Node,
    ns: &str,
    name: &str,
    (package, type_name): (&str, &str),
) -> Client<Req, Resp> {
    let service = ros2_client::Name::parse(&format!("{ns}/hodyn/{name}")).expect("service name");
    peer.create_client(
        &service,
        &ros2_client::ServiceTypeName::new(package, type_name),
    )
    .expect("client")
}

/// A `hodyn serve` child that is killed if the test fails before stopping it, so that no node
/// outlives its test.
pub struct RunningNode(Option<Child>);

impl RunningNode {
    /// Still running (not exited)?
    pub fn is_running(&mut self) -> bool {
        self.0
            .as_mut()
            .is_some_and(|c| c.try_wait().ok().flatten().is_none())
    }

    /// SIGINT and the node's closing lines ([`stop_node`]).
    pub fn stop(mut self) -> NodeReport {
        stop_node(self.0.take().expect("a running node"))
    }
}

impl Drop for RunningNode {
    fn drop(&mut self) {
        if let Some(mut child) = self.0.take() {
            let _ = child.kill();
            let _ = child.wait();
        }
    }
}

/// A live test's setting on one router: a peer and, in each namespace, `hodyn serve`, the
/// peer's subscription to its derivatives and publisher of its input, warmed up until every
/// node's outputs came back. One such test at a time (a lock held while it lives): the node
/// binary's private copy is removed only when no test is about to start a node, and the 2-core
/// machine runs one test's nodes at a time. Dropped in field order: the nodes (killed unless
/// stopped), the peer, the router.
pub struct Live {
    pub outputs: Vec<Subscription<JointHigherDerivatives>>,
    pub inputs: Vec<Publisher<JointAccelerations>>,
    pub nodes: Vec<RunningNode>,
    pub names: Vec<String>,
    /// Warm-up samples published to each node.
    pub warmed: i64,
    pub peer: Node,
    _context: Context,
    pub domain: u16,
    pub endpoint: String,
    /// Closed by a test that stops the router.
    pub router: Option<zenoh::Session>,
    _one: std::sync::MutexGuard<'static, ()>,
}

impl Live {
    /// `base`: the private domain's base (loopback_env).
    pub fn new(base: u16, spaces: &[&str]) -> Self {
        static ONE: std::sync::Mutex<()> = std::sync::Mutex::new(());
        let one = ONE.lock().unwrap_or_else(|e| e.into_inner());
        let (router, endpoint) = loopback_router();
        let env = loopback_env(base);
        let (context, peer) = zenoh_peer(&endpoint, env.domain_id, "live_peer");
        let topic = |ns: &str, name: &str| format!("{ns}/{name}");
        let outputs: Vec<_> = spaces
            .iter()
            .map(|ns| zenoh_subscription(&peer, &topic(ns, "joint_higher_derivatives")))
            .collect();
        let inputs: Vec<_> = spaces
            .iter()
            .map(|ns| zenoh_publisher(&peer, &topic(ns, "joint_accelerations")))
            .collect();
        let nodes = spaces
            .iter()
            .map(|ns| RunningNode(Some(spawn_zenoh_node(&env, ns, &endpoint))))
            .collect();
        let names = joint_names();
        let warmed = prime(
            |k| {
                for input in &inputs {
                    input.publish(warmup_sample(k, &names)).expect("publish");
                }
            },
            &outputs,
        );
        Self {
            outputs,
            inputs,
            nodes,
            names,
            warmed,
            peer,
            _context: context,
            domain: env.domain_id,
            endpoint,
            router: Some(router),
            _one: one,
        }
    }

    /// Stops every node (SIGINT) and removes the node binary's private copy: their reports.
    pub fn stop(&mut self) -> Vec<NodeReport> {
        let reports = self.nodes.drain(..).map(RunningNode::stop).collect();
        remove_node_binary_copy();
        reports
    }
}
