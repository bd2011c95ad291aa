//! `hodyn demo` end to end (loopback only by construction, private domain): it runs for the
//! given time, the node receives the simulated sensor's samples, and its recording replays to
//! the same outputs (`hodyn replay --expect`, tolerance 0).

use std::process::Command;

#[test]
fn demo_runs_records_and_replays_identically() {
    let dir = std::env::temp_dir().join(format!("hodyn-demo-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("demo.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args(["demo", "--seconds", "2", "--record"])
        .arg(&record)
        .env_remove("ROS_DOMAIN_ID")
        .output()
        .expect("hodyn demo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // "samples: N published by the sensor, M received by the node, 0 rejected"
    let line = stdout
        .lines()
        .find(|l| l.trim_start().starts_with("samples:"))
        .unwrap_or_else(|| panic!("no summary in {stdout}"));
    let numbers: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter_map(|t| t.parse().ok())
        .collect();
    let (sent, received, rejected) = (numbers[0], numbers[1], numbers[2]);
    // 2 s at 30 Hz ≈ 60 samples; best effort on loopback may drop a few at start-up.
    assert!(sent >= 50, "{line}");
    assert!(received >= sent * 9 / 10, "{line}");
    assert_eq!(rejected, 0, "{line}");
    let replayed = dir.join("replay.mcap");
    let config = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/launch-configs/fanuc.params.yaml"
    );
    let replay = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .arg("replay")
        .arg(&record)
        .arg("--out")
        .arg(&replayed)
        .args(["--config", config, "--expect"])
        .arg(&record)
        .output()
        .expect("hodyn replay runs");
    assert!(
        replay.status.success(),
        "live demo recording differs from its replay:\n{}",
        String::from_utf8_lossy(&replay.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// `hodyn demo --input joint-states`: a robot's `sensor_msgs/JointState` at 1 kHz (20-bit
/// encoder positions) through the position estimator; the peak jerk the node reports is the
/// motion's to 1 %, and the recording replays to the same outputs with the node's settings.
#[test]
fn demo_with_joint_states_estimates_jerk_and_replays_identically() {
    let dir = std::env::temp_dir().join(format!("hodyn-demo-js-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let record = dir.join("demo.mcap");
    let out = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .args([
            "demo",
            "--input",
            "joint-states",
            "--seconds",
            "2.5",
            "--record",
        ])
        .arg(&record)
        .env_remove("ROS_DOMAIN_ID")
        .output()
        .expect("hodyn demo runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let numbers_of = |prefix: &str| -> Vec<f64> {
        let line = stdout
            .lines()
            .find(|l| l.trim_start().starts_with(prefix))
            .unwrap_or_else(|| panic!("no {prefix} line in {stdout}"));
        line.split(|c: char| !(c.is_ascii_digit() || c == '.'))
            .filter_map(|t| t.parse().ok())
            .collect()
    };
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

    let config = dir.join("demo.params.yaml");
    std::fs::write(
        &config,
        format!(
            "/**:\n  ros__parameters:\n    robot_description_file: {}/robots/fanuc_arm.urdf\n    \
             input:\n      type: joint_states\n    position:\n      resolution_bits: 20\n",
            env!("CARGO_MANIFEST_DIR")
        ),
    )
    .expect("config written");
    let replay = Command::new(env!("CARGO_BIN_EXE_hodyn"))
        .arg("replay")
        .arg(&record)
        .arg("--out")
        .arg(dir.join("replay.mcap"))
        .arg("--config")
        .arg(&config)
        .arg("--expect")
        .arg(&record)
        .output()
        .expect("hodyn replay runs");
    assert!(
        replay.status.success(),
        "live demo recording differs from its replay:\n{}",
        String::from_utf8_lossy(&replay.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}
