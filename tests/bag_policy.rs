//! `bag::ThreadedBagWriter`'s policies and write options: drop-and-count gives the same file
//! as block when nothing is dropped; a stalled disk makes it drop and count, never wait; the
//! flush interval makes messages durable while the caller is idle; lz4 and uncompressed
//! chunks read back the same messages.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::io::{Cursor, Seek, SeekFrom, Write};
use std::sync::atomic::Ordering;
use std::sync::{Arc, Condvar, Mutex};
use std::time::{Duration, Instant};

use hodyn::bag::{
    BagReader, Compression, Policy, QosProfile, ReadMode, ThreadedBagWriter, ThreadedOptions,
    WriteOptions,
};
use hodyn::msgs::std_msgs::msg::String as RosString;

/// A seekable buffer shared with the test, whose writes can be held (a stalled disk).
#[derive(Clone, Default)]
struct Gated(Arc<(Mutex<GateState>, Condvar)>);

#[derive(Default)]
struct GateState {
    bytes: Cursor<Vec<u8>>,
    held: bool,
    /// A write is waiting at the gate.
    waiting: bool,
}

impl Gated {
    fn hold(&self, held: bool) {
        let (state, opened) = &*self.0;
        state.lock().unwrap().held = held;
        opened.notify_all();
    }
    fn snapshot(&self) -> Vec<u8> {
        self.0.0.lock().unwrap().bytes.get_ref().clone()
    }
    fn is_waiting(&self) -> bool {
        self.0.0.lock().unwrap().waiting
    }
}

/// Opens the gate when dropped, so a failing assertion cannot leave the writer thread held.
struct Opens(Gated);

impl Drop for Opens {
    fn drop(&mut self) {
        self.0.hold(false);
    }
}

impl Write for Gated {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let (state, opened) = &*self.0;
        let mut state = state.lock().unwrap();
        state.waiting = state.held;
        let mut state = opened.wait_while(state, |s| s.held).unwrap();
        state.waiting = false;
        state.bytes.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Gated {
    fn seek(&mut self, pos: SeekFrom) -> std::io::Result<u64> {
        self.0.0.lock().unwrap().bytes.seek(pos)
    }
}

fn text(i: u64) -> RosString {
    RosString {
        data: format!("message {i}"),
    }
}

fn write_all<W: Write + Seek + Send + 'static>(writer: &mut ThreadedBagWriter<W>, count: u64) {
    writer
        .add_topic::<RosString>("/text", &QosProfile::RELIABLE)
        .unwrap();
    for i in 0..count {
        writer.write("/text", &text(i), 10 + i).unwrap();
        let cdr = hodyn::msgs::encode_cdr(&text(i)).unwrap();
        writer.write_cdr("/text", &cdr, 10 + i).unwrap();
    }
}

#[test]
fn drop_and_count_without_drops_gives_the_bytes_of_block() {
    let count = 20_000;
    let mut block = ThreadedBagWriter::new(Cursor::new(Vec::new())).unwrap();
    write_all(&mut block, count);
    let expected = block.finish().unwrap().into_inner();

    let options = ThreadedOptions {
        policy: Policy::DropAndCount,
        flush_interval: None,
        write: WriteOptions::default(),
    };
    let mut live = ThreadedBagWriter::with_options(Cursor::new(Vec::new()), &options).unwrap();
    write_all(&mut live, count);
    let stats = Arc::clone(live.stats());
    let bytes = live.finish().unwrap().into_inner();
    assert_eq!(stats.dropped.load(Ordering::Relaxed), 0);
    assert_eq!(stats.written.load(Ordering::Relaxed), 2 * count);
    assert!(
        bytes == expected,
        "{} vs {} bytes",
        bytes.len(),
        expected.len()
    );
}

#[test]
fn a_stalled_disk_drops_and_counts_and_the_caller_never_waits() {
    let out = Gated::default();
    // Uncompressed 1 KiB chunks: the thread writes to the stream (and stalls) at once.
    let options = ThreadedOptions {
        policy: Policy::DropAndCount,
        flush_interval: None,
        write: WriteOptions {
            compression: Compression::None,
            chunk_size_bytes: 1024,
        },
    };
    let mut writer = ThreadedBagWriter::with_options(out.clone(), &options).unwrap();
    let opens = Opens(out.clone());
    out.hold(true);
    // A first batch, which the thread takes and gets stuck writing.
    let first = hodyn::bag::threaded::BATCH_RECORDS as u64;
    write_all(&mut writer, first / 2);
    let deadline = Instant::now() + Duration::from_secs(10);
    while !out.is_waiting() {
        assert!(Instant::now() < deadline, "the thread never wrote");
        std::thread::sleep(Duration::from_millis(5));
    }
    // Then more than the queue holds.
    let more = hodyn::bag::threaded::QUEUE_RECORDS as u64 + 1000;
    let started = Instant::now();
    for i in 0..more {
        writer.write("/text", &text(i), 1_000_000 + i).unwrap();
    }
    let elapsed = started.elapsed();
    let total = first + more;
    let stats = Arc::clone(writer.stats());
    let dropped = stats.dropped.load(Ordering::Relaxed);
    let queued = writer.messages_written();
    assert!(dropped >= 1000, "{dropped} dropped with the disk stalled");
    assert_eq!(queued + dropped, total);
    assert!(
        elapsed < Duration::from_secs(10),
        "the caller waited: {elapsed:?}"
    );
    drop(opens);
    writer.finish().unwrap();
    assert_eq!(stats.written.load(Ordering::Relaxed), queued);
    assert_eq!(stats.dropped.load(Ordering::Relaxed), dropped);
    let reader = BagReader::from_bytes(out.snapshot(), "stalled").unwrap();
    assert_eq!(reader.message_count(), Some(queued));
}

#[test]
fn the_flush_interval_makes_messages_durable_while_the_caller_is_idle() {
    let out = Gated::default();
    let options = ThreadedOptions {
        flush_interval: Some(Duration::from_millis(50)),
        ..ThreadedOptions::live()
    };
    let mut writer = ThreadedBagWriter::with_options(out.clone(), &options).unwrap();
    // Far below a batch: only the interval hands these to the thread.
    write_all(&mut writer, 10);
    let deadline = Instant::now() + Duration::from_secs(5);
    let durable = loop {
        let reader = BagReader::from_bytes(out.snapshot(), "idle").unwrap();
        let count = reader.messages().count();
        if count == 20 || Instant::now() > deadline {
            break (reader.mode(), count);
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert_eq!(durable, (ReadMode::Linear, 20), "what a kill would leave");
    writer.finish().unwrap();
}

#[test]
fn lz4_and_uncompressed_chunks_read_back_the_same_messages() {
    let mut expected = None;
    for compression in [Compression::DEFAULT, Compression::Lz4, Compression::None] {
        let options = ThreadedOptions {
            write: WriteOptions {
                compression,
                chunk_size_bytes: 64 * 1024,
            },
            ..ThreadedOptions::replay()
        };
        let mut writer =
            ThreadedBagWriter::with_options(Cursor::new(Vec::new()), &options).unwrap();
        write_all(&mut writer, 5_000);
        let bytes = writer.finish().unwrap().into_inner();
        let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
        let names: Vec<_> = summary
            .chunk_indexes
            .iter()
            .map(|c| c.compression.clone())
            .collect();
        let name = match compression {
            Compression::Zstd { .. } => "zstd",
            Compression::Lz4 => "lz4",
            Compression::None => "",
        };
        assert!(
            names.len() > 1 && names.iter().all(|n| n == name),
            "{compression}: {names:?}"
        );
        let reader = BagReader::from_bytes(bytes, "compressed").unwrap();
        let messages: Vec<_> = reader.messages().map(|m| m.unwrap()).collect();
        assert_eq!(messages.len(), 10_000, "{compression}");
        match &expected {
            None => expected = Some(messages),
            Some(expected) => assert!(messages == *expected, "{compression}"),
        }
    }
}

#[test]
fn compression_names_parse() {
    assert_eq!("zstd".parse::<Compression>().unwrap(), Compression::DEFAULT);
    assert_eq!("lz4".parse::<Compression>().unwrap(), Compression::Lz4);
    assert_eq!("none".parse::<Compression>().unwrap(), Compression::None);
    let err = "gzip".parse::<Compression>().unwrap_err();
    assert!(err.to_string().contains("gzip"), "{err}");
    assert_eq!(
        "zstd:-10".parse::<Compression>().unwrap(),
        Compression::Zstd { level: -10 }
    );
    assert_eq!(
        "zstd:3".parse::<Compression>().unwrap(),
        Compression::Zstd { level: 3 }
    );
    for bad in ["zstd:", "zstd:23", "zstd:fast", "zstd:-131073", "lz4:1"] {
        let err = bad.parse::<Compression>().unwrap_err();
        assert!(err.to_string().contains(bad), "{err}");
    }
    assert_eq!(
        WriteOptions::default().chunk_size_bytes,
        hodyn::bag::writer::CHUNK_SIZE_BYTES
    );
}
