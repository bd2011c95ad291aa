//! Files written by other tools (fixtures made by tests/fixtures/bag/make_foreign_fixtures.py
//! with rosbags' rosbag2 writer and with mcap-ros2-support) read and decode, and recover.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;

use hodyn::bag::{BagReader, ReadMode, recover_bytes};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;

fn fixture(name: &str) -> Vec<u8> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/bag")
        .join(name);
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn expected(i: u64) -> (u64, JointAccelerations) {
    let stamp = 1_700_000_000_000_000_000 + i * 10_000_000;
    let msg = JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(stamp as i64),
            frame_id: "imu".into(),
        },
        name: vec!["a".into(), "b".into()],
        acceleration: vec![i as f64, -0.5 * i as f64],
    };
    (stamp, msg)
}

fn check(bytes: Vec<u8>, name: &str) {
    let reader = BagReader::from_bytes(bytes.clone(), name).unwrap();
    assert_eq!(reader.mode(), ReadMode::Indexed, "{name}");
    assert_eq!(reader.profile(), "ros2", "{name}");
    let decoded: Vec<_> = reader
        .messages_of::<JointAccelerations>()
        .map(|m| m.unwrap())
        .collect();
    assert_eq!(decoded.len(), 20, "{name}");
    for (i, (message, msg)) in decoded.into_iter().enumerate() {
        let (stamp, expected) = expected(i as u64);
        assert_eq!(message.topic(), "/joint_accelerations");
        assert_eq!(message.log_time_ns, stamp, "{name}");
        assert_eq!(msg, expected, "{name}");
    }
    let (report, recovered) = recover_bytes(bytes, name).unwrap();
    assert_eq!(report.messages, 20);
    assert!(report.truncation.is_none());
    let again = BagReader::from_bytes(recovered, "recovered").unwrap();
    assert_eq!(
        again.channels().values().next().unwrap().metadata,
        reader.channels().values().next().unwrap().metadata
    );
    assert_eq!(again.messages().count(), 20);
}

#[test]
fn reads_a_rosbag2_layout_file_written_by_rosbags() {
    check(fixture("rosbags_writer.mcap"), "rosbags_writer.mcap");
}

#[test]
fn reads_a_file_written_by_mcap_ros2_support() {
    check(fixture("mcap_ros2_writer.mcap"), "mcap_ros2_writer.mcap");
}

#[test]
fn reads_a_truncated_foreign_file() {
    let bytes = fixture("mcap_ros2_writer.mcap");
    let summary_start = mcap::read::footer(&bytes).unwrap().summary_start as usize;
    let reader = BagReader::from_bytes(bytes[..summary_start].to_vec(), "cut").unwrap();
    assert_eq!(reader.mode(), ReadMode::Linear);
    assert!(reader.truncation().unwrap().data_section_complete);
    let decoded: Vec<_> = reader
        .messages_of::<JointAccelerations>()
        .map(|m| m.unwrap().1)
        .collect();
    assert_eq!(decoded, (0..20).map(|i| expected(i).1).collect::<Vec<_>>());
}
