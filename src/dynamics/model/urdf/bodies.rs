//! The bodies of the model: the links reached from the root, merged through fixed and locked
//! joints into the body of the movable joint before them, with their mass properties.

use super::{Builder, Role};
use crate::dynamics::error::ModelError;
use crate::dynamics::model::{Body, BodyWrench, JointKind};
use crate::dynamics::spatial::{Mat3, Transform, Vec3};

/// Mass properties of one body as its links are added, about the body frame's origin.
struct Accumulator {
    mass: f64,
    first_moment: Vec3<f64>,
    inertia_about_origin: Mat3<f64>,
}

impl Accumulator {
    fn zero() -> Self {
        Accumulator {
            mass: 0.0,
            first_moment: Vec3::zero(),
            inertia_about_origin: Mat3::c([[0.0; 3]; 3]),
        }
    }

    /// Adds the inertial of `link`, placed at `body_from_link` in the body frame.
    fn add_link(&mut self, link: &urdf_rs::Link, body_from_link: &Transform) {
        let inertial = &link.inertial;
        let mass = inertial.mass.value;
        if mass <= 0.0 {
            return;
        }
        let link_from_com = Transform::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
        let body_from_com = body_from_link.compose(&link_from_com);
        let i = &inertial.inertia;
        let inertia_com = Mat3::symmetric(i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz);
        let r = body_from_com.rotation;
        let rotated = r.matmul(&inertia_com).matmul(&r.transpose());
        let c = body_from_com.translation;
        self.mass += mass;
        self.first_moment += c.scale_const(mass);
        self.inertia_about_origin = self
            .inertia_about_origin
            .add(&rotated)
            .add(&parallel_axis(&c, mass));
    }

    /// Mass, COM and inertias of `body` from what was added.
    fn finish(&self, body: &mut Body) {
        body.mass = self.mass;
        body.inertia_about_origin = self.inertia_about_origin;
        if self.mass > 0.0 {
            let c = self.first_moment.scale_const(1.0 / self.mass);
            body.com = c;
            let inertia_com = self
                .inertia_about_origin
                .add(&parallel_axis(&c, self.mass).scaled(-1.0));
            body.planar_inertia_about_com = Mat3::identity()
                .scaled(0.5 * inertia_com.trace())
                .add(&inertia_com.scaled(-1.0));
        }
    }
}

/// Each link's body (`None`: the root's) and pose in that body's frame; `None`: not reached.
pub(super) type LinkPlaces = Vec<Option<(Option<usize>, Transform)>>;

impl Builder<'_> {
    /// Walks the tree depth-first from the root: a coordinate joint starts a body, a fixed or
    /// locked joint adds its child link to the current one. Bodies come out parents first (a
    /// body is pushed when its joint is met, after the body that holds its parent link).
    pub(super) fn bodies(&self, roles: &[Role]) -> (Vec<Body>, LinkPlaces) {
        let links = &self.robot.links;
        let joints = &self.robot.joints;
        let mut bodies: Vec<Body> = Vec::new();
        let mut accumulators: Vec<Accumulator> = Vec::new();
        let mut link_place: LinkPlaces = vec![None; links.len()];
        let mut stack = vec![(self.root, None::<usize>, Transform::identity())];
        while let Some((link, body, body_from_link)) = stack.pop() {
            link_place[link] = Some((body, body_from_link));
            if let Some(b) = body {
                accumulators[b].add_link(&links[link], &body_from_link);
            }
            for &ji in self.child_joints[link].iter().rev() {
                let joint = &joints[ji];
                let child = self.link_by_name[joint.child.link.as_str()];
                let origin = Transform::from_xyz_rpy(joint.origin.xyz.0, joint.origin.rpy.0);
                let axis_raw = Vec3::from_array(joint.axis.xyz.0);
                let axis = axis_raw.scale_const(1.0 / axis_raw.norm());
                let prismatic = joint.joint_type == urdf_rs::JointType::Prismatic;
                match roles[ji] {
                    Role::Fixed => stack.push((child, body, body_from_link.compose(&origin))),
                    Role::Locked(value) => {
                        let motion = joint_motion(prismatic, &axis, value);
                        let place = body_from_link.compose(&origin).compose(&motion);
                        stack.push((child, body, place));
                    }
                    Role::Coordinate {
                        index,
                        multiplier,
                        offset,
                    } => {
                        let align = Mat3::aligning_z_to(&axis);
                        let parent_from_joint =
                            body_from_link.compose(&origin).compose(&Transform {
                                rotation: align,
                                translation: Vec3::zero(),
                            });
                        bodies.push(Body {
                            link_name: joint.child.link.clone(),
                            joint_name: joint.name.clone(),
                            parent: body,
                            kind: if prismatic {
                                JointKind::Prismatic
                            } else {
                                JointKind::Revolute
                            },
                            parent_from_joint,
                            coordinate: index,
                            multiplier,
                            offset,
                            mass: 0.0,
                            com: Vec3::zero(),
                            inertia_about_origin: Mat3::c([[0.0; 3]; 3]),
                            planar_inertia_about_com: Mat3::c([[0.0; 3]; 3]),
                        });
                        accumulators.push(Accumulator::zero());
                        // The child link frame is the body frame turned back by the alignment.
                        let body_from_child = Transform {
                            rotation: align.transpose(),
                            translation: Vec3::zero(),
                        };
                        stack.push((child, Some(bodies.len() - 1), body_from_child));
                    }
                }
            }
        }
        for (body, acc) in bodies.iter_mut().zip(&accumulators) {
            acc.finish(body);
        }
        (bodies, link_place)
    }

    /// The configured external wrench, on the body that holds its link (`None` when that link
    /// is fixed to the root: it cannot do anything there).
    pub(super) fn external(
        &self,
        link_place: &LinkPlaces,
    ) -> Result<Option<BodyWrench>, ModelError> {
        let Some(w) = &self.config.external_wrench else {
            return Ok(None);
        };
        let force = Vec3::from_array(w.force);
        let torque = Vec3::from_array(w.torque);
        if !force.is_finite() || !torque.is_finite() {
            return Err(ModelError::NonFiniteConfig(format!(
                "external wrench on \"{}\"",
                w.link
            )));
        }
        let link = *self
            .link_by_name
            .get(w.link.as_str())
            .ok_or_else(|| ModelError::UnknownWrenchLink(w.link.clone()))?;
        Ok(match link_place[link] {
            Some((Some(body), place)) => Some(BodyWrench {
                body,
                point_in_body: place.translation,
                force_world: force,
                torque_world: torque,
            }),
            _ => None,
        })
    }
}

/// Every movable joint must move some mass (its body or one below it).
pub(super) fn check_subtree_mass(bodies: &[Body]) -> Result<(), ModelError> {
    let mut subtree_mass: Vec<f64> = bodies.iter().map(|b| b.mass).collect();
    for i in (0..bodies.len()).rev() {
        if let Some(p) = bodies[i].parent {
            subtree_mass[p] += subtree_mass[i];
        }
    }
    match subtree_mass.iter().position(|&m| m <= 0.0) {
        Some(i) => Err(ModelError::MovesNoMass {
            joint: bodies[i].joint_name.clone(),
            link: bodies[i].link_name.clone(),
        }),
        None => Ok(()),
    }
}

/// `m·(|c|²·1 − c cᵀ)`: the inertia of a point mass `m` at `c` about the origin.
fn parallel_axis(c: &Vec3<f64>, mass: f64) -> Mat3<f64> {
    let cc = c.dot(c);
    let v = [c.x, c.y, c.z];
    let mut m = [[0.0; 3]; 3];
    for (i, row) in m.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            let delta = if i == j { cc } else { 0.0 };
            *e = mass * (delta - v[i] * v[j]);
        }
    }
    Mat3::c(m)
}

/// The motion of a joint at `value`: rotation about `axis`, or translation along it.
fn joint_motion(prismatic: bool, axis: &Vec3<f64>, value: f64) -> Transform {
    if prismatic {
        Transform {
            rotation: Mat3::identity(),
            translation: axis.scale_const(value),
        }
    } else {
        Transform {
            rotation: Mat3::from_axis_angle(axis, value),
            translation: Vec3::zero(),
        }
    }
}
