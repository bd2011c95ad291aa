//! A long recording through `hodyn replay` keeps its memory flat. The input (7
//! joints at 1 kHz, HODYN_REPLAY_LOAD_SAMPLES samples, default 1 000 000) is written by the test;
//! `hodyn replay` runs on it spline-only while the test reads VmRSS from /proc/<pid>/status every
//! 50 ms. After warm-up (the first fifth of the run) every reading must stay within ±5 MB (the
//! issue's figure) of the reading at the end of warm-up, plus, upwards, what an MCAP summary
//! must hold: one chunk index per output chunk written since then (the output's chunk count
//! from its summary, prorated by time: the chunk rate is steady after warm-up) × the bound
//! `bag::writer::SUMMARY_BYTES_PER_CHUNK_BOUND` (derived in writer.rs, checked against a
//! counting allocator by tests/bag_index_memory.rs). That allowance is printed separately, so
//! what grows and by how much stays visible. The figures are printed (run with `--nocapture`
//! to see them); README "Replay throughput" reports the 10 M run made by hand:
//!
//! ```sh
//! HODYN_REPLAY_LOAD_SAMPLES=10000000 cargo test --release --test replay_load -- --nocapture
//! ```
//!
//! HODYN_REPLAY_LOAD_BIN replaces the `hodyn` binary under test (e.g. a private copy, when a
//! target directory shared between checkouts may be rebuilt meanwhile).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::path::PathBuf;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use hodyn::bag::writer::SUMMARY_BYTES_PER_CHUNK_BOUND;
use hodyn::bag::{BagWriter, QosProfile};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;

const TOPIC: &str = "/joint_accelerations";
/// The issue's bound on RSS drift after warm-up.
const FLAT_BYTES: i64 = 5 * 1024 * 1024;

/// Removes the test's files however the test ends.
struct Scratch(Vec<PathBuf>);

impl Drop for Scratch {
    fn drop(&mut self) {
        for path in &self.0 {
            let _ = std::fs::remove_file(path);
        }
    }
}

fn samples() -> u64 {
    match std::env::var("HODYN_REPLAY_LOAD_SAMPLES") {
        Ok(text) => text
            .parse()
            .unwrap_or_else(|_| panic!("HODYN_REPLAY_LOAD_SAMPLES={text:?} is not a count")),
        Err(_) => 1_000_000,
    }
}

fn write_input(path: &std::path::Path, count: u64) {
    let joints: Vec<String> = (1..=7).map(|j| format!("joint_{j}")).collect();
    let mut writer = BagWriter::create(path).unwrap();
    writer
        .add_topic::<JointAccelerations>(TOPIC, &QosProfile::SENSOR_DATA)
        .unwrap();
    let mut message = JointAccelerations {
        header: Header::default(),
        name: joints,
        acceleration: vec![0.0; 7],
    };
    for i in 0..count {
        let stamp_ns = 1_700_000_000_000_000_000 + i as i64 * 1_000_000;
        let t = i as f64 * 1e-3;
        message.header.stamp = Time::from_nanos(stamp_ns);
        for (j, a) in message.acceleration.iter_mut().enumerate() {
            *a = (1.0 + j as f64) * (t * (1.0 + 0.3 * j as f64)).sin();
        }
        writer.write(TOPIC, &message, stamp_ns as u64).unwrap();
    }
    writer.finish().unwrap();
}

/// Chunks in the summary of the MCAP file at `path` (read with seeks: the file may be GBs).
fn chunk_count(path: &std::path::Path) -> usize {
    use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
    use std::io::{Read, Seek};
    let mut file = std::fs::File::open(path).unwrap();
    let len = file.metadata().unwrap().len();
    let mut reader =
        SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(len));
    while let Some(event) = reader.next_event() {
        match event.unwrap() {
            SummaryReadEvent::ReadRequest(n) => {
                let read = file.read(reader.insert(n)).unwrap();
                reader.notify_read(read);
            }
            SummaryReadEvent::SeekRequest(to) => {
                let position = file.seek(to).unwrap();
                reader.notify_seeked(position);
            }
        }
    }
    let summary = reader.finish().expect("the replay output has a summary");
    summary.chunk_indexes.len()
}

/// VmRSS of `pid` in bytes, `None` once the process is gone.
fn rss_bytes(pid: u32) -> Option<i64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: i64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

#[test]
fn replay_memory_stays_flat_over_a_long_recording() {
    let count = samples();
    let dir = std::env::temp_dir();
    let tag = format!("hodyn-replay-load-{}", std::process::id());
    let input = dir.join(format!("{tag}.in.mcap"));
    let output = dir.join(format!("{tag}.out.mcap"));
    let _scratch = Scratch(vec![input.clone(), output.clone()]);

    let started = Instant::now();
    write_input(&input, count);
    let input_bytes = std::fs::metadata(&input).unwrap().len();
    eprintln!(
        "replay_load: {count} samples, input {:.1} MB written in {:.1} s",
        input_bytes as f64 / 1e6,
        started.elapsed().as_secs_f64()
    );

    let started = Instant::now();
    let bin = std::env::var_os("HODYN_REPLAY_LOAD_BIN")
        .map_or_else(|| PathBuf::from(env!("CARGO_BIN_EXE_hodyn")), PathBuf::from);
    let mut child = Command::new(bin)
        .arg("replay")
        .arg(&input)
        .arg("--out")
        .arg(&output)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let pid = child.id();
    let mut readings: Vec<(Duration, i64)> = Vec::new();
    while child.try_wait().unwrap().is_none() {
        if let Some(rss) = rss_bytes(pid) {
            readings.push((started.elapsed(), rss));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    let output_result = child.wait_with_output().unwrap();
    let elapsed = started.elapsed();
    let stderr = String::from_utf8_lossy(&output_result.stderr);
    assert!(output_result.status.success(), "{stderr}");
    assert!(
        stderr.contains(&format!("{count} samples in, {count} accepted")),
        "{stderr}"
    );

    // Readings of a zombie (exited, not yet reaped) show no VmRSS and are skipped above.
    let warm_up = elapsed / 5;
    let after: Vec<i64> = readings
        .iter()
        .filter(|(t, _)| *t >= warm_up)
        .map(|&(_, rss)| rss)
        .collect();
    assert!(
        after.len() >= 10,
        "only {} RSS readings after warm-up ({} in all over {elapsed:?}): make the run longer",
        after.len(),
        readings.len()
    );
    let reference = after[0];
    let reference_time = readings
        .iter()
        .find(|(t, _)| *t >= warm_up)
        .map_or(warm_up, |&(t, _)| t);
    let (low, high) = (*after.iter().min().unwrap(), *after.iter().max().unwrap());
    let peak = readings.iter().map(|r| r.1).max().unwrap();
    let chunks = chunk_count(&output);
    // Chunks written after the reference reading, the output being written at a steady rate.
    let chunks_since = (chunks as f64 * (elapsed - reference_time).as_secs_f64()
        / elapsed.as_secs_f64())
    .ceil() as i64;
    let index_allowance = chunks_since * SUMMARY_BYTES_PER_CHUNK_BOUND as i64;
    let mb = |b: i64| b as f64 / (1024.0 * 1024.0);
    eprintln!(
        "replay_load: replay {:.1} s ({:.0} samples/s), output {:.1} MB; RSS after warm-up \
         {:.1} MB, range {:.1} … {:.1} MB ({:+.1} / {:+.1} MB), peak {:.1} MB, {} readings",
        elapsed.as_secs_f64(),
        count as f64 / elapsed.as_secs_f64(),
        std::fs::metadata(&output).unwrap().len() as f64 / 1e6,
        mb(reference),
        mb(low),
        mb(high),
        mb(low - reference),
        mb(high - reference),
        mb(peak),
        readings.len()
    );
    eprintln!(
        "replay_load: summary chunk indexes: {chunks} output chunks ({:.0} per million samples), \
         {chunks_since} since warm-up × ≤ {SUMMARY_BYTES_PER_CHUNK_BOUND} B = ≤ {:.2} MB allowed \
         ({:.2} MB per million samples); RSS growth {:.0} B per chunk since warm-up, beyond the \
         allowance {:+.1} MB (bound ±5 MB)",
        chunks as f64 * 1e6 / count as f64,
        mb(index_allowance),
        mb(chunks as i64 * SUMMARY_BYTES_PER_CHUNK_BOUND as i64) * 1e6 / count as f64,
        (high - reference) as f64 / chunks_since.max(1) as f64,
        mb(high - reference - index_allowance),
    );
    assert!(
        high - reference <= FLAT_BYTES + index_allowance && reference - low <= FLAT_BYTES,
        "RSS not flat: {:.1} MB at the end of warm-up, then {:.1} … {:.1} MB (allowed: ±5 MB, \
         +{:.2} MB for {chunks_since} chunk indexes)",
        mb(reference),
        mb(low),
        mb(high),
        mb(index_allowance)
    );
}
