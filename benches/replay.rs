//! Replay throughput, samples/s, 7 joints (tests/fixtures/dynamics/arm7.urdf), in one run side by
//! side: spline-only and with full dynamics. Each iteration does what `hodyn replay` does for an
//! in-memory recording of N samples: open the MCAP, decode every JointAccelerations, run the
//! pipeline, write the input and every output into a new MCAP (zstd chunks) and finish it.
//! Goals: ≥ 300 k samples/s spline-only, ≥ 150 k samples/s with full outputs (docs/benchmarks.md).
//! `pipeline_only_*`: the same samples through the pipeline alone (decoded, no MCAP), to show
//! where the time goes. `benches/replay_side_by_side.sh` runs this and the rosbags + scipy
//! script on the same input and prints the ratio.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::hint::black_box;
use std::io::Cursor;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use hodyn::bag::{BagReader, BagWriter, QosProfile, ThreadedBagWriter};
use hodyn::config::HodynConfig;
use hodyn::driver::Driver;
use hodyn::driver::bag_sink::BagSink;
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::Pipeline;

const SAMPLES: usize = 20_000;
const TOPIC: &str = "/joint_accelerations";

fn model() -> Model {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/fixtures/dynamics/arm7.urdf"
    );
    let text = std::fs::read_to_string(path).expect("arm7 fixture");
    Model::from_urdf_str(&text, &ModelConfig::default()).expect("arm7 model")
}

/// 1 kHz, smooth motion on every joint.
fn input_bag(joints: &[String]) -> Vec<u8> {
    let mut writer = BagWriter::new(Cursor::new(Vec::new())).expect("writer");
    writer
        .add_topic::<JointAccelerations>(TOPIC, &QosProfile::SENSOR_DATA)
        .expect("topic");
    for i in 0..SAMPLES {
        let stamp_ns = 1_700_000_000_000_000_000 + i as i64 * 1_000_000;
        let t = i as f64 * 1e-3;
        let message = JointAccelerations {
            header: Header {
                stamp: Time::from_nanos(stamp_ns),
                frame_id: String::new(),
            },
            name: joints.to_vec(),
            acceleration: (0..joints.len())
                .map(|j| (1.0 + j as f64) * (t * (1.0 + 0.3 * j as f64)).sin())
                .collect(),
        };
        writer
            .write(TOPIC, &message, stamp_ns as u64)
            .expect("write");
    }
    writer.finish().expect("finish").into_inner()
}

/// The writer calls the replay loop makes, on either writer (the synchronous [`BagWriter`] is
/// kept here for the side-by-side comparison with `hodyn replay`'s [`ThreadedBagWriter`]).
/// What `hodyn replay` does, through the same driver and sink.
fn replay(input: &[u8], model: Option<Model>) -> Vec<u8> {
    let mut pipeline = Pipeline::new(&HodynConfig::default(), model).expect("pipeline");
    let reader = BagReader::from_bytes(input.to_vec(), "bench input").expect("reader");
    let writer = ThreadedBagWriter::new(Cursor::new(Vec::new())).expect("writer");
    let mut sink = BagSink::new(writer);
    let mut driver = Driver::new();
    let mut last = 0;
    let mut input_channels = Vec::new();
    for message in reader.messages() {
        let message = message.expect("message");
        let channel = &message.channel;
        if !input_channels.contains(&channel.id) {
            sink.writer().add_topic_like(channel).expect("input topic");
            input_channels.push(channel.id);
        }
        sink.set_input_topic(&channel.topic);
        let _ = driver.process_cdr(&mut pipeline, &message.data, message.log_time_ns, &mut sink);
        last = message.log_time_ns;
    }
    driver.finish(&mut pipeline, last, &mut sink);
    sink.finish().expect("finish").into_inner()
}

/// The pipeline alone on decoded samples (no MCAP read or write), for comparison.
fn pipeline_only(samples: &[JointAccelerations], model: Option<Model>) -> usize {
    let mut pipeline = Pipeline::new(&HodynConfig::default(), model).expect("pipeline");
    let mut outputs = Vec::new();
    let mut count = 0;
    for sample in samples {
        pipeline.recycle(&mut outputs);
        let _ = pipeline.process(sample, &mut outputs);
        count += outputs.len();
    }
    pipeline.recycle(&mut outputs);
    pipeline.finish(&mut outputs);
    count + outputs.len()
}

fn bench(c: &mut Criterion) {
    let model = model();
    let joints = model.joint_names().to_vec();
    assert_eq!(joints.len(), 7);
    let input = input_bag(&joints);
    // benches/replay_side_by_side.sh gives the Python script the same input.
    if let Ok(path) = std::env::var("HODYN_REPLAY_BENCH_INPUT") {
        std::fs::write(&path, &input).expect("writing HODYN_REPLAY_BENCH_INPUT");
    }
    let bytes = replay(&input, None).len();
    eprintln!(
        "output {} bytes, {:.0} per sample",
        bytes,
        bytes as f64 / SAMPLES as f64
    );
    let mut group = c.benchmark_group("replay_7_joints");
    group.throughput(Throughput::Elements(SAMPLES as u64));
    group.sample_size(10);
    // `spline_only` / `full_dynamics`: what `hodyn replay` does (threaded writer).
    group.bench_function("spline_only", |b| {
        b.iter(|| black_box(replay(black_box(&input), None)))
    });
    group.bench_function("full_dynamics", |b| {
        b.iter(|| black_box(replay(black_box(&input), Some(model.clone()))))
    });
    let samples: Vec<JointAccelerations> = BagReader::from_bytes(input.clone(), "input")
        .expect("reader")
        .messages()
        .map(|m| m.expect("message").decode().expect("decode"))
        .collect();
    group.bench_function("pipeline_only_spline", |b| {
        b.iter(|| black_box(pipeline_only(black_box(&samples), None)))
    });
    group.bench_function("pipeline_only_dynamics", |b| {
        b.iter(|| black_box(pipeline_only(black_box(&samples), Some(model.clone()))))
    });
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
