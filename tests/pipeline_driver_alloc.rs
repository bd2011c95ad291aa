//! The per-sample path (decode → process → encode → sink → recycle) allocates nothing after
//! warm-up: a counting global allocator around 10 000 samples of a 7-joint arm with full
//! dynamics, through the driver with a sink shaped like the live node's (it takes each encoded
//! output by swapping buffers, as the publisher does), decoded both ways the input arrives:
//! from stored bytes (replay) and through the DDS reader's in-place body decoder (live).
//! The same for `sensor_msgs/JointState` input through the position estimator.
//! The one exception is the pipeline's own `/diagnostics` message, at most once per second of
//! stamp time, whose text is formatted anew: samples that emit it are excluded and counted.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

use hodyn::config::{HodynConfig, InputType, ParameterValue};
use hodyn::driver::{Driver, Sink};
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::cdr::InPlaceBody;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::{OutputKind, Pipeline};
use serde::de::DeserializeSeed;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// The counter is global: the tests take turns.
static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// As the live sink: takes the bytes by swapping in its own buffer, "publishes" them (here:
/// checks the encapsulation header and counts), and notes a diagnostics output.
struct PublishLike {
    buffer: Vec<u8>,
    published: u64,
    bytes: u64,
    diagnostics_in_sample: bool,
    per_kind: [u64; 6],
}

impl Sink for PublishLike {
    fn output(&mut self, kind: OutputKind, _stamp_ns: i64, _log_time_ns: u64, cdr: &mut Vec<u8>) {
        std::mem::swap(&mut self.buffer, cdr);
        assert_eq!(self.buffer[..2], [0x00, 0x01]);
        self.published += 1;
        self.bytes += self.buffer.len() as u64;
        self.per_kind[kind.index()] += 1;
        self.diagnostics_in_sample |= kind == OutputKind::Diagnostics;
    }
}

const WARM_UP: usize = 1_000;
const MEASURED: usize = 10_000;

fn samples(joints: &[String]) -> Vec<Vec<u8>> {
    (0..WARM_UP + MEASURED)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let message = JointAccelerations {
                header: Header {
                    stamp: Time::from_nanos(1_700_000_000_000_000_000 + i as i64 * 1_000_000),
                    frame_id: "base".into(),
                },
                name: joints.to_vec(),
                acceleration: (0..joints.len())
                    .map(|j| (1.0 + j as f64) * (t * (1.0 + 0.3 * j as f64)).sin())
                    .collect(),
            };
            hodyn::msgs::encode_cdr(&message).unwrap()
        })
        .collect()
}

fn model() -> Model {
    let text = std::fs::read_to_string(format!(
        "{}/tests/fixtures/dynamics/arm7.urdf",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    Model::from_urdf_str(&text, &ModelConfig::default()).unwrap()
}

/// Runs every sample through `step`; returns (allocations on samples without diagnostics,
/// samples with diagnostics) over the measured part.
fn measure(
    inputs: &[Vec<u8>],
    sink: &mut PublishLike,
    mut step: impl FnMut(&[u8], &mut PublishLike),
) -> (usize, usize) {
    let mut allocations = 0;
    let mut with_diagnostics = 0;
    let mut warm_up = 0;
    for (i, cdr) in inputs.iter().enumerate() {
        sink.diagnostics_in_sample = false;
        let before = ALLOCATIONS.load(Ordering::SeqCst);
        step(cdr, sink);
        let made = ALLOCATIONS.load(Ordering::SeqCst) - before;
        if i < WARM_UP {
            warm_up += made;
            continue;
        }
        if sink.diagnostics_in_sample {
            with_diagnostics += 1;
        } else {
            allocations += made;
        }
    }
    // The counter is live: the first samples (names, the fit, the spare messages) allocate.
    assert!(warm_up > 0);
    (allocations, with_diagnostics)
}

fn new_sink() -> PublishLike {
    PublishLike {
        buffer: Vec::new(),
        published: 0,
        bytes: 0,
        diagnostics_in_sample: false,
        per_kind: [0; 6],
    }
}

#[test]
fn the_sample_path_allocates_nothing_after_warm_up() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let model = model();
    let joints = model.joint_names().to_vec();
    let inputs = samples(&joints);

    // Stored bytes (replay, benchmarks).
    let mut pipeline = Pipeline::new(&HodynConfig::default(), Some(model.clone())).unwrap();
    let mut driver = Driver::new();
    let mut sink = new_sink();
    let (allocations, with_diagnostics) = measure(&inputs, &mut sink, |cdr, sink| {
        driver.process_cdr(&mut pipeline, cdr, 0, sink).unwrap();
    });
    assert_eq!(allocations, 0, "allocations on the stored-bytes path");
    // 10 s of stamps: one diagnostics message per second, nothing else excluded.
    assert!((9..=11).contains(&with_diagnostics), "{with_diagnostics}");
    // Every output kind of a model run was produced and published.
    for kind in [
        OutputKind::Derivatives,
        OutputKind::Energies,
        OutputKind::Torques,
        OutputKind::JointState,
        OutputKind::Segments,
    ] {
        assert!(sink.per_kind[kind.index()] >= MEASURED as u64, "{kind:?}");
    }
    assert!(sink.bytes > sink.published * 100);
    let stored = sink.per_kind;

    // The live reader's way: the body (after the encapsulation header) decoded in place.
    let mut pipeline = Pipeline::new(&HodynConfig::default(), Some(model)).unwrap();
    let mut driver = Driver::new();
    let mut sink = new_sink();
    let (allocations, _) = measure(&inputs, &mut sink, |cdr, sink| {
        let mut body = cdr_encoding::CdrDeserializer::<byteorder::LittleEndian>::new(&cdr[4..]);
        InPlaceBody(driver.sample_mut())
            .deserialize(&mut body)
            .unwrap();
        driver.process_decoded(&mut pipeline, sink).unwrap();
    });
    assert_eq!(allocations, 0, "allocations on the live decoding path");
    // Live equals replay: the same outputs per kind.
    assert_eq!(sink.per_kind, stored);
}

fn joint_state_samples(joints: &[String]) -> Vec<Vec<u8>> {
    let step = std::f64::consts::TAU / 2f64.powi(20);
    (0..WARM_UP + MEASURED)
        .map(|i| {
            let t = i as f64 * 1e-3;
            let message = JointState {
                header: Header {
                    stamp: Time::from_nanos(1_700_000_000_000_000_000 + i as i64 * 1_000_000),
                    frame_id: "base".into(),
                },
                name: joints.to_vec(),
                position: (0..joints.len())
                    .map(|j| {
                        let q = (0.5 + 0.1 * j as f64) * (t * (1.0 + 0.3 * j as f64)).sin();
                        (q / step).round() * step
                    })
                    .collect(),
                velocity: Vec::new(),
                effort: Vec::new(),
            };
            hodyn::msgs::encode_cdr(&message).unwrap()
        })
        .collect()
}

fn joint_states_config() -> HodynConfig {
    let pairs = [
        ("input.type", ParameterValue::String("joint_states".into())),
        ("position.resolution_bits", ParameterValue::Integer(20)),
    ];
    HodynConfig::from_parameters(pairs.iter().map(|(n, v)| (*n, v))).unwrap()
}

/// The same on `sensor_msgs/JointState` encoder positions (the position estimator at its
/// default lag, 157 samples at 1 kHz).
#[test]
fn the_joint_state_path_allocates_nothing_after_warm_up() {
    let _turn = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let model = model();
    let joints = model.joint_names().to_vec();
    let inputs = joint_state_samples(&joints);
    let config = joint_states_config();

    let mut pipeline = Pipeline::new(&config, Some(model.clone())).unwrap();
    let mut driver = Driver::for_input(InputType::JointStates);
    let mut sink = new_sink();
    let (allocations, with_diagnostics) = measure(&inputs, &mut sink, |cdr, sink| {
        driver.process_cdr(&mut pipeline, cdr, 0, sink).unwrap();
    });
    assert_eq!(allocations, 0, "allocations on the stored-bytes path");
    assert!((9..=11).contains(&with_diagnostics), "{with_diagnostics}");
    for kind in [
        OutputKind::Derivatives,
        OutputKind::Energies,
        OutputKind::Torques,
        OutputKind::JointState,
        OutputKind::Segments,
    ] {
        // Outputs lag the input by the estimator's lag (157 samples).
        assert!(sink.per_kind[kind.index()] >= MEASURED as u64, "{kind:?}");
    }
    let stored = sink.per_kind;

    let mut pipeline = Pipeline::new(&config, Some(model)).unwrap();
    let mut driver = Driver::for_input(InputType::JointStates);
    let mut sink = new_sink();
    let (allocations, _) = measure(&inputs, &mut sink, |cdr, sink| {
        let mut body = cdr_encoding::CdrDeserializer::<byteorder::LittleEndian>::new(&cdr[4..]);
        InPlaceBody(driver.joint_state_mut())
            .deserialize(&mut body)
            .unwrap();
        driver
            .process_decoded_at(&mut pipeline, Some(0), sink)
            .unwrap();
    });
    assert_eq!(allocations, 0, "allocations on the live decoding path");
    assert_eq!(sink.per_kind, stored);
}
