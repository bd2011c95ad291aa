//! A robot's `sensor_msgs/JointState` at 1 kHz through the real `hodyn serve` binary
//! (`input.type: joint_states`, docs/benchmarks.md#joint-states-at-1-khz) for
//! HODYN_LOAD_SECONDS (default 5 s, what the suite runs; the documented figure is 60 s): the
//! 7-joint arm's joints in reversed order plus a gripper joint the model does not have, 20-bit
//! encoder positions of a smooth motion, reliable QoS, recording on, every participant on
//! loopback in a private domain (docs/testing.md, the network rule). Asserts nothing is lost:
//! sent = received by the node = recorded on the input topic, one estimated_joint_states per
//! sample (the last lag's worth at the finish), nothing rejected or dropped.
//!
//! `HODYN_LOAD_SECONDS=60 cargo test --release --test ros_load_joint_states -- --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::time::{Duration, Instant};

use hodyn::bag::BagReader;
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use ros_support::*;

const RATE_HZ: f64 = 1000.0;
const PERIOD_NS: i64 = 1_000_000;
const ENCODER_BITS: i32 = 20;
/// Ticks per second of /proc/<pid>/stat (USER_HZ on Linux).
const TICKS_PER_S: f64 = 100.0;

/// Sample `k` as a robot's joint_state_broadcaster sends it: the model's joints reversed, then
/// a gripper joint, positions read by a 20-bit encoder.
fn joint_state(k: i64, names: &[String]) -> JointState {
    let t = k as f64 * PERIOD_NS as f64 * 1e-9;
    let quantum = std::f64::consts::TAU / 2f64.powi(ENCODER_BITS);
    let mut name: Vec<String> = names.iter().rev().cloned().collect();
    name.push("gripper_finger_joint".to_owned());
    let position = (0..names.len())
        .rev()
        .map(|j| {
            let q = 0.3 * (std::f64::consts::TAU * (0.4 + 0.1 * j as f64) * t + j as f64).sin();
            (q / quantum).round() * quantum
        })
        .chain([0.01])
        .collect();
    JointState {
        header: Header {
            stamp: Time::from_nanos(START_NS + k * PERIOD_NS),
            frame_id: String::new(),
        },
        name,
        position,
        velocity: Vec::new(),
        effort: Vec::new(),
    }
}

#[test]
fn joint_states_at_1khz_lose_nothing() {
    let seconds: f64 = std::env::var("HODYN_LOAD_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(5.0);
    run_with_node(run(seconds));
}

async fn run(seconds: f64) {
    let dds = loopback_env(200);
    let names = joint_names();
    let dir = std::env::temp_dir().join(format!("hodyn-load-js-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("load.mcap");
    let node = spawn_node_with(
        &dds,
        "/load",
        Some(&record),
        &[],
        &["input.type:=joint_states", "position.resolution_bits:=20"],
    );
    let pid = node.id();
    let (_context, mut sensor) = peer(&dds, "load_joint_states");
    // 1 s of history: nothing is replaced before the node acknowledged it.
    let input = publisher::<JointState>(&mut sensor, "/joint_states", 1000);
    let deadline = Instant::now() + Duration::from_secs(20);
    assert!(
        wait_matched(deadline, || input.get_subscription_count(&sensor) > 0).await,
        "the node's input did not match within 20 s"
    );
    tokio::time::sleep(Duration::from_millis(500)).await;

    let count = (seconds * RATE_HZ) as i64;
    let (ticks0, rss_before) = proc_stats(&format!("/proc/{pid}"));
    let cores0 = cpu_jiffies();
    let started = Instant::now();
    let failures = tokio::task::block_in_place(|| {
        let mut failures = 0u64;
        let interval = Duration::from_secs_f64(1.0 / RATE_HZ);
        for k in 0..count {
            // Sleep to ~150 µs before each due time, then spin (as ros_support's pacing).
            let due = started + interval.mul_f64(k as f64);
            if let Some(ahead) = due.checked_duration_since(Instant::now()) {
                if ahead > Duration::from_micros(150) {
                    std::thread::sleep(ahead - Duration::from_micros(150));
                }
                while Instant::now() < due {
                    std::hint::spin_loop();
                }
            }
            if input.publish(joint_state(k, &names)).is_err() {
                failures += 1;
            }
        }
        failures
    });
    let wall = started.elapsed().as_secs_f64();
    let (ticks1, rss_end) = proc_stats(&format!("/proc/{pid}"));
    let cores1 = cpu_jiffies();
    // Reliable and acknowledged: a short wait lets the node take the last samples.
    tokio::time::sleep(Duration::from_millis(500)).await;
    let report = stop_node(node);

    let cpu = ticks1.saturating_sub(ticks0) as f64 / TICKS_PER_S / wall * 100.0;
    let per_core: Vec<String> = cores0
        .iter()
        .zip(&cores1)
        .enumerate()
        .map(|(i, ((b0, t0), (b1, t1)))| {
            format!(
                "cpu{i} {:.0} %",
                (b1 - b0) as f64 / (t1 - t0).max(1) as f64 * 100.0
            )
        })
        .collect();
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "joint-state load: {seconds} s at 1 kHz, 7 joints + a gripper joint, reliable, \
         recording on: {count} sent ({failures} publish failures) in {wall:.1} s"
    );
    println!("node: {}", report.summary);
    println!("node: {}", report.stages);
    println!(
        "node CPU {cpu:.0} % of one core; RSS {rss_before} kB before, {rss_end} kB at the end; \
         machine: {} (load average {})",
        per_core.join(", "),
        load.trim()
    );

    assert!(
        report.exited_cleanly,
        "the node did not exit cleanly: {report:?}"
    );
    assert_eq!(failures, 0, "publish failures");
    assert_eq!(
        report.received(),
        Some(count as u64),
        "samples received by the node: {}",
        report.summary
    );
    assert!(
        report.summary.contains(", 0 rejected,"),
        "rejections: {}",
        report.summary
    );
    assert!(
        !report.summary.contains("dropped"),
        "the recorder dropped messages: {}",
        report.summary
    );
    let bag = BagReader::open(&record).expect("the recording opens");
    let (mut inputs, mut states) = (0u64, 0u64);
    for m in bag.messages() {
        let m = m.expect("every recorded message reads back");
        match m.topic() {
            "/joint_states" => inputs += 1,
            "/estimated_joint_states" => states += 1,
            _ => {}
        }
    }
    println!("recording: {inputs} inputs, {states} estimated_joint_states");
    assert_eq!(inputs, count as u64, "input samples in the recording");
    assert_eq!(
        states, count as u64,
        "estimated_joint_states in the recording"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
