//! Recursive Newton–Euler inverse dynamics, generic over the scalar, in body frames
//! (Featherstone's formulation; every joint axis is the body's z axis, aligned at model build).
//!
//! `Q = M(q) q'' + C(q, q') q' + g(q) − Jᵀ F_ext`. With `S = Jet<K>` and inputs that are the Taylor
//! jets of `q(t)`, `q'(t)`, `q''(t)`, the output is the Taylor jet of `Q(t)`: `Q, Q', Q''/2, …`.

use super::error::DynamicsError;
use super::jet::Scalar;
use super::kinematics::joint_value;
use super::model::{Body, JointKind, Model};
use super::spatial::{Mat3, Vec3};

/// A spatial motion vector (angular, linear-at-the-origin), body coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion<S> {
    pub angular: Vec3<S>,
    pub linear: Vec3<S>,
}

/// A spatial force (moment about the origin, force), body coordinates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Force<S> {
    pub moment: Vec3<S>,
    pub force: Vec3<S>,
}

/// Preallocated buffers of one RNEA over scalar `S`.
#[derive(Clone, Debug)]
pub struct RneaWorkspace<S> {
    pub(crate) velocity: Vec<Motion<S>>,
    pub(crate) acceleration: Vec<Motion<S>>,
    pub(crate) force: Vec<Force<S>>,
    /// `(cos q, sin q)` of revolute joints, joint value of prismatic ones (as `(q, 0)`).
    pub(crate) joint_cs: Vec<(S, S)>,
    /// `world_from_body` rotations, computed only when the model has an external wrench.
    pub(crate) world_rotation: Vec<Mat3<S>>,
    pub(crate) effort: Vec<S>,
}

impl<S: Scalar> RneaWorkspace<S> {
    pub fn new(model: &Model) -> Self {
        let n = model.bodies.len();
        let zero_motion = Motion {
            angular: Vec3::zero(),
            linear: Vec3::zero(),
        };
        Self {
            velocity: vec![zero_motion; n],
            acceleration: vec![zero_motion; n],
            force: vec![
                Force {
                    moment: Vec3::zero(),
                    force: Vec3::zero(),
                };
                n
            ],
            joint_cs: vec![(S::zero(), S::zero()); n],
            world_rotation: vec![Mat3::identity(); n],
            effort: vec![S::zero(); model.nq()],
        }
    }

    pub(crate) fn fits(&self, model: &Model) -> bool {
        self.velocity.len() == model.bodies.len() && self.effort.len() == model.nq()
    }
}

/// Motion vector of the parent, seen in the joint frame (constant placement `E0`, `r0`):
/// `ω_j = E0ᵀ ω`, `v_j = E0ᵀ (v + ω × r0)`.
#[inline(always)]
fn parent_to_joint<S: Scalar>(m: &Motion<S>, e0: &Mat3<f64>, r0: &Vec3<f64>) -> Motion<S> {
    Motion {
        angular: e0.apply_transpose(&m.angular),
        linear: e0.apply_transpose(&(m.linear + m.angular.cross_const(r0))),
    }
}

/// Through the joint's motion, from the joint frame to the body frame.
#[inline(always)]
fn joint_to_body<S: Scalar>(m: &Motion<S>, kind: JointKind, cs: (S, S)) -> Motion<S> {
    match kind {
        JointKind::Revolute => Motion {
            angular: m.angular.rotate_z_inverse(cs.0, cs.1),
            linear: m.linear.rotate_z_inverse(cs.0, cs.1),
        },
        // Body origin displaced by q along z: v_b = v_j + ω × (q z).
        JointKind::Prismatic => {
            let q = cs.0;
            Motion {
                angular: m.angular,
                linear: Vec3::new(
                    m.linear.x + m.angular.y * q,
                    m.linear.y - m.angular.x * q,
                    m.linear.z,
                ),
            }
        }
    }
}

/// Which terms of `Q = M q'' + C q' + g − Jᵀ F_ext` the RNEA includes besides the inertial ones
/// (with `v = a = 0` it gives the gravity or external part alone).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Terms {
    pub gravity: bool,
    pub external: bool,
}

impl Terms {
    pub const ALL: Terms = Terms {
        gravity: true,
        external: true,
    };
}

/// Inverse dynamics into the workspace; returns the effort per coordinate. `q`, `v`, `a` need
/// `model.nq()` entries and `ws` must be made for `model`, else an error (nothing is checked
/// for finiteness here: see [`super::rnea()`]).
pub fn rnea_in<'w, S: Scalar>(
    model: &Model,
    ws: &'w mut RneaWorkspace<S>,
    q: &[S],
    v: &[S],
    a: &[S],
) -> Result<&'w [S], DynamicsError> {
    rnea_terms_in(model, ws, q, v, a, Terms::ALL)
}

/// [`rnea_in`] with a choice of the gravity and external-wrench terms.
pub fn rnea_terms_in<'w, S: Scalar>(
    model: &Model,
    ws: &'w mut RneaWorkspace<S>,
    q: &[S],
    v: &[S],
    a: &[S],
    terms: Terms,
) -> Result<&'w [S], DynamicsError> {
    if !ws.fits(model) {
        return Err(DynamicsError::WorkspaceMismatch {
            got: ws.velocity.len(),
            expected: model.bodies.len(),
        });
    }
    let nq = model.nq();
    for (field, len) in [("q", q.len()), ("qd", v.len()), ("qdd", a.len())] {
        if len != nq {
            return Err(DynamicsError::Length {
                field,
                got: len,
                expected: nq,
            });
        }
    }
    let base_velocity = Motion {
        angular: Vec3::<S>::zero(),
        linear: Vec3::zero(),
    };
    // Gravity as a fictitious upward acceleration of the base.
    let base_acceleration = Motion {
        angular: Vec3::<S>::zero(),
        linear: if terms.gravity {
            Vec3::from_const(&model.gravity).scale_const(-1.0)
        } else {
            Vec3::zero()
        },
    };
    let with_wrench = terms.external && model.external.is_some();
    for (i, body) in model.bodies.iter().enumerate() {
        let qi = joint_value(body, q);
        let vi = v[body.coordinate] * body.multiplier;
        let ai = a[body.coordinate] * body.multiplier;
        let cs = match body.kind {
            JointKind::Revolute => {
                let (s, c) = qi.sin_cos();
                (c, s)
            }
            JointKind::Prismatic => (qi, S::zero()),
        };
        ws.joint_cs[i] = cs;
        let (parent_v, parent_a) = match body.parent {
            None => (base_velocity, base_acceleration),
            Some(p) => (ws.velocity[p], ws.acceleration[p]),
        };
        let e0 = &body.parent_from_joint.rotation;
        let (vel, acc) = body_motion(body, &parent_v, &parent_a, cs, vi, ai);
        ws.velocity[i] = vel;
        ws.acceleration[i] = acc;
        let mut f = body_force(body, &vel, &acc);
        if with_wrench {
            let world_rotation = {
                let parent_rotation = match body.parent {
                    None => Mat3::from_const(e0),
                    Some(p) => ws.world_rotation[p].mul_const(e0),
                };
                match body.kind {
                    JointKind::Revolute => parent_rotation.mul_rz(cs.0, cs.1),
                    JointKind::Prismatic => parent_rotation,
                }
            };
            ws.world_rotation[i] = world_rotation;
            if let Some(w) = model.external.as_ref().filter(|w| w.body == i) {
                let force_body = world_rotation.tr_mul_vec(&Vec3::from_const(&w.force_world));
                let torque_body = world_rotation.tr_mul_vec(&Vec3::from_const(&w.torque_world));
                f.force -= force_body;
                f.moment -= torque_body + Vec3::const_cross(&w.point_in_body, &force_body);
            }
        }
        ws.force[i] = f;
    }

    backward_pass(model, ws);
    Ok(&ws.effort)
}

/// The body's spatial velocity and acceleration (body frame) from its parent's, the joint's
/// (cos, sin) or (q, 0) and its rate and acceleration: the forward pass of one body.
#[inline]
fn body_motion<S: Scalar>(
    body: &Body,
    parent_v: &Motion<S>,
    parent_a: &Motion<S>,
    cs: (S, S),
    vi: S,
    ai: S,
) -> (Motion<S>, Motion<S>) {
    let e0 = &body.parent_from_joint.rotation;
    let r0 = &body.parent_from_joint.translation;
    let mut vel = joint_to_body(&parent_to_joint(parent_v, e0, r0), body.kind, cs);
    let mut acc = joint_to_body(&parent_to_joint(parent_a, e0, r0), body.kind, cs);
    // Joint rate along z, and the velocity-product term v × (S q̇).
    match body.kind {
        JointKind::Revolute => {
            vel.angular.z += vi;
            // [ω; v] ×m [q̇ z; 0] = [ω × q̇z; v × q̇z]
            acc.angular.x += vel.angular.y * vi;
            acc.angular.y -= vel.angular.x * vi;
            acc.linear.x += vel.linear.y * vi;
            acc.linear.y -= vel.linear.x * vi;
            acc.angular.z += ai;
        }
        JointKind::Prismatic => {
            vel.linear.z += vi;
            // [ω; v] ×m [0; q̇ z] = [0; ω × q̇z]
            acc.linear.x += vel.angular.y * vi;
            acc.linear.y -= vel.angular.x * vi;
            acc.linear.z += ai;
        }
    }
    (vel, acc)
}

/// f = I a + v ×f (I v), the spatial inertia taken at the body origin.
#[inline]
fn body_force<S: Scalar>(body: &Body, vel: &Motion<S>, acc: &Motion<S>) -> Force<S> {
    let inertia = &body.inertia_about_origin;
    let m = body.mass;
    let c = &body.com;
    let momentum = |x: &Motion<S>| Force {
        moment: inertia.apply(&x.angular) + Vec3::const_cross(c, &x.linear).scale_const(m),
        force: (x.linear - Vec3::const_cross(c, &x.angular)).scale_const(m),
    };
    let h = momentum(vel);
    let ia = momentum(acc);
    Force {
        moment: ia.moment + vel.angular.cross(&h.moment) + vel.linear.cross(&h.force),
        force: ia.force + vel.angular.cross(&h.force),
    }
}

/// The backward pass: each body's force projected on its joint (the effort), then carried to
/// its parent, children before parents.
#[inline]
fn backward_pass<S: Scalar>(model: &Model, ws: &mut RneaWorkspace<S>) {
    for e in ws.effort.iter_mut() {
        *e = S::zero();
    }
    for (i, body) in model.bodies.iter().enumerate().rev() {
        let f = ws.force[i];
        let tau = match body.kind {
            JointKind::Revolute => f.moment.z,
            JointKind::Prismatic => f.force.z,
        };
        ws.effort[body.coordinate] += tau * body.multiplier;
        let Some(p) = body.parent else { continue };
        let cs = ws.joint_cs[i];
        // Body → joint frame, then joint → parent: f_p = E0 f_j, n_p = E0 n_j + r0 × (E0 f_j).
        let fj = match body.kind {
            JointKind::Revolute => Force {
                moment: f.moment.rotate_z(cs.0, cs.1),
                force: f.force.rotate_z(cs.0, cs.1),
            },
            JointKind::Prismatic => {
                let q = cs.0;
                // n_j = n_b + (q z) × f_b
                Force {
                    moment: Vec3::new(
                        f.moment.x - f.force.y * q,
                        f.moment.y + f.force.x * q,
                        f.moment.z,
                    ),
                    force: f.force,
                }
            }
        };
        let e0 = &body.parent_from_joint.rotation;
        let r0 = &body.parent_from_joint.translation;
        let force_parent = e0.apply(&fj.force);
        let moment_parent = e0.apply(&fj.moment) + Vec3::const_cross(r0, &force_parent);
        let pf = &mut ws.force[p];
        pf.force += force_parent;
        pf.moment += moment_parent;
    }
}
