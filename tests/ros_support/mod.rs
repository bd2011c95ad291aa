//! Shared by the live-node tests (tests/ros_*.rs) and the latency bench
//! (benches/latency.rs): ros2-client peers on loopback only in a private domain (docs/testing.md, the network rule),
//! the real `hodyn serve` binary as a child process, paced publishing and /proc readings.
#![allow(dead_code)]

use std::io::Read;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::ros::dds::{self, DdsEnvironment, DiscoveryRange};
use ros2_client::qos::History;
use ros2_client::{Context, Name, Node, NodeName, NodeOptions, Publisher, Subscription};

/// First sample's stamp (2026-01-01T00:00:00Z).
pub const START_NS: i64 = 1_767_225_600_000_000_000;
/// The 7-joint arm with full dynamics.
pub const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/dynamics/arm7.urdf"
);

/// A private domain for this process (docs/testing.md, the network rule), loopback only.
pub fn loopback_env(base: u16) -> DdsEnvironment {
    DdsEnvironment {
        domain_id: base + (std::process::id() % 30) as u16,
        discovery: DiscoveryRange::Localhost,
    }
}

pub fn joint_names() -> Vec<String> {
    let text = std::fs::read_to_string(URDF).expect("arm7.urdf");
    Model::from_urdf_str(&text, &ModelConfig::default())
        .expect("model")
        .joint_names()
        .to_vec()
}

/// Sample `k` of a smooth motion, stamped `START_NS + k · period_ns`.
pub fn sample(k: i64, period_ns: i64, names: &[String]) -> JointAccelerations {
    let t = k as f64 * period_ns as f64 * 1e-9;
    JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(START_NS + k * period_ns),
            frame_id: String::new(),
        },
        name: names.to_vec(),
        acceleration: (0..names.len())
            .map(|j| (2.0 + j as f64) * (3.0 * t + j as f64).sin())
            .collect(),
    }
}

/// Sample index of a stamp.
pub fn index_of(stamp_ns: i64, period_ns: i64) -> i64 {
    (stamp_ns - START_NS).div_euclid(period_ns)
}

/// A ros2-client node on its own participant, spinner running.
pub fn peer(dds: &DdsEnvironment, name: &str) -> (Context, Node) {
    let context = dds.new_context().expect("context");
    let mut node = context
        .new_node(
            NodeName::new("/", name).expect("name"),
            NodeOptions::new().enable_rosout(false),
        )
        .expect("node");
    let spinner = node.spinner().expect("spinner");
    tokio::spawn(spinner.spin());
    (context, node)
}

/// A reliable topic of type `T`, keep last `depth`, and its QoS.
fn reliable_topic<T: hodyn::msgs::RosMessage>(
    node: &mut Node,
    topic: &str,
    depth: usize,
) -> (rustdds::Topic, ros2_client::QosProfile) {
    let qos = dds::reliable_qos().history(History::KeepLast { depth });
    let name = Name::parse(topic).expect("name");
    let t = node
        .create_topic(&name, dds::message_type_name::<T>(), &qos)
        .expect("topic");
    (t, qos)
}

/// A reliable publisher with a history of `depth` (deep enough that nothing is replaced before
/// the reader acknowledged it).
pub fn publisher<T: ros2_client::Message + hodyn::msgs::RosMessage>(
    node: &mut Node,
    topic: &str,
    depth: usize,
) -> Publisher<T> {
    let (t, qos) = reliable_topic::<T>(node, topic, depth);
    node.create_publisher(&t, Some(qos)).expect("publisher")
}

/// A reliable subscription, keep last 1000.
pub fn subscription<T: ros2_client::Message + hodyn::msgs::RosMessage>(
    node: &mut Node,
    topic: &str,
) -> Subscription<T> {
    let (t, qos) = reliable_topic::<T>(node, topic, 1000);
    node.create_subscription(&t, Some(qos))
        .expect("subscription")
}

/// The `hodyn` binary to run: HODYN_NODE_BIN if set (e.g. an older build, for before/after
/// comparisons), else a private copy of this build's binary (the shared target directory's
/// binary may be rebuilt by another checkout while a long run is under way).
pub fn node_binary() -> std::path::PathBuf {
    static COPYING: std::sync::Mutex<()> = std::sync::Mutex::new(());
    if let Ok(path) = std::env::var("HODYN_NODE_BIN") {
        return path.into();
    }
    let dir = std::env::temp_dir().join(format!("hodyn-node-bin-{}", std::process::id()));
    let copy = dir.join("hodyn");
    // (Made again after a test's `run_with_node` removed it, for the next test of the binary.)
    let _one = COPYING.lock().unwrap_or_else(|e| e.into_inner());
    if !copy.exists() {
        std::fs::create_dir_all(&dir).expect("temp dir");
        let partial = dir.join("hodyn.partial");
        std::fs::copy(env!("CARGO_BIN_EXE_hodyn"), &partial).expect("copy of the hodyn binary");
        std::fs::rename(&partial, &copy).expect("copy of the hodyn binary in place");
    }
    copy
}

/// Removes the private copy of the binary (end of a run).
pub fn remove_node_binary_copy() {
    let dir = std::env::temp_dir().join(format!("hodyn-node-bin-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(dir);
}

/// `hodyn serve` in namespace `ns` with reliable input and the 7-joint arm; records to
/// `record` if given.
pub fn spawn_node(dds: &DdsEnvironment, ns: &str, record: Option<&Path>) -> Child {
    spawn_node_with_env(dds, ns, record, &[])
}

/// As [`spawn_node`], with extra environment variables (e.g. `HODYN_INPUT_PATH=task`).
#[allow(dead_code)]
pub fn spawn_node_with_env(
    dds: &DdsEnvironment,
    ns: &str,
    record: Option<&Path>,
    env: &[(&str, &str)],
) -> Child {
    spawn_node_with(dds, ns, record, env, &[])
}

/// As [`spawn_node_with_env`], with extra `-p name:=value` parameters.
#[allow(dead_code)]
pub fn spawn_node_with(
    dds: &DdsEnvironment,
    ns: &str,
    record: Option<&Path>,
    env: &[(&str, &str)],
    parameters: &[&str],
) -> Child {
    let mut cmd = Command::new(node_binary());
    cmd.envs(env.iter().copied());
    cmd.args(["serve", "--ros-args", "-r", &format!("__ns:={ns}")])
        .args([
            "-p",
            "input.qos:=reliable",
            "-p",
            &format!("robot_description_file:={URDF}"),
        ])
        .env("ROS_DOMAIN_ID", dds.domain_id.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(path) = record {
        cmd.args(["-p", &format!("record.path:={}", path.display())]);
    }
    for parameter in parameters {
        cmd.args(["-p", parameter]);
    }
    cmd.spawn().expect("hodyn serve starts")
}

/// What `hodyn serve` said when it stopped.
#[derive(Debug, Default)]
pub struct NodeReport {
    /// `hodyn serve: N samples received, …`
    pub summary: String,
    /// `hodyn serve stages (…): dds_receive a/b, wake c/d, process e/f, publish g/h`
    pub stages: String,
    pub exited_cleanly: bool,
}

impl NodeReport {
    /// The samples the node says it received.
    pub fn received(&self) -> Option<u64> {
        self.summary
            .strip_prefix("hodyn serve: ")?
            .split_whitespace()
            .next()?
            .parse()
            .ok()
    }
}

/// Runs a test that starts `hodyn serve` on a tokio runtime with 2 workers, then removes the
/// private copy of the node binary ([`node_binary`]).
pub fn run_with_node(test: impl std::future::Future<Output = ()>) {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .expect("runtime");
    runtime.block_on(test);
    remove_node_binary_copy();
}

/// SIGINT, wait (≤ 15 s, then SIGKILL), and the node's closing lines.
pub fn stop_node(mut child: Child) -> NodeReport {
    // std has no way to send SIGINT: use kill(1).
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let deadline = Instant::now() + Duration::from_secs(15);
    let mut exited_cleanly = false;
    while Instant::now() < deadline {
        if let Ok(Some(status)) = child.try_wait() {
            exited_cleanly = status.success();
            break;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if child.try_wait().ok().flatten().is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    let last = |prefix: &str| {
        err.lines()
            .rfind(|l| l.starts_with(prefix))
            .unwrap_or("")
            .to_owned()
    };
    NodeReport {
        summary: last("hodyn serve: "),
        stages: last("hodyn serve stages"),
        exited_cleanly,
    }
}

/// CPU time (utime + stime, clock ticks) and VmRSS (kB) of a process or one of its threads.
pub fn proc_stats(stat_dir: &str) -> (u64, u64) {
    let stat = std::fs::read_to_string(format!("{stat_dir}/stat")).unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let fields: Vec<&str> = after.split_whitespace().collect();
    let field = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0)
    };
    let ticks = field(11) + field(12);
    let status = std::fs::read_to_string(format!("{stat_dir}/status")).unwrap_or_default();
    let rss = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    (ticks, rss)
}

/// CPU ticks of each thread of `pid`, by thread name (threads of one name summed).
pub fn thread_ticks(pid: u32) -> Vec<(String, u64)> {
    let mut by_name: Vec<(String, u64)> = Vec::new();
    let Ok(dir) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return by_name;
    };
    for entry in dir.flatten() {
        let path = entry.path();
        let name = std::fs::read_to_string(path.join("comm"))
            .unwrap_or_default()
            .trim()
            .to_owned();
        let (ticks, _) = proc_stats(&path.display().to_string());
        match by_name.iter_mut().find(|(n, _)| *n == name) {
            Some((_, t)) => *t += ticks,
            None => by_name.push((name, ticks)),
        }
    }
    by_name
}

/// CPU ticks (1/100 s) of a node's input thread (`hodyn-input`) so far.
pub fn input_thread_ticks(pid: u32) -> u64 {
    thread_ticks(pid)
        .into_iter()
        .find(|(name, _)| name == "hodyn-input")
        .map_or(0, |(_, ticks)| ticks)
}

/// Every sample came back as one estimate, the node took them all, rejected none, exited 0.
pub fn assert_every_sample_processed(count: &StreamCount, report: &NodeReport, samples: i64) {
    assert_eq!(count.failures, 0, "publish failures");
    assert_eq!(
        count.received, count.expected,
        "estimated_joint_states received for {samples} samples"
    );
    assert_eq!(
        report.received(),
        Some(samples as u64),
        "{}",
        report.summary
    );
    assert!(
        report.summary.contains(" 0 rejected"),
        "nothing rejected: {}",
        report.summary
    );
    assert!(report.exited_cleanly, "node exit: {}", report.summary);
}

/// Busy and total jiffies of each CPU (/proc/stat `cpuN` lines).
pub fn cpu_jiffies() -> Vec<(u64, u64)> {
    let text = std::fs::read_to_string("/proc/stat").unwrap_or_default();
    text.lines()
        .filter(|l| l.starts_with("cpu") && l.as_bytes().get(3).is_some_and(u8::is_ascii_digit))
        .map(|l| {
            let v: Vec<u64> = l
                .split_whitespace()
                .skip(1)
                .filter_map(|x| x.parse().ok())
                .collect();
            let total: u64 = v.iter().sum();
            // idle + iowait
            let idle = v.get(3).copied().unwrap_or(0) + v.get(4).copied().unwrap_or(0);
            (total - idle, total)
        })
        .collect()
}

/// How a stream is paced and stamped.
#[derive(Clone, Copy, Debug)]
pub struct Pacing {
    pub rate_hz: f64,
    /// Stamp spacing (may differ from the wall-clock rate).
    pub period_ns: i64,
    /// Send instants are stored as ns since this instant.
    pub base: Instant,
}

/// Publishes samples `first..first + count` at `pacing.rate_hz` from this (dedicated)
/// thread: up to 2 kHz it sleeps to ~150 µs before each due time, then spins (a 1 kHz stream
/// leaves the CPU mostly idle); above, it sleeps until the next due time and publishes what is
/// due (small bursts, the average rate exact). Stores each send instant in `sent[k]` before
/// publishing, so a fast reply never finds its send time missing. Returns the publish
/// failures.
pub fn publish_paced(
    publisher: &Publisher<JointAccelerations>,
    first: i64,
    count: i64,
    pacing: Pacing,
    names: &[String],
    sent: &[AtomicU64],
) -> u64 {
    publish_paced_with(
        |m| publisher.publish(m).is_ok(),
        first,
        count,
        pacing,
        names,
        sent,
    )
}

/// [`publish_paced`] through any publisher (`publish` says whether the send succeeded).
pub fn publish_paced_with(
    mut publish: impl FnMut(JointAccelerations) -> bool,
    first: i64,
    count: i64,
    pacing: Pacing,
    names: &[String],
    sent: &[AtomicU64],
) -> u64 {
    let interval = Duration::from_secs_f64(1.0 / pacing.rate_hz);
    let spin = pacing.rate_hz <= 2000.0;
    let start = Instant::now();
    let mut failed = 0;
    for i in 0..count {
        let due = start + interval.mul_f64(i as f64);
        let now = Instant::now();
        if due > now {
            let ahead = due - now;
            if spin {
                if ahead > Duration::from_micros(150) {
                    std::thread::sleep(ahead - Duration::from_micros(150));
                }
                while Instant::now() < due {
                    std::hint::spin_loop();
                }
            } else {
                std::thread::sleep(ahead);
            }
        }
        let k = first + i;
        let msg = sample(k, pacing.period_ns, names);
        if let Some(slot) = sent.get(k as usize) {
            slot.store(pacing.base.elapsed().as_nanos() as u64, Ordering::Release);
        }
        if !publish(msg) {
            failed += 1;
        }
    }
    failed
}

/// p-quantile of sorted values (nearest rank).
pub fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

/// Polls `matched` every 10 ms until it holds or `deadline` passes; true if it held.
#[allow(dead_code)]
pub async fn wait_matched(deadline: Instant, matched: impl Fn() -> bool) -> bool {
    loop {
        if matched() {
            return true;
        }
        if Instant::now() >= deadline {
            return false;
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
}

/// What [`stream_and_count_states`] saw.
#[derive(Debug)]
pub struct StreamCount {
    /// Publish failures on the sensor side.
    pub failures: u64,
    /// `estimated_joint_states` received (each within 5 s of the previous one).
    pub received: i64,
    /// What the node owes before its fit ends: one per sample but the last
    /// `spline.lag_samples` (README "Replay and sample bags", output timing).
    pub expected: i64,
}

/// Publishes samples `0..samples` at `rate_hz` (1 ms stamps) and counts the node's
/// `estimated_joint_states` until all expected ones arrived or 5 s pass without one.
pub async fn stream_and_count_states(
    input: &Publisher<JointAccelerations>,
    states: Subscription<hodyn::msgs::sensor_msgs::msg::JointState>,
    names: &[String],
    samples: i64,
    rate_hz: f64,
) -> StreamCount {
    use futures::StreamExt;
    let lag = hodyn::config::HodynConfig::default().spline_lag_samples as i64;
    let expected = samples - lag;
    let receiving = tokio::spawn(async move {
        let mut stream = Box::pin(states.async_stream());
        let mut received = 0;
        while received < expected {
            match tokio::time::timeout(Duration::from_secs(5), stream.next()).await {
                Ok(Some(Ok(_))) => received += 1,
                _ => break,
            }
        }
        received
    });
    let sent: Vec<AtomicU64> = (0..samples).map(|_| AtomicU64::new(0)).collect();
    let pacing = Pacing {
        rate_hz,
        period_ns: 1_000_000,
        base: Instant::now(),
    };
    let failures =
        tokio::task::block_in_place(|| publish_paced(input, 0, samples, pacing, names, &sent));
    let received = receiving.await.unwrap_or(0);
    StreamCount {
        failures,
        received,
        expected,
    }
}

/// A sensor peer for the node in namespace `ns`: its input publisher and its
/// `estimated_joint_states` subscription, both matched (polled, 20 s; not ros2-client's wait
/// futures, tests/ros_discovery.rs).
pub struct Sensor {
    pub context: Context,
    pub node: Node,
    pub input: Publisher<JointAccelerations>,
    pub states: Subscription<hodyn::msgs::sensor_msgs::msg::JointState>,
}

pub async fn matched_sensor(dds: &DdsEnvironment, ns: &str, name: &str) -> Sensor {
    let (context, mut node) = peer(dds, name);
    let input =
        publisher::<JointAccelerations>(&mut node, &format!("{ns}/joint_accelerations"), 1000);
    let states = subscription(&mut node, &format!("{ns}/estimated_joint_states"));
    let deadline = Instant::now() + Duration::from_secs(20);
    assert!(
        wait_matched(deadline, || input.get_subscription_count(&node) > 0
            && states.get_publisher_count(&node) > 0)
        .await,
        "the node in {ns} did not match within 20 s"
    );
    Sensor {
        context,
        node,
        input,
        states,
    }
}
