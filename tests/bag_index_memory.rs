//! What an MCAP writer's memory grows by: measured with a counting allocator (this test binary
//! only), the heap after N chunks minus the heap after the first message, per chunk, must stay
//! within `bag::writer::SUMMARY_BYTES_PER_CHUNK_BOUND` (derived by analysis in writer.rs), and
//! nothing else may grow (the heap per chunk is the same early and late in the run: not a
//! leak proportional to messages). tests/replay_load.rs uses the same bound for RSS.
//! The figures are printed (`--nocapture`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::io::{Cursor, Seek, SeekFrom, Write};
use std::sync::atomic::{AtomicI64, Ordering};

use hodyn::bag::writer::{CHUNK_SIZE_BYTES, SUMMARY_BYTES_PER_CHUNK_BOUND};
use hodyn::bag::{BagReader, BagWriter, QosProfile, ThreadedBagWriter};
use hodyn::msgs::std_msgs::msg::String as RosString;

/// Live heap bytes (requested sizes).
static LIVE: AtomicI64 = AtomicI64::new(0);

struct Counting;

// SAFETY: forwards to the system allocator, only counting.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        LIVE.fetch_add(layout.size() as i64, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE.fetch_sub(layout.size() as i64, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        LIVE.fetch_add(new_size as i64 - layout.size() as i64, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// The counter is process-wide: the tests of this file take turns.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Discards what is written but keeps the position, so a long file costs no memory here.
#[derive(Default)]
struct Discard {
    position: u64,
    len: u64,
}

impl Write for Discard {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.position += buf.len() as u64;
        self.len = self.len.max(self.position);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl Seek for Discard {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        self.position = match to {
            SeekFrom::Start(n) => n,
            SeekFrom::End(d) => self.len.saturating_add_signed(d),
            SeekFrom::Current(d) => self.position.saturating_add_signed(d),
        };
        Ok(self.position)
    }
}

/// Topics per chunk, as in a spline-only replay (input + derivatives, joint state, segments,
/// diagnostics).
const TOPICS: [&str; 5] = ["/in", "/a", "/b", "/c", "/d"];
/// Payload bytes per message: ~1 KiB, zeros (compress to almost nothing; chunks are
/// counted uncompressed).
const PAYLOAD: usize = 1024;

#[test]
fn writer_heap_grows_by_at_most_the_bound_per_chunk_and_nothing_else() {
    let _turn = SERIAL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // Record = opcode 1 + length 8 + header 22 + payload (the second test checks the cut). 600
    // chunks: the Vec of indexes goes
    // through several doublings.
    let per_chunk = CHUNK_SIZE_BYTES as usize / (PAYLOAD + 31);
    let messages = 600 * per_chunk;
    let payload = {
        let mut cdr = hodyn::msgs::encode_cdr(&RosString::default()).unwrap();
        cdr.resize(PAYLOAD, 0);
        cdr
    };
    // The synchronous writer (the threaded one makes the same calls on its thread).
    let mut writer = BagWriter::new(Discard::default()).unwrap();
    for topic in TOPICS {
        writer
            .add_topic::<RosString>(topic, &QosProfile::RELIABLE)
            .unwrap();
    }
    // Heap snapshots in the same phase of a chunk (half full: the open chunk's scratch, e.g.
    // its message index entries, is then the same each time), after chunks 10, 300 and 590.
    let snapshot_at = |chunk: usize| chunk * per_chunk + per_chunk / 2;
    let mut snapshots = Vec::with_capacity(3);
    for i in 0..messages {
        writer
            .write_cdr(TOPICS[i % TOPICS.len()], &payload, i as u64)
            .unwrap();
        if [10, 300, 590].iter().any(|&c| i == snapshot_at(c)) {
            snapshots.push(LIVE.load(Ordering::Relaxed));
        }
    }
    let out = writer.finish().unwrap();
    let [at_10, at_300, at_590] = snapshots[..] else {
        panic!("{} snapshots", snapshots.len())
    };
    let per_index = (at_590 - at_10) as f64 / 580.0;
    let first_half = (at_300 - at_10) as f64 / 290.0;
    let second_half = (at_590 - at_300) as f64 / 290.0;
    eprintln!(
        "bag_index_memory: {messages} messages, 600 chunks, file {:.1} MB; heap from chunk 10 \
         to 590 +{:.0} kB = {per_index:.0} B per chunk (chunks 10–300 {first_half:.0} B, \
         300–590 {second_half:.0} B), bound {SUMMARY_BYTES_PER_CHUNK_BOUND} B (ChunkIndex \
         inline {} B)",
        out.len as f64 / 1e6,
        (at_590 - at_10) as f64 / 1e3,
        std::mem::size_of::<mcap::records::ChunkIndex>()
    );
    assert!(
        per_index <= SUMMARY_BYTES_PER_CHUNK_BOUND as f64,
        "{per_index:.0} B of heap per chunk > the bound {SUMMARY_BYTES_PER_CHUNK_BOUND} B"
    );
    // Something per chunk must be kept (the index): a figure near 0 would mean the count is
    // wrong, not that memory is flat.
    assert!(
        per_index >= 100.0,
        "{per_index:.0} B per chunk: implausibly small"
    );
    for (range, figure) in [("10–300", first_half), ("300–590", second_half)] {
        assert!(
            figure <= SUMMARY_BYTES_PER_CHUNK_BOUND as f64,
            "chunks {range}: {figure:.0} B per chunk > {SUMMARY_BYTES_PER_CHUNK_BOUND} B"
        );
    }
}

#[test]
fn the_threaded_writer_reports_the_same_chunk_layout() {
    let _turn = SERIAL
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    // Sanity for the chunk count used above: a small run kept in memory, its chunk count read
    // from the summary, equals (messages − 1) / per_chunk + 1 (the last, partial chunk).
    let per_chunk = CHUNK_SIZE_BYTES as usize / (PAYLOAD + 31);
    let messages = 5 * per_chunk + 10;
    let payload = {
        let mut cdr = hodyn::msgs::encode_cdr(&RosString::default()).unwrap();
        cdr.resize(PAYLOAD, 0);
        cdr
    };
    let mut writer = ThreadedBagWriter::new(Cursor::new(Vec::new())).unwrap();
    for topic in TOPICS {
        writer
            .add_topic::<RosString>(topic, &QosProfile::RELIABLE)
            .unwrap();
    }
    for i in 0..messages {
        writer
            .write_cdr(TOPICS[i % TOPICS.len()], &payload, i as u64)
            .unwrap();
    }
    let bytes = writer.finish().unwrap().into_inner();
    let summary = mcap::Summary::read(&bytes).unwrap().unwrap();
    assert_eq!(summary.chunk_indexes.len(), (messages - 1) / per_chunk + 1);
    let reader = BagReader::from_bytes(bytes, "t").unwrap();
    assert_eq!(reader.message_count(), Some(messages as u64));
}
