//! `input.wait: spin` (a latency knob, docs/benchmarks.md#live-latency): the real `hodyn serve` binary with the
//! parameter set processes every sample exactly like the default and its input thread really
//! polls. Loopback only, private domain (docs/testing.md, the network rule), bounded: ~5 s.
//!
//! What could fail: the parameter not reaching the input path (the thread would sleep: ~0 %
//! of a core while idle instead of ~100 %), or the spinning path losing or mishandling samples
//! (every sample must come back as one `estimated_joint_states` — all but the last
//! `spline.lag_samples`, which are emitted when the fit ends — and none rejected).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::time::{Duration, Instant};

use ros_support::*;

const SAMPLES: i64 = 300;
const RATE_HZ: f64 = 1000.0;
/// A polling thread is runnable all the time; even on a busy 2-core machine it gets far more
/// than this share of a core, while a blocking thread gets ~0 % with no input.
const MIN_SPIN_SHARE: f64 = 0.3;

fn input_thread_ticks(pid: u32) -> u64 {
    thread_ticks(pid)
        .into_iter()
        .find(|(name, _)| name == "hodyn-input")
        .map_or(0, |(_, ticks)| ticks)
}

#[test]
fn spinning_input_thread_polls_and_loses_nothing() {
    run_with_node(run());
}

async fn run() {
    let dds = loopback_env(110);
    let names = joint_names();
    let node = spawn_node_with(&dds, "/spin", None, &[], &["input.wait:=spin"]);
    let pid = node.id();
    let sensor = matched_sensor(&dds, "/spin", "spin_sensor").await;

    // While no input arrives, the input thread must be burning CPU (it polls).
    let ticks0 = input_thread_ticks(pid);
    let idle_start = Instant::now();
    tokio::time::sleep(Duration::from_secs(1)).await;
    let share =
        (input_thread_ticks(pid) - ticks0) as f64 / 100.0 / idle_start.elapsed().as_secs_f64();
    assert!(
        share >= MIN_SPIN_SHARE,
        "input.wait:=spin, but the idle input thread used only {:.0} % of a core",
        share * 100.0
    );

    let count =
        stream_and_count_states(&sensor.input, sensor.states, &names, SAMPLES, RATE_HZ).await;
    let report = stop_node(node);
    assert_eq!(count.failures, 0, "publish failures");
    assert_eq!(
        count.received, count.expected,
        "estimated_joint_states received for {SAMPLES} samples"
    );
    assert_eq!(
        report.received(),
        Some(SAMPLES as u64),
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
