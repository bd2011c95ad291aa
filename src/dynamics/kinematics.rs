//! Forward kinematics, generic over the scalar: world poses and COM positions of every body.
//! With `S = Jet<K>` and joint values that are Taylor jets of the joint path `q(t)`, the result
//! holds the time derivatives of the poses up to order `K − 1`.

use super::error::DynamicsError;
use super::jet::Scalar;
use super::model::{Body, JointKind, Model};
use super::spatial::{Mat3, Vec3};

/// World pose of one body.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyPose<S> {
    /// `world_from_body` rotation.
    pub rotation: Mat3<S>,
    /// Body-frame origin in the world.
    pub origin: Vec3<S>,
    /// Body COM in the world.
    pub com: Vec3<S>,
}

impl<S: Scalar> BodyPose<S> {
    pub fn identity() -> Self {
        Self {
            rotation: Mat3::identity(),
            origin: Vec3::zero(),
            com: Vec3::zero(),
        }
    }
}

/// The joint value of `body` from the coordinates (mimic joints: `m·q + o`).
#[inline(always)]
pub(crate) fn joint_value<S: Scalar>(body: &Body, q: &[S]) -> S {
    let q = q[body.coordinate];
    if body.multiplier == 1.0 && body.offset == 0.0 {
        q
    } else {
        q * body.multiplier + S::constant(body.offset)
    }
}

/// Forward kinematics into `poses` (one per body, in [`Model::bodies`] order). `q` needs
/// `model.nq()` entries and `poses` one per body, else an error.
pub fn forward_kinematics<S: Scalar>(
    model: &Model,
    q: &[S],
    poses: &mut [BodyPose<S>],
) -> Result<(), DynamicsError> {
    if q.len() != model.nq() {
        return Err(DynamicsError::Length {
            field: "q",
            got: q.len(),
            expected: model.nq(),
        });
    }
    if poses.len() != model.bodies.len() {
        return Err(DynamicsError::WorkspaceMismatch {
            got: poses.len(),
            expected: model.bodies.len(),
        });
    }
    for (i, body) in model.bodies.iter().enumerate() {
        let x = &body.parent_from_joint;
        let (joint_rotation, joint_origin) = match body.parent {
            None => (
                Mat3::from_const(&x.rotation),
                Vec3::from_const(&x.translation),
            ),
            Some(p) => {
                let parent = &poses[p];
                (
                    parent.rotation.mul_const(&x.rotation),
                    parent.origin + parent.rotation.mul_const_vec(&x.translation),
                )
            }
        };
        let qi = joint_value(body, q);
        let (rotation, origin) = match body.kind {
            JointKind::Revolute => {
                let (s, c) = qi.sin_cos();
                (joint_rotation.mul_rz(c, s), joint_origin)
            }
            JointKind::Prismatic => (
                joint_rotation,
                joint_origin + joint_rotation.column(2).scale(qi),
            ),
        };
        let com = origin + rotation.mul_const_vec(&body.com);
        poses[i] = BodyPose {
            rotation,
            origin,
            com,
        };
    }
    Ok(())
}
