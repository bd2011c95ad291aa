//! `sensor_msgs/JointState` input through the one sample path (the driver: CDR decode under the
//! one policy → the pipeline's position estimator → outputs encoded), as the live node and
//! replay run it: the 2TR robot's joints in any order, with joints the model does not have,
//! duplicated, missing or invented names; positions and velocities of any length, NaN/±Inf,
//! huge, a sudden 100× jump; stamps forward, duplicate, backward, zero (with and without
//! `input.stamp_fallback`), far jumps; and raw bytes that are not a valid message at all.
//!
//! Besides "never panics", every input checks (a failure is a finding):
//! - a rejected sample is counted under its reason, and every sample is accounted for;
//! - derivative outputs carry the model's joints in model order, one value per joint, stamps
//!   strictly increasing over the run;
//! - the run is deterministic: a second driver and pipeline give the same bytes.

#![no_main]

use std::sync::OnceLock;

use arbitrary::Arbitrary;
use hodyn::config::{HodynConfig, ParameterValue};
use hodyn::driver::{Driver, SampleError, Sink};
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointHigherDerivatives;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::msgs::{decode_cdr, encode_cdr};
use hodyn::pipeline::{OutputKind, Pipeline};
use libfuzzer_sys::fuzz_target;

const TWO_TR_URDF: &str = include_str!("../../robots/two_tr.urdf");
/// The movable joints of robots/two_tr.urdf, in model order.
const JOINTS: [&str; 3] = ["q1", "q2", "q3"];
const START_NS: i64 = 1_767_225_600_000_000_000;

fn two_tr() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        Model::from_urdf_str(TWO_TR_URDF, &ModelConfig::default())
            .expect("robots/two_tr.urdf loads (tested in the dynamics suite)")
    })
}

#[derive(Arbitrary, Debug)]
struct Scenario {
    with_model: bool,
    stamp_fallback: bool,
    use_velocity: u8,
    lag: u8,
    steps: Vec<Step>,
}

#[derive(Arbitrary, Debug)]
enum Step {
    Sample(Sample),
    /// Bytes as received, decodable or not.
    Raw(Vec<u8>),
}

#[derive(Arbitrary, Debug)]
struct Sample {
    stamp: StampStep,
    names: Names,
    /// Hundredths of a radian (or metre) per joint of the 2TR motion, added to a smooth one.
    offsets: [i16; 4],
    special: Special,
    positions: Length,
    velocities: Length,
}

#[derive(Arbitrary, Debug)]
enum StampStep {
    /// +1 ms: a 1 kHz robot.
    Regular,
    ForwardMicros(u16),
    BackwardMicros(u16),
    JumpMillis(u32),
    Zero,
    Raw { sec: i32, nanosec: u32 },
}

#[derive(Arbitrary, Debug)]
enum Names {
    Model,
    /// As joint_state_publisher: another order plus a gripper joint.
    Publisher,
    Missing(u8),
    Duplicate(u8),
    Invented(Vec<String>),
    Empty,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Special {
    None,
    NaN(u8),
    Inf(u8),
    Huge(u8),
    /// The position ×100 (an encoder glitch).
    Jump(u8),
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Length {
    Match,
    Empty,
    OneShort,
    OneLong,
}

fn config(scenario: &Scenario) -> HodynConfig {
    let values = [
        ("input.type", ParameterValue::String("joint_states".into())),
        (
            "input.stamp_fallback",
            ParameterValue::Bool(scenario.stamp_fallback),
        ),
        (
            "position.use_velocity",
            ParameterValue::String(
                ["auto", "true", "false"][usize::from(scenario.use_velocity % 3)].into(),
            ),
        ),
        ("position.resolution_bits", ParameterValue::Integer(20)),
        (
            "position.lag",
            ParameterValue::String(["auto", "8", "0.05"][usize::from(scenario.lag % 3)].into()),
        ),
        ("joints", ParameterValue::StringArray(JOINTS.map(String::from).to_vec())),
    ];
    HodynConfig::from_parameters(values.iter().map(|(n, v)| (*n, v)))
        .expect("every combination above is a valid configuration")
}

fn message(sample: &Sample, k: usize, stamp: Time) -> JointState {
    let t = k as f64 * 1e-3;
    let model_names: Vec<String> = JOINTS.map(String::from).to_vec();
    let at = |i: u8| usize::from(i) % JOINTS.len();
    let name: Vec<String> = match &sample.names {
        Names::Model => model_names,
        Names::Publisher => vec!["q3".into(), "gripper_finger_joint".into(), "q1".into(), "q2".into()],
        Names::Missing(i) => {
            let mut v = model_names;
            v.remove(at(*i));
            v
        }
        Names::Duplicate(i) => {
            let mut v = model_names;
            let j = at(*i);
            v[(j + 1) % JOINTS.len()] = v[j].clone();
            v
        }
        Names::Invented(names) => names.iter().take(8).cloned().collect(),
        Names::Empty => Vec::new(),
    };
    let value = |j: usize, derivative: bool| {
        let phase = j as f64;
        let smooth = if derivative {
            0.6 * (0.6 * t + phase).cos()
        } else {
            (0.6 * t + phase).sin()
        };
        let mut v = smooth + f64::from(sample.offsets[j % 4]) * 0.01;
        match sample.special {
            Special::NaN(i) if usize::from(i) % 4 == j => v = f64::NAN,
            Special::Inf(i) if usize::from(i) % 4 == j => v = f64::INFINITY,
            Special::Huge(i) if usize::from(i) % 4 == j => v = 1e300,
            Special::Jump(i) if usize::from(i) % 4 == j => v *= 100.0,
            _ => {}
        }
        v
    };
    let length = |l: Length| match l {
        Length::Match => name.len(),
        Length::Empty => 0,
        Length::OneShort => name.len().saturating_sub(1),
        Length::OneLong => name.len() + 1,
    };
    JointState {
        header: Header {
            stamp,
            frame_id: String::new(),
        },
        position: (0..length(sample.positions)).map(|j| value(j, false)).collect(),
        velocity: (0..length(sample.velocities)).map(|j| value(j, true)).collect(),
        effort: Vec::new(),
        name,
    }
}

/// Keeps every output's bytes and checks the derivatives as they come.
#[derive(Default)]
struct Collect {
    outputs: Vec<(OutputKind, Vec<u8>)>,
    last_derivatives_ns: Option<i64>,
}

impl Sink for Collect {
    fn output(&mut self, kind: OutputKind, stamp_ns: i64, _log_time_ns: u64, cdr: &mut Vec<u8>) {
        if kind == OutputKind::Derivatives {
            let m: JointHigherDerivatives = decode_cdr(cdr).expect("own output decodes");
            assert_eq!(m.name, JOINTS.map(String::from).to_vec(), "derivatives: names");
            for v in [&m.position, &m.velocity, &m.acceleration, &m.jerk, &m.snap] {
                assert_eq!(v.len(), JOINTS.len(), "derivatives: one value per joint");
            }
            if let Some(previous) = self.last_derivatives_ns {
                assert!(
                    stamp_ns > previous,
                    "derivative stamps must strictly increase: {stamp_ns} after {previous}"
                );
            }
            self.last_derivatives_ns = Some(stamp_ns);
        }
        if kind != OutputKind::Diagnostics {
            self.outputs.push((kind, cdr.clone()));
        }
    }
}

fn run(scenario: &Scenario) -> Option<Vec<(OutputKind, Vec<u8>)>> {
    let config = config(scenario);
    let model = scenario.with_model.then(|| two_tr().clone());
    let mut pipeline = Pipeline::new(&config, model).ok()?;
    let mut driver = Driver::for_input(config.input_type);
    let mut sink = Collect::default();
    let mut newest_ns = START_NS;
    let mut sent = 0u64;
    for (k, step) in scenario.steps.iter().enumerate().take(4096) {
        let bytes = match step {
            Step::Raw(bytes) => bytes.clone(),
            Step::Sample(sample) => {
                let stamp = match sample.stamp {
                    StampStep::Regular => Time::from_nanos(newest_ns + 1_000_000),
                    StampStep::ForwardMicros(us) => Time::from_nanos(newest_ns + i64::from(us) * 1_000),
                    StampStep::BackwardMicros(us) => Time::from_nanos(newest_ns - i64::from(us) * 1_000),
                    StampStep::JumpMillis(ms) => Time::from_nanos(newest_ns + i64::from(ms) * 1_000_000),
                    StampStep::Zero => Time { sec: 0, nanosec: 0 },
                    StampStep::Raw { sec, nanosec } => Time { sec, nanosec },
                };
                if stamp.as_nanos() > 0 {
                    newest_ns = stamp.as_nanos().min(i64::from(i32::MAX) * 1_000_000_000);
                }
                encode_cdr(&message(sample, k, stamp)).expect("in-memory CDR encoding")
            }
        };
        sent += 1;
        let before = pipeline.counters().clone();
        // The log time stands for the receive time (the stamp fallback), as in replay.
        let log_time_ns = START_NS as u64 + k as u64 * 1_000_000;
        let result = driver.process_cdr(&mut pipeline, &bytes, log_time_ns, &mut sink);
        let after = pipeline.counters();
        // A held stamp jump found to be an outlier is counted with the next sample, whatever
        // that one's fate: at most one rejection besides the sample's own. The start block's
        // samples count as accepted and, if its fit fails, again as fit_error (all at once).
        let own = match &result {
            Err(SampleError::Malformed(_)) => Some("malformed_cdr"),
            Err(SampleError::Rejected(rejection)) => Some(rejection.reason()),
            Ok(()) => None,
        };
        if let Some(reason) = own {
            assert!(
                after.rejected_by(reason) > before.rejected_by(reason),
                "rejection {result:?} counted under {reason}"
            );
        }
        let fit_errors = after.rejected_by("fit_error") - before.rejected_by("fit_error");
        let added = after.rejected_total() - before.rejected_total() - fit_errors
            + u64::from(own == Some("fit_error"));
        assert!(
            added >= u64::from(own.is_some()) && added <= u64::from(own.is_some()) + 1,
            "{added} rejections counted for one sample ({result:?}): {before:?} → {after:?}"
        );
    }
    driver.finish(&mut pipeline, newest_ns.max(0) as u64, &mut sink);
    let counters = pipeline.counters();
    if counters.rejected_by("fit_error") == 0 {
        // A sample in the start block counts as accepted and may be refused by the fit later
        // (then it counts twice); otherwise each sample is exactly one of the two.
        assert_eq!(
            counters.accepted + counters.rejected_total(),
            sent,
            "every sample accepted or rejected: {counters:?}"
        );
    }
    Some(sink.outputs)
}

fuzz_target!(|scenario: Scenario| {
    let Some(first) = run(&scenario) else {
        return;
    };
    let again = run(&scenario).expect("the same configuration builds twice");
    assert!(first == again, "the same input gave different outputs");
});
