//! `sensor_msgs/JointState` samples checked and mapped onto the tracked joints
//! (docs/design.md#gaps-and-validation). Pure: the pipeline's position path calls it.
//!
//! A robot's `/joint_states` holds every joint its drivers know, in any order, often with
//! grippers and other joints the model does not track: those are ignored (reported once by the
//! caller). Arrays follow the message's rule: each as long as `name`, or empty.

use super::validate::Rejection;
use crate::msgs::sensor_msgs::msg::JointState;

/// Which arrays of a JointState the estimator uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fields {
    pub position: bool,
    pub velocity: bool,
}

/// The outcome of [`map_joint_state`] besides the order: whether the message named joints that
/// are not tracked.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct Mapped {
    pub untracked: bool,
}

/// Maps `message` onto `tracked`: `order[k]` is the message index of tracked joint k (reusing
/// `order`'s allocation). The arrays in `fields` must be present and finite for every tracked
/// joint; other joints and unused arrays (effort) are not looked at beyond their lengths.
pub fn map_joint_state(
    tracked: &[String],
    message: &JointState,
    fields: Fields,
    order: &mut Vec<usize>,
) -> Result<Mapped, Rejection> {
    let names = &message.name;
    if names.is_empty() {
        return Err(Rejection::Empty);
    }
    for (field, len) in [
        ("position", message.position.len()),
        ("velocity", message.velocity.len()),
        ("effort", message.effort.len()),
    ] {
        if len != 0 && len != names.len() {
            return Err(Rejection::ArrayLength {
                field,
                names: names.len(),
                values: len,
            });
        }
    }
    for (field, used, len) in [
        ("position", fields.position, message.position.len()),
        ("velocity", fields.velocity, message.velocity.len()),
    ] {
        if used && len == 0 {
            return Err(Rejection::MissingField { field });
        }
    }
    let mut untracked = false;
    order.clear();
    if names.as_slice() == tracked {
        // The usual case: exactly the tracked joints in their order (distinct by construction).
        order.extend(0..names.len());
    } else {
        for (i, name) in names.iter().enumerate() {
            if names[..i].contains(name) {
                return Err(Rejection::DuplicateJoint {
                    joint: name.clone(),
                });
            }
        }
        for joint in tracked {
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
        untracked = names.len() > tracked.len();
    }
    for (used, values) in [
        (fields.position, &message.position),
        (fields.velocity, &message.velocity),
    ] {
        if !used {
            continue;
        }
        if let Some(&i) = order.iter().find(|&&i| !values[i].is_finite()) {
            return Err(Rejection::NonFinite {
                joint: names[i].clone(),
                value: values[i],
            });
        }
    }
    Ok(Mapped { untracked })
}

/// The names of `message` that are not in `tracked`, for the one-time notice.
pub fn untracked_names(tracked: &[String], message: &JointState) -> Vec<String> {
    message
        .name
        .iter()
        .filter(|n| !tracked.contains(n))
        .cloned()
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(v: &[&str]) -> Vec<String> {
        v.iter().map(|s| (*s).to_owned()).collect()
    }

    fn message(n: &[&str], position: &[f64], velocity: &[f64]) -> JointState {
        JointState {
            name: names(n),
            position: position.to_vec(),
            velocity: velocity.to_vec(),
            ..JointState::default()
        }
    }

    const POSITION: Fields = Fields {
        position: true,
        velocity: false,
    };
    const VELOCITY: Fields = Fields {
        position: false,
        velocity: true,
    };

    #[test]
    fn catalogue() {
        let tracked = names(&["a", "b"]);
        let mut order = Vec::new();
        let mut check = |m: JointState, fields| {
            map_joint_state(&tracked, &m, fields, &mut order).map(|mapped| (mapped, order.clone()))
        };
        let plain = Mapped { untracked: false };
        assert_eq!(
            check(message(&["a", "b"], &[1.0, 2.0], &[]), POSITION),
            Ok((plain, vec![0, 1]))
        );
        assert_eq!(
            check(message(&["b", "a"], &[1.0, 2.0], &[]), POSITION),
            Ok((plain, vec![1, 0]))
        );
        // A gripper finger in between: ignored, and said so.
        assert_eq!(
            check(
                message(&["b", "finger", "a"], &[1.0, 9.0, 2.0], &[]),
                POSITION
            ),
            Ok((Mapped { untracked: true }, vec![2, 0]))
        );
        // NaN in an ignored joint or in an unused array is no reason to refuse.
        assert_eq!(
            check(
                message(&["a", "finger", "b"], &[1.0, f64::NAN, 2.0], &[f64::NAN; 3]),
                POSITION
            )
            .map(|(_, o)| o),
            Ok(vec![0, 2])
        );
        // Velocity only.
        assert_eq!(
            check(message(&["a", "b"], &[], &[0.1, 0.2]), VELOCITY).map(|(_, o)| o),
            Ok(vec![0, 1])
        );
        let reason = |r: Result<_, Rejection>| r.map_err(|e| e.reason());
        assert_eq!(
            reason(check(message(&["a", "b"], &[], &[0.1, 0.2]), POSITION)),
            Err("missing_field")
        );
        assert_eq!(
            reason(check(message(&["a", "b", "c"], &[1.0, 2.0], &[]), POSITION)),
            Err("array_length")
        );
        assert_eq!(
            reason(check(message(&["a", "b"], &[1.0, 2.0], &[0.1]), POSITION)),
            Err("array_length")
        );
        assert_eq!(
            reason(check(message(&[], &[], &[]), POSITION)),
            Err("empty")
        );
        assert_eq!(
            reason(check(
                message(&["a", "b", "a"], &[1.0, 2.0, 3.0], &[]),
                POSITION
            )),
            Err("duplicate_joint")
        );
        assert_eq!(
            reason(check(message(&["a", "finger"], &[1.0, 2.0], &[]), POSITION)),
            Err("missing_joint")
        );
        let nan = check(message(&["b", "a"], &[1.0, f64::NAN], &[]), POSITION);
        assert!(
            matches!(&nan, Err(Rejection::NonFinite { joint, .. }) if joint == "a"),
            "{nan:?}"
        );
        assert_eq!(
            reason(check(
                message(&["a", "b"], &[1.0, 2.0], &[0.0, f64::INFINITY]),
                Fields {
                    position: true,
                    velocity: true
                }
            )),
            Err("non_finite")
        );
    }

    #[test]
    fn untracked_names_in_message_order() {
        let tracked = names(&["a", "b"]);
        let m = message(&["f2", "a", "f1", "b"], &[0.0; 4], &[]);
        assert_eq!(untracked_names(&tracked, &m), names(&["f2", "f1"]));
    }
}
