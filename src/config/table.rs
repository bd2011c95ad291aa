//! The parameter table: every name hodyn knows, with its type (by its default), default,
//! description and whether it can change at run time.

use std::fmt;

/// A ROS 2 parameter value (the variants of rcl_interfaces/ParameterValue that hodyn uses).
#[derive(Clone, Debug, PartialEq)]
pub enum ParameterValue {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
    BoolArray(Vec<bool>),
    IntegerArray(Vec<i64>),
    DoubleArray(Vec<f64>),
    StringArray(Vec<String>),
}

impl ParameterValue {
    pub fn type_name(&self) -> &'static str {
        match self {
            ParameterValue::Bool(_) => "bool",
            ParameterValue::Integer(_) => "integer",
            ParameterValue::Double(_) => "double",
            ParameterValue::String(_) => "string",
            ParameterValue::BoolArray(_) => "bool array",
            ParameterValue::IntegerArray(_) => "integer array",
            ParameterValue::DoubleArray(_) => "double array",
            ParameterValue::StringArray(_) => "string array",
        }
    }
}

impl fmt::Display for ParameterValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParameterValue::Bool(v) => write!(f, "{v}"),
            ParameterValue::Integer(v) => write!(f, "{v}"),
            ParameterValue::Double(v) => write!(f, "{v:?}"),
            ParameterValue::String(v) => write!(f, "{v:?}"),
            ParameterValue::BoolArray(v) => write!(f, "{v:?}"),
            ParameterValue::IntegerArray(v) => write!(f, "{v:?}"),
            ParameterValue::DoubleArray(v) => write!(f, "{v:?}"),
            ParameterValue::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// One entry of the parameter table.
pub struct ParameterSpec {
    pub name: &'static str,
    pub default: fn() -> ParameterValue,
    pub description: &'static str,
    /// Whether the live node accepts a new value while running.
    pub read_only: bool,
}

/// Every parameter hodyn knows, in the order of the README table.
pub const PARAMETERS: &[ParameterSpec] = &[
    ParameterSpec {
        name: "robot_description_file",
        default: || ParameterValue::String(String::new()),
        description: "URDF file of the robot; empty: use `robot_description` or run spline-only",
        read_only: true,
    },
    ParameterSpec {
        name: "robot_description",
        default: || ParameterValue::String(String::new()),
        description: "URDF text of the robot (as robot_state_publisher serves it)",
        read_only: true,
    },
    ParameterSpec {
        name: "joints",
        default: || ParameterValue::StringArray(Vec::new()),
        description: "joint names in output order; empty: the model's movable joints, else the first message's",
        read_only: true,
    },
    ParameterSpec {
        name: "gravity",
        default: || ParameterValue::DoubleArray(vec![0.0, 0.0, -9.81]),
        description: "gravity in the URDF world frame, m/s^2",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.start",
        default: || ParameterValue::String("jerk".into()),
        description: "condition at the first knot: jerk | snap | not-a-knot",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.start_value",
        default: || ParameterValue::Double(0.0),
        description: "value of the start condition (jerk in rad/s^3 or snap in rad/s^4); 0 = rest-to-rest start",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.leading_edge",
        default: || ParameterValue::String("not-a-knot".into()),
        description: "condition at the newest knot: not-a-knot | snap (natural, 0) | jerk (0)",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.lag_samples",
        default: || ParameterValue::Integer(1),
        description: "outputs are stamped this many samples behind the newest (0 = zero lag, biased snap)",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.settle_tolerance",
        default: || ParameterValue::Double(1e-10),
        description: "a segment settles when later samples can move it by at most this (relative)",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.window",
        default: || ParameterValue::Integer(1024),
        description: "settled segments kept per joint for ~/evaluate and ~/get_segments",
        read_only: true,
    },
    ParameterSpec {
        name: "spline.smoothing",
        default: || ParameterValue::String("off".into()),
        description: "off | auto | gcv | lambda=V | SIGMA (acceleration noise, rad/s^2): smoothing spline instead of interpolation",
        read_only: true,
    },
    ParameterSpec {
        name: "initial.position",
        default: || ParameterValue::DoubleArray(Vec::new()),
        description: "joint positions at the first sample, in `joints` order; empty: zeros",
        read_only: true,
    },
    ParameterSpec {
        name: "initial.velocity",
        default: || ParameterValue::DoubleArray(Vec::new()),
        description: "joint velocities at the first sample, in `joints` order; empty: zeros",
        read_only: true,
    },
    ParameterSpec {
        name: "input.type",
        default: || ParameterValue::String("joint_accelerations".into()),
        description: "input message: joint_accelerations (hodyn_msgs/JointAccelerations, the acceleration spline) | joint_states (sensor_msgs/JointState encoder positions and velocities, the position estimator)",
        read_only: true,
    },
    ParameterSpec {
        name: "input.topic",
        default: || ParameterValue::String(String::new()),
        description: "input topic; empty: joint_accelerations (in the node's namespace) or /joint_states, by input.type",
        read_only: true,
    },
    ParameterSpec {
        name: "input.stamp_fallback",
        default: || ParameterValue::Bool(false),
        description: "joint_states: a sample with a zero header.stamp takes its receive (or, in replay, log) time instead of being rejected as zero_stamp; warned once",
        read_only: true,
    },
    ParameterSpec {
        name: "position.noise",
        default: || ParameterValue::String("auto".into()),
        description: "joint_states: sigma of the positions (rad or m), or auto: estimated per joint from the first 64 samples",
        read_only: true,
    },
    ParameterSpec {
        name: "position.resolution_bits",
        default: || ParameterValue::Integer(0),
        description: "joint_states: instead of position.noise, a revolute encoder's resolution: sigma = 2 pi / 2^bits / sqrt(12); 0 = not given",
        read_only: true,
    },
    ParameterSpec {
        name: "position.bandwidth_hz",
        default: || ParameterValue::Double(16.0),
        description: "joint_states: cutoff of the smoothing spline (Hz); higher follows faster motion, lower suppresses more encoder noise; kept below 0.4 x the sample rate",
        read_only: true,
    },
    ParameterSpec {
        name: "position.use_velocity",
        default: || ParameterValue::String("auto".into()),
        description: "joint_states: fit the velocities too: auto (when the first message carries them) | true | false",
        read_only: true,
    },
    ParameterSpec {
        name: "velocity.noise",
        default: || ParameterValue::Double(1e-3),
        description: "joint_states: sigma of the velocities (rad/s or m/s), when they are used",
        read_only: true,
    },
    ParameterSpec {
        name: "position.lag",
        default: || ParameterValue::String("auto".into()),
        description: "joint_states: outputs and segments (final) this far behind the newest sample: auto (2.5 / position.bandwidth_hz) | seconds (0.16, 160 ms) | N samples",
        read_only: true,
    },
    ParameterSpec {
        name: "input.qos",
        default: || ParameterValue::String("sensor_data".into()),
        description: "sensor_data (best effort, keep last 5) | reliable (keep last 3000 = 0.3 s at 10 kHz, for loss-free links)",
        read_only: true,
    },
    ParameterSpec {
        name: "input.wait",
        default: || ParameterValue::String("adaptive".into()),
        description: "how the input thread waits for samples: block (sleeps until one arrives) | adaptive (sleeps, but wakes shortly before the next sample is due, from the recent arrivals, and polls until it comes; irregular input falls back to block) | spin (polls without sleeping, costs one whole core; for an isolated core); latency and CPU of each: docs/benchmarks.md#live-latency",
        read_only: true,
    },
    ParameterSpec {
        name: "input.max_gap",
        default: || ParameterValue::Double(0.5),
        description: "a gap between samples longer than this (s) restarts the fit, carrying q and q'",
        read_only: false,
    },
    ParameterSpec {
        name: "input.max_abs_acceleration",
        default: || ParameterValue::Double(1e6),
        description: "samples with |acceleration| above this (rad/s^2 or m/s^2) are rejected as out_of_range",
        read_only: true,
    },
    ParameterSpec {
        name: "output.rate_hz",
        default: || ParameterValue::Double(0.0),
        description: "0: one output per input sample; > 0: outputs on a fixed time grid at this rate",
        read_only: true,
    },
    ParameterSpec {
        name: "record.path",
        default: || ParameterValue::String(String::new()),
        description: "record inputs and outputs to this MCAP file; empty: no recording",
        read_only: true,
    },
];

/// Looks a parameter up in the table.
pub fn spec(name: &str) -> Option<&'static ParameterSpec> {
    PARAMETERS.iter().find(|p| p.name == name)
}
