//! `hodyn replay` on recordings hodyn did not write: other topics and types, several input
//! topics, undecodable payloads (counted as `malformed_cdr`, never fatal), a truncated file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod cli_support;

use cli_support::hodyn;
use std::path::{Path, PathBuf};

use hodyn::bag::{BagReader, BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::{Header, String as RosString};
use hodyn::msgs::{RosMessage, encode_cdr};
use hodyn::synth::Scenario;

fn tmp(name: &str) -> PathBuf {
    cli_support::tmp("replay-inputs", name)
}

fn samples() -> Vec<JointAccelerations> {
    let synthesis = Scenario::TwoTr.generate();
    synthesis
        .samples
        .iter()
        .map(|s| JointAccelerations {
            header: Header {
                stamp: Time::from_nanos(s.stamp_ns),
                frame_id: "world".into(),
            },
            name: synthesis.joint_names.clone(),
            acceleration: s.acceleration.clone(),
        })
        .collect()
}

/// The clean samples on `topic`, plus (when `dirty`) chatter, another input topic and two
/// undecodable payloads on `topic`.
fn write_bag(path: &Path, topic: &str, dirty: bool) {
    let mut writer = BagWriter::create(path).unwrap();
    writer
        .add_topic::<JointAccelerations>(topic, &QosProfile::SENSOR_DATA)
        .unwrap();
    for (i, m) in samples().iter().enumerate() {
        let t = m.header.stamp.as_nanos() as u64;
        if dirty && i == 10 {
            let chatter = RosString {
                data: "hello".into(),
            };
            writer.write("/chatter", &chatter, t - 1).unwrap();
            let good = encode_cdr(m).unwrap();
            writer
                .write_cdr(topic, &good[..good.len() / 2], t - 1)
                .unwrap();
            let mut wrong = good.clone();
            wrong[1] = 0x07;
            writer.write_cdr(topic, &wrong, t - 1).unwrap();
            // Another JointAccelerations topic: ignored with --input-topic.
            let mut other = m.clone();
            other.name[0] = "elsewhere".into();
            writer
                .write("/other/joint_accelerations", &other, t - 1)
                .unwrap();
        }
        writer.write(topic, m, t).unwrap();
    }
    writer.finish().unwrap();
}

#[test]
fn foreign_recordings_with_malformed_payloads_replay_like_the_clean_one() {
    let topic = "/robot/joint_accelerations";
    let (clean, dirty) = (tmp("clean.mcap"), tmp("dirty.mcap"));
    write_bag(&clean, topic, false);
    write_bag(&dirty, topic, true);
    let (clean_out, dirty_out) = (tmp("clean.out.mcap"), tmp("dirty.out.mcap"));
    let config = "launch-configs/two_tr.params.yaml";
    let done = hodyn(&[
        "replay",
        clean.to_str().unwrap(),
        "--config",
        config,
        "--out",
        clean_out.to_str().unwrap(),
    ]);
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    let done = hodyn(&[
        "replay",
        dirty.to_str().unwrap(),
        "--config",
        config,
        "--input-topic",
        topic,
        "--out",
        dirty_out.to_str().unwrap(),
        "--expect",
        clean_out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert_eq!(done.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains("103 samples in, 101 accepted, 2 rejected (malformed_cdr 2)"),
        "{stderr}"
    );
    // OUT holds the inputs exactly as they were (malformed ones too) on their own topic.
    let read = |p: &Path, t: &str| -> Vec<Vec<u8>> {
        BagReader::open(p)
            .unwrap()
            .messages()
            .map(|m| m.unwrap())
            .filter(|m| m.topic() == t)
            .map(|m| m.data)
            .collect()
    };
    assert_eq!(read(&dirty_out, topic), read(&dirty, topic));
    assert!(read(&dirty_out, "/chatter").is_empty());
    // Without --input-topic the other JointAccelerations topic is an input too: its unknown
    // joint is rejected and counted.
    let done = hodyn(&[
        "replay",
        dirty.to_str().unwrap(),
        "--config",
        config,
        "--out",
        dirty_out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(stderr.contains("unknown_joint 1"), "{stderr}");
    let first_schema = BagReader::open(&dirty_out)
        .unwrap()
        .channels()
        .values()
        .find(|c| c.topic == topic)
        .unwrap()
        .schema
        .clone()
        .unwrap();
    assert_eq!(first_schema.name, JointAccelerations::TYPE_NAME);
}

#[test]
fn a_truncated_recording_replays_up_to_the_cut() {
    let full = tmp("full.mcap");
    write_bag(&full, "/joint_accelerations", false);
    let bytes = std::fs::read(&full).unwrap();
    let cut = tmp("cut.mcap");
    std::fs::write(&cut, &bytes[..bytes.len() * 2 / 3]).unwrap();
    let out = tmp("cut.out.mcap");
    let done = hodyn(&[
        "replay",
        cut.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&done.stderr);
    assert!(done.status.success(), "{stderr}");
    assert!(stderr.contains("truncated"), "{stderr}");
    let reader = BagReader::open(&out).unwrap();
    assert!(reader.truncation().is_none());
    let _ = JointAccelerations::TYPE_NAME;
}
