//! `hodyn replay` with a config whose joints match none of the recording's: an error (exit 2,
//! one line naming both sets of joints and what to do), not a silent run with no outputs.
//! When some joints match, the per-sample rejection rules apply unchanged (exit 0).
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

use cli_support::hodyn;
use std::path::PathBuf;

use hodyn::bag::{BagReader, BagWriter, QosProfile};
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;

fn tmp(name: &str) -> PathBuf {
    cli_support::tmp("replay-joints", name)
}

#[test]
fn a_config_matching_none_of_the_input_joints_is_an_error() {
    // bags/two-tr.mcap records q1, q2, q3; the fanuc model has the single joint j3.
    let out = tmp("none.mcap");
    let run = hodyn(&[
        "replay",
        "bags/two-tr.mcap",
        "--config",
        "launch-configs/fanuc.params.yaml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{stderr}");
    let lines: Vec<&str> = stderr.lines().collect();
    assert_eq!(lines.len(), 1, "one line expected: {stderr}");
    for expected in ["q1, q2, q3", "(j3)", "--config", "--input-topic"] {
        assert!(lines[0].contains(expected), "no `{expected}` in: {stderr}");
    }
    let _ = std::fs::remove_file(&out);
}

#[test]
fn a_config_matching_some_input_joints_keeps_the_per_sample_rules() {
    // Samples naming j3 (the model's joint) and one joint the model lacks: rejected one by one
    // as unknown_joint, as before; the run itself succeeds.
    let input = tmp("some.in.mcap");
    let out = tmp("some.out.mcap");
    let reader = BagReader::open(std::path::Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/bags/fanuc-rotation.mcap"
    )))
    .unwrap();
    let mut writer = BagWriter::create(&input).unwrap();
    writer
        .add_topic::<JointAccelerations>("/joint_accelerations", &QosProfile::SENSOR_DATA)
        .unwrap();
    let mut count = 0;
    for message in reader.messages() {
        let message = message.unwrap();
        let mut sample: JointAccelerations = message.decode().unwrap();
        sample.name.push("not_in_the_model".into());
        sample.acceleration.push(0.0);
        writer
            .write("/joint_accelerations", &sample, message.log_time_ns)
            .unwrap();
        count += 1;
    }
    writer.finish().unwrap();
    let run = hodyn(&[
        "replay",
        input.to_str().unwrap(),
        "--config",
        "launch-configs/fanuc.params.yaml",
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    let expected =
        format!("{count} samples in, 0 accepted, {count} rejected (unknown_joint {count})");
    assert!(stderr.contains(&expected), "no `{expected}` in: {stderr}");
    let _ = std::fs::remove_file(&input);
    let _ = std::fs::remove_file(&out);
}
