//! The streaming reader: a file opened from disk (read chunk by chunk) gives exactly what the
//! same bytes give in memory, complete or cut; a truncated file whose chunks are out of time
//! order still comes out in log-time order, file order among equal times.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;

use hodyn::bag::{BagMessage, BagReader, BagWriter, QosProfile, ReadMode};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;

const TOPIC: &str = "/joint_accelerations";

fn sample(stamp_ns: i64, value: f64) -> JointAccelerations {
    JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: String::new(),
        },
        name: vec!["j".to_owned()],
        acceleration: vec![value],
    }
}

/// Messages with the given log times, a chunk closed (flush) after each group.
fn recording(groups: &[&[u64]]) -> Vec<u8> {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    writer
        .add_topic::<JointAccelerations>(TOPIC, &QosProfile::SENSOR_DATA)
        .unwrap();
    let mut value = 0.0;
    for group in groups {
        for &t in *group {
            writer.write(TOPIC, &sample(t as i64, value), t).unwrap();
            value += 1.0;
        }
        writer.flush().unwrap();
    }
    writer.finish().unwrap().into_inner()
}

fn summary_start(bytes: &[u8]) -> usize {
    // Footer: opcode, length, summary_start u64, summary_offset_start u64, crc u32; then magic.
    let footer = bytes.len() - 8 - 29;
    u64::from_le_bytes(bytes[footer + 9..footer + 17].try_into().unwrap()) as usize
}

fn all(reader: &BagReader) -> Vec<BagMessage> {
    reader.messages().map(|m| m.unwrap()).collect()
}

fn on_disk(bytes: &[u8], name: &str) -> BagReader {
    let path =
        std::env::temp_dir().join(format!("hodyn-bag-streaming-{}-{name}", std::process::id()));
    std::fs::write(&path, bytes).unwrap();
    let reader = BagReader::open(&path).unwrap();
    // The reader keeps the file open; removing the name does not affect it (Unix).
    std::fs::remove_file(&path).unwrap();
    reader
}

#[test]
fn file_and_memory_readers_agree_complete_and_cut() {
    let groups: Vec<Vec<u64>> = (0..20)
        .map(|g| (0..50).map(|i| 1_000 + g * 50 + i).collect())
        .collect();
    let groups: Vec<&[u64]> = groups.iter().map(|g| g.as_slice()).collect();
    let bytes = recording(&groups);
    let cuts = [
        bytes.len(),
        summary_start(&bytes),
        bytes.len() / 2,
        bytes.len() / 3 + 7,
        bytes.len() - 3,
    ];
    for cut in cuts {
        let memory = BagReader::from_bytes(bytes[..cut].to_vec(), "memory").unwrap();
        let file = on_disk(&bytes[..cut], &format!("cut{cut}"));
        assert_eq!(memory.mode(), file.mode(), "cut {cut}");
        assert_eq!(
            memory.mode(),
            if cut == bytes.len() {
                ReadMode::Indexed
            } else {
                ReadMode::Linear
            },
            "cut {cut}"
        );
        assert_eq!(memory.truncation(), file.truncation(), "cut {cut}");
        assert_eq!(memory.message_count(), file.message_count(), "cut {cut}");
        assert_eq!(memory.file_len(), file.file_len());
        assert_eq!(memory.profile(), file.profile());
        assert_eq!(memory.channels(), file.channels());
        let (m, f) = (all(&memory), all(&file));
        assert_eq!(m, f, "cut {cut}");
        assert_eq!(Some(m.len() as u64), memory.message_count(), "cut {cut}");
        if cut >= summary_start(&bytes) {
            // The data section is whole: nothing lost.
            assert_eq!(m.len(), 1000, "cut {cut}");
        } else {
            assert!(m.len() < 1000, "cut {cut}: {}", m.len());
        }
    }
}

#[test]
fn truncated_file_with_chunks_out_of_order_reads_in_log_time_order() {
    // Chunks: [30 31 32], [10 20 30], [5 40], [31]; cut before the summary (linear mode).
    let bytes = recording(&[&[30, 31, 32], &[10, 20, 30], &[5, 40], &[31]]);
    let cut = summary_start(&bytes);
    let reader = on_disk(&bytes[..cut], "unordered");
    assert_eq!(reader.mode(), ReadMode::Linear);
    assert!(reader.truncation().unwrap().data_section_complete);
    let got: Vec<(u64, f64)> = reader
        .messages_of::<JointAccelerations>()
        .map(|m| {
            let (message, decoded) = m.unwrap();
            (message.log_time_ns, decoded.acceleration[0])
        })
        .collect();
    // Values number the messages in file order: equal times keep it (30: 0 before 5; 31: 1
    // before 8).
    assert_eq!(
        got,
        vec![
            (5, 6.0),
            (10, 3.0),
            (20, 4.0),
            (30, 0.0),
            (30, 5.0),
            (31, 1.0),
            (31, 8.0),
            (32, 2.0),
            (40, 7.0),
        ]
    );
}
