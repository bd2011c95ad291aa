//! Errors of the dynamics module: building a [`Model`](super::Model) from a URDF, and evaluating.

use thiserror::Error;

/// Why a URDF (with its configuration) could not become a [`Model`](super::Model).
/// Every message names the element (link or joint, and the field).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ModelError {
    #[error("URDF is not valid: {0}")]
    Urdf(String),
    #[error("URDF has no links")]
    NoLinks,
    #[error("URDF has no root link (every link is some joint's child: a cycle)")]
    NoRoot,
    #[error("URDF has several root links ({0}): the links must form one tree")]
    SeveralRoots(String),
    #[error("link \"{link}\" is not connected to the root link \"{root}\" (a cycle?)")]
    Disconnected { link: String, root: String },
    #[error("link \"{0}\" is defined twice")]
    DuplicateLink(String),
    #[error("joint \"{0}\" is defined twice")]
    DuplicateJoint(String),
    #[error("joint \"{joint}\": its {role} link \"{link}\" is not defined")]
    UnknownLink {
        joint: String,
        role: &'static str,
        link: String,
    },
    #[error("link \"{link}\" is the child of two joints, \"{first}\" and \"{second}\"")]
    TwoParents {
        link: String,
        first: String,
        second: String,
    },
    #[error(
        "joint \"{joint}\" has type {kind}, which is not supported (revolute, continuous, prismatic, fixed)"
    )]
    UnsupportedJointType { joint: String, kind: String },
    #[error("{kind} \"{name}\": {field} is not finite ({value})")]
    NonFinite {
        /// `"link"` or `"joint"`.
        kind: &'static str,
        name: String,
        field: &'static str,
        value: String,
    },
    #[error("joint \"{0}\": <axis xyz> is zero")]
    ZeroAxis(String),
    #[error("link \"{link}\": <mass value=\"{mass}\"> is negative")]
    NegativeMass { link: String, mass: f64 },
    #[error("link \"{0}\": <mass> is 0 but <inertia> is not zero")]
    ZeroMassWithInertia(String),
    #[error("link \"{link}\": <inertia {field}> is negative ({value})")]
    NegativeInertia {
        link: String,
        field: &'static str,
        value: f64,
    },
    #[error(
        "joint \"{joint}\" moves no mass: link \"{link}\" and everything attached to it have no <inertial> (or mass 0)"
    )]
    MovesNoMass { joint: String, link: String },
    #[error("{context}: no joint named \"{name}\" (movable joints: {available})")]
    UnknownJoint {
        context: &'static str,
        name: String,
        available: String,
    },
    #[error("{context}: joint \"{name}\" is {kind}, not a movable joint")]
    NotMovable {
        context: &'static str,
        name: String,
        kind: String,
    },
    #[error("joint list: joint \"{0}\" is listed twice")]
    ListedTwice(String),
    #[error("joint \"{0}\" is both listed and locked")]
    ListedAndLocked(String),
    #[error(
        "joint list: joint \"{joint}\" is a <mimic> of \"{source_joint}\"; list \"{source_joint}\" instead (or lock \"{joint}\")"
    )]
    MimicListed { joint: String, source_joint: String },
    #[error(
        "joint \"{joint}\": <mimic joint=\"{source_joint}\"> refers to a joint that is not a movable, non-mimic joint"
    )]
    BadMimicSource { joint: String, source_joint: String },
    #[error("external wrench: no link named \"{0}\"")]
    UnknownWrenchLink(String),
    #[error("{0} is not finite")]
    NonFiniteConfig(String),
    /// Another error, located at a line of the URDF text.
    #[error("line {line}: {error}")]
    AtLine { line: usize, error: Box<ModelError> },
}

impl ModelError {
    /// The URDF element the error is about, as `("link" | "joint", name)`, if any.
    pub fn element(&self) -> Option<(&'static str, &str)> {
        use ModelError::*;
        match self {
            DuplicateLink(link)
            | ZeroMassWithInertia(link)
            | NegativeMass { link, .. }
            | NegativeInertia { link, .. }
            | Disconnected { link, .. } => Some(("link", link)),
            DuplicateJoint(joint)
            | ZeroAxis(joint)
            | UnknownLink { joint, .. }
            | UnsupportedJointType { joint, .. }
            | MovesNoMass { joint, .. }
            | MimicListed { joint, .. }
            | BadMimicSource { joint, .. } => Some(("joint", joint)),
            TwoParents { second, .. } => Some(("joint", second)),
            NonFinite { kind, name, .. } => Some((kind, name)),
            _ => None,
        }
    }
}

/// Why an evaluation could not run (inputs that do not fit the model).
#[derive(Debug, Error, Clone, PartialEq)]
pub enum DynamicsError {
    #[error("{field} has {got} values, the model has {expected} joints")]
    Length {
        field: &'static str,
        got: usize,
        expected: usize,
    },
    #[error("{field}[{index}] is not finite ({value})")]
    NonFinite {
        field: &'static str,
        index: usize,
        value: f64,
    },
    #[error("the workspace was made for another model ({got} bodies, this model has {expected})")]
    WorkspaceMismatch { got: usize, expected: usize },
    #[error(
        "acceleration energy of order {order} needs {needed} derivatives of q (q … q^({order_plus_one})), {got} were given and the jet holds {jet}"
    )]
    OrderTooHigh {
        order: usize,
        needed: usize,
        order_plus_one: usize,
        got: usize,
        jet: usize,
    },
}
