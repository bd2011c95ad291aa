//! Truncated recordings: the reader returns every message of every complete chunk (counted
//! against an independent reading of the intact file and against what the writer had
//! flushed), reports the cut, never panics; `recover` turns each into a complete file.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bag_support;

use bag_support::SharedBuffer;
use hodyn::bag::{BagReader, BagWriter, QosProfile, ReadMode, recover_bytes};
use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, JointHigherDerivatives};

const SAMPLES: u64 = 6000;
const FLUSH_EVERY: u64 = 700;
const TOPIC_IN: &str = "joint_accelerations";
const TOPIC_OUT: &str = "joint_higher_derivatives";

fn stamp(i: u64) -> u64 {
    1_700_000_000_000_000_000 + i * 1_000_000
}

struct Recording {
    bytes: Vec<u8>,
    /// (file length right after flush(), messages written before it).
    flushes: Vec<(usize, u64)>,
    /// (chunk record end offset, messages in it), from the mcap crate's reading of the intact file.
    chunks: Vec<(u64, u64)>,
    /// Chunk record start offsets, in file order.
    chunk_starts: Vec<u64>,
    data_end: u64,
    summary_start: u64,
    footer_start: u64,
    /// A snapshot taken mid-chunk, after writing past the last flush without flushing: what a
    /// SIGKILL leaves behind; with the number of messages flushed at that point.
    killed: (Vec<u8>, u64),
}

fn record() -> Recording {
    let buffer = SharedBuffer::default();
    let mut writer = BagWriter::new(buffer.clone()).unwrap();
    writer
        .add_topic::<JointAccelerations>(TOPIC_IN, &QosProfile::SENSOR_DATA)
        .unwrap();
    writer
        .add_topic::<JointHigherDerivatives>(TOPIC_OUT, &QosProfile::RELIABLE)
        .unwrap();
    let mut flushes = Vec::new();
    let mut killed = None;
    for i in 0..SAMPLES {
        writer
            .write(
                TOPIC_IN,
                &bag_support::joint_accelerations(stamp(i) as i64),
                stamp(i),
            )
            .unwrap();
        writer
            .write(
                TOPIC_OUT,
                &bag_support::joint_higher_derivatives(stamp(i) as i64),
                stamp(i),
            )
            .unwrap();
        if i % FLUSH_EVERY == FLUSH_EVERY - 1 {
            writer.flush().unwrap();
            flushes.push((buffer.snapshot().len(), writer.messages_written()));
        }
        if i == 4 * FLUSH_EVERY + FLUSH_EVERY / 2 {
            killed = Some((buffer.snapshot(), flushes.last().unwrap().1));
        }
    }
    writer.finish().unwrap();
    let bytes = buffer.snapshot();

    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    let mut chunks = Vec::new();
    for index in &summary.chunk_indexes {
        let count = summary.stream_chunk(&bytes, index).unwrap().count() as u64;
        chunks.push((index.chunk_start_offset + index.chunk_length, count));
    }
    chunks.sort();
    let mut chunk_starts: Vec<u64> = summary
        .chunk_indexes
        .iter()
        .map(|c| c.chunk_start_offset)
        .collect();
    chunk_starts.sort();
    let footer = mcap::read::footer(&bytes).unwrap();
    // Footer record: opcode + length (9) + 20 bytes, then 8 magic bytes.
    let footer_start = bytes.len() as u64 - 8 - 29;
    let mut data_end = 0;
    for record in mcap::read::LinearReader::new(&bytes).unwrap() {
        if let mcap::records::Record::DataEnd(_) = record.unwrap() {
            break;
        }
    }
    // DataEnd (9 + 4 bytes) ends where the summary starts.
    if footer.summary_start > 0 {
        data_end = footer.summary_start - 13;
    }
    Recording {
        bytes,
        flushes,
        chunks,
        chunk_starts,
        data_end,
        summary_start: footer.summary_start,
        footer_start,
        killed: killed.unwrap(),
    }
}

impl Recording {
    fn complete_messages_before(&self, cut: u64) -> u64 {
        self.chunks
            .iter()
            .filter(|(end, _)| *end <= cut)
            .map(|(_, n)| n)
            .sum()
    }
    fn flushed_before(&self, cut: u64) -> u64 {
        self.flushes
            .iter()
            .filter(|(len, _)| *len as u64 <= cut)
            .map(|(_, n)| *n)
            .max()
            .unwrap_or(0)
    }
}

/// Checks one truncated file; returns the number of messages read.
fn check_cut(rec: &Recording, truncated: &[u8], expected: u64, label: &str) -> u64 {
    let reader =
        BagReader::from_bytes(truncated.to_vec(), label).unwrap_or_else(|e| panic!("{label}: {e}"));
    assert_eq!(reader.mode(), ReadMode::Linear, "{label}");
    let truncation = reader
        .truncation()
        .unwrap_or_else(|| panic!("{label}: no truncation reported"));
    assert_eq!(truncation.file_len, truncated.len() as u64, "{label}");
    assert!(truncation.complete_up_to <= truncation.file_len, "{label}");
    assert!(!truncation.to_string().is_empty());
    let messages: Vec<_> = reader.messages().map(|m| m.unwrap()).collect();
    assert_eq!(messages.len() as u64, expected, "{label}: {truncation}");
    // They are the first `expected` messages written, in order, intact.
    for (k, message) in messages.iter().enumerate() {
        let i = k as u64 / 2;
        assert_eq!(message.log_time_ns, stamp(i), "{label}: message {k}");
        if k % 2 == 0 {
            assert_eq!(
                message.decode::<JointAccelerations>().unwrap(),
                bag_support::joint_accelerations(stamp(i) as i64)
            );
        } else {
            assert_eq!(
                message.decode::<JointHigherDerivatives>().unwrap(),
                bag_support::joint_higher_derivatives(stamp(i) as i64)
            );
        }
    }

    // recover → a complete file the mcap crate reads entirely, with a summary.
    let (report, recovered) = recover_bytes(truncated.to_vec(), label).unwrap();
    assert_eq!(report.messages, expected, "{label}");
    assert_eq!(report.truncation.as_ref(), Some(truncation));
    let summary = mcap::Summary::read(&recovered)
        .unwrap()
        .expect("recovered file has a summary");
    assert_eq!(
        summary.stats.as_ref().unwrap().message_count,
        expected,
        "{label}"
    );
    let streamed = count_ok(mcap::MessageStream::new(&recovered).unwrap());
    assert_eq!(streamed, expected, "{label}");
    let again = BagReader::from_bytes(recovered, "recovered").unwrap();
    assert_eq!(again.mode(), ReadMode::Indexed);
    assert!(again.truncation().is_none());
    assert_eq!(
        again.profile(),
        reader.profile(),
        "{label}: profile kept (empty if the header was cut)"
    );
    let channels: Vec<_> = again
        .channels()
        .values()
        .map(|c| (c.topic.clone(), c.metadata.clone()))
        .collect();
    let original: Vec<_> = BagReader::from_bytes(rec.bytes.clone(), "intact")
        .unwrap()
        .channels()
        .values()
        .map(|c| (c.topic.clone(), c.metadata.clone()))
        .collect();
    if expected > 0 {
        assert_eq!(
            channels, original,
            "{label}: channels and their metadata survive"
        );
    } else {
        assert!(
            channels.is_empty(),
            "{label}: the channel records were in the lost chunk"
        );
    }
    let recovered_messages: Vec<_> = again.messages().map(|m| m.unwrap()).collect();
    assert_eq!(recovered_messages, messages, "{label}");
    expected
}

#[test]
fn named_cut_points_keep_every_complete_chunk() {
    let rec = record();
    assert!(
        rec.chunks.len() >= 6,
        "multi-chunk file: {} chunks",
        rec.chunks.len()
    );
    let len = rec.bytes.len() as u64;
    let (first_end, _) = rec.chunks[0];
    let (third_end, _) = rec.chunks[2];
    let cuts: Vec<(&str, u64)> = vec![
        (
            "inside the first chunk",
            (rec.chunk_starts[0] + first_end) / 2,
        ),
        ("right after the first chunk record", first_end),
        ("between chunks (after a flush)", rec.flushes[1].0 as u64),
        (
            "inside the third chunk",
            (rec.chunk_starts[2] + third_end) / 2,
        ),
        (
            "between a chunk and its message indexes",
            rec.chunks[3].0 + 1,
        ),
        ("before the summary (after DataEnd)", rec.summary_start),
        ("inside DataEnd", rec.data_end + 5),
        (
            "inside the summary",
            (rec.summary_start + rec.footer_start) / 2,
        ),
        ("inside the footer", rec.footer_start + 10),
        ("inside the end magic", len - 3),
        ("inside the header record", 12),
    ];
    for (label, cut) in cuts {
        let expected = rec.complete_messages_before(cut);
        assert!(
            expected >= rec.flushed_before(cut),
            "{label}: a flush must make its messages durable"
        );
        check_cut(&rec, &rec.bytes[..cut as usize], expected, label);
    }
}

#[test]
fn a_killed_writer_loses_only_what_came_after_the_last_flush() {
    let rec = record();
    let (snapshot, flushed) = &rec.killed;
    // The snapshot ends inside an open chunk whose header still has placeholder lengths.
    let expected = rec.complete_messages_before(snapshot.len() as u64);
    // Here chunks close only on flush (700 samples stay below the chunk size), so exactly the
    // flushed messages survive.
    assert_eq!(expected, *flushed);
    check_cut(&rec, snapshot, expected, "killed mid-chunk");
    let reader = BagReader::from_bytes(snapshot.clone(), "killed").unwrap();
    assert!(
        reader
            .truncation()
            .unwrap()
            .cut
            .contains("unfinished Chunk"),
        "{}",
        reader.truncation().unwrap()
    );
}

#[test]
fn every_cut_point_along_the_file_is_handled() {
    let rec = record();
    let len = rec.bytes.len();
    let mut previous = 0;
    // A stride that is not a multiple of any record size hits all kinds of positions.
    for cut in (8..len).step_by(len / 150 + 7).chain([len - 1]) {
        let reader = BagReader::from_bytes(rec.bytes[..cut].to_vec(), "cut").unwrap();
        let count = count_ok(reader.messages());
        assert_eq!(
            count,
            rec.complete_messages_before(cut as u64),
            "cut at {cut}"
        );
        assert!(count >= previous, "more bytes never give fewer messages");
        assert!(reader.truncation().is_some(), "cut at {cut}");
        previous = count;
    }
    for cut in 0..8 {
        assert!(BagReader::from_bytes(rec.bytes[..cut].to_vec(), "cut").is_err());
    }
    // The intact file: indexed, nothing lost.
    let reader = BagReader::from_bytes(rec.bytes.clone(), "intact").unwrap();
    assert_eq!(reader.mode(), ReadMode::Indexed);
    assert_eq!(reader.messages().count() as u64, 2 * SAMPLES);
}

#[test]
fn damaged_chunks_are_skipped_and_reported() {
    let rec = record();
    let mut bytes = rec.bytes[..rec.summary_start as usize].to_vec(); // no summary: linear scan
    // Flip bytes in the middle of the compressed data of the second chunk.
    let middle = ((rec.chunk_starts[1] + rec.chunks[1].0) / 2) as usize;
    for b in &mut bytes[middle..middle + 16] {
        *b ^= 0xA5;
    }
    let reader = BagReader::from_bytes(bytes.clone(), "damaged").unwrap();
    let truncation = reader.truncation().unwrap();
    assert_eq!(truncation.damaged_chunks.len(), 1, "{truncation}");
    let count = reader.messages().count() as u64;
    assert_eq!(count, 2 * SAMPLES - rec.chunks[1].1);
}

/// Counts the items of an iterator of results, failing on the first error.
fn count_ok<T, E: std::fmt::Display>(items: impl Iterator<Item = Result<T, E>>) -> u64 {
    let mut count = 0;
    for item in items {
        if let Err(err) = item {
            panic!("item {count}: {err}");
        }
        count += 1;
    }
    count
}
