//! `hodyn demo` end to end (loopback only by construction, private domain): it runs for the
//! given time, the node receives the simulated sensor's samples, and its recording replays to
//! the same outputs (`hodyn replay --expect`, tolerance 0) with the parameter file its summary
//! names.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod demo_support;

use std::sync::Mutex;

use demo_support::{replay_as_the_demo_says, run_demo, summary_numbers};

/// One demo at a time: two 1 kHz demos side by side on a 2-core machine starve each other's
/// best-effort loopback traffic, which is not what these tests measure.
static ONE_DEMO_AT_A_TIME: Mutex<()> = Mutex::new(());

/// The 2TR robot's acceleration sensor (the Fanuc arm's runs in the README walkthrough and in
/// `hodyn demo --help`'s examples, tests/cli_help.rs).
#[test]
fn demo_runs_records_and_replays_identically() {
    let _one = ONE_DEMO_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (dir, record, stdout) = run_demo("hodyn-demo", &["--robot", "two-tr", "--seconds", "2"]);
    // "samples: N published by the sensor, M received by the node, 0 rejected"
    let samples = summary_numbers(&stdout, "samples:");
    let (sent, received, rejected) = (samples[0], samples[1], samples[2]);
    // 2 s at 50 Hz ≈ 100 samples; best effort on loopback may drop a few at start-up.
    assert!(sent >= 50.0, "{stdout}");
    assert!(received >= sent * 0.9, "{stdout}");
    assert_eq!(rejected, 0.0, "{stdout}");
    replay_as_the_demo_says(&stdout, &record, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hodyn demo --input joint-states`: a robot's `sensor_msgs/JointState` at 1 kHz (20-bit
/// encoder positions) through the position estimator; the peak jerk the node reports is the
/// motion's to 1 %, and the recording replays to the same outputs with the node's settings.
#[test]
fn demo_with_joint_states_estimates_jerk_and_replays_identically() {
    let _one = ONE_DEMO_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (dir, record, stdout) = run_demo(
        "hodyn-demo-js",
        &["--input", "joint-states", "--seconds", "2.5"],
    );
    let numbers_of = |prefix: &str| summary_numbers(&stdout, prefix);
    let samples = numbers_of("samples:");
    let (sent, received, rejected) = (samples[0], samples[1], samples[2]);
    // 2.5 s at 1 kHz; best effort on loopback may drop a few at start-up.
    assert!(sent >= 2000.0, "{stdout}");
    assert!(received >= sent * 0.9, "{stdout}");
    assert_eq!(rejected, 0.0, "{stdout}");
    // "peak |jerk| A rad/s³, peak |snap| B rad/s⁴ (fanuc-rotation's exact peaks: jerk C, snap D)"
    let peaks = numbers_of("peak |jerk|");
    let (jerk, exact_jerk) = (peaks[0], peaks[2]);
    assert!(
        (jerk - exact_jerk).abs() <= 0.01 * exact_jerk,
        "peak jerk {jerk} vs {exact_jerk}: {stdout}"
    );

    replay_as_the_demo_says(&stdout, &record, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}

/// The 2TR robot's three joints as 20-bit encoders: the node fits all three from positions.
#[test]
fn two_tr_demo_with_joint_states_replays_identically() {
    let _one = ONE_DEMO_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (dir, record, stdout) = run_demo(
        "hodyn-demo-js-2tr",
        &[
            "--robot",
            "two-tr",
            "--input",
            "joint-states",
            "--seconds",
            "1.5",
        ],
    );
    replay_as_the_demo_says(&stdout, &record, &dir);
    let _ = std::fs::remove_dir_all(&dir);
}
