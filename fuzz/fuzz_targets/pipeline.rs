//! The pipeline fed arbitrary sample sequences and service calls: stamps that go forward,
//! repeat, go back, jump far or are invalid; joint names valid, reordered, unknown, duplicated,
//! missing or invented; values NaN/±Inf/huge/subnormal; evaluate / get_segments / reset / finish
//! in between; with and without the 2TR robot model, smoothing off and on, per-sample and grid
//! output.
//!
//! Besides "never panics", every input checks (a failure is a finding):
//! - every output's per-joint arrays have one entry per tracked joint, in tracked order; torques
//!   and energies match the model;
//! - derivative stamps strictly increase over the whole run, and JointState/energies/torques
//!   are stamped like the derivatives they come with;
//! - a rejected sample is counted under its reason; at the end every sample is accounted for
//!   (accepted or rejected) and the `outputs` counter equals the outputs delivered;
//! - successful service replies have the promised shape and stay within `MAX_REPLY_BYTES`;
//! - the run is deterministic (a second pipeline gives the same bytes), and feeding only the
//!   samples that were accepted gives the same outputs (diagnostics aside) as long as no stamp
//!   jump was pending (a pending jump is resolved by whatever sample comes next, even a rejected
//!   one: documented in `hodyn::pipeline`).

#![no_main]

use std::sync::OnceLock;

use arbitrary::Arbitrary;
use hodyn::config::{HodynConfig, ParameterValue};
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::hodyn_msgs::srv::{Evaluate_Request, GetSegments_Request, Reset_Request};
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::msgs::{RosMessage, encode_cdr};
use hodyn::pipeline::{MAX_REPLY_BYTES, Output, Pipeline};
use libfuzzer_sys::fuzz_target;

const TWO_TR_URDF: &str = include_str!("../../robots/two_tr.urdf");
/// The movable joints of robots/two_tr.urdf, in model order.
const JOINTS: [&str; 3] = ["q1", "q2", "q3"];
const NS_PER_MS: i64 = 1_000_000;

fn two_tr() -> &'static Model {
    static MODEL: OnceLock<Model> = OnceLock::new();
    MODEL.get_or_init(|| {
        Model::from_urdf_str(TWO_TR_URDF, &ModelConfig::default())
            .expect("robots/two_tr.urdf loads (tested in the dynamics suite)")
    })
}

#[derive(Arbitrary, Debug)]
struct Scenario {
    setup: Setup,
    steps: Vec<Step>,
}

#[derive(Arbitrary, Debug)]
struct Setup {
    with_model: bool,
    /// `joints` set in the configuration (else from the model or the first valid message).
    joints_configured: bool,
    smoothing: u8,
    lag_samples: u8,
    rate: u8,
    max_gap: u8,
    window: u8,
    start: u8,
    leading_edge: u8,
    initial_state: bool,
}

#[derive(Arbitrary, Debug)]
enum Step {
    Sample(Sample),
    Evaluate(Vec<StampRef>),
    /// Evaluate at this many stamps 1 µs apart from the newest (the request-size bound).
    EvaluateMany(u16),
    GetSegments {
        joints: Vec<NameRef>,
        start: StampRef,
        end: StampRef,
    },
    Reset {
        names: Vec<NameRef>,
        position: Vec<Value>,
        velocity: Vec<Value>,
    },
    Finish,
}

#[derive(Arbitrary, Debug)]
struct Sample {
    stamp: StampStep,
    names: Names,
    values: [Value; 4],
    lengths: Lengths,
    new_frame: bool,
}

/// The next stamp, relative to the last one sent.
#[derive(Arbitrary, Debug)]
enum StampStep {
    /// +1 ms: a 1 kHz sensor.
    Regular,
    /// + the given number of µs (0 = duplicate).
    ForwardMicros(u16),
    BackwardMicros(u16),
    /// + the given number of ms (up to ~50 days).
    JumpMillis(u32),
    /// An absolute stamp as sent (negative seconds, nanosec ≥ 1e9 are invalid).
    Raw {
        sec: i32,
        nanosec: u32,
    },
}

#[derive(Arbitrary, Debug)]
enum Names {
    Valid,
    Reversed,
    Rotated,
    Missing(u8),
    Unknown(u8),
    Duplicate(u8),
    Extra(String),
    Empty,
    Invented(Vec<String>),
}

#[derive(Arbitrary, Debug)]
enum Lengths {
    Match,
    OneShort,
    OneLong,
}

#[derive(Arbitrary, Debug, Clone, Copy)]
enum Value {
    /// Hundredths, ±327: ordinary accelerations.
    Small(i16),
    Raw(f64),
    NaN,
    PosInf,
    NegInf,
    Huge(bool),
    Subnormal,
}

impl Value {
    fn get(self) -> f64 {
        match self {
            Value::Small(v) => f64::from(v) / 100.0,
            Value::Raw(v) => v,
            Value::NaN => f64::NAN,
            Value::PosInf => f64::INFINITY,
            Value::NegInf => f64::NEG_INFINITY,
            Value::Huge(negative) => {
                if negative {
                    -1e300
                } else {
                    f64::MAX
                }
            }
            Value::Subnormal => 5e-324,
        }
    }
}

#[derive(Arbitrary, Debug, Clone)]
enum StampRef {
    /// The newest stamp sent plus this many µs.
    Newest(i32),
    Raw {
        sec: i32,
        nanosec: u32,
    },
}

#[derive(Arbitrary, Debug, Clone)]
enum NameRef {
    Known(u8),
    Other(String),
}

impl NameRef {
    fn name(&self) -> String {
        match self {
            NameRef::Known(i) => JOINTS[usize::from(*i) % JOINTS.len()].to_owned(),
            NameRef::Other(s) => s.clone(),
        }
    }
}

fn time(stamp_ns: i64) -> Time {
    Time::from_nanos(stamp_ns)
}

fn stamp_of(r: &StampRef, newest_ns: i64) -> Time {
    match r {
        StampRef::Newest(us) => time(newest_ns.saturating_add(i64::from(*us) * 1_000)),
        StampRef::Raw { sec, nanosec } => Time {
            sec: *sec,
            nanosec: *nanosec,
        },
    }
}

fn config(setup: &Setup) -> HodynConfig {
    let pick =
        |choice: u8, options: &[&str]| options[usize::from(choice) % options.len()].to_owned();
    let string = |s: String| ParameterValue::String(s);
    let mut values = vec![
        (
            "spline.smoothing",
            string(pick(
                setup.smoothing,
                &["off", "off", "auto", "gcv", "0.01"],
            )),
        ),
        (
            "spline.lag_samples",
            ParameterValue::Integer(i64::from(setup.lag_samples % 4)),
        ),
        (
            "output.rate_hz",
            ParameterValue::Double([0.0, 0.0, 100.0, 1000.0][usize::from(setup.rate % 4)]),
        ),
        (
            "input.max_gap",
            ParameterValue::Double([0.5, 0.05, 5.0][usize::from(setup.max_gap % 3)]),
        ),
        (
            "spline.window",
            ParameterValue::Integer([1024, 8, 64][usize::from(setup.window % 3)]),
        ),
        (
            "spline.start",
            string(pick(setup.start, &["jerk", "snap", "not-a-knot"])),
        ),
        (
            "spline.leading_edge",
            string(pick(setup.leading_edge, &["not-a-knot", "jerk", "snap"])),
        ),
    ];
    if setup.joints_configured {
        values.push((
            "joints",
            ParameterValue::StringArray(JOINTS.iter().map(|j| (*j).to_owned()).collect()),
        ));
    }
    if setup.initial_state && (setup.joints_configured || setup.with_model) {
        values.push((
            "initial.position",
            ParameterValue::DoubleArray(vec![0.1, -0.2, 0.3]),
        ));
        values.push((
            "initial.velocity",
            ParameterValue::DoubleArray(vec![0.0, 0.5, -1.0]),
        ));
    }
    HodynConfig::from_parameters(values.iter().map(|(n, v)| (*n, v)))
        .expect("every combination above is a valid configuration")
}

fn sample_message(sample: &Sample, stamp: Time, frame: &str) -> JointAccelerations {
    let valid: Vec<String> = JOINTS.iter().map(|j| (*j).to_owned()).collect();
    let at = |i: u8| usize::from(i) % JOINTS.len();
    let name: Vec<String> = match &sample.names {
        Names::Valid => valid,
        Names::Reversed => valid.into_iter().rev().collect(),
        Names::Rotated => {
            let mut v = valid;
            v.rotate_left(1);
            v
        }
        Names::Missing(i) => {
            let mut v = valid;
            v.remove(at(*i));
            v
        }
        Names::Unknown(i) => {
            let mut v = valid;
            v[at(*i)] = "elbow_of_another_robot".to_owned();
            v
        }
        Names::Duplicate(i) => {
            let mut v = valid;
            let k = at(*i);
            v[(k + 1) % JOINTS.len()] = v[k].clone();
            v
        }
        Names::Extra(extra) => {
            let mut v = valid;
            v.push(extra.clone());
            v
        }
        Names::Empty => Vec::new(),
        Names::Invented(names) => names.iter().take(8).cloned().collect(),
    };
    let count = match sample.lengths {
        Lengths::Match => name.len(),
        Lengths::OneShort => name.len().saturating_sub(1),
        Lengths::OneLong => name.len() + 1,
    };
    let acceleration = (0..count).map(|i| sample.values[i % 4].get()).collect();
    JointAccelerations {
        header: Header {
            stamp,
            frame_id: frame.to_owned(),
        },
        name,
        acceleration,
    }
}

fn bytes<T: RosMessage>(msg: &T) -> Vec<u8> {
    encode_cdr(msg).expect("in-memory CDR encoding of a generated message")
}

fn output_bytes(output: &Output) -> Vec<u8> {
    match output {
        Output::Derivatives(m) => bytes(m),
        Output::Energies(m) => bytes(m),
        Output::Torques(m) => bytes(m),
        Output::JointState(m) => bytes(m),
        Output::Segments(m) => bytes(m),
        Output::Diagnostics(m) => bytes(m),
    }
}

/// What one run produced, for comparing runs.
#[derive(Default, PartialEq, Debug)]
struct Record {
    /// CDR of every output except diagnostics (whose counters differ between runs that saw
    /// different rejected samples), in order.
    outputs: Vec<Vec<u8>>,
    /// CDR of every service reply, in order.
    replies: Vec<Vec<u8>>,
    /// Per sample step: whether `process` returned Ok.
    accepted: Vec<bool>,
    diagnostics: Vec<Vec<u8>>,
    /// A stamp jump may have been pending when a rejected sample arrived.
    jumps: bool,
}

/// The invariants on the outputs of one run, with state carried across calls.
struct Checker {
    joints: Vec<String>,
    nq: Option<usize>,
    links: Option<usize>,
    last_derivatives_ns: Option<i64>,
    delivered: u64,
}

/// The messages emitted for one stamp: derivatives, then (with a model) energies and torques,
/// then the JointState.
struct Group {
    stamp_ns: i64,
    finite: bool,
    energies: bool,
    torques: bool,
}

impl Checker {
    fn check(&mut self, pipeline: &Pipeline, new: &[Output]) {
        if self.joints.is_empty() {
            self.joints = pipeline.joint_names().to_vec();
        }
        let n = self.joints.len();
        self.delivered += new.len() as u64;
        let mut group: Option<Group> = None;
        for output in new {
            let stamp = output.stamp_ns();
            let in_group = |group: &Option<Group>, what: &str| match group {
                Some(g) => assert_eq!(g.stamp_ns, stamp, "{what} stamped like its derivatives"),
                None => panic!("{what} without derivatives before it"),
            };
            match output {
                Output::Derivatives(m) => {
                    assert!(
                        group.is_none(),
                        "derivatives before the previous JointState"
                    );
                    assert_eq!(m.name, self.joints, "derivatives: names");
                    let arrays = [
                        ("position", &m.position),
                        ("velocity", &m.velocity),
                        ("acceleration", &m.acceleration),
                        ("jerk", &m.jerk),
                        ("snap", &m.snap),
                        ("crackle", &m.crackle),
                    ];
                    for (what, v) in arrays {
                        assert_eq!(v.len(), n, "derivatives: {what} length");
                    }
                    if let Some(previous) = self.last_derivatives_ns {
                        assert!(
                            stamp > previous,
                            "derivative stamps must strictly increase: {stamp} after {previous}"
                        );
                    }
                    self.last_derivatives_ns = Some(stamp);
                    group = Some(Group {
                        stamp_ns: stamp,
                        finite: arrays.iter().all(|(_, v)| v.iter().all(|x| x.is_finite())),
                        energies: false,
                        torques: false,
                    });
                }
                Output::Energies(m) => {
                    in_group(&group, "energies");
                    let links = self.links.expect("energies only with a model");
                    assert_eq!(m.link_name.len(), links, "energies: links");
                    for v in [
                        &m.kinetic_per_link,
                        &m.first_order_per_link,
                        &m.second_order_per_link,
                        &m.third_order_per_link,
                    ] {
                        assert_eq!(v.len(), links, "energies: per-link length");
                    }
                    if let Some(g) = group.as_mut() {
                        g.energies = true;
                    }
                }
                Output::Torques(m) => {
                    in_group(&group, "torques");
                    assert_eq!(m.name, self.joints, "torques: names");
                    let nq = self.nq.expect("torques only with a model");
                    assert_eq!(nq, n, "the model's coordinates are the tracked joints");
                    for v in [
                        &m.effort,
                        &m.effort_first_derivative,
                        &m.effort_second_derivative,
                    ] {
                        assert_eq!(v.len(), n, "torques: length");
                    }
                    if let Some(g) = group.as_mut() {
                        g.torques = true;
                    }
                }
                Output::JointState(m) => {
                    in_group(&group, "joint_state");
                    let Some(g) = group.take() else { continue };
                    assert_eq!(m.name, self.joints, "joint_state: names");
                    assert_eq!(m.position.len(), n, "joint_state: position length");
                    assert_eq!(m.velocity.len(), n, "joint_state: velocity length");
                    if self.nq.is_some() {
                        assert_eq!(g.energies, g.torques, "energies and torques come together");
                        // The dynamics may refuse a state only if it is not finite (derivatives
                        // of absurd but finite inputs such as 1e300 overflow).
                        assert!(
                            g.torques || !g.finite,
                            "no torques for a finite state at {stamp} ns"
                        );
                        let effort = if g.torques { n } else { 0 };
                        assert_eq!(m.effort.len(), effort, "joint_state: effort length");
                    } else {
                        assert!(
                            !g.energies && !g.torques,
                            "dynamics outputs without a model"
                        );
                        assert!(m.effort.is_empty(), "joint_state: effort without a model");
                    }
                }
                Output::Segments(m) => {
                    assert!(group.is_none(), "segments inside a derivatives group");
                    assert!(!m.segments.is_empty(), "no empty SegmentArray");
                    for s in &m.segments {
                        assert!(
                            self.joints.contains(&s.joint),
                            "segment of unknown joint {}",
                            s.joint
                        );
                    }
                }
                Output::Diagnostics(m) => {
                    assert!(group.is_none(), "diagnostics inside a derivatives group");
                    assert_eq!(m.status.len(), 1);
                }
            }
        }
        assert!(group.is_none(), "derivatives without their JointState");
    }
}

/// Runs the scenario; `only` = per sample step whether to send it (None: all).
fn run(scenario: &Scenario, only: Option<&[bool]>) -> Option<Record> {
    let config = config(&scenario.setup);
    let model = scenario.setup.with_model.then(|| two_tr().clone());
    let links = model.as_ref().map(|m| m.bodies().len());
    let nq = model.as_ref().map(|m| m.nq());
    let mut pipeline = match Pipeline::new(&config, model) {
        Ok(p) => p,
        // Some window/end-condition combinations are refused up front: fine.
        Err(_) => return None,
    };
    let mut checker = Checker {
        joints: Vec::new(),
        nq,
        links,
        last_derivatives_ns: None,
        delivered: 0,
    };
    let mut record = Record::default();
    let mut out = Vec::new();
    let mut newest_ns: i64 = 1_700_000_000 * 1_000_000_000;
    let mut frame = 0u32;
    let mut samples_sent = 0u64;
    let mut sample_index = 0usize;
    let max_gap_ns = (config.input_max_gap_s * 1e9) as i64;
    let mut last_ok_ns: Option<i64> = None;
    for step in &scenario.steps {
        out.clear();
        match step {
            Step::Sample(sample) => {
                let index = sample_index;
                sample_index += 1;
                let stamp = match sample.stamp {
                    StampStep::Regular => time(newest_ns + NS_PER_MS),
                    StampStep::ForwardMicros(us) => time(newest_ns + i64::from(us) * 1_000),
                    StampStep::BackwardMicros(us) => time(newest_ns - i64::from(us) * 1_000),
                    StampStep::JumpMillis(ms) => time(newest_ns + i64::from(ms) * NS_PER_MS),
                    StampStep::Raw { sec, nanosec } => Time { sec, nanosec },
                };
                if sample.new_frame {
                    frame += 1;
                }
                // The harness's clock follows what it sent, valid or not (as a sensor's would).
                newest_ns = stamp
                    .as_nanos()
                    .clamp(0, i64::from(i32::MAX) * 1_000_000_000);
                if only.is_some_and(|keep| !keep[index]) {
                    continue;
                }
                let message = sample_message(sample, stamp.clone(), &format!("frame{frame}"));
                let before = pipeline.counters().clone();
                samples_sent += 1;
                let result = pipeline.process(&message, &mut out);
                match &result {
                    Err(rejection) => {
                        let reason = rejection.reason();
                        assert_eq!(
                            pipeline.counters().rejected_by(reason),
                            before.rejected_by(reason) + 1,
                            "rejection {rejection} counted under {reason}"
                        );
                    }
                    Ok(()) => {
                        let stamp_ns = stamp.as_nanos();
                        if last_ok_ns.is_some_and(|last| stamp_ns - last > max_gap_ns) {
                            record.jumps = true;
                        }
                        last_ok_ns = Some(stamp_ns);
                    }
                }
                record.accepted.push(result.is_ok());
            }
            Step::Evaluate(stamps) => {
                let request = Evaluate_Request {
                    stamps: stamps
                        .iter()
                        .take(64)
                        .map(|s| stamp_of(s, newest_ns))
                        .collect(),
                };
                evaluate(&pipeline, &request, &checker, &mut record);
            }
            Step::EvaluateMany(count) => {
                let request = Evaluate_Request {
                    stamps: (0..i64::from(*count))
                        .map(|k| time(newest_ns - k * 1_000))
                        .collect(),
                };
                evaluate(&pipeline, &request, &checker, &mut record);
            }
            Step::GetSegments { joints, start, end } => {
                let request = GetSegments_Request {
                    joints: joints.iter().take(8).map(NameRef::name).collect(),
                    start: stamp_of(start, newest_ns),
                    end: stamp_of(end, newest_ns),
                };
                let reply = pipeline.get_segments(&request);
                let encoded = bytes(&reply);
                if reply.success {
                    assert!(
                        encoded.len() <= MAX_REPLY_BYTES,
                        "get_segments reply of {} bytes",
                        encoded.len()
                    );
                    for s in &reply.segments {
                        assert!(pipeline.joint_names().contains(&s.joint));
                    }
                }
                record.replies.push(encoded);
            }
            Step::Reset {
                names,
                position,
                velocity,
            } => {
                let request = Reset_Request {
                    name: names.iter().take(8).map(NameRef::name).collect(),
                    position: position.iter().take(8).map(|v| v.get()).collect(),
                    velocity: velocity.iter().take(8).map(|v| v.get()).collect(),
                };
                let reply = pipeline.reset(&request);
                record.replies.push(bytes(&reply));
                // Its outputs come with the next process/finish.
                continue;
            }
            Step::Finish => pipeline.finish(&mut out),
        }
        checker.check(&pipeline, &out);
        keep(&out, &mut record);
    }
    out.clear();
    pipeline.finish(&mut out);
    checker.check(&pipeline, &out);
    keep(&out, &mut record);

    let counters = pipeline.counters();
    assert_eq!(counters.outputs, checker.delivered, "the outputs counter");
    if counters.rejected_by("fit_error") == 0 {
        // A sample in the smoothing block counts as accepted and may be refused by the fit
        // later (then it counts twice); otherwise each sample is exactly one of the two.
        assert_eq!(
            counters.accepted + counters.rejected_total(),
            samples_sent,
            "every sample accepted or rejected: {counters:?}"
        );
    }
    Some(record)
}

fn evaluate(
    pipeline: &Pipeline,
    request: &Evaluate_Request,
    checker: &Checker,
    record: &mut Record,
) {
    let reply = pipeline.evaluate(request);
    let encoded = bytes(&reply);
    if reply.success {
        assert!(
            encoded.len() <= MAX_REPLY_BYTES,
            "evaluate reply of {} bytes",
            encoded.len()
        );
        assert_eq!(reply.derivatives.len(), request.stamps.len());
        let n = pipeline.joint_names().len();
        for d in &reply.derivatives {
            assert_eq!(d.position.len(), n);
            assert_eq!(d.crackle.len(), n);
        }
        let with_model = checker.nq.is_some();
        let expected = if with_model { request.stamps.len() } else { 0 };
        assert_eq!(reply.energies.len(), expected);
        assert_eq!(reply.torques.len(), expected);
    } else {
        assert!(!reply.message.is_empty(), "a refusal says why");
    }
    record.replies.push(encoded);
}

fn keep(out: &[Output], record: &mut Record) {
    for output in out {
        match output {
            Output::Diagnostics(_) => record.diagnostics.push(output_bytes(output)),
            _ => record.outputs.push(output_bytes(output)),
        }
    }
}

fuzz_target!(|scenario: Scenario| {
    let Some(first) = run(&scenario, None) else {
        return;
    };
    let again = run(&scenario, None).expect("the same configuration builds twice");
    assert!(first == again, "the same input gave different outputs");

    let rejected_any = first.accepted.iter().any(|ok| !ok);
    if rejected_any && !first.jumps {
        let clean = run(&scenario, Some(&first.accepted)).expect("builds");
        assert!(
            clean.outputs == first.outputs,
            "rejected samples changed the outputs ({} vs {} outputs)",
            first.outputs.len(),
            clean.outputs.len()
        );
        assert!(
            clean.replies == first.replies,
            "rejected samples changed a service reply"
        );
    }
});
