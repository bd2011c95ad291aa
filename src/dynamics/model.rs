//! The robot model: what the robot is (immutable), built from a URDF.
//!
//! Conventions (documented here once):
//! - The URDF root link is fixed at the world origin; gravity and external wrenches are given in
//!   root-link (= world) coordinates. Gravity defaults to (0, 0, −9.81) m/s².
//! - Bodies: every movable, not locked joint starts a body; links attached through fixed (or
//!   locked) joints are merged into it (masses, COMs and inertias combined with the parallel-axis
//!   theorem). A body is named after the child link of its joint. The root link and everything
//!   fixed to it never move and are not a body.
//! - Joint order (the coordinates `q`): the configured list of names, or by default every movable,
//!   non-mimic, not locked joint in depth-first tree order (children in document order).
//! - Movable joints not in a configured list are locked at 0, or at their `locked` value; a locked
//!   joint becomes a fixed joint at that value.
//! - `<mimic joint=J multiplier=m offset=o>`: a dependent coordinate `q = m·q_J + o` when `J` is
//!   a coordinate (its torque then adds `m·τ` to `J`'s effort), locked at `m·v + o` when `J` is
//!   locked at `v`. A mimic joint cannot itself be listed, and a mimic of a mimic is rejected.
//! - Inertials: urdf-rs reads a missing `<inertial>` as mass 0 with zero inertia, so the two cannot
//!   be told apart; such a link is massless. A massless link is fine as long as the joint that
//!   moves it moves some mass (a child link carries it); a movable joint whose whole subtree has no
//!   mass is an error. Negative mass, zero mass with non-zero inertia, a negative diagonal inertia
//!   entry and non-finite numbers are errors naming the link or joint.
//! - External wrench ("manipulating load"): a force and torque exerted *on* the named link *by*
//!   the environment, constant in world coordinates, the force acting at the origin of the link's
//!   frame. It enters `Q = M q'' + C q' + g − Jᵀ F_ext`. On a link fixed to the root it has no effect.
//! - Geometry (`<visual>`, `<collision>`, meshes, `package://` paths), `<transmission>`, limits and
//!   `<dynamics>` are ignored.

use std::collections::HashMap;

use super::error::ModelError;
use super::spatial::{Mat3, Transform, Vec3};

/// How the model is cut out of a URDF.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelConfig {
    /// The coordinates, in order; `None` = every movable joint in depth-first tree order.
    pub joints: Option<Vec<String>>,
    /// Joints locked at a value (rad or m): they become fixed joints.
    pub locked: Vec<(String, f64)>,
    /// Gravity in world (root link) coordinates, m/s².
    pub gravity: [f64; 3],
    /// An optional constant external wrench on a link.
    pub external_wrench: Option<ExternalWrench>,
}

impl Default for ModelConfig {
    fn default() -> Self {
        Self {
            joints: None,
            locked: Vec::new(),
            gravity: [0.0, 0.0, -9.81],
            external_wrench: None,
        }
    }
}

/// A wrench exerted on `link` by the environment, constant in world coordinates; the force acts
/// at the origin of the link's frame (N, N·m).
#[derive(Clone, Debug, PartialEq)]
pub struct ExternalWrench {
    pub link: String,
    pub force: [f64; 3],
    pub torque: [f64; 3],
}

/// The motion a body's joint allows, about or along the body's z axis (axes are aligned at build time).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum JointKind {
    Revolute,
    Prismatic,
}

/// One moving rigid body (a movable joint's child link plus everything fixed to it).
#[derive(Clone, Debug, PartialEq)]
pub struct Body {
    /// The child link of the body's joint.
    pub link_name: String,
    pub joint_name: String,
    /// Index of the parent body (always smaller), `None` for a body hanging from the root.
    pub parent: Option<usize>,
    pub kind: JointKind,
    /// Pose of the joint frame (before the joint's motion) in the parent body frame (or the world);
    /// its z axis is the joint axis.
    pub parent_from_joint: Transform,
    /// The body's joint value is `multiplier · q[coordinate] + offset` (1, 0 unless a mimic).
    pub coordinate: usize,
    pub multiplier: f64,
    pub offset: f64,
    /// Merged mass (kg), COM in the body frame (m).
    pub mass: f64,
    pub com: Vec3<f64>,
    /// Rotational inertia about the body-frame origin, body axes (kg·m²).
    pub inertia_about_origin: Mat3<f64>,
    /// Planar inertia `∫ r rᵀ dm = ½ tr(I_c)·1 − I_c` about the COM, body axes (kg·m²).
    pub planar_inertia_about_com: Mat3<f64>,
}

/// An external wrench resolved to a body.
#[derive(Clone, Debug, PartialEq)]
pub struct BodyWrench {
    pub body: usize,
    /// Where the force acts, in the body frame.
    pub point_in_body: Vec3<f64>,
    pub force_world: Vec3<f64>,
    pub torque_world: Vec3<f64>,
}

/// The immutable robot model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub(crate) bodies: Vec<Body>,
    pub(crate) joint_names: Vec<String>,
    pub(crate) gravity: Vec3<f64>,
    pub(crate) external: Option<BodyWrench>,
    pub(crate) root_link: String,
}

impl Model {
    /// Parse a URDF document and build the model.
    pub fn from_urdf_str(urdf: &str, config: &ModelConfig) -> Result<Self, ModelError> {
        let robot = urdf_rs::read_from_string(urdf)
            .map_err(|e| ModelError::Urdf(e.to_string().replace('\n', " ")))?;
        Self::from_urdf(&robot, config).map_err(|error| {
            let line = error
                .element()
                .and_then(|(kind, name)| element_line(urdf, kind, name));
            match line {
                Some(line) => ModelError::AtLine {
                    line,
                    error: Box::new(error),
                },
                None => error,
            }
        })
    }

    /// Build the model from a parsed URDF.
    pub fn from_urdf(robot: &urdf_rs::Robot, config: &ModelConfig) -> Result<Self, ModelError> {
        Builder::new(robot, config)?.build()
    }

    /// Names of the coordinates (joints), in the order of `q`.
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }
    /// Number of coordinates.
    pub fn nq(&self) -> usize {
        self.joint_names.len()
    }
    /// The moving bodies, parents before children.
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// Gravity in world coordinates.
    pub fn gravity(&self) -> [f64; 3] {
        self.gravity.to_array()
    }
    /// The root link (fixed at the world origin).
    pub fn root_link(&self) -> &str {
        &self.root_link
    }
    /// The external wrench, if it acts on a moving body.
    pub fn external_wrench(&self) -> Option<&BodyWrench> {
        self.external.as_ref()
    }
}

/// What one URDF joint becomes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Role {
    Fixed,
    Locked(f64),
    Coordinate {
        index: usize,
        multiplier: f64,
        offset: f64,
    },
}

struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    config: &'a ModelConfig,
    root: usize,
    /// Joint indices whose parent is each link, in document order.
    child_joints: Vec<Vec<usize>>,
    /// Joints in depth-first order from the root.
    dfs_joints: Vec<usize>,
    joint_by_name: HashMap<&'a str, usize>,
    link_by_name: HashMap<&'a str, usize>,
}

fn is_movable(kind: &urdf_rs::JointType) -> bool {
    matches!(
        kind,
        urdf_rs::JointType::Revolute
            | urdf_rs::JointType::Continuous
            | urdf_rs::JointType::Prismatic
    )
}

fn kind_name(kind: &urdf_rs::JointType) -> String {
    format!("{kind:?}").to_lowercase()
}

fn check_finite(
    kind: &'static str,
    name: &str,
    field: &'static str,
    values: &[f64],
) -> Result<(), ModelError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(ModelError::NonFinite {
            kind,
            name: name.to_owned(),
            field,
            value: format!("{values:?}"),
        })
    }
}

/// The 1-based line of the `<link>` or `<joint>` element named `name` in the URDF text: the
/// first `name="…"` (or `'…'`) attribute whose enclosing tag opens with `<kind`.
fn element_line(urdf: &str, kind: &str, name: &str) -> Option<usize> {
    let opener = format!("<{kind}");
    for quoted in [format!("name=\"{name}\""), format!("name='{name}'")] {
        let mut from = 0;
        while let Some(found) = urdf[from..].find(&quoted) {
            let at = from + found;
            let tag_start = urdf[..at].rfind('<')?;
            let tag = &urdf[tag_start..at];
            let opens_kind = tag.starts_with(&opener)
                && tag[opener.len()..].starts_with(|c: char| c.is_whitespace());
            if opens_kind && !tag.contains('>') {
                return Some(urdf[..tag_start].matches('\n').count() + 1);
            }
            from = at + quoted.len();
        }
    }
    None
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot, config: &'a ModelConfig) -> Result<Self, ModelError> {
        if robot.links.is_empty() {
            return Err(ModelError::NoLinks);
        }
        let mut link_by_name = HashMap::new();
        for (i, link) in robot.links.iter().enumerate() {
            if link_by_name.insert(link.name.as_str(), i).is_some() {
                return Err(ModelError::DuplicateLink(link.name.clone()));
            }
        }
        let mut joint_by_name = HashMap::new();
        let mut parent_joint: Vec<Option<usize>> = vec![None; robot.links.len()];
        let mut child_joints = vec![Vec::new(); robot.links.len()];
        for (ji, joint) in robot.joints.iter().enumerate() {
            if joint_by_name.insert(joint.name.as_str(), ji).is_some() {
                return Err(ModelError::DuplicateJoint(joint.name.clone()));
            }
            let lookup = |role: &'static str, link: &str| {
                link_by_name
                    .get(link)
                    .copied()
                    .ok_or_else(|| ModelError::UnknownLink {
                        joint: joint.name.clone(),
                        role,
                        link: link.to_owned(),
                    })
            };
            let parent = lookup("parent", &joint.parent.link)?;
            let child = lookup("child", &joint.child.link)?;
            if let Some(first) = parent_joint[child] {
                return Err(ModelError::TwoParents {
                    link: joint.child.link.clone(),
                    first: robot.joints[first].name.clone(),
                    second: joint.name.clone(),
                });
            }
            parent_joint[child] = Some(ji);
            child_joints[parent].push(ji);
            Self::validate_joint(joint)?;
        }
        for link in &robot.links {
            Self::validate_link(link)?;
        }
        let roots: Vec<usize> = (0..robot.links.len())
            .filter(|&l| parent_joint[l].is_none())
            .collect();
        let root = match roots.as_slice() {
            [] => return Err(ModelError::NoRoot),
            [root] => *root,
            many => {
                let names: Vec<&str> = many.iter().map(|&l| robot.links[l].name.as_str()).collect();
                return Err(ModelError::SeveralRoots(names.join(", ")));
            }
        };
        // Depth-first order, children in document order; also checks connectivity.
        let mut dfs_joints = Vec::with_capacity(robot.joints.len());
        let mut visited = vec![false; robot.links.len()];
        let mut stack = vec![root];
        while let Some(link) = stack.pop() {
            visited[link] = true;
            for &ji in child_joints[link].iter().rev() {
                let child = link_by_name[robot.joints[ji].child.link.as_str()];
                stack.push(child);
            }
            if let Some(ji) = parent_joint[link] {
                dfs_joints.push(ji);
            }
        }
        if let Some(l) = visited.iter().position(|v| !v) {
            return Err(ModelError::Disconnected {
                link: robot.links[l].name.clone(),
                root: robot.links[root].name.clone(),
            });
        }
        Ok(Self {
            robot,
            config,
            root,
            child_joints,
            dfs_joints,
            joint_by_name,
            link_by_name,
        })
    }

    fn validate_joint(joint: &urdf_rs::Joint) -> Result<(), ModelError> {
        let name = joint.name.as_str();
        check_finite("joint", name, "<origin xyz>", &joint.origin.xyz.0)?;
        check_finite("joint", name, "<origin rpy>", &joint.origin.rpy.0)?;
        match joint.joint_type {
            urdf_rs::JointType::Fixed => {}
            ref k if is_movable(k) => {
                check_finite("joint", name, "<axis xyz>", &joint.axis.xyz.0)?;
                if Vec3::from_array(joint.axis.xyz.0).norm() == 0.0 {
                    return Err(ModelError::ZeroAxis(joint.name.clone()));
                }
                if let Some(mimic) = &joint.mimic {
                    check_finite(
                        "joint",
                        name,
                        "<mimic multiplier/offset>",
                        &[mimic.multiplier.unwrap_or(1.0), mimic.offset.unwrap_or(0.0)],
                    )?;
                }
            }
            ref other => {
                return Err(ModelError::UnsupportedJointType {
                    joint: joint.name.clone(),
                    kind: kind_name(other),
                });
            }
        }
        Ok(())
    }

    fn validate_link(link: &urdf_rs::Link) -> Result<(), ModelError> {
        let name = link.name.as_str();
        let inertial = &link.inertial;
        check_finite(
            "link",
            name,
            "<inertial> <origin xyz>",
            &inertial.origin.xyz.0,
        )?;
        check_finite(
            "link",
            name,
            "<inertial> <origin rpy>",
            &inertial.origin.rpy.0,
        )?;
        check_finite(
            "link",
            name,
            "<inertial> <mass value>",
            &[inertial.mass.value],
        )?;
        let i = &inertial.inertia;
        let entries = [i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz];
        check_finite("link", name, "<inertial> <inertia>", &entries)?;
        let mass = inertial.mass.value;
        if mass < 0.0 {
            return Err(ModelError::NegativeMass {
                link: link.name.clone(),
                mass,
            });
        }
        if mass == 0.0 && entries.iter().any(|&e| e != 0.0) {
            return Err(ModelError::ZeroMassWithInertia(link.name.clone()));
        }
        for (field, value) in [("ixx", i.ixx), ("iyy", i.iyy), ("izz", i.izz)] {
            if value < 0.0 {
                return Err(ModelError::NegativeInertia {
                    link: link.name.clone(),
                    field,
                    value,
                });
            }
        }
        Ok(())
    }

    fn movable_names(&self) -> String {
        let names: Vec<&str> = self
            .dfs_joints
            .iter()
            .map(|&j| &self.robot.joints[j])
            .filter(|j| is_movable(&j.joint_type))
            .map(|j| j.name.as_str())
            .collect();
        names.join(", ")
    }

    fn movable_joint(&self, context: &'static str, name: &str) -> Result<usize, ModelError> {
        let ji = *self
            .joint_by_name
            .get(name)
            .ok_or_else(|| ModelError::UnknownJoint {
                context,
                name: name.to_owned(),
                available: self.movable_names(),
            })?;
        let kind = &self.robot.joints[ji].joint_type;
        if !is_movable(kind) {
            return Err(ModelError::NotMovable {
                context,
                name: name.to_owned(),
                kind: kind_name(kind),
            });
        }
        Ok(ji)
    }

    /// Decide what every joint becomes, and the coordinate names.
    fn roles(&self) -> Result<(Vec<Role>, Vec<String>), ModelError> {
        let joints = &self.robot.joints;
        let mut locked: Vec<Option<f64>> = vec![None; joints.len()];
        for (name, value) in &self.config.locked {
            let ji = self.movable_joint("lock", name)?;
            if !value.is_finite() {
                return Err(ModelError::NonFiniteConfig(format!(
                    "lock value of \"{name}\""
                )));
            }
            locked[ji] = Some(*value);
        }
        let is_mimic = |ji: usize| joints[ji].mimic.is_some();
        let listed: Vec<usize> = match &self.config.joints {
            Some(names) => {
                let mut seen = vec![false; joints.len()];
                let mut list = Vec::with_capacity(names.len());
                for name in names {
                    let ji = self.movable_joint("joint list", name)?;
                    if seen[ji] {
                        return Err(ModelError::ListedTwice(name.clone()));
                    }
                    seen[ji] = true;
                    if locked[ji].is_some() {
                        return Err(ModelError::ListedAndLocked(name.clone()));
                    }
                    if let Some(m) = &joints[ji].mimic {
                        return Err(ModelError::MimicListed {
                            joint: name.clone(),
                            source_joint: m.joint.clone(),
                        });
                    }
                    list.push(ji);
                }
                list
            }
            None => self
                .dfs_joints
                .iter()
                .copied()
                .filter(|&ji| {
                    is_movable(&joints[ji].joint_type) && !is_mimic(ji) && locked[ji].is_none()
                })
                .collect(),
        };
        let mut roles = vec![Role::Fixed; joints.len()];
        for (ji, joint) in joints.iter().enumerate() {
            if is_movable(&joint.joint_type) && !is_mimic(ji) {
                roles[ji] = Role::Locked(locked[ji].unwrap_or(0.0));
            }
        }
        for (index, &ji) in listed.iter().enumerate() {
            roles[ji] = Role::Coordinate {
                index,
                multiplier: 1.0,
                offset: 0.0,
            };
        }
        for (ji, joint) in joints.iter().enumerate() {
            let Some(mimic) = &joint.mimic else { continue };
            if !is_movable(&joint.joint_type) {
                continue;
            }
            if let Some(value) = locked[ji] {
                roles[ji] = Role::Locked(value);
                continue;
            }
            let bad_source = || ModelError::BadMimicSource {
                joint: joint.name.clone(),
                source_joint: mimic.joint.clone(),
            };
            let source = *self
                .joint_by_name
                .get(mimic.joint.as_str())
                .ok_or_else(bad_source)?;
            if !is_movable(&joints[source].joint_type) || is_mimic(source) {
                return Err(bad_source());
            }
            let multiplier = mimic.multiplier.unwrap_or(1.0);
            let offset = mimic.offset.unwrap_or(0.0);
            roles[ji] = match roles[source] {
                Role::Locked(v) => Role::Locked(multiplier * v + offset),
                Role::Coordinate { index, .. } => Role::Coordinate {
                    index,
                    multiplier,
                    offset,
                },
                Role::Fixed => return Err(bad_source()),
            };
        }
        let names = listed.iter().map(|&ji| joints[ji].name.clone()).collect();
        Ok((roles, names))
    }

    fn build(self) -> Result<Model, ModelError> {
        let (roles, joint_names) = self.roles()?;
        let g = Vec3::from_array(self.config.gravity);
        if !g.is_finite() {
            return Err(ModelError::NonFiniteConfig("gravity".into()));
        }
        let links = &self.robot.links;
        let joints = &self.robot.joints;

        struct Accumulator {
            mass: f64,
            first_moment: Vec3<f64>,
            inertia_about_origin: Mat3<f64>,
        }
        let mut bodies: Vec<Body> = Vec::new();
        let mut accumulators: Vec<Accumulator> = Vec::new();
        // Each link's body (None = root) and pose in that body's frame.
        let mut link_place: Vec<Option<(Option<usize>, Transform)>> = vec![None; links.len()];
        let mut stack = vec![(self.root, None::<usize>, Transform::identity())];
        while let Some((link, body, body_from_link)) = stack.pop() {
            link_place[link] = Some((body, body_from_link));
            if let Some(b) = body {
                let inertial = &links[link].inertial;
                let mass = inertial.mass.value;
                if mass > 0.0 {
                    let link_from_com =
                        Transform::from_xyz_rpy(inertial.origin.xyz.0, inertial.origin.rpy.0);
                    let body_from_com = body_from_link.compose(&link_from_com);
                    let i = &inertial.inertia;
                    let inertia_com = Mat3::symmetric(i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz);
                    let r = body_from_com.rotation;
                    let rotated = r.matmul(&inertia_com).matmul(&r.transpose());
                    let c = body_from_com.translation;
                    let acc = &mut accumulators[b];
                    acc.mass += mass;
                    acc.first_moment += c.scale_const(mass);
                    acc.inertia_about_origin = acc
                        .inertia_about_origin
                        .add(&rotated)
                        .add(&parallel_axis(&c, mass));
                }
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
                        accumulators.push(Accumulator {
                            mass: 0.0,
                            first_moment: Vec3::zero(),
                            inertia_about_origin: Mat3::c([[0.0; 3]; 3]),
                        });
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
        // Bodies are pushed when their joint is met, but the stack is depth-first: a body's index
        // is still larger than its parent's because the parent body existed before the push.
        for (body, acc) in bodies.iter_mut().zip(&accumulators) {
            body.mass = acc.mass;
            body.inertia_about_origin = acc.inertia_about_origin;
            if acc.mass > 0.0 {
                let c = acc.first_moment.scale_const(1.0 / acc.mass);
                body.com = c;
                let inertia_com = acc
                    .inertia_about_origin
                    .add(&parallel_axis(&c, acc.mass).scaled(-1.0));
                body.planar_inertia_about_com = Mat3::identity()
                    .scaled(0.5 * inertia_com.trace())
                    .add(&inertia_com.scaled(-1.0));
            }
        }
        let mut subtree_mass: Vec<f64> = bodies.iter().map(|b| b.mass).collect();
        for i in (0..bodies.len()).rev() {
            if let Some(p) = bodies[i].parent {
                subtree_mass[p] += subtree_mass[i];
            }
        }
        if let Some(i) = subtree_mass.iter().position(|&m| m <= 0.0) {
            return Err(ModelError::MovesNoMass {
                joint: bodies[i].joint_name.clone(),
                link: bodies[i].link_name.clone(),
            });
        }
        let external = match &self.config.external_wrench {
            None => None,
            Some(w) => {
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
                match link_place[link] {
                    Some((Some(body), place)) => Some(BodyWrench {
                        body,
                        point_in_body: place.translation,
                        force_world: force,
                        torque_world: torque,
                    }),
                    _ => None,
                }
            }
        };
        Ok(Model {
            bodies,
            joint_names,
            gravity: g,
            external,
            root_link: links[self.root].name.clone(),
        })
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

#[cfg(test)]
mod tests {
    use super::element_line;

    #[test]
    fn element_lines_are_found_by_tag_and_name() {
        let text = "<robot name=\"j1\">\n  <link name=\"j1\"/>\n  <joint type=\"fixed\"\n    name='j1'>\n</robot>";
        assert_eq!(element_line(text, "link", "j1"), Some(2));
        assert_eq!(element_line(text, "joint", "j1"), Some(3));
        assert_eq!(element_line(text, "joint", "j2"), None);
        assert_eq!(element_line(text, "link", "j"), None);
    }
}
