//! hodyn's parameters: one table of names, types, defaults and descriptions, read from ROS 2
//! parameter files and `-p name:=value` overrides into a typed [`HodynConfig`].
//!
//! The same table serves the live node's parameter services, the launch-config check and the
//! README's parameter reference, so a name exists in exactly one place.

pub mod params_file;

use std::fmt;

use crate::spline::smoothing::Smoothing;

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
        name: "input.qos",
        default: || ParameterValue::String("sensor_data".into()),
        description: "sensor_data (best effort, keep last 5) | reliable (keep last 3000 = 0.3 s at 10 kHz, for loss-free links)",
        read_only: true,
    },
    ParameterSpec {
        name: "input.wait",
        default: || ParameterValue::String("block".into()),
        description: "how the input thread waits for samples: block (sleeps until one arrives) | spin (polls without sleeping: ~20-40 us lower latency on an idle machine, costs one whole core; for an isolated core)",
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

/// Condition at one end of the spline, as the parameters spell it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EndKind {
    Jerk,
    Snap,
    NotAKnot,
}

impl std::str::FromStr for EndKind {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "jerk" => Ok(EndKind::Jerk),
            "snap" => Ok(EndKind::Snap),
            "not-a-knot" => Ok(EndKind::NotAKnot),
            other => Err(format!("`{other}` is not one of jerk, snap, not-a-knot")),
        }
    }
}

/// QoS of the input subscription.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputQos {
    SensorData,
    Reliable,
}

/// How the live node's input thread waits for the next sample (`input.wait`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputWait {
    /// Sleep in the kernel until the DDS reader signals a sample.
    Block,
    /// Poll the reader without sleeping: saves the thread wake-up, burns one core.
    Spin,
}

/// The typed parameters. Built only through [`HodynConfig::from_parameters`], which checks them.
#[derive(Clone, Debug, PartialEq)]
pub struct HodynConfig {
    pub robot_description_file: String,
    pub robot_description: String,
    pub joints: Vec<String>,
    pub gravity: [f64; 3],
    pub spline_start: EndKind,
    pub spline_start_value: f64,
    pub spline_leading_edge: EndKind,
    pub spline_lag_samples: usize,
    pub spline_settle_tolerance: f64,
    pub spline_window: usize,
    /// The smoothing setting as written: `off`, `auto`, `gcv` or a σ.
    pub spline_smoothing: String,
    pub initial_position: Vec<f64>,
    pub initial_velocity: Vec<f64>,
    pub input_qos: InputQos,
    pub input_wait: InputWait,
    pub input_max_gap_s: f64,
    /// Bound on |sample| (rad/s² or m/s²); beyond it a sample is rejected (`out_of_range`).
    pub input_max_abs_acceleration: f64,
    pub output_rate_hz: f64,
    pub record_path: String,
}

/// A parameter that is unknown, has the wrong type or an invalid value; names it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter `{name}`: {message}")]
pub struct ParameterError {
    pub name: String,
    pub message: String,
}

impl ParameterError {
    fn new(name: &str, message: impl Into<String>) -> Self {
        ParameterError {
            name: name.to_owned(),
            message: message.into(),
        }
    }
}

impl Default for HodynConfig {
    fn default() -> Self {
        // The defaults of the table are valid by construction (tested below).
        match HodynConfig::from_parameters(std::iter::empty()) {
            Ok(config) => config,
            Err(err) => unreachable!("the parameter table's defaults are invalid: {err}"),
        }
    }
}

impl HodynConfig {
    /// Builds the configuration from (name, value) pairs over the table's defaults; later pairs
    /// override earlier ones. Unknown names are errors (a typo must not pass silently).
    pub fn from_parameters<'a>(
        values: impl IntoIterator<Item = (&'a str, &'a ParameterValue)>,
    ) -> Result<Self, ParameterError> {
        let mut all: Vec<(&str, ParameterValue)> =
            PARAMETERS.iter().map(|p| (p.name, (p.default)())).collect();
        for (name, value) in values {
            let Some(slot) = all.iter_mut().find(|(n, _)| *n == name) else {
                if name == "use_sim_time" {
                    continue; // a standard node parameter, handled by the ROS adapter
                }
                return Err(ParameterError::new(
                    name,
                    "unknown parameter (see `hodyn serve --help` for the list)",
                ));
            };
            slot.1 = value.clone();
        }
        let get = |name: &str| -> &ParameterValue {
            // Every name asked for below is in the table, so the lookup cannot fail.
            all.iter()
                .find(|(n, _)| *n == name)
                .map(|(_, v)| v)
                .unwrap_or_else(|| unreachable!("{name}"))
        };
        let string = |name: &str| match get(name) {
            ParameterValue::String(s) => Ok(s.clone()),
            other => Err(ParameterError::new(
                name,
                format!("expected a string, got {} {other}", other.type_name()),
            )),
        };
        let double = |name: &str| match get(name) {
            ParameterValue::Double(v) => Ok(*v),
            ParameterValue::Integer(v) => Ok(*v as f64),
            other => Err(ParameterError::new(
                name,
                format!("expected a double, got {} {other}", other.type_name()),
            )),
        };
        let doubles = |name: &str| match get(name) {
            ParameterValue::DoubleArray(v) => Ok(v.clone()),
            ParameterValue::IntegerArray(v) => Ok(v.iter().map(|&i| i as f64).collect()),
            ParameterValue::StringArray(v) if v.is_empty() => Ok(Vec::new()),
            other => Err(ParameterError::new(
                name,
                format!("expected a double array, got {} {other}", other.type_name()),
            )),
        };
        let count = |name: &str, min: i64| match get(name) {
            ParameterValue::Integer(v) if *v >= min => Ok(*v as usize),
            ParameterValue::Integer(v) => Err(ParameterError::new(
                name,
                format!("must be at least {min}, got {v}"),
            )),
            other => Err(ParameterError::new(
                name,
                format!("expected an integer, got {} {other}", other.type_name()),
            )),
        };
        let end = |name: &str| {
            string(name)?
                .parse::<EndKind>()
                .map_err(|m| ParameterError::new(name, m))
        };
        let finite = |name: &str, v: f64| {
            if v.is_finite() {
                Ok(v)
            } else {
                Err(ParameterError::new(
                    name,
                    format!("must be finite, got {v}"),
                ))
            }
        };
        let positive = |name: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(v)
            } else {
                Err(ParameterError::new(
                    name,
                    format!("must be positive, got {v}"),
                ))
            }
        };

        let gravity = doubles("gravity")?;
        let gravity: [f64; 3] = gravity.as_slice().try_into().map_err(|_| {
            ParameterError::new(
                "gravity",
                format!("expected 3 values [gx, gy, gz], got {}", gravity.len()),
            )
        })?;
        for g in gravity {
            finite("gravity", g)?;
        }
        let joints = match get("joints") {
            ParameterValue::StringArray(v) => v.clone(),
            other => {
                return Err(ParameterError::new(
                    "joints",
                    format!("expected a string array, got {} {other}", other.type_name()),
                ));
            }
        };
        if let Some(dup) = joints
            .iter()
            .enumerate()
            .find_map(|(i, j)| joints[..i].contains(j).then_some(j))
        {
            return Err(ParameterError::new(
                "joints",
                format!("joint `{dup}` is listed twice"),
            ));
        }
        let smoothing = string("spline.smoothing")?;
        // The one parser of this spelling: `hodyn fit --smoothing` and the pipeline use it too.
        if let Err(e) = smoothing.parse::<Smoothing>() {
            return Err(ParameterError::new(
                "spline.smoothing",
                format!("`{smoothing}`: {e}"),
            ));
        }
        let input_qos = match string("input.qos")?.as_str() {
            "sensor_data" => InputQos::SensorData,
            "reliable" => InputQos::Reliable,
            other => {
                return Err(ParameterError::new(
                    "input.qos",
                    format!("`{other}` is not sensor_data or reliable"),
                ));
            }
        };
        let input_wait = match string("input.wait")?.as_str() {
            "block" => InputWait::Block,
            "spin" => InputWait::Spin,
            other => {
                return Err(ParameterError::new(
                    "input.wait",
                    format!("`{other}` is not block or spin"),
                ));
            }
        };
        let initial_position = doubles("initial.position")?;
        let initial_velocity = doubles("initial.velocity")?;
        for (name, values) in [
            ("initial.position", &initial_position),
            ("initial.velocity", &initial_velocity),
        ] {
            for &v in values {
                finite(name, v)?;
            }
            if !joints.is_empty() && !values.is_empty() && values.len() != joints.len() {
                return Err(ParameterError::new(
                    name,
                    format!(
                        "has {} values but `joints` names {} joints",
                        values.len(),
                        joints.len()
                    ),
                ));
            }
        }
        let output_rate_hz = double("output.rate_hz")?;
        if !(output_rate_hz >= 0.0 && output_rate_hz.is_finite()) {
            return Err(ParameterError::new(
                "output.rate_hz",
                format!("must be 0 or positive, got {output_rate_hz}"),
            ));
        }
        let settle = double("spline.settle_tolerance")?;
        if !(settle > 0.0 && settle < 1.0) {
            return Err(ParameterError::new(
                "spline.settle_tolerance",
                format!("must lie in (0, 1), got {settle}"),
            ));
        }
        Ok(HodynConfig {
            robot_description_file: string("robot_description_file")?,
            robot_description: string("robot_description")?,
            joints,
            gravity,
            spline_start: end("spline.start")?,
            spline_start_value: finite("spline.start_value", double("spline.start_value")?)?,
            spline_leading_edge: end("spline.leading_edge")?,
            spline_lag_samples: count("spline.lag_samples", 0)?,
            spline_settle_tolerance: settle,
            spline_window: count("spline.window", 1)?,
            spline_smoothing: smoothing,
            initial_position,
            initial_velocity,
            input_qos,
            input_wait,
            input_max_gap_s: positive("input.max_gap", double("input.max_gap")?)?,
            input_max_abs_acceleration: positive(
                "input.max_abs_acceleration",
                double("input.max_abs_acceleration")?,
            )?,
            output_rate_hz,
            record_path: string("record.path")?,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_design() {
        let c = HodynConfig::default();
        assert_eq!(c.spline_lag_samples, 1);
        assert_eq!(c.spline_leading_edge, EndKind::NotAKnot);
        assert_eq!(c.spline_start, EndKind::Jerk);
        assert_eq!(c.gravity, [0.0, 0.0, -9.81]);
        assert_eq!(c.input_qos, InputQos::SensorData);
        assert_eq!(c.input_wait, InputWait::Block);
        assert_eq!(c.output_rate_hz, 0.0);
    }

    #[test]
    fn bad_values_name_the_parameter() {
        let cases: Vec<(&str, ParameterValue, &str)> = vec![
            (
                "spline.lag_samples",
                ParameterValue::Integer(-1),
                "at least 0",
            ),
            (
                "spline.start",
                ParameterValue::String("clamped".into()),
                "not one of",
            ),
            (
                "gravity",
                ParameterValue::DoubleArray(vec![0.0, 1.0]),
                "3 values",
            ),
            (
                "spline.smoothing",
                ParameterValue::String("-2".into()),
                "noise",
            ),
            (
                "input.qos",
                ParameterValue::String("best".into()),
                "sensor_data",
            ),
            (
                "input.wait",
                ParameterValue::String("busy".into()),
                "block or spin",
            ),
            ("spline.window", ParameterValue::Double(3.0), "integer"),
            ("no.such", ParameterValue::Bool(true), "unknown"),
        ];
        for (name, value, needle) in cases {
            let err = HodynConfig::from_parameters([(name, &value)]).unwrap_err();
            assert_eq!(err.name, name);
            assert!(err.to_string().contains(needle), "{name}: {err}");
        }
    }

    /// `spline.smoothing` accepts exactly what `hodyn fit --smoothing` accepts (one parser).
    #[test]
    fn smoothing_parameter_takes_the_cli_spellings() {
        let spellings = [
            ("off", true),
            ("auto", true),
            ("gcv", true),
            ("GCV", true),
            ("0.05", true),
            (" 2 ", true),
            ("lambda=0.5", true),
            ("lambda=0", true),
            ("lambda=1e-9", true),
            ("lambda=-1", false),
            ("lambda=inf", false),
            ("lambda=", false),
            ("-2", false),
            ("0", false),
            ("NaN", false),
            ("", false),
            ("smooth", false),
        ];
        for (spelling, valid) in spellings {
            let value = ParameterValue::String(spelling.into());
            let from_parameter = HodynConfig::from_parameters([("spline.smoothing", &value)]);
            let from_cli = spelling.parse::<Smoothing>();
            assert_eq!(from_cli.is_ok(), valid, "`{spelling}` on the command line");
            assert_eq!(
                from_parameter.is_ok(),
                valid,
                "`{spelling}` as spline.smoothing: {:?}",
                from_parameter.err()
            );
            if let Err(err) = from_parameter {
                assert_eq!(err.name, "spline.smoothing");
                let cli_message = from_cli.unwrap_err().to_string();
                assert!(err.to_string().contains(&cli_message), "{err}");
            }
        }
        let lambda = ParameterValue::String("lambda=0.5".into());
        let config = HodynConfig::from_parameters([("spline.smoothing", &lambda)]).unwrap();
        assert_eq!(
            config.spline_smoothing.parse::<Smoothing>().unwrap(),
            Smoothing::Lambda(0.5)
        );
    }

    #[test]
    fn initial_state_must_match_joints() {
        let joints = ParameterValue::StringArray(vec!["a".into(), "b".into()]);
        let position = ParameterValue::DoubleArray(vec![1.0]);
        let err =
            HodynConfig::from_parameters([("joints", &joints), ("initial.position", &position)])
                .unwrap_err();
        assert_eq!(err.name, "initial.position");
    }
}
