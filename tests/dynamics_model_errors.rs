//! Every model error names the element (link, joint, field) it is about.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use hodyn::dynamics::{ExternalWrench, Model, ModelConfig, ModelError};

/// base —j1 (revolute z)→ l1 —j2 (revolute y)→ l2 —fix (fixed)→ tip
const GOOD: &str = r#"<?xml version="1.0"?>
<robot name="r">
  <link name="base"/>
  <joint name="j1" type="revolute">
    <parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1" rpy="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l1">
    <inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <joint name="j2" type="revolute">
    <parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.2" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <link name="l2">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="fix" type="fixed">
    <parent link="l2"/><child link="tip"/><origin xyz="0.2 0 0"/>
  </joint>
  <link name="tip"/>
</robot>"#;

fn build(urdf: &str, config: &ModelConfig) -> Result<Model, ModelError> {
    Model::from_urdf_str(urdf, config)
}

fn err(urdf: &str, config: &ModelConfig) -> String {
    match build(urdf, config) {
        Ok(_) => panic!("expected an error"),
        Err(e) => e.to_string(),
    }
}

fn expect(urdf: &str, config: &ModelConfig, needles: &[&str]) {
    let message = err(urdf, config);
    for needle in needles {
        assert!(
            message.contains(needle),
            "{message:?} should name {needle:?}"
        );
    }
    assert!(!message.contains('\n'), "one line: {message:?}");
}

fn with_joints(names: &[&str]) -> ModelConfig {
    ModelConfig {
        joints: Some(names.iter().map(|s| s.to_string()).collect()),
        ..ModelConfig::default()
    }
}

#[test]
fn the_good_urdf_builds() {
    let model = build(GOOD, &ModelConfig::default()).unwrap();
    assert_eq!(model.joint_names(), ["j1", "j2"]);
    assert_eq!(model.root_link(), "base");
}

#[test]
fn malformed_xml_is_an_urdf_error() {
    expect(
        &GOOD.replace("</robot>", ""),
        &ModelConfig::default(),
        &["URDF"],
    );
    expect("not xml at all", &ModelConfig::default(), &["URDF"]);
}

#[test]
fn a_moving_leaf_without_inertial_is_named() {
    let urdf = GOOD.replace(
        r#"<inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.002" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>"#,
        "",
    );
    expect(
        &urdf,
        &ModelConfig::default(),
        &["j2", "l2", "no <inertial>"],
    );
    // A massless intermediate link is fine while its child carries mass.
    let urdf = GOOD.replace(
        r#"<inertial><origin xyz="0 0 0.1"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#,
        "",
    );
    assert!(build(&urdf, &ModelConfig::default()).is_ok());
}

#[test]
fn bad_masses_and_inertias_are_named() {
    expect(
        &GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#),
        &ModelConfig::default(),
        &["l2", "negative"],
    );
    expect(
        &GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="0"/>"#),
        &ModelConfig::default(),
        &["l2", "mass", "0"],
    );
    expect(
        &GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="nan"/>"#),
        &ModelConfig::default(),
        &["l2", "mass", "not finite"],
    );
    expect(
        &GOOD.replace(r#"iyy="0.002""#, r#"iyy="-0.002""#),
        &ModelConfig::default(),
        &["l2", "iyy", "negative"],
    );
}

#[test]
fn bad_numbers_and_axes_are_named() {
    expect(
        &GOOD.replace(
            r#"<origin xyz="0 0 0.2" rpy="0 0 0"/>"#,
            r#"<origin xyz="0 0 inf" rpy="0 0 0"/>"#,
        ),
        &ModelConfig::default(),
        &["j2", "origin xyz", "not finite"],
    );
    expect(
        &GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#),
        &ModelConfig::default(),
        &["j2", "axis", "zero"],
    );
    let gravity = ModelConfig {
        gravity: [0.0, f64::NAN, 0.0],
        ..ModelConfig::default()
    };
    expect(GOOD, &gravity, &["gravity"]);
}

#[test]
fn tree_structure_errors_are_named() {
    expect(
        &GOOD.replace(r#"<child link="l2"/>"#, r#"<child link="nowhere"/>"#),
        &ModelConfig::default(),
        &["j2", "child", "nowhere"],
    );
    expect(
        &GOOD.replace(
            r#"<link name="tip"/>"#,
            r#"<link name="tip"/><link name="tip"/>"#,
        ),
        &ModelConfig::default(),
        &["tip", "twice"],
    );
    expect(
        &GOOD.replace(
            r#"<link name="tip"/>"#,
            r#"<link name="tip"/><link name="stray"/>"#,
        ),
        &ModelConfig::default(),
        &["base", "stray", "root"],
    );
    let two_parents = GOOD.replace(
        "</robot>",
        r#"<joint name="again" type="fixed"><parent link="base"/><child link="l2"/></joint></robot>"#,
    );
    expect(
        &two_parents,
        &ModelConfig::default(),
        &["l2", "j2", "again"],
    );
    expect(
        &GOOD.replace(
            r#"type="revolute">
    <parent link="l1"/>"#,
            r#"type="floating">
    <parent link="l1"/>"#,
        ),
        &ModelConfig::default(),
        &["j2", "floating"],
    );
}

#[test]
fn configuration_errors_name_the_joint() {
    expect(GOOD, &with_joints(&["j1", "elbow"]), &["elbow", "j1, j2"]);
    expect(GOOD, &with_joints(&["j1", "fix"]), &["fix", "fixed"]);
    expect(GOOD, &with_joints(&["j1", "j1"]), &["j1", "twice"]);
    let lock_unknown = ModelConfig {
        locked: vec![("wrist".into(), 0.1)],
        ..ModelConfig::default()
    };
    expect(GOOD, &lock_unknown, &["wrist", "lock"]);
    let listed_and_locked = ModelConfig {
        joints: Some(vec!["j1".into(), "j2".into()]),
        locked: vec![("j2".into(), 0.1)],
        ..ModelConfig::default()
    };
    expect(GOOD, &listed_and_locked, &["j2", "locked"]);
    let wrench = ModelConfig {
        external_wrench: Some(ExternalWrench {
            link: "gripper".into(),
            force: [0.0; 3],
            torque: [0.0; 3],
        }),
        ..ModelConfig::default()
    };
    expect(GOOD, &wrench, &["gripper"]);
}

#[test]
fn mimic_errors_name_both_joints() {
    let mimic = GOOD.replace(
        r#"<axis xyz="0 1 0"/>"#,
        r#"<axis xyz="0 1 0"/><mimic joint="j1" multiplier="2"/>"#,
    );
    // Listing a mimic joint is rejected with the source named.
    expect(&mimic, &with_joints(&["j1", "j2"]), &["j2", "mimic", "j1"]);
    // A mimic of an unknown joint.
    let dangling = GOOD.replace(
        r#"<axis xyz="0 1 0"/>"#,
        r#"<axis xyz="0 1 0"/><mimic joint="ghost"/>"#,
    );
    expect(&dangling, &ModelConfig::default(), &["j2", "ghost"]);
    // By default the mimic follows its source; locked source → locked mimic.
    let model = build(&mimic, &ModelConfig::default()).unwrap();
    assert_eq!(model.joint_names(), ["j1"]);
    assert_eq!(model.bodies()[1].multiplier, 2.0);
}

#[test]
fn unlisted_joints_are_locked_at_zero_or_their_value() {
    let model = build(GOOD, &with_joints(&["j2"])).unwrap();
    assert_eq!(model.joint_names(), ["j2"]);
    assert_eq!(model.bodies().len(), 1);
    assert_eq!(model.bodies()[0].link_name, "l2");
}

#[test]
fn errors_about_an_element_carry_its_line() {
    let line_of =
        |text: &str, needle: &str| text.lines().position(|l| l.contains(needle)).unwrap() + 1;
    let urdf = GOOD.replace(r#"<axis xyz="0 1 0"/>"#, r#"<axis xyz="0 0 0"/>"#);
    let message = err(&urdf, &ModelConfig::default());
    let line = line_of(&urdf, r#"<joint name="j2""#);
    assert!(
        message.starts_with(&format!("line {line}: joint \"j2\"")),
        "{message}"
    );
    let urdf = GOOD.replace(r#"<mass value="0.5"/>"#, r#"<mass value="-0.5"/>"#);
    let message = err(&urdf, &ModelConfig::default());
    let line = line_of(&urdf, r#"<link name="l2""#);
    assert!(
        message.starts_with(&format!("line {line}: link \"l2\"")),
        "{message}"
    );
    // Configuration errors have no line.
    assert!(err(GOOD, &with_joints(&["nope"])).starts_with("joint list"));
}
