//! URDF to [`Model`]: validation of links and joints, the role of every joint (coordinate,
//! mimic, locked, fixed) and the merge of fixed links into bodies. Kept apart from the model, as
//! Pinocchio keeps its parsers apart from its model; the conventions are in the parent module.

mod bodies;

use std::collections::HashMap;

use super::{Model, ModelConfig};
use crate::dynamics::error::ModelError;
use crate::dynamics::spatial::Vec3;

/// What one URDF joint becomes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Role {
    Fixed,
    Locked(f64),
    Coordinate {
        index: usize,
        multiplier: f64,
        offset: f64,
    },
}

pub(super) struct Builder<'a> {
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
pub(super) fn element_line(urdf: &str, kind: &str, name: &str) -> Option<usize> {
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
    pub(super) fn new(
        robot: &'a urdf_rs::Robot,
        config: &'a ModelConfig,
    ) -> Result<Self, ModelError> {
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

    pub(super) fn build(self) -> Result<Model, ModelError> {
        let (roles, joint_names) = self.roles()?;
        let g = Vec3::from_array(self.config.gravity);
        if !g.is_finite() {
            return Err(ModelError::NonFiniteConfig("gravity".into()));
        }
        let (bodies, link_place) = self.bodies(&roles);
        bodies::check_subtree_mass(&bodies)?;
        let external = self.external(&link_place)?;
        Ok(Model {
            bodies,
            joint_names,
            gravity: g,
            external,
            root_link: self.robot.links[self.root].name.clone(),
        })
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
