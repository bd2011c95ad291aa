//! `input.wait: spin` and `input.wait: adaptive` (latency knobs,
//! docs/benchmarks.md#live-latency): the real `hodyn serve` binary with the parameter set
//! processes every sample exactly like the blocking thread; a spinning input thread really polls, an
//! adaptive one sleeps while no input comes and polls only around each expected sample.
//! Loopback only, private domain (docs/testing.md, the network rule), bounded: ~10 s. One
//! node at a time: a spinning node would starve the other's timing on 2 cores.
//!
//! What could fail: the parameter not reaching the input path (a spinning thread would sleep:
//! ~0 % of a core while idle instead of ~100 %; an adaptive one would never be polling when a
//! sample comes, or would poll all the time), or either path losing or mishandling samples
//! (every sample must come back as one `estimated_joint_states` — all but the last
//! `spline.lag_samples`, which are emitted when the fit ends — and none rejected).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod ros_support;

use std::sync::Mutex;
use std::time::{Duration, Instant};

use ros_support::*;

const SAMPLES: i64 = 300;
const RATE_HZ: f64 = 1000.0;
/// A polling thread is runnable all the time; even on a busy 2-core machine it gets far more
/// than this share of a core, while a blocking thread gets ~0 % with no input.
const MIN_SPIN_SHARE: f64 = 0.3;

static ONE_NODE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The input thread's share of one core over `seconds` of no input.
async fn idle_share(pid: u32, seconds: u64) -> f64 {
    let ticks0 = input_thread_ticks(pid);
    let start = Instant::now();
    tokio::time::sleep(Duration::from_secs(seconds)).await;
    (input_thread_ticks(pid) - ticks0) as f64 / 100.0 / start.elapsed().as_secs_f64()
}

/// `N of M samples taken while the input thread polled` from the closing stages line.
fn taken_while_polling(stages: &str) -> Option<(u64, u64)> {
    let (_, tail) = stages.rsplit_once("; ")?;
    let mut words = tail.split_whitespace();
    let taken = words.next()?.parse().ok()?;
    let total = words.nth(1)?.parse().ok()?;
    Some((taken, total))
}

#[test]
fn spinning_input_thread_polls_and_loses_nothing() {
    let _one = ONE_NODE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_with_node(run());
}

async fn run() {
    let dds = loopback_env(110);
    let names = joint_names();
    let node = spawn_node_with(&dds, "/spin", None, &[], &["input.wait:=spin"]);
    let pid = node.id();
    let sensor = matched_sensor(&dds, "/spin", "spin_sensor").await;

    // While no input arrives, the input thread must be burning CPU (it polls).
    let share = idle_share(pid, 1).await;
    assert!(
        share >= MIN_SPIN_SHARE,
        "input.wait:=spin, but the idle input thread used only {:.0} % of a core",
        share * 100.0
    );

    let count =
        stream_and_count_states(&sensor.input, sensor.states, &names, SAMPLES, RATE_HZ).await;
    let report = stop_node(node);
    assert_every_sample_processed(&count, &report, SAMPLES);
}

/// At 1 kHz the adaptive window is at most a quarter of the period (src/ros/arrival.rs), and
/// processing a sample takes a few percent of a core: far below a spinning thread.
const MAX_ADAPTIVE_SHARE: f64 = 0.6;
/// A thread that sleeps while no input comes: timer and reader wake-ups only.
const MAX_IDLE_SHARE: f64 = 0.05;
/// Samples that must find the adaptive thread already polling: 90–94 % in four idle runs here
/// (a thread that never polled gets 0 %); half leaves room for a loaded machine.
const MIN_ADAPTIVE_POLLED: f64 = 0.5;
const ADAPTIVE_SAMPLES: i64 = 2000;

#[test]
fn adaptive_input_thread_sleeps_when_idle_and_polls_around_each_sample() {
    let _one = ONE_NODE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    run_with_node(run_adaptive());
}

async fn run_adaptive() {
    let dds = loopback_env(111);
    let names = joint_names();
    let node = spawn_node_with(&dds, "/adaptive", None, &[], &["input.wait:=adaptive"]);
    let pid = node.id();
    let sensor = matched_sensor(&dds, "/adaptive", "adaptive_sensor").await;

    let share = idle_share(pid, 1).await;
    assert!(
        share <= MAX_IDLE_SHARE,
        "input.wait:=adaptive with no input, but the input thread used {:.0} % of a core",
        share * 100.0
    );

    let ticks0 = input_thread_ticks(pid);
    let streaming = Instant::now();
    let count = stream_and_count_states(
        &sensor.input,
        sensor.states,
        &names,
        ADAPTIVE_SAMPLES,
        RATE_HZ,
    )
    .await;
    let share =
        (input_thread_ticks(pid) - ticks0) as f64 / 100.0 / streaming.elapsed().as_secs_f64();
    let report = stop_node(node);
    assert_every_sample_processed(&count, &report, ADAPTIVE_SAMPLES);
    assert!(
        share <= MAX_ADAPTIVE_SHARE,
        "the adaptive input thread used {:.0} % of a core at 1 kHz",
        share * 100.0
    );
    let (polled, total) = taken_while_polling(&report.stages)
        .unwrap_or_else(|| panic!("no polling count in: {}", report.stages));
    assert_eq!(total, ADAPTIVE_SAMPLES as u64, "{}", report.stages);
    assert!(
        polled as f64 >= MIN_ADAPTIVE_POLLED * total as f64,
        "only {polled} of {total} samples found the adaptive thread polling: {}",
        report.stages
    );
    println!(
        "input.wait adaptive at 1 kHz: {:.0} % of a core; {}",
        share * 100.0,
        report.stages
    );
}
