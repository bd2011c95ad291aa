//! Input validation: every way a JointAccelerations sample can be unusable, named and counted.
//!
//! A rejected sample changes nothing downstream: the fit continues as if it had never arrived.

use std::fmt;

/// Why a sample was rejected. The `reason` names are stable: diagnostics and replay summaries
/// count by them.
#[derive(Clone, Debug, PartialEq)]
pub enum Rejection {
    /// `name[]` and `acceleration[]` differ in length.
    LengthMismatch { names: usize, values: usize },
    /// No joints at all.
    Empty,
    /// A joint name appears twice.
    DuplicateJoint { joint: String },
    /// A joint the pipeline does not track.
    UnknownJoint { joint: String },
    /// A tracked joint is absent.
    MissingJoint { joint: String },
    /// NaN or ±Inf.
    NonFinite { joint: String, value: f64 },
    /// Finite but beyond `input.max_abs_acceleration`: no joint accelerates like that, and the
    /// fit's higher derivatives (÷ spacing³) and the energies (squares of them) would overflow.
    OutOfRange {
        joint: String,
        value: f64,
        limit: f64,
    },
    /// The stamp is not after the previous accepted sample's.
    StampNotIncreasing { stamp_ns: i64, previous_ns: i64 },
    /// A stamp that jumps further ahead than `input.max_gap` and is contradicted by the next
    /// sample, which continues the previous stream.
    StampOutlier { stamp_ns: i64, previous_ns: i64 },
    /// The stamp is negative or its nanoseconds field is out of range.
    InvalidStamp { sec: i64, nanosec: u64 },
    /// The payload could not be decoded (truncated, wrong encapsulation, …): counted by the
    /// adapters that decode (replay, the live node) through `Pipeline::reject_malformed`.
    MalformedCdr { message: String },
    /// The fit refused a sample that passed validation (an internal limit, e.g. a solver's
    /// capacity); the sample is dropped like any rejected one.
    FitError { message: String },
    /// JointState: an array (position, velocity, effort) neither empty nor as long as `name`.
    ArrayLength {
        field: &'static str,
        names: usize,
        values: usize,
    },
    /// JointState: the array the estimator measures (position, or velocity) is empty.
    MissingField { field: &'static str },
    /// JointState: `header.stamp` is zero (not stamped by its publisher) and
    /// `input.stamp_fallback` is off.
    ZeroStamp,
    /// JointState: a position (or velocity) further from the estimator's prediction than the
    /// outlier gate allows (docs/design.md#gaps-and-validation).
    Outlier {
        joint: String,
        value: f64,
        predicted: f64,
        limit: f64,
    },
    /// A message of the other input type than `input.type` says.
    WrongInputType {
        expected: &'static str,
        found: &'static str,
    },
}

/// Something about the input the adapter should log once (not a rejection: the samples are
/// used). The core counts it; [`crate::driver::Core::take_notice`] hands it over once.
#[derive(Clone, Debug, PartialEq)]
pub enum Notice {
    /// The input names joints that are not tracked (a gripper's fingers in a robot's
    /// `/joint_states`): their values are ignored.
    IgnoredJoints { joints: Vec<String> },
    /// A zero `header.stamp` was replaced by the receive (or log) time, as
    /// `input.stamp_fallback` allows: outputs are stamped with arrival times, not measurement
    /// times.
    StampFallback { receive_time_ns: u64 },
    /// `position.bandwidth_hz` is too close to the sample rate for the model: a lower cutoff
    /// is used.
    BandwidthLimited { configured_hz: f64, used_hz: f64 },
    /// The position estimator could not be built from the first samples (their stamps or
    /// values); the block's samples are counted as `fit_error`.
    EstimatorRefused { message: String },
}

impl fmt::Display for Notice {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Notice::IgnoredJoints { joints } => write!(
                f,
                "ignoring joints of the input that are not tracked: {}",
                joints.join(", ")
            ),
            Notice::StampFallback { receive_time_ns } => write!(
                f,
                "a sample has a zero header.stamp: using its receive time {} s instead \
                 (input.stamp_fallback); outputs carry arrival times, not measurement times",
                seconds(*receive_time_ns as i64)
            ),
            Notice::BandwidthLimited {
                configured_hz,
                used_hz,
            } => write!(
                f,
                "position.bandwidth_hz {configured_hz} Hz is too high for the sample rate: \
                 using {used_hz:.3} Hz (0.4 x the rate)"
            ),
            Notice::EstimatorRefused { message } => {
                write!(
                    f,
                    "the position estimator refused the first samples: {message}"
                )
            }
        }
    }
}

impl Rejection {
    /// Stable short name for counters.
    pub fn reason(&self) -> &'static str {
        match self {
            Rejection::LengthMismatch { .. } => "length_mismatch",
            Rejection::Empty => "empty",
            Rejection::DuplicateJoint { .. } => "duplicate_joint",
            Rejection::UnknownJoint { .. } => "unknown_joint",
            Rejection::MissingJoint { .. } => "missing_joint",
            Rejection::NonFinite { .. } => "non_finite",
            Rejection::OutOfRange { .. } => "out_of_range",
            Rejection::StampNotIncreasing { .. } => "stamp_not_increasing",
            Rejection::StampOutlier { .. } => "stamp_outlier",
            Rejection::InvalidStamp { .. } => "invalid_stamp",
            Rejection::MalformedCdr { .. } => "malformed_cdr",
            Rejection::FitError { .. } => "fit_error",
            Rejection::WrongInputType { .. } => "wrong_input_type",
            Rejection::ArrayLength { .. } => "array_length",
            Rejection::MissingField { .. } => "missing_field",
            Rejection::ZeroStamp => "zero_stamp",
            Rejection::Outlier { .. } => "outlier",
        }
    }

    /// Every reason, for counters that report zeros too.
    pub const REASONS: [&'static str; 17] = [
        "length_mismatch",
        "empty",
        "duplicate_joint",
        "unknown_joint",
        "missing_joint",
        "non_finite",
        "out_of_range",
        "stamp_not_increasing",
        "stamp_outlier",
        "invalid_stamp",
        "malformed_cdr",
        "fit_error",
        "wrong_input_type",
        "array_length",
        "missing_field",
        "zero_stamp",
        "outlier",
    ];

    /// Position of this rejection's reason in [`REASONS`](Self::REASONS).
    pub fn reason_index(&self) -> usize {
        let reason = self.reason();
        Self::REASONS
            .iter()
            .position(|r| *r == reason)
            .unwrap_or(Self::REASONS.len() - 1)
    }
}

impl fmt::Display for Rejection {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Rejection::LengthMismatch { names, values } => {
                write!(f, "{names} joint names but {values} accelerations")
            }
            Rejection::Empty => write!(f, "no joints in the sample"),
            Rejection::DuplicateJoint { joint } => write!(f, "joint `{joint}` appears twice"),
            Rejection::UnknownJoint { joint } => write!(f, "unknown joint `{joint}`"),
            Rejection::MissingJoint { joint } => write!(f, "joint `{joint}` is missing"),
            Rejection::NonFinite { joint, value } => {
                write!(f, "value of `{joint}` is {value}")
            }
            Rejection::OutOfRange {
                joint,
                value,
                limit,
            } => write!(
                f,
                "acceleration of `{joint}` is {value:e}, beyond input.max_abs_acceleration {limit:e}"
            ),
            Rejection::StampNotIncreasing {
                stamp_ns,
                previous_ns,
            } => write!(
                f,
                "stamp {} s is not after the previous sample's {} s",
                seconds(*stamp_ns),
                seconds(*previous_ns)
            ),
            Rejection::StampOutlier {
                stamp_ns,
                previous_ns,
            } => write!(
                f,
                "stamp {} s jumps {:.3} s ahead and the next sample continues from {} s",
                seconds(*stamp_ns),
                (*stamp_ns - *previous_ns) as f64 * 1e-9,
                seconds(*previous_ns)
            ),
            Rejection::InvalidStamp { sec, nanosec } => {
                write!(f, "invalid stamp sec={sec} nanosec={nanosec}")
            }
            Rejection::MalformedCdr { message } => write!(f, "undecodable message: {message}"),
            Rejection::FitError { message } => write!(f, "the fit refused the sample: {message}"),
            Rejection::ArrayLength {
                field,
                names,
                values,
            } => write!(
                f,
                "{names} joint names but {values} {field} values (each array is as long as \
                 `name` or empty)"
            ),
            Rejection::MissingField { field } => {
                write!(f, "no {field} values, and the estimator measures {field}")
            }
            Rejection::ZeroStamp => write!(
                f,
                "header.stamp is zero (set input.stamp_fallback to use the receive time)"
            ),
            Rejection::Outlier {
                joint,
                value,
                predicted,
                limit,
            } => write!(
                f,
                "`{joint}` is {value:e}, {:e} from the predicted {predicted:e} (gate {limit:e})",
                (value - predicted).abs()
            ),
            Rejection::WrongInputType { expected, found } => {
                write!(f, "a {found} message, but input.type expects {expected}")
            }
        }
    }
}

fn seconds(stamp_ns: i64) -> String {
    format!(
        "{}.{:09}",
        stamp_ns.div_euclid(1_000_000_000),
        stamp_ns.rem_euclid(1_000_000_000)
    )
}

/// Converts a ROS stamp to nanoseconds, rejecting what no clock produces.
pub fn stamp_ns(sec: i32, nanosec: u32) -> Result<i64, Rejection> {
    if sec < 0 || nanosec >= 1_000_000_000 {
        return Err(Rejection::InvalidStamp {
            sec: sec.into(),
            nanosec: nanosec.into(),
        });
    }
    Ok(i64::from(sec) * 1_000_000_000 + i64::from(nanosec))
}

/// Maps a message's joint order onto the tracked order: `order[k]` is the index in the message
/// of tracked joint k. Reuses `order`'s allocation. `tracked` must hold distinct names. Values
/// must be finite and within ±`max_abs` (`input.max_abs_acceleration`).
pub fn map_joints(
    tracked: &[String],
    names: &[String],
    values: &[f64],
    max_abs: f64,
    order: &mut Vec<usize>,
) -> Result<(), Rejection> {
    if names.len() != values.len() {
        return Err(Rejection::LengthMismatch {
            names: names.len(),
            values: values.len(),
        });
    }
    if names.is_empty() {
        return Err(Rejection::Empty);
    }
    // Fast path, the usual case: exactly the tracked names in the tracked order (tracked names
    // are distinct, so no duplicate check is needed).
    if names == tracked {
        order.clear();
        order.extend(0..names.len());
        return check_values(names, values, max_abs, order);
    }
    for (i, name) in names.iter().enumerate() {
        if names[..i].contains(name) {
            return Err(Rejection::DuplicateJoint {
                joint: name.clone(),
            });
        }
        if !tracked.contains(name) {
            return Err(Rejection::UnknownJoint {
                joint: name.clone(),
            });
        }
    }
    order.clear();
    for joint in tracked {
        // Fast path: the same order as tracked, the usual case.
        let guess = order.len();
        let index = if names.get(guess) == Some(joint) {
            Some(guess)
        } else {
            names.iter().position(|n| n == joint)
        };
        match index {
            Some(i) => order.push(i),
            None => {
                return Err(Rejection::MissingJoint {
                    joint: joint.clone(),
                });
            }
        }
    }
    check_values(names, values, max_abs, order)
}

fn check_values(
    names: &[String],
    values: &[f64],
    max_abs: f64,
    order: &[usize],
) -> Result<(), Rejection> {
    for &i in order {
        let value = values[i];
        if !value.is_finite() {
            return Err(Rejection::NonFinite {
                joint: names[i].clone(),
                value,
            });
        }
        if value.abs() > max_abs {
            return Err(Rejection::OutOfRange {
                joint: names[i].clone(),
                value,
                limit: max_abs,
            });
        }
    }
    Ok(())
}

/// Whether every derivative of every joint is finite (checked before publishing: the input
/// bound makes overflow impossible in practice, this makes it impossible to publish).
pub fn derivatives_finite(derivatives: &[crate::spline::Derivatives]) -> bool {
    derivatives.iter().flatten().all(|x| x.is_finite())
}

/// Whether the energies and efforts of a dynamics evaluation are all finite.
pub fn dynamics_finite(output: &crate::dynamics::Output) -> bool {
    let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
    finite(&output.energy)
        && finite(&output.effort)
        && finite(&output.effort_first_derivative)
        && finite(&output.effort_second_derivative)
        && output.energy_per_body.iter().all(|e| finite(e))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| (*s).to_owned()).collect()
    }

    #[test]
    fn catalogue() {
        let tracked = names(&["a", "b"]);
        let mut order = Vec::new();
        let check = |n: &[&str], v: &[f64], order: &mut Vec<usize>| {
            map_joints(&tracked, &names(n), v, 1e6, order)
        };
        assert_eq!(check(&["a", "b"], &[1.0, 2.0], &mut order), Ok(()));
        assert_eq!(order, [0, 1]);
        assert_eq!(check(&["b", "a"], &[1.0, 2.0], &mut order), Ok(()));
        assert_eq!(order, [1, 0]);
        assert_eq!(
            check(&["a"], &[1.0, 2.0], &mut order).map_err(|r| r.reason()),
            Err("length_mismatch")
        );
        assert_eq!(
            check(&[], &[], &mut order).map_err(|r| r.reason()),
            Err("empty")
        );
        assert_eq!(
            check(&["a", "a"], &[1.0, 2.0], &mut order).map_err(|r| r.reason()),
            Err("duplicate_joint")
        );
        assert_eq!(
            check(&["a", "c"], &[1.0, 2.0], &mut order).map_err(|r| r.reason()),
            Err("unknown_joint")
        );
        assert_eq!(
            check(&["a"], &[1.0], &mut order).map_err(|r| r.reason()),
            Err("missing_joint")
        );
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let err = check(&["b", "a"], &[1.0, bad], &mut order).unwrap_err();
            let Rejection::NonFinite { joint, value } = err else {
                panic!("expected non_finite, got {err:?}")
            };
            assert_eq!(joint, "a");
            assert_eq!(value.to_bits(), bad.to_bits());
        }
        for absurd in [f64::MAX, -1e300, 1e6 * (1.0 + f64::EPSILON)] {
            let err = check(&["a", "b"], &[1.0, absurd], &mut order).unwrap_err();
            assert_eq!(err.reason(), "out_of_range", "{absurd}");
            assert!(err.to_string().contains("`b`"), "{err}");
        }
        // The bound itself is accepted (|a| ≤ limit).
        assert_eq!(check(&["a", "b"], &[-1e6, 1e6], &mut order), Ok(()));
        assert_eq!(
            stamp_ns(-1, 0).map_err(|r| r.reason()),
            Err("invalid_stamp")
        );
        assert_eq!(
            stamp_ns(1, 1_000_000_000).map_err(|r| r.reason()),
            Err("invalid_stamp")
        );
        assert_eq!(stamp_ns(2, 5), Ok(2_000_000_005));
    }

    #[test]
    fn reason_index_matches_the_reason_table() {
        let all = [
            Rejection::LengthMismatch {
                names: 1,
                values: 2,
            },
            Rejection::Empty,
            Rejection::DuplicateJoint { joint: "a".into() },
            Rejection::UnknownJoint { joint: "a".into() },
            Rejection::MissingJoint { joint: "a".into() },
            Rejection::NonFinite {
                joint: "a".into(),
                value: f64::NAN,
            },
            Rejection::OutOfRange {
                joint: "a".into(),
                value: 1e300,
                limit: 1e6,
            },
            Rejection::StampNotIncreasing {
                stamp_ns: 1,
                previous_ns: 2,
            },
            Rejection::StampOutlier {
                stamp_ns: 9,
                previous_ns: 2,
            },
            Rejection::InvalidStamp {
                sec: -1,
                nanosec: 0,
            },
            Rejection::MalformedCdr {
                message: "x".into(),
            },
            Rejection::FitError {
                message: "x".into(),
            },
            Rejection::WrongInputType {
                expected: "a",
                found: "b",
            },
            Rejection::ArrayLength {
                field: "position",
                names: 2,
                values: 1,
            },
            Rejection::MissingField { field: "position" },
            Rejection::ZeroStamp,
            Rejection::Outlier {
                joint: "a".into(),
                value: 100.0,
                predicted: 1.0,
                limit: 0.01,
            },
        ];
        assert_eq!(all.len(), Rejection::REASONS.len());
        for (i, r) in all.iter().enumerate() {
            assert_eq!(r.reason_index(), i);
            assert_eq!(Rejection::REASONS[i], r.reason());
            assert!(!r.to_string().is_empty());
        }
    }
}
