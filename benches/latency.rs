//! Live-node benchmarks, all on loopback in a private domain (DESIGN.md §6), bounded in time:
//!
//! 1. End-to-end latency at 1 kHz, 7 joints (tests/fixtures/dynamics/arm7.urdf, full dynamics):
//!    sample published → its outputs received (the `estimated_joint_states` message, the last
//!    per-sample output the node publishes for it), through the real `hodyn serve` binary;
//!    side by side, in the same run, the raw pub→sub latency of the same message
//!    (JointAccelerations, 7 joints) between two ros2-client/RustDDS participants.
//! 2. Sustained 10 kHz, reliable QoS, recording on: samples lost, the node's CPU (percent of one
//!    core) and RSS.
//!
//! `cargo bench --bench latency` (HODYN_BENCH_SHORT=1: 1 s / 2 s phases for CI;
//! HODYN_BENCH_SUSTAIN_S=60 for the full sustained run).

use std::io::Read;
use std::process::{Child, Command, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use futures::StreamExt;
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::ros::dds::{self, DdsEnvironment, DiscoveryRange};
use ros2_client::qos::History;
use ros2_client::{Context, Name, Node, NodeName, NodeOptions, Publisher, Subscription};

const START_NS: i64 = 1_767_225_600_000_000_000;
const URDF: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/dynamics/arm7.urdf"
);

fn percentile_us(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    sorted[((sorted.len() - 1) as f64 * q).round() as usize]
}

fn joint_names() -> Vec<String> {
    let text = std::fs::read_to_string(URDF).expect("arm7.urdf");
    Model::from_urdf_str(&text, &ModelConfig::default())
        .expect("model")
        .joint_names()
        .to_vec()
}

fn sample(k: i64, period_ns: i64, names: &[String]) -> JointAccelerations {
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

fn peer(dds: &DdsEnvironment, name: &str) -> (Context, Node) {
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

fn publisher<T: ros2_client::Message + hodyn::msgs::RosMessage>(
    node: &mut Node,
    topic: &str,
    depth: usize,
) -> Publisher<T> {
    let qos = dds::reliable_qos().history(History::KeepLast { depth });
    let t = node
        .create_topic(
            &Name::parse(topic).expect("name"),
            dds::message_type_name::<T>(),
            &qos,
        )
        .expect("topic");
    node.create_publisher(&t, Some(qos)).expect("publisher")
}

fn subscription<T: ros2_client::Message + hodyn::msgs::RosMessage>(
    node: &mut Node,
    topic: &str,
) -> Subscription<T> {
    let qos = dds::reliable_qos().history(History::KeepLast { depth: 1000 });
    let t = node
        .create_topic(
            &Name::parse(topic).expect("name"),
            dds::message_type_name::<T>(),
            &qos,
        )
        .expect("topic");
    node.create_subscription(&t, Some(qos))
        .expect("subscription")
}

fn spawn_node(domain_id: u16, ns: &str, record: Option<&std::path::Path>) -> Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_hodyn"));
    cmd.args(["serve", "--ros-args", "-r", &format!("__ns:={ns}")])
        .args([
            "-p",
            "input.qos:=reliable",
            "-p",
            &format!("robot_description_file:={URDF}"),
        ])
        .env("ROS_DOMAIN_ID", domain_id.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .env("RUST_LOG", "error")
        .stdout(Stdio::null())
        .stderr(Stdio::piped());
    if let Some(path) = record {
        cmd.args(["-p", &format!("record.path:={}", path.display())]);
    }
    cmd.spawn().expect("hodyn serve starts")
}

/// SIGINT, wait, and the node's closing summary line.
fn stop_node(mut child: Child) -> String {
    // std has no way to send SIGINT: use kill(1).
    let _ = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status();
    let deadline = Instant::now() + Duration::from_secs(15);
    while Instant::now() < deadline {
        if let Ok(Some(_)) = child.try_wait() {
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    if child.try_wait().ok().flatten().is_none() {
        let _ = child.kill();
        let _ = child.wait();
    }
    let mut err = String::new();
    if let Some(mut e) = child.stderr.take() {
        let _ = e.read_to_string(&mut err);
    }
    err.lines()
        .rfind(|l| l.starts_with("hodyn serve:"))
        .unwrap_or("")
        .to_owned()
}

/// (utime + stime) in clock ticks and VmRSS in kB of a process.
fn proc_stats(pid: u32) -> (u64, u64) {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks = fields
        .get(11)
        .and_then(|v| v.parse::<u64>().ok())
        .unwrap_or(0)
        + fields
            .get(12)
            .and_then(|v| v.parse::<u64>().ok())
            .unwrap_or(0);
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let rss = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap_or(0);
    (ticks, rss)
}

/// Publishes `count` samples at `rate_hz` on `publisher` and returns the send instants by index.
async fn publish_paced(
    publisher: &Publisher<JointAccelerations>,
    count: i64,
    rate_hz: f64,
    names: &[String],
    sent: &Arc<Mutex<Vec<Option<Instant>>>>,
) -> u64 {
    let period_ns = (1e9 / rate_hz) as i64;
    let start = Instant::now();
    let mut failed = 0;
    for k in 0..count {
        let due = start + Duration::from_nanos((k * period_ns) as u64);
        let now = Instant::now();
        if due > now {
            // Sleep for the bulk, spin the last 200 µs (tokio timers have ms granularity).
            if due - now > Duration::from_micros(1200) {
                tokio::time::sleep(due - now - Duration::from_micros(1000)).await;
            }
            while Instant::now() < due {
                std::hint::spin_loop();
            }
        }
        let msg = sample(k, period_ns, names);
        let at = Instant::now();
        if publisher.publish(msg).is_err() {
            failed += 1;
        } else if let Ok(mut s) = sent.lock() {
            s[k as usize] = Some(at);
        }
    }
    failed
}

/// Receives until `expected` messages (or 2 s of silence); latency of each = receive instant −
/// send instant of sample (stamp index + `offset`), µs.
fn spawn_receiver<T: ros2_client::Message + Send + Sync + 'static>(
    subscription: Subscription<T>,
    sent: Arc<Mutex<Vec<Option<Instant>>>>,
    expected: usize,
    offset: usize,
    stamp_ns: fn(&T) -> i64,
) -> tokio::task::JoinHandle<Vec<f64>> {
    tokio::spawn(async move {
        let mut lat: Vec<f64> = Vec::new();
        let mut stream = Box::pin(subscription.async_stream());
        while lat.len() < expected {
            match tokio::time::timeout(Duration::from_secs(2), stream.next()).await {
                Ok(Some(Ok((m, _)))) => {
                    let now = Instant::now();
                    let k = ((stamp_ns(&m) - START_NS) / 1_000_000) as usize + offset;
                    if let Some(Some(at)) = sent.lock().ok().and_then(|s| s.get(k).copied()) {
                        lat.push((now - at).as_secs_f64() * 1e6);
                    }
                }
                _ => break,
            }
        }
        lat
    })
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    // `cargo bench` passes `--bench`; nothing else is accepted.
    let short = std::env::var("HODYN_BENCH_SHORT").is_ok_and(|v| v == "1");
    let latency_s: f64 = if short { 1.0 } else { 5.0 };
    let sustain_s: f64 = std::env::var("HODYN_BENCH_SUSTAIN_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(if short { 2.0 } else { 10.0 });
    let domain_id = 200 + (std::process::id() % 30) as u16;
    let dds = DdsEnvironment {
        domain_id,
        discovery: DiscoveryRange::Localhost,
    };
    let names = joint_names();
    let size = hodyn::ros::node::cdr_len(&sample(0, 1_000_000, &names));
    println!(
        "latency bench: {} joints, JointAccelerations {size} bytes CDR, domain {domain_id}, loopback",
        names.len()
    );

    // --- 1a. Raw pub→sub, same message, two participants in this process.
    let (_ca, mut a) = peer(&dds, "raw_pub");
    let (_cb, mut b) = peer(&dds, "raw_sub");
    let raw_pub = publisher::<JointAccelerations>(&mut a, "/raw_bench", 100);
    let raw_sub = subscription::<JointAccelerations>(&mut b, "/raw_bench");
    let _ = tokio::time::timeout(Duration::from_secs(10), raw_pub.wait_for_subscription(&a)).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    let count = (latency_s * 1000.0) as i64;
    let sent: Arc<Mutex<Vec<Option<Instant>>>> = Arc::new(Mutex::new(vec![None; count as usize]));
    let receiver = spawn_receiver(
        raw_sub,
        Arc::clone(&sent),
        count as usize,
        0,
        |m: &JointAccelerations| m.header.stamp.as_nanos(),
    );
    publish_paced(&raw_pub, count, 1000.0, &names, &sent).await;
    let mut raw = receiver.await.expect("receiver");
    raw.sort_by(f64::total_cmp);

    // --- 1b. Through the node: sample k → its estimated_joint_states (stamp k - lag, lag 1).
    let node = spawn_node(domain_id, "/bench", None);
    let (_cs, mut s) = peer(&dds, "bench_sensor");
    let input = publisher::<JointAccelerations>(&mut s, "/bench/joint_accelerations", 100);
    let states = subscription::<JointState>(&mut s, "/bench/estimated_joint_states");
    let _ = tokio::time::timeout(Duration::from_secs(10), input.wait_for_subscription(&s)).await;
    let _ = tokio::time::timeout(Duration::from_secs(10), states.wait_for_publisher(&s)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let sent: Arc<Mutex<Vec<Option<Instant>>>> = Arc::new(Mutex::new(vec![None; count as usize]));
    // The output stamped at knot j is published when sample j + 1 arrives (lag 1).
    let receiver = spawn_receiver(
        states,
        Arc::clone(&sent),
        count as usize - 1,
        1,
        |m: &JointState| m.header.stamp.as_nanos(),
    );
    publish_paced(&input, count, 1000.0, &names, &sent).await;
    let mut e2e = receiver.await.expect("receiver");
    e2e.sort_by(f64::total_cmp);
    let node_line = stop_node(node);
    println!(
        "| path (1 kHz, {} joints, {size} B) | samples | p50 µs | p99 µs |",
        names.len()
    );
    println!("|---|---|---|---|");
    println!(
        "| raw ros2-client/RustDDS pub→sub | {} | {:.0} | {:.0} |",
        raw.len(),
        percentile_us(&raw, 0.5),
        percentile_us(&raw, 0.99)
    );
    println!(
        "| sample → hodyn serve → estimated_joint_states | {} | {:.0} | {:.0} |",
        e2e.len(),
        percentile_us(&e2e, 0.5),
        percentile_us(&e2e, 0.99)
    );
    println!(
        "added by the node at the median: {:.0} µs; node: {node_line}",
        percentile_us(&e2e, 0.5) - percentile_us(&raw, 0.5)
    );

    // --- 2. Sustained 10 kHz, reliable, recording on.
    let dir = std::env::temp_dir().join(format!("hodyn-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("sustained.mcap");
    let node = spawn_node(domain_id, "/sustain", Some(&record));
    let pid = node.id();
    let input = publisher::<JointAccelerations>(&mut s, "/sustain/joint_accelerations", 1000);
    let _ = tokio::time::timeout(Duration::from_secs(10), input.wait_for_subscription(&s)).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    let count = (sustain_s * 10_000.0) as i64;
    let sent: Arc<Mutex<Vec<Option<Instant>>>> = Arc::new(Mutex::new(vec![None; count as usize]));
    let (ticks0, rss0) = proc_stats(pid);
    let t0 = Instant::now();
    let rss_samples = Arc::new(Mutex::new(Vec::new()));
    let sampler = {
        let rss_samples = Arc::clone(&rss_samples);
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(Duration::from_millis(500)).await;
                let (_, rss) = proc_stats(pid);
                if let Ok(mut v) = rss_samples.lock() {
                    v.push(rss);
                }
            }
        })
    };
    let failed = publish_paced(&input, count, 10_000.0, &names, &sent).await;
    let wall = t0.elapsed().as_secs_f64();
    let (ticks1, rss1) = proc_stats(pid);
    sampler.abort();
    tokio::time::sleep(Duration::from_millis(500)).await;
    let node_line = stop_node(node);
    let ticks_per_s = 100.0; // USER_HZ on Linux
    let cpu = (ticks1.saturating_sub(ticks0)) as f64 / ticks_per_s / wall * 100.0;
    let received: u64 = node_line
        .strip_prefix("hodyn serve: ")
        .and_then(|r| r.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0);
    let rss_max = rss_samples
        .lock()
        .map(|v| v.iter().copied().max().unwrap_or(0))
        .unwrap_or(0);
    println!(
        "sustained {sustain_s} s at 10 kHz ({count} samples, reliable, recording on): \
         {failed} publish failures, {} received by the node, {} lost; node CPU {cpu:.0} % of one \
         core; RSS {} kB before load, {} kB at the end, {} kB max",
        received,
        count as u64 - received.min(count as u64),
        rss0,
        rss1,
        rss_max
    );
    println!("node: {node_line}");
    let _ = std::fs::remove_dir_all(&dir);
}
