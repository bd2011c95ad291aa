//! hodyn's parameters: one table of names, types, defaults and descriptions, read from ROS 2
//! parameter files and `-p name:=value` overrides into a typed [`HodynConfig`].
//!
//! The same table serves the live node's parameter services, the launch-config check and the
//! README's parameter reference, so a name exists in exactly one place.

pub mod params_file;
pub mod position;
mod table;
#[cfg(test)]
mod tests;

pub use position::{PositionLag, PositionNoise, PositionSettings, UseVelocity};
pub use table::{PARAMETERS, ParameterSpec, ParameterValue, spec};

use crate::spline::smoothing::Smoothing;

/// Condition at one end of the spline, as the parameters spell it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EndKind {
    Jerk,
    Snap,
    NotAKnot,
}

/// A spelling of [`EndKind`] that is none of `jerk`, `snap`, `not-a-knot`.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("`{0}` is not one of jerk, snap, not-a-knot")]
pub struct UnknownEndKind(pub String);

impl std::str::FromStr for EndKind {
    type Err = UnknownEndKind;
    fn from_str(s: &str) -> Result<Self, UnknownEndKind> {
        match s {
            "jerk" => Ok(EndKind::Jerk),
            "snap" => Ok(EndKind::Snap),
            "not-a-knot" => Ok(EndKind::NotAKnot),
            other => Err(UnknownEndKind(other.to_owned())),
        }
    }
}

/// QoS of the input subscription.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputQos {
    SensorData,
    Reliable,
}

/// The input message type (`input.type`): accelerations fitted by the acceleration spline, or
/// encoder positions (and velocities) fitted by the position estimator.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputType {
    /// `hodyn_msgs/msg/JointAccelerations`.
    JointAccelerations,
    /// `sensor_msgs/msg/JointState` (position, optionally velocity).
    JointStates,
}

impl InputType {
    /// The spelling of `input.type`.
    pub fn name(self) -> &'static str {
        match self {
            Self::JointAccelerations => "joint_accelerations",
            Self::JointStates => "joint_states",
        }
    }

    /// The ROS message type name (`package/msg/Type`).
    pub fn message_type(self) -> &'static str {
        match self {
            Self::JointAccelerations => "hodyn_msgs/msg/JointAccelerations",
            Self::JointStates => "sensor_msgs/msg/JointState",
        }
    }

    /// The input topic when `input.topic` is empty: relative to the node's namespace for the
    /// node's own message, the absolute `/joint_states` that robot drivers publish.
    pub fn default_topic(self) -> &'static str {
        match self {
            Self::JointAccelerations => "joint_accelerations",
            Self::JointStates => "/joint_states",
        }
    }
}

/// How the live node's input thread waits for the next sample (`input.wait`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputWait {
    /// Sleep in the kernel until the DDS reader signals a sample.
    Block,
    /// Poll the reader without sleeping: saves the thread wake-up, burns one core.
    Spin,
    /// Sleep, but wake shortly before the next sample is due (from the recent arrivals) and
    /// poll until it is in: most of the wake-up saved, a fraction of a core spent.
    Adaptive,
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
    /// `input.type`: which message the node subscribes to and replay reads.
    pub input_type: InputType,
    /// `input.topic` as given (empty: by type, see [`HodynConfig::input_topic`]).
    pub input_topic: String,
    pub input_qos: InputQos,
    pub input_wait: InputWait,
    pub input_max_gap_s: f64,
    /// Bound on |sample| (rad/s² or m/s²); beyond it a sample is rejected (`out_of_range`).
    pub input_max_abs_acceleration: f64,
    pub output_rate_hz: f64,
    pub record_path: String,
    /// The position estimator's settings (`input.type: joint_states`).
    pub position: PositionSettings,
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
        let v = Values(all);

        let gravity = v.doubles("gravity")?;
        let gravity: [f64; 3] = gravity.as_slice().try_into().map_err(|_| {
            ParameterError::new(
                "gravity",
                format!("expected 3 values [gx, gy, gz], got {}", gravity.len()),
            )
        })?;
        for g in gravity {
            finite("gravity", g)?;
        }
        let joints = v.joints()?;
        let smoothing = v.string("spline.smoothing")?;
        // The one parser of this spelling: `hodyn fit --smoothing` and the pipeline use it too.
        if let Err(e) = smoothing.parse::<Smoothing>() {
            return Err(ParameterError::new(
                "spline.smoothing",
                format!("`{smoothing}`: {e}"),
            ));
        }
        let input_qos = v.choice(
            "input.qos",
            &[
                ("sensor_data", InputQos::SensorData),
                ("reliable", InputQos::Reliable),
            ],
        )?;
        let input_type = v.choice(
            "input.type",
            &[
                ("joint_accelerations", InputType::JointAccelerations),
                ("joint_states", InputType::JointStates),
            ],
        )?;
        let input_wait = v.choice(
            "input.wait",
            &[
                ("block", InputWait::Block),
                ("spin", InputWait::Spin),
                ("adaptive", InputWait::Adaptive),
            ],
        )?;
        let initial_position = v.initial_state("initial.position", joints.len())?;
        let initial_velocity = v.initial_state("initial.velocity", joints.len())?;
        let output_rate_hz = v.double("output.rate_hz")?;
        if !(output_rate_hz >= 0.0 && output_rate_hz.is_finite()) {
            return Err(ParameterError::new(
                "output.rate_hz",
                format!("must be 0 or positive, got {output_rate_hz}"),
            ));
        }
        let settle = v.double("spline.settle_tolerance")?;
        if !(settle > 0.0 && settle < 1.0) {
            return Err(ParameterError::new(
                "spline.settle_tolerance",
                format!("must lie in (0, 1), got {settle}"),
            ));
        }
        Ok(HodynConfig {
            robot_description_file: v.string("robot_description_file")?,
            robot_description: v.string("robot_description")?,
            joints,
            gravity,
            spline_start: v.end("spline.start")?,
            spline_start_value: finite("spline.start_value", v.double("spline.start_value")?)?,
            spline_leading_edge: v.end("spline.leading_edge")?,
            spline_lag_samples: v.count("spline.lag_samples", 0)?,
            spline_settle_tolerance: settle,
            spline_window: v.count("spline.window", 1)?,
            spline_smoothing: smoothing,
            initial_position,
            initial_velocity,
            input_type,
            input_qos,
            input_wait,
            input_max_gap_s: positive("input.max_gap", v.double("input.max_gap")?)?,
            input_max_abs_acceleration: positive(
                "input.max_abs_acceleration",
                v.double("input.max_abs_acceleration")?,
            )?,
            output_rate_hz,
            record_path: v.string("record.path")?,
            input_topic: v.string("input.topic")?,
            position: PositionSettings::read(&v)?,
        })
    }

    /// The input topic: `input.topic`, or the input type's default.
    pub fn input_topic(&self) -> &str {
        if self.input_topic.is_empty() {
            self.input_type.default_topic()
        } else {
            &self.input_topic
        }
    }
}

/// Every parameter of the table with its value, and typed reads whose errors name it.
struct Values<'a>(Vec<(&'a str, ParameterValue)>);

impl Values<'_> {
    fn get(&self, name: &str) -> Result<&ParameterValue, ParameterError> {
        self.0
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, v)| v)
            .ok_or_else(|| ParameterError::new(name, "not in the parameter table"))
    }

    fn string(&self, name: &str) -> Result<String, ParameterError> {
        match self.get(name)? {
            ParameterValue::String(s) => Ok(s.clone()),
            other => Err(wrong_type(name, "a string", other)),
        }
    }

    fn double(&self, name: &str) -> Result<f64, ParameterError> {
        match self.get(name)? {
            ParameterValue::Double(v) => Ok(*v),
            ParameterValue::Integer(v) => Ok(*v as f64),
            other => Err(wrong_type(name, "a double", other)),
        }
    }

    fn doubles(&self, name: &str) -> Result<Vec<f64>, ParameterError> {
        match self.get(name)? {
            ParameterValue::DoubleArray(v) => Ok(v.clone()),
            ParameterValue::IntegerArray(v) => Ok(v.iter().map(|&i| i as f64).collect()),
            ParameterValue::StringArray(v) if v.is_empty() => Ok(Vec::new()),
            other => Err(wrong_type(name, "a double array", other)),
        }
    }

    fn count(&self, name: &str, min: i64) -> Result<usize, ParameterError> {
        match self.get(name)? {
            ParameterValue::Integer(v) if *v >= min => usize::try_from(*v)
                .map_err(|_| ParameterError::new(name, format!("{v} is too large"))),
            ParameterValue::Integer(v) => Err(ParameterError::new(
                name,
                format!("must be at least {min}, got {v}"),
            )),
            other => Err(wrong_type(name, "an integer", other)),
        }
    }

    fn end(&self, name: &str) -> Result<EndKind, ParameterError> {
        self.string(name)?
            .parse::<EndKind>()
            .map_err(|e| ParameterError::new(name, e.to_string()))
    }

    /// One of `options`, by its spelling.
    fn choice<T: Copy>(&self, name: &str, options: &[(&str, T)]) -> Result<T, ParameterError> {
        let text = self.string(name)?;
        options
            .iter()
            .find(|(spelling, _)| *spelling == text)
            .map(|(_, value)| *value)
            .ok_or_else(|| {
                let names: Vec<&str> = options.iter().map(|(s, _)| *s).collect();
                ParameterError::new(name, format!("`{text}` is not {}", names.join(" or ")))
            })
    }

    /// The joint names, each listed once.
    fn joints(&self) -> Result<Vec<String>, ParameterError> {
        let joints = match self.get("joints")? {
            ParameterValue::StringArray(v) => v.clone(),
            other => return Err(wrong_type("joints", "a string array", other)),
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
        Ok(joints)
    }

    /// `initial.position` / `initial.velocity`: finite, and one per joint when both are given.
    fn initial_state(&self, name: &str, joints: usize) -> Result<Vec<f64>, ParameterError> {
        let values = self.doubles(name)?;
        for &v in &values {
            finite(name, v)?;
        }
        if joints != 0 && !values.is_empty() && values.len() != joints {
            return Err(ParameterError::new(
                name,
                format!(
                    "has {} values but `joints` names {joints} joints",
                    values.len()
                ),
            ));
        }
        Ok(values)
    }
}

fn wrong_type(name: &str, expected: &str, found: &ParameterValue) -> ParameterError {
    ParameterError::new(
        name,
        format!("expected {expected}, got {} {found}", found.type_name()),
    )
}

fn finite(name: &str, v: f64) -> Result<f64, ParameterError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(ParameterError::new(
            name,
            format!("must be finite, got {v}"),
        ))
    }
}

fn positive(name: &str, v: f64) -> Result<f64, ParameterError> {
    if v > 0.0 && v.is_finite() {
        Ok(v)
    } else {
        Err(ParameterError::new(
            name,
            format!("must be positive, got {v}"),
        ))
    }
}
