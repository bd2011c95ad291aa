//! `bag::ThreadedBagWriter` (the writer `hodyn replay` uses): the same calls give the same
//! bytes as the synchronous `BagWriter`, across many batches; caller-side errors are those of
//! `BagWriter`; a write error on the writer thread comes back once, naming the file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::Cursor;
use std::path::Path;

use hodyn::bag::{BagError, BagReader, BagWriter, QosProfile, ThreadedBagWriter};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::{Header, String as RosString};

fn sample(i: u64) -> JointAccelerations {
    JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(1_000_000 * i as i64),
            frame_id: String::new(),
        },
        name: (1..=7).map(|j| format!("joint_{j}")).collect(),
        acceleration: (0..7)
            .map(|j| (i as f64 * 1e-3 * (1.0 + j as f64)).sin())
            .collect(),
    }
}

/// The same sequence of calls on either writer: an explicit topic, a raw topic, topics added
/// by their first `write`, copied CDR payloads and encoded messages, interleaved.
macro_rules! write_sequence {
    ($writer:expr, $count:expr) => {{
        let writer = &mut $writer;
        writer
            .add_topic::<JointAccelerations>("/in", &QosProfile::SENSOR_DATA)
            .unwrap();
        let metadata = [("offered_qos_profiles".to_string(), String::new())].into();
        writer
            .add_topic_raw("/raw", "std_msgs/msg/String", "string data\n", &metadata)
            .unwrap();
        for i in 0..$count {
            let message = sample(i);
            let cdr = hodyn::msgs::encode_cdr(&message).unwrap();
            writer.write_cdr("/in", &cdr, 10 + i).unwrap();
            writer.write("/out", &message, 10 + i).unwrap();
            if i % 7 == 0 {
                let text = RosString {
                    data: format!("message {i}"),
                };
                writer.write("/text", &text, 10 + i).unwrap();
                let raw = hodyn::msgs::encode_cdr(&text).unwrap();
                writer.write_cdr("/raw", &raw, 10 + i).unwrap();
            }
        }
    }};
}

#[test]
fn gives_the_same_bytes_as_the_synchronous_writer() {
    // 30 000 × ~150 B payloads + records: ~40 batches of 128 KiB and ≥ 5 MCAP chunks.
    let count = 30_000;
    let mut sync = BagWriter::new(Cursor::new(Vec::new())).unwrap();
    write_sequence!(sync, count);
    let expected = sync.finish().unwrap().into_inner();

    let mut threaded = ThreadedBagWriter::new(Cursor::new(Vec::new())).unwrap();
    write_sequence!(threaded, count);
    let queued = threaded.messages_written();
    let bytes = threaded.finish().unwrap().into_inner();

    let per_topic = 2 * count + 2 * count.div_ceil(7);
    assert_eq!(queued, per_topic);
    assert!(
        bytes == expected,
        "threaded output differs ({} vs {} bytes)",
        bytes.len(),
        expected.len()
    );
    let reader = BagReader::from_bytes(bytes, "threaded").unwrap();
    assert_eq!(reader.message_count(), Some(per_topic));
}

#[test]
fn caller_side_errors_are_those_of_the_synchronous_writer() {
    let mut writer = ThreadedBagWriter::new(Cursor::new(Vec::new())).unwrap();
    writer
        .add_topic::<JointAccelerations>("/in", &QosProfile::RELIABLE)
        .unwrap();
    // Same topic, same type: a no-op; another type: a conflict.
    writer
        .add_topic::<JointAccelerations>("/in", &QosProfile::RELIABLE)
        .unwrap();
    let conflict = writer
        .write("/in", &RosString { data: "x".into() }, 1)
        .unwrap_err();
    assert!(
        matches!(conflict, BagError::TopicTypeConflict { .. }),
        "{conflict}"
    );
    let unknown = writer.write_cdr("/nowhere", &[0, 1, 0, 0], 1).unwrap_err();
    assert!(matches!(unknown, BagError::UnknownTopic(_)), "{unknown}");
    // The writer goes on after caller-side errors, as the synchronous one does.
    writer.write("/in", &sample(1), 1).unwrap();
    let reader = BagReader::from_bytes(writer.finish().unwrap().into_inner(), "t").unwrap();
    assert_eq!(reader.message_count(), Some(1));
}

#[test]
fn a_write_error_on_the_writer_thread_is_returned_once_with_the_path() {
    // /dev/full: every write fails with ENOSPC, like a full disk. BufWriter holds 8 KiB and
    // zstd holds some, so the error shows only after enough data: write until it does.
    let path = Path::new("/dev/full");
    let mut writer = ThreadedBagWriter::create(path).unwrap();
    let mut first_error = None;
    for i in 0..200_000 {
        if let Err(err) = writer.write("/out", &sample(i), i) {
            first_error = Some(err);
            break;
        }
    }
    let err = first_error.expect("no error within 200 000 messages written to /dev/full");
    let text = err.to_string();
    assert!(
        matches!(err, BagError::Mcap { .. } | BagError::Io { .. }),
        "{text}"
    );
    assert!(text.contains("/dev/full"), "{text}");
    // Reported once: later calls say the writer stopped, they do not repeat the error.
    let again = writer.write("/out", &sample(0), 0);
    let finish = writer.finish().unwrap_err();
    for later in [again.err(), Some(finish)].into_iter().flatten() {
        assert!(matches!(later, BagError::WriterStopped(_)), "{later}");
        assert!(later.to_string().contains("/dev/full"), "{later}");
    }
}

#[test]
fn the_synchronous_writer_gives_the_same_error_text_on_dev_full() {
    // The threaded error is the synchronous path's error (same variant, same context).
    let mut sync = BagWriter::create(Path::new("/dev/full")).unwrap();
    let mut sync_error = None;
    for i in 0..200_000 {
        if let Err(err) = sync.write("/out", &sample(i), i) {
            sync_error = Some(err.to_string());
            break;
        }
    }
    let mut threaded = ThreadedBagWriter::create(Path::new("/dev/full")).unwrap();
    let mut threaded_error = None;
    for i in 0..200_000 {
        if let Err(err) = threaded.write("/out", &sample(i), i) {
            threaded_error = Some(err.to_string());
            break;
        }
    }
    let sync_error = sync_error.expect("synchronous writer: no error on /dev/full");
    assert_eq!(threaded_error.as_deref(), Some(sync_error.as_str()));
}
