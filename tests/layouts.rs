//! The Foxglove (JSON) and PlotJuggler (XML) layouts under launch-configs/ parse, hang together
//! (every panel referenced exists, splitter counts match) and refer only to hodyn's topics and
//! to fields that exist in those topics' message types (the generated `RosMessage::FIELDS`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeSet;

use hodyn::msgs::RosMessage;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};
use hodyn::msgs::sensor_msgs::msg::JointState;
use quick_xml::events::Event;
use serde_json::Value;

const FOXGLOVE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/launch-configs/foxglove-layout.json"
);
const PLOTJUGGLER: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/launch-configs/plotjuggler-layout.xml"
);

/// hodyn's topics under the root namespace (docs/interfaces.md) and their types.
const TOPICS: [(&str, &str); 7] = [
    ("/joint_accelerations", JointAccelerations::TYPE_NAME),
    (
        "/joint_higher_derivatives",
        JointHigherDerivatives::TYPE_NAME,
    ),
    ("/acceleration_energies", AccelerationEnergies::TYPE_NAME),
    ("/higher_order_torques", HigherOrderTorques::TYPE_NAME),
    ("/estimated_joint_states", JointState::TYPE_NAME),
    ("/segments", SegmentArray::TYPE_NAME),
    ("/diagnostics", DiagnosticArray::TYPE_NAME),
];

fn topic_type(topic: &str) -> Option<&'static str> {
    TOPICS.iter().find(|(t, _)| *t == topic).map(|(_, ty)| *ty)
}

/// One step of a field path: a field name and an optional array index.
struct Step {
    field: String,
    index: Option<usize>,
}

fn parse_step(text: &str) -> Result<Step, String> {
    match text.split_once('[') {
        None => Ok(Step {
            field: text.to_owned(),
            index: None,
        }),
        Some((field, rest)) => {
            let index = rest
                .strip_suffix(']')
                .and_then(|i| i.parse().ok())
                .ok_or_else(|| format!("bad index in `{text}`"))?;
            Ok(Step {
                field: field.to_owned(),
                index: Some(index),
            })
        }
    }
}

/// A `.msg` field type → (element type, array bound: None = scalar, Some(None) = unbounded).
fn split_array(ros_type: &str) -> (&str, Option<Option<usize>>) {
    match ros_type.split_once('[') {
        None => (ros_type, None),
        Some((element, bound)) => {
            let bound = bound.trim_end_matches(']').trim_start_matches("<=");
            (element, Some(bound.parse().ok()))
        }
    }
}

const NUMERIC: [&str; 12] = [
    "float64", "float32", "int8", "int16", "int32", "int64", "uint8", "uint16", "uint32", "uint64",
    "byte", "bool",
];

/// Full name of a nested message type written in a .msg file of package `package`.
fn nested_type_name(element: &str, package: &str) -> String {
    match element.split_once('/') {
        Some((pkg, name)) => format!("{pkg}/msg/{name}"),
        None => format!("{package}/msg/{element}"),
    }
}

/// Checks that `steps` name a numeric value inside `type_name`; returns what is wrong.
fn check_numeric_path(type_name: &str, steps: &[Step]) -> Result<(), String> {
    let Some((last, init)) = steps.split_last() else {
        return Err(format!("no field of {type_name} named"));
    };
    let mut current = type_name.to_owned();
    for (i, step) in steps.iter().enumerate() {
        let info = hodyn::msgs::type_info(&current)
            .ok_or_else(|| format!("type {current} is not generated"))?;
        let field = info
            .fields
            .iter()
            .find(|f| f.name == step.field)
            .ok_or_else(|| format!("{current} has no field `{}`", step.field))?;
        let (element, bound) = split_array(field.ros_type);
        match (step.index, bound) {
            (Some(_), None) => return Err(format!("{current}.{} is not an array", step.field)),
            (Some(index), Some(Some(n))) if index >= n => {
                return Err(format!(
                    "{current}.{}[{index}] is out of [0, {n})",
                    step.field
                ));
            }
            (None, Some(_)) => {
                return Err(format!("{current}.{} is an array: index it", step.field));
            }
            _ => {}
        }
        if i == init.len() {
            return if NUMERIC.contains(&element) {
                Ok(())
            } else {
                Err(format!(
                    "{current}.{} is {element}, not a number",
                    last.field
                ))
            };
        }
        let package = current.split('/').next().unwrap_or_default().to_owned();
        current = nested_type_name(element, &package);
    }
    Ok(())
}

/// `/topic.field[0].sub` (Foxglove message path) → errors, if any.
fn check_foxglove_path(path: &str) -> Result<(), String> {
    let (topic, fields) = path
        .split_once('.')
        .ok_or_else(|| format!("`{path}` has no field"))?;
    let type_name = topic_type(topic).ok_or_else(|| format!("`{topic}` is not a hodyn topic"))?;
    let steps = fields
        .split('.')
        .map(parse_step)
        .collect::<Result<Vec<_>, _>>()?;
    check_numeric_path(type_name, &steps)
}

/// Panel ids a Foxglove mosaic node refers to.
fn mosaic_ids(node: &Value, out: &mut Vec<String>) {
    match node {
        Value::String(id) => out.push(id.clone()),
        Value::Object(split) => {
            assert!(
                matches!(
                    split.get("direction").and_then(Value::as_str),
                    Some("row" | "column")
                ),
                "split without direction: {node}"
            );
            for side in ["first", "second"] {
                mosaic_ids(
                    split
                        .get(side)
                        .unwrap_or_else(|| panic!("split without {side}")),
                    out,
                );
            }
        }
        other => panic!("unexpected layout node {other}"),
    }
}

#[test]
fn foxglove_layout_refers_to_existing_topics_and_fields() {
    let text = std::fs::read_to_string(FOXGLOVE).expect("read foxglove layout");
    let layout: Value = serde_json::from_str(&text).expect("foxglove layout is JSON");
    let configs = layout["configById"].as_object().expect("configById object");
    let mut referenced = Vec::new();
    mosaic_ids(&layout["layout"], &mut referenced);
    let mut errors = Vec::new();
    let mut plotted_topics = BTreeSet::new();
    let mut i = 0;
    while i < referenced.len() {
        let id = referenced[i].clone();
        i += 1;
        let Some(config) = configs.get(&id) else {
            errors.push(format!("panel {id} is referenced but not configured"));
            continue;
        };
        match id.split('!').next().unwrap_or_default() {
            "Tab" => {
                for tab in config["tabs"].as_array().expect("tabs array") {
                    mosaic_ids(&tab["layout"], &mut referenced);
                }
            }
            "Plot" => {
                let paths = config["paths"].as_array().expect("plot paths");
                assert!(!paths.is_empty(), "{id} plots nothing");
                for path in paths {
                    let value = path["value"].as_str().expect("path value");
                    plotted_topics.insert(value.split('.').next().unwrap_or_default().to_owned());
                    if let Err(e) = check_foxglove_path(value) {
                        errors.push(format!("{id}: {e}"));
                    }
                    let method = path["timestampMethod"].as_str();
                    assert!(
                        matches!(method, Some("headerStamp" | "receiveTime")),
                        "{id}: timestampMethod {method:?}"
                    );
                }
            }
            "RawMessages" => {
                let topic = config["topicPath"].as_str().expect("topicPath");
                if topic_type(topic).is_none() {
                    errors.push(format!("{id}: `{topic}` is not a hodyn topic"));
                }
            }
            "DiagnosticSummary" => {
                let topic = config["topicToRender"].as_str().expect("topicToRender");
                if topic_type(topic) != Some(DiagnosticArray::TYPE_NAME) {
                    errors.push(format!("{id}: `{topic}` does not carry DiagnosticArray"));
                }
            }
            other => errors.push(format!("{id}: unexpected panel type {other}")),
        }
    }
    let referenced: BTreeSet<&String> = referenced.iter().collect();
    for id in configs.keys() {
        if !referenced.contains(id) {
            errors.push(format!("panel {id} is configured but not in the layout"));
        }
    }
    assert!(errors.is_empty(), "{errors:#?}");
    // Sensible means every output quantity is on screen.
    for topic in [
        "/joint_higher_derivatives",
        "/acceleration_energies",
        "/higher_order_torques",
        "/joint_accelerations",
    ] {
        assert!(plotted_topics.contains(topic), "{topic} not plotted");
    }
}

/// `/topic/field[0]/sub` (PlotJuggler curve name) → errors, if any.
fn check_plotjuggler_curve(name: &str) -> Result<(), String> {
    let (topic, type_name) = TOPICS
        .iter()
        .find(|(t, _)| {
            name.strip_prefix(t)
                .is_some_and(|rest| rest.starts_with('/'))
        })
        .ok_or_else(|| format!("`{name}` is not on a hodyn topic"))?;
    let steps = name[topic.len() + 1..]
        .split('/')
        .map(parse_step)
        .collect::<Result<Vec<_>, _>>()?;
    check_numeric_path(type_name, &steps)
}

#[test]
fn plotjuggler_layout_refers_to_existing_topics_and_fields() {
    let text = std::fs::read_to_string(PLOTJUGGLER).expect("read plotjuggler layout");
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut errors = Vec::new();
    let mut curves = 0;
    let mut splitters_checked = 0;
    let mut root_seen = false;
    // Per open DockSplitter: declared count, number of sizes, children seen.
    let mut splitters: Vec<(usize, usize, usize)> = Vec::new();
    let mut depth_of_splitter: Vec<usize> = Vec::new();
    let mut depth = 0usize;
    loop {
        let event = reader
            .read_event()
            .expect("plotjuggler layout is well-formed XML");
        let (element, is_empty) = match &event {
            Event::Start(e) => (Some(e.clone()), false),
            Event::Empty(e) => (Some(e.clone()), true),
            Event::End(_) => {
                depth -= 1;
                if depth_of_splitter.last() == Some(&depth) {
                    depth_of_splitter.pop();
                    let (count, sizes, children) = splitters.pop().expect("open splitter");
                    splitters_checked += 1;
                    if count != children || sizes != count {
                        errors.push(format!(
                            "DockSplitter count {count}, {sizes} sizes, {children} children"
                        ));
                    }
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let Some(e) = element else { continue };
        let name = e.name().into_inner().to_owned();
        // quick-xml 0.42 deprecates unescape_value for normalized_value(XmlVersion); both read
        // these plain attributes the same.
        #[allow(deprecated)]
        let attr = |key: &str| -> Option<String> {
            e.try_get_attribute(key)
                .expect("attribute syntax")
                .map(|a| a.unescape_value().expect("attribute text").into_owned())
        };
        if depth == 0 {
            assert_eq!(name, "root", "root element");
            root_seen = true;
        }
        if (name == "DockArea" || name == "DockSplitter")
            && depth
                .checked_sub(1)
                .is_some_and(|parent| depth_of_splitter.last() == Some(&parent))
            && let Some(top) = splitters.last_mut()
        {
            top.2 += 1;
        }
        match name.as_str() {
            "DockSplitter" => {
                let count: usize = attr("count").and_then(|c| c.parse().ok()).expect("count");
                let sizes = attr("sizes").expect("sizes").split(';').count();
                let orientation = attr("orientation");
                assert!(
                    matches!(orientation.as_deref(), Some("-" | "|")),
                    "orientation {orientation:?}"
                );
                splitters.push((count, sizes, 0));
                depth_of_splitter.push(depth);
            }
            "curve" => {
                curves += 1;
                let curve = attr("name").expect("curve name");
                if let Err(err) = check_plotjuggler_curve(&curve) {
                    errors.push(err);
                }
            }
            "selected_topics" => {
                for topic in attr("value").expect("value").split(';') {
                    if topic_type(topic).is_none() {
                        errors.push(format!("selected topic `{topic}` is not a hodyn topic"));
                    }
                }
            }
            _ => {}
        }
        if !is_empty {
            depth += 1;
        }
    }
    assert!(root_seen, "no root element");
    assert!(curves >= 20, "only {curves} curves");
    // 4 tabs, the energies tab with two nested row splitters.
    assert_eq!(splitters_checked, 6, "DockSplitters checked");
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn the_checker_rejects_what_does_not_exist() {
    // The checks above must be able to fail: a misspelt field, a wrong topic, a missing index.
    assert!(check_foxglove_path("/joint_higher_derivatives.jerk[0]").is_ok());
    assert!(check_foxglove_path("/joint_higher_derivatives.header.stamp.sec").is_ok());
    assert!(check_foxglove_path("/joint_higher_derivatives.jerks[0]").is_err());
    assert!(check_foxglove_path("/joint_higher_derivative.jerk[0]").is_err());
    assert!(check_foxglove_path("/joint_higher_derivatives.jerk").is_err());
    assert!(check_foxglove_path("/joint_higher_derivatives.name[0]").is_err());
    assert!(check_foxglove_path("/segments.segments[0].coefficients[5]").is_ok());
    assert!(check_foxglove_path("/segments.segments[0].coefficients[6]").is_err());
    assert!(check_plotjuggler_curve("/acceleration_energies/third_order").is_ok());
    assert!(check_plotjuggler_curve("/acceleration_energies/fourth_order").is_err());
    assert!(check_plotjuggler_curve("/higher_order_torques/effort[1]").is_ok());
    assert!(check_plotjuggler_curve("/higher_order_torques/effort").is_err());
}
