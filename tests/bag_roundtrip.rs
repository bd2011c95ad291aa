//! MCAP round trip of every message type, rosbag2 schema/channel conventions, determinism.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bag_support;

use std::io::Cursor;

use hodyn::bag::{BagReader, BagWriter, QosProfile, ReadMode};
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};

const RELIABLE_YAML: &str = "- history: keep_last
  depth: 10
  reliability: reliable
  durability: volatile
  deadline:
    sec: 9223372036
    nsec: 854775807
  lifespan:
    sec: 9223372036
    nsec: 854775807
  liveliness: automatic
  liveliness_lease_duration:
    sec: 9223372036
    nsec: 854775807
  avoid_ros_namespace_conventions: false";

#[test]
fn qos_yaml_is_rosbag2s() {
    assert_eq!(QosProfile::RELIABLE.to_rosbag2_yaml(), RELIABLE_YAML);
    let best_effort = QosProfile::SENSOR_DATA.to_rosbag2_yaml();
    assert_eq!(
        best_effort,
        RELIABLE_YAML
            .replace("depth: 10", "depth: 5")
            .replace("reliability: reliable", "reliability: best_effort")
    );
}

/// Writes one sample of every type on its own topic (`/t/<index>`), stamps 1000·(index+1) ns.
fn write_every_type() -> (Vec<u8>, Vec<(String, &'static str, u64)>) {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    let mut written = Vec::new();
    macro_rules! write_one {
        ($t:ty, $value:expr) => {{
            let value: $t = $value;
            let topic = format!("/t/{}", written.len());
            let stamp = 1000 * (written.len() as u64 + 1);
            let qos = if written.len() % 2 == 0 {
                QosProfile::RELIABLE
            } else {
                QosProfile::SENSOR_DATA
            };
            writer.add_topic::<$t>(&topic, &qos).unwrap();
            writer.write(&topic, &value, stamp).unwrap();
            written.push((topic, <$t>::TYPE_NAME, stamp));
        }};
    }
    let count = for_every_sample!(write_one);
    assert_eq!(count, written.len());
    (writer.finish().unwrap().into_inner(), written)
}

#[test]
fn every_type_round_trips_through_mcap() {
    let (bytes, written) = write_every_type();
    let reader = BagReader::from_bytes(bytes.clone(), "memory").unwrap();
    assert_eq!(reader.mode(), ReadMode::Indexed);
    assert!(reader.truncation().is_none());
    assert_eq!(reader.profile(), "ros2");
    assert_eq!(reader.message_count(), Some(written.len() as u64));
    let mut messages = reader.messages();
    macro_rules! read_back {
        ($t:ty, $value:expr) => {{
            let value: $t = $value;
            let message = messages
                .next()
                .expect("one message per type")
                .expect("readable");
            assert_eq!(message.schema_name(), <$t>::TYPE_NAME);
            assert_eq!(
                message.decode::<$t>().unwrap(),
                value,
                "{}",
                <$t>::TYPE_NAME
            );
            let schema = message.channel.schema.as_ref().unwrap();
            assert_eq!(schema.encoding, "ros2msg");
            assert_eq!(schema.data, <$t>::SCHEMA_TEXT.as_bytes());
            assert_eq!(message.channel.message_encoding, "cdr");
            assert_eq!(message.channel.metadata["topic_type_hash"], <$t>::TYPE_HASH);
            let qos = &message.channel.metadata["offered_qos_profiles"];
            assert!(
                qos.contains("reliability: reliable") || qos.contains("reliability: best_effort"),
                "{qos}"
            );
            assert_eq!(message.channel.metadata.len(), 2);
            assert_eq!(message.log_time_ns, message.publish_time_ns);
            assert_eq!(message.sequence, 1, "first message of its channel");
        }};
    }

    let checked = for_every_sample!(read_back);
    assert_eq!(checked, written.len());
    assert!(messages.next().is_none());

    // Independently, with the mcap crate's own reader: topics, schemas, times, and a summary
    // with statistics, chunk indexes and message indexes.
    let mut seen = Vec::new();
    for message in mcap::MessageStream::new(&bytes).unwrap() {
        let message = message.unwrap();
        let schema = message.channel.schema.as_ref().unwrap();
        seen.push((
            message.channel.topic.clone(),
            schema.name.clone(),
            message.log_time,
        ));
        assert_eq!(message.publish_time, message.log_time);
        assert_eq!(&message.data[..4], &[0, 1, 0, 0]);
    }
    let expected: Vec<_> = written
        .iter()
        .map(|(t, n, s)| (t.clone(), n.to_string(), *s))
        .collect();
    assert_eq!(seen, expected);
    let summary = mcap::Summary::read(&bytes).unwrap().expect("summary");
    let stats = summary.stats.as_ref().unwrap();
    assert_eq!(stats.message_count, written.len() as u64);
    assert_eq!(stats.channel_count as usize, written.len());
    assert!(!summary.chunk_indexes.is_empty());
    for chunk in &summary.chunk_indexes {
        assert!(
            !chunk.message_index_offsets.is_empty(),
            "message indexes present"
        );
        assert_eq!(chunk.compression, "zstd");
        assert!(chunk.uncompressed_size <= 1024 * 1024);
    }
}

fn stream_of(n: u64, flush_every: u64) -> Vec<u8> {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    writer
        .add_topic::<JointAccelerations>("joint_accelerations", &QosProfile::SENSOR_DATA)
        .unwrap();
    for i in 0..n {
        let stamp = 1_000_000 + i * 33_333_333;
        writer
            .write(
                "joint_accelerations",
                &bag_support::joint_accelerations(stamp as i64),
                stamp,
            )
            .unwrap();
        writer
            .write(
                "joint_higher_derivatives",
                &bag_support::joint_higher_derivatives(stamp as i64),
                stamp,
            )
            .unwrap();
        if flush_every > 0 && i % flush_every == flush_every - 1 {
            writer.flush().unwrap();
        }
    }
    writer.finish().unwrap().into_inner()
}

#[test]
fn the_same_messages_give_byte_identical_files() {
    let a = stream_of(3000, 250);
    let b = stream_of(3000, 250);
    assert!(a.len() > 10_000);
    assert_eq!(a, b);
    // And a different flush schedule changes chunking but not the content.
    let c = stream_of(3000, 0);
    // Without flushes the chunk size bounds the chunks: several, each ≤ 1 MiB uncompressed.
    let summary = mcap::Summary::read(&c).unwrap().unwrap();
    assert!(
        summary.chunk_indexes.len() >= 2,
        "{} chunks",
        summary.chunk_indexes.len()
    );
    for chunk in &summary.chunk_indexes {
        assert!(
            chunk.uncompressed_size <= 1024 * 1024,
            "{}",
            chunk.uncompressed_size
        );
    }
    let read = |bytes: Vec<u8>| -> Vec<(String, u64, Vec<u8>)> {
        let reader = BagReader::from_bytes(bytes, "memory").unwrap();
        reader
            .messages()
            .map(|m| m.unwrap())
            .map(|m| (m.topic().to_string(), m.log_time_ns, m.data))
            .collect()
    };
    assert_eq!(read(a), read(c));
}

#[test]
fn a_topic_copied_from_another_file_keeps_schema_and_metadata() {
    let source = BagReader::from_bytes(stream_of(5, 0), "source").unwrap();
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    for message in source.messages() {
        let message = message.unwrap();
        writer.add_topic_like(&message.channel).unwrap();
        writer
            .write_cdr(message.topic(), &message.data, message.log_time_ns)
            .unwrap();
    }
    let copy = BagReader::from_bytes(writer.finish().unwrap().into_inner(), "copy").unwrap();
    let strip = |c: &hodyn::bag::ChannelInfo| {
        (
            c.topic.clone(),
            c.message_encoding.clone(),
            c.metadata.clone(),
            c.schema
                .as_ref()
                .map(|s| (s.name.clone(), s.encoding.clone(), s.data.clone())),
        )
    };
    let a: Vec<_> = source.channels().values().map(|c| strip(c)).collect();
    let b: Vec<_> = copy.channels().values().map(|c| strip(c)).collect();
    assert_eq!(a, b);
    let payloads = |r: &BagReader| r.messages().map(|m| m.unwrap().data).collect::<Vec<_>>();
    assert_eq!(payloads(&source), payloads(&copy));
}

#[test]
fn typed_iteration_selects_and_decodes_one_type() {
    let bytes = stream_of(10, 3);
    let reader = BagReader::from_bytes(bytes, "memory").unwrap();
    let inputs: Vec<JointAccelerations> = reader
        .messages_of::<JointAccelerations>()
        .map(|m| m.unwrap().1)
        .collect();
    assert_eq!(inputs.len(), 10);
    for (i, input) in inputs.iter().enumerate() {
        let stamp = 1_000_000 + i as u64 * 33_333_333;
        assert_eq!(input, &bag_support::joint_accelerations(stamp as i64));
    }
}

#[test]
fn messages_come_in_log_time_order_with_per_channel_sequences() {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    // Out of order on purpose: outputs lag inputs.
    for (topic, stamp) in [("a", 30u64), ("b", 10), ("a", 20), ("b", 40), ("a", 10)] {
        writer
            .write(
                topic,
                &bag_support::joint_accelerations(stamp as i64),
                stamp,
            )
            .unwrap();
        writer.flush().unwrap(); // one chunk per message: order must come from the index
    }
    let reader = BagReader::from_bytes(writer.finish().unwrap().into_inner(), "memory").unwrap();
    let got: Vec<(String, u64, u32)> = reader
        .messages()
        .map(|m| m.unwrap())
        .map(|m| (m.topic().to_string(), m.log_time_ns, m.sequence))
        .collect();
    let expected = [
        ("b", 10, 1),
        ("a", 10, 3),
        ("a", 20, 2),
        ("a", 30, 1),
        ("b", 40, 2),
    ];
    let expected: Vec<(String, u64, u32)> = expected
        .iter()
        .map(|(t, s, q)| (t.to_string(), *s, *q))
        .collect();
    assert_eq!(got, expected);
}

#[test]
fn topic_type_conflicts_and_wrong_decodes_are_errors() {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    writer
        .write("x", &bag_support::joint_accelerations(1), 1)
        .unwrap();
    let err = writer
        .write("x", &bag_support::joint_higher_derivatives(1), 2)
        .unwrap_err();
    assert!(err.to_string().contains("JointAccelerations"), "{err}");
    assert!(writer.write_cdr("never_added", &[0, 1, 0, 0], 3).is_err());
    let bytes = writer.finish().unwrap().into_inner();
    let reader = BagReader::from_bytes(bytes, "memory").unwrap();
    let message = reader.messages().next().unwrap().unwrap();
    let err = message.decode::<JointHigherDerivatives>().unwrap_err();
    let text = err.to_string();
    assert!(
        text.contains("topic x")
            && text.contains("JointHigherDerivatives")
            && text.contains("JointAccelerations"),
        "{text}"
    );

    // Malformed payload behind a correct schema: the error names topic and type.
    let mut damaged = message.clone();
    damaged.data.truncate(damaged.data.len() - 3);
    let text = damaged
        .decode::<JointAccelerations>()
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("topic x") && text.contains("hodyn_msgs/msg/JointAccelerations"),
        "{text}"
    );
    // PL_CDR_BE: an encapsulation no plain message uses (CDR_BE `00 00` is decoded).
    damaged.data = vec![0, 2, 0, 0, 1, 2, 3];
    let text = damaged
        .decode::<JointAccelerations>()
        .unwrap_err()
        .to_string();
    assert!(
        text.contains("encapsulation") && text.contains("topic x"),
        "{text}"
    );
}

#[test]
fn not_mcap_inputs_are_rejected_cleanly() {
    for bytes in [
        vec![],
        b"\x89MCA".to_vec(),
        b"hello world, not an mcap file".to_vec(),
    ] {
        let err = BagReader::from_bytes(bytes, "junk.mcap")
            .err()
            .expect("rejected");
        assert!(
            err.to_string().contains("junk.mcap") && err.to_string().contains("not an MCAP"),
            "{err}"
        );
    }
}

/// Informative only (run with `--ignored --nocapture`): write + read throughput.
#[test]
#[ignore]
fn throughput_of_a_million_small_messages() {
    let n = 1_000_000u64;
    let msg = bag_support::joint_accelerations(0);
    let start = std::time::Instant::now();
    let mut writer = BagWriter::new(Cursor::new(Vec::with_capacity(64 << 20))).unwrap();
    for i in 0..n {
        writer.write("joint_accelerations", &msg, i * 1000).unwrap();
    }
    let bytes = writer.finish().unwrap().into_inner();
    let write_s = start.elapsed().as_secs_f64();
    let start = std::time::Instant::now();
    let reader = BagReader::from_bytes(bytes.clone(), "memory").unwrap();
    let mut count = 0u64;
    for message in reader.messages() {
        let decoded: JointAccelerations = message.unwrap().decode().unwrap();
        count += decoded.name.len() as u64 / 3;
    }
    let read_s = start.elapsed().as_secs_f64();
    assert_eq!(count, n);
    println!(
        "{n} messages, {} bytes: write {:.2} s ({:.0} msg/s), read+decode {:.2} s ({:.0} msg/s)",
        bytes.len(),
        write_s,
        n as f64 / write_s,
        read_s,
        n as f64 / read_s
    );
}
