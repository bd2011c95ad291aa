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

mod urdf;

use super::error::ModelError;
use super::spatial::{Mat3, Transform, Vec3};
use urdf::{Builder, element_line};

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
