//! Sustained load on the real `hodyn serve` binary (docs/benchmarks.md#sustained-load): 7-joint samples
//! at 10 kHz for HODYN_LOAD_SECONDS (default 10 s, what the suite runs; docs/benchmarks.md's 60 s
//! figure is `HODYN_LOAD_SECONDS=60`), reliable QoS, recording on, every participant on
//! loopback in a private domain (docs/testing.md, the network rule). Asserts:
//! - nothing lost: samples sent by the publisher = received by the node = recorded on the
//!   input topic of the MCAP, every sample's estimated_joint_states recorded, nothing dropped
//!   by the recorder, no publish failure;
//! - memory flat: the node's RSS after a warm-up (the first 2 s of load) stays within ±5 MB of
//!   its value at the end of the warm-up (#6's criterion) and under 30 MB (#5's goal).
//!
//! Reports the node's CPU (percent of one core, by thread) and each core's busy share.
//! `HODYN_LOAD_SECONDS=60 cargo test --release --test ros_load -- --nocapture`.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::time::{Duration, Instant};

use futures::StreamExt;
use hodyn::bag::BagReader;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use ros_support::*;

const RATE_HZ: f64 = 10_000.0;
const PERIOD_NS: i64 = 100_000;
const WARM_UP: Duration = Duration::from_secs(2);
/// #6 item 4: RSS flat within ±5 MB after warm-up.
const RSS_BAND_KB: i64 = 5 * 1024;
/// #5: RSS ≤ 30 MB steady.
const RSS_LIMIT_KB: u64 = 30 * 1024;
/// Ticks per second of /proc/<pid>/stat (USER_HZ on Linux).
const TICKS_PER_S: f64 = 100.0;

fn wall_clock_ns() -> i64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_nanos() as i64)
}

/// The node's `received` counter in its wall-clock status on /diagnostics.
fn node_received(array: &DiagnosticArray) -> Option<u64> {
    array
        .status
        .iter()
        .filter(|s| s.name.starts_with("hodyn: node "))
        .flat_map(|s| &s.values)
        .find(|kv| kv.key == "received")
        .and_then(|kv| kv.value.parse().ok())
}

#[test]
fn sustained_10khz_reliable_recording_loses_nothing_and_memory_is_flat() {
    let seconds: f64 = std::env::var("HODYN_LOAD_SECONDS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10.0);
    assert!(
        seconds >= 3.0,
        "HODYN_LOAD_SECONDS must cover the 2 s warm-up and more"
    );
    run_with_node(run(seconds));
}

async fn run(seconds: f64) {
    let dds = loopback_env(170);
    let names = joint_names();
    let dir = std::env::temp_dir().join(format!("hodyn-load-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("load.mcap");
    let node = spawn_node(&dds, "/load", Some(&record));
    let pid = node.id();
    let (_context, mut sensor) = peer(&dds, "load_sensor");
    // 1 s of history: nothing is replaced before the node acknowledged it.
    let input = publisher::<JointAccelerations>(&mut sensor, "/load/joint_accelerations", 10_000);
    let diagnostics = subscription::<DiagnosticArray>(&mut sensor, "/diagnostics");
    // A polled match count, not ros2-client's wait future (it can lose its wake-up:
    // tests/ros_discovery.rs).
    let deadline = Instant::now() + Duration::from_secs(20);
    assert!(
        wait_matched(deadline, || input.get_subscription_count(&sensor) > 0).await,
        "the node's input did not match within 20 s"
    );
    tokio::time::sleep(Duration::from_millis(500)).await;

    let count = (seconds * RATE_HZ) as i64;
    let base = Instant::now();
    let sent: Vec<AtomicU64> = (0..count).map(|_| AtomicU64::new(0)).collect();

    // RSS every 250 ms from a thread of its own, with the time since the load started.
    let stop_sampler = Arc::new(AtomicBool::new(false));
    let sampler = {
        let stop = Arc::clone(&stop_sampler);
        std::thread::spawn(move || {
            let mut samples: Vec<(Duration, u64)> = Vec::new();
            while !stop.load(Ordering::Relaxed) {
                samples.push((base.elapsed(), proc_stats(&format!("/proc/{pid}")).1));
                std::thread::sleep(Duration::from_millis(250));
            }
            samples
        })
    };
    let (ticks0, rss_before) = proc_stats(&format!("/proc/{pid}"));
    let threads0 = thread_ticks(pid);
    let cores0 = cpu_jiffies();
    let pacing = Pacing {
        rate_hz: RATE_HZ,
        period_ns: PERIOD_NS,
        base,
    };
    let failures =
        tokio::task::block_in_place(|| publish_paced(&input, 0, count, pacing, &names, &sent));
    let wall = base.elapsed().as_secs_f64();
    let load_end_ns = wall_clock_ns();
    let (ticks1, rss_end) = proc_stats(&format!("/proc/{pid}"));
    let threads1 = thread_ticks(pid);
    let cores1 = cpu_jiffies();
    // Before SIGINT, let the node work off what is queued: wait until its 1 Hz status says it
    // received every sample, or no sample arrived in the last status period (a stall or a
    // loss; the assertions below tell which), at most 30 s.
    let drained = tokio::time::timeout(Duration::from_secs(30), async {
        let mut stream = Box::pin(diagnostics.async_stream());
        let mut last = None;
        while let Some(m) = stream.next().await {
            let Ok((array, _)) = m else { continue };
            // Only statuses from after the load (the node stamps them with its wall clock).
            if array.header.stamp.as_nanos() < load_end_ns {
                continue;
            }
            let Some(received) = node_received(&array) else {
                continue;
            };
            if received >= count as u64 || last == Some(received) {
                return received;
            }
            last = Some(received);
        }
        0
    })
    .await;
    println!("node status after the load: {drained:?} samples received");
    stop_sampler.store(true, Ordering::Relaxed);
    let rss = sampler.join().expect("sampler");
    let report = stop_node(node);

    // --- CPU and memory report.
    let cpu = ticks1.saturating_sub(ticks0) as f64 / TICKS_PER_S / wall * 100.0;
    let by_thread: Vec<String> = threads1
        .iter()
        .filter_map(|(name, t1)| {
            let t0 = threads0
                .iter()
                .find(|(n, _)| n == name)
                .map_or(0, |(_, t)| *t);
            let pct = t1.saturating_sub(t0) as f64 / TICKS_PER_S / wall * 100.0;
            (pct >= 0.5).then(|| format!("{name} {pct:.0} %"))
        })
        .collect();
    let per_core: Vec<String> = cores0
        .iter()
        .zip(&cores1)
        .enumerate()
        .map(|(i, ((b0, t0), (b1, t1)))| {
            let busy = (b1 - b0) as f64 / (t1 - t0).max(1) as f64 * 100.0;
            format!("cpu{i} {busy:.0} %")
        })
        .collect();
    let warm: Vec<u64> = rss
        .iter()
        .filter(|(t, _)| *t >= WARM_UP)
        .map(|(_, kb)| *kb)
        .collect();
    let rss_warm = warm.first().copied().unwrap_or(rss_end);
    let rss_max = warm.iter().copied().max().unwrap_or(rss_end);
    let rss_min = warm.iter().copied().min().unwrap_or(rss_end);
    let load = std::fs::read_to_string("/proc/loadavg").unwrap_or_default();
    println!(
        "load test: {seconds} s at 10 kHz, 7 joints, reliable, recording on: {count} sent \
         ({failures} publish failures) in {wall:.1} s"
    );
    println!("node: {}", report.summary);
    println!("node: {}", report.stages);
    println!(
        "node CPU {cpu:.0} % of one core ({}); machine: {} (load average {})",
        by_thread.join(", "),
        per_core.join(", "),
        load.trim()
    );
    println!(
        "node RSS: {rss_before} kB before the load, {rss_warm} kB after the {} s warm-up, \
         {rss_min}..{rss_max} kB after it, {rss_end} kB at the end",
        WARM_UP.as_secs()
    );

    // --- Nothing lost.
    assert!(
        report.exited_cleanly,
        "the node did not exit cleanly on SIGINT: {report:?}"
    );
    assert_eq!(failures, 0, "publish failures");
    assert_eq!(
        report.received(),
        Some(count as u64),
        "samples received by the node: {}",
        report.summary
    );
    assert!(
        !report.summary.contains("dropped"),
        "the recorder dropped messages: {}",
        report.summary
    );
    let bag = BagReader::open(&record).expect("the recording opens");
    let mut inputs = 0u64;
    let mut states = 0u64;
    let mut other = 0u64;
    for m in bag.messages() {
        let m = m.expect("every recorded message reads back");
        match m.topic() {
            "/load/joint_accelerations" => inputs += 1,
            "/estimated_joint_states" => states += 1,
            _ => other += 1,
        }
    }
    println!(
        "recording: {inputs} inputs, {states} estimated_joint_states, {other} other outputs, \
         {} MB",
        std::fs::metadata(&record).map_or(0, |m| m.len()) / 1_000_000
    );
    assert_eq!(inputs, count as u64, "input samples in the recording");
    // One state per input sample's knot: lag 1 while running, the last at the finish.
    assert_eq!(
        states, count as u64,
        "estimated_joint_states in the recording"
    );
    let _ = std::fs::remove_dir_all(&dir);

    // --- Memory flat after warm-up.
    assert!(
        warm.len() >= 4,
        "too few RSS samples after warm-up: {rss:?}"
    );
    for &kb in &warm {
        assert!(
            (kb as i64 - rss_warm as i64).abs() <= RSS_BAND_KB,
            "RSS {kb} kB left the ±5 MB band around {rss_warm} kB (after warm-up): {rss:?}"
        );
    }
    assert!(
        rss_max <= RSS_LIMIT_KB,
        "RSS {rss_max} kB above the 30 MB goal"
    );
}
