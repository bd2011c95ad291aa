//! The generated types against the interface files they come from (drift), the RIHS01 hashes
//! against those real rosidl generated, and the rosbag2 schema texts against hand-built ones.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod bag_support;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hodyn::msgs::hodyn_msgs::msg::{JointAccelerations, SegmentArray};
use hodyn::msgs::hodyn_msgs::srv::{Evaluate, GetSegments, Reset};
use hodyn::msgs::{ALL_TYPES, RosMessage, RosService, TypeInfo};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Independent minimal reading of a definition: `(type, name)` of each field line.
fn fields_of(text: &str) -> Vec<(String, String)> {
    text.lines()
        .map(|l| l.split('#').next().unwrap().trim())
        .filter(|l| !l.is_empty() && !l.contains('='))
        .map(|l| {
            let mut words = l.split_whitespace();
            (
                words.next().unwrap().to_string(),
                words.next().unwrap().to_string(),
            )
        })
        .collect()
}

/// The definition text of a type, read from its file.
fn definition_text(type_name: &str) -> String {
    let parts: Vec<&str> = type_name.split('/').collect();
    let [package, namespace, name] = parts[..] else {
        panic!("bad type name {type_name}")
    };
    match (package, namespace) {
        ("hodyn_msgs", "msg") => read(&root().join(format!("msg/msg/{name}.msg"))),
        ("hodyn_msgs", "srv") => {
            let (service, part) = name.rsplit_once('_').unwrap();
            let text = read(&root().join(format!("msg/srv/{service}.srv")));
            let (request, response) = text.split_once("\n---\n").expect("one --- line");
            match part {
                "Request" => format!("{request}\n"),
                "Response" => response.to_string(),
                other => panic!("unexpected service part {other}"),
            }
        }
        (package, "msg") => read(&root().join(format!("src/msgs/ros/{package}/msg/{name}.msg"))),
        _ => panic!("unexpected type {type_name}"),
    }
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn generated_field_lists_match_the_interface_files() {
    for info in ALL_TYPES {
        let expected = fields_of(&definition_text(info.type_name));
        let generated: Vec<(String, String)> = info
            .fields
            .iter()
            .map(|f| (f.ros_type.to_string(), f.name.to_string()))
            .collect();
        assert_eq!(generated, expected, "{}", info.type_name);
    }
}

/// Top-level keys of a JSON object, in order (serde serialises struct fields in declaration
/// order, which is what CDR follows).
fn json_keys_in_order(json: &str) -> Vec<String> {
    let mut keys = Vec::new();
    let (mut depth, mut in_string, mut escaped, mut current, mut expecting_key) =
        (0, false, false, String::new(), false);
    for c in json.chars() {
        if in_string {
            if escaped {
                escaped = false;
            } else if c == '\\' {
                escaped = true;
            } else if c == '"' {
                in_string = false;
                if depth == 1 && expecting_key {
                    keys.push(std::mem::take(&mut current));
                    expecting_key = false;
                }
                continue;
            }
            if depth == 1 && expecting_key {
                current.push(c);
            }
            continue;
        }
        match c {
            '"' => in_string = true,
            '{' | '[' => {
                depth += 1;
                if depth == 1 {
                    expecting_key = true;
                }
            }
            '}' | ']' => depth -= 1,
            ',' if depth == 1 => expecting_key = true,
            _ => {}
        }
    }
    keys
}

macro_rules! serde_field_order {
    ($t:ty, $value:expr) => {{
        let value: $t = $value;
        let keys = json_keys_in_order(&serde_json::to_string(&value).unwrap());
        let declared: Vec<&str> = <$t>::FIELDS.iter().map(|f| f.name).collect();
        assert_eq!(keys, declared, "{}", <$t>::TYPE_NAME);
    }};
}

#[test]
fn struct_fields_serialise_in_definition_order() {
    let checked = for_every_sample!(serde_field_order);
    assert_eq!(checked, ALL_TYPES.len());
}

#[test]
fn every_interface_file_has_a_generated_type() {
    let mut expected = Vec::new();
    for entry in std::fs::read_dir(root().join("msg/msg")).unwrap() {
        let path = entry.unwrap().path();
        expected.push(format!(
            "hodyn_msgs/msg/{}",
            path.file_stem().unwrap().to_str().unwrap()
        ));
    }
    for entry in std::fs::read_dir(root().join("msg/srv")).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_stem().unwrap().to_str().unwrap().to_string();
        expected.push(format!("hodyn_msgs/srv/{name}_Request"));
        expected.push(format!("hodyn_msgs/srv/{name}_Response"));
    }
    for name in expected {
        assert!(
            hodyn::msgs::type_info(&name).is_some(),
            "{name} was not generated"
        );
    }
}

fn rosidl_hashes() -> BTreeMap<String, String> {
    let text = read(&root().join("tests/fixtures/bag/rosidl_type_hashes.json"));
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    json["type_hashes"]
        .as_object()
        .unwrap()
        .iter()
        .map(|(k, v)| (k.clone(), v.as_str().unwrap().to_string()))
        .collect()
}

fn service_hashes() -> Vec<(&'static str, &'static str, &'static str)> {
    fn of<S: RosService>() -> (&'static str, &'static str, &'static str) {
        (S::TYPE_NAME, S::TYPE_HASH, S::EVENT_TYPE_HASH)
    }
    vec![of::<Evaluate>(), of::<GetSegments>(), of::<Reset>()]
}

/// The fixture holds the `type_hashes` of the JSON type descriptions that rosidl 4.6.6 (ROS 2
/// Jazzy) generated for these very files, so this compares against the reference
/// implementation, not against a re-implementation.
#[test]
fn type_hashes_equal_what_rosidl_generates() {
    let expected = rosidl_hashes();
    let mut compared = 0;
    for info in ALL_TYPES {
        let hash = expected
            .get(info.type_name)
            .unwrap_or_else(|| panic!("{} not in fixture", info.type_name));
        assert_eq!(info.type_hash, hash, "{}", info.type_name);
        compared += 1;
    }
    for (name, hash, event_hash) in service_hashes() {
        assert_eq!(Some(&hash.to_string()), expected.get(name), "{name}");
        assert_eq!(
            Some(&event_hash.to_string()),
            expected.get(&format!("{name}_Event")),
            "{name}_Event"
        );
        compared += 2;
    }
    assert_eq!(compared, expected.len(), "every fixture entry was compared");
}

/// tests/fixtures/bag/expected_type_hashes.json: the interop suite's extraction (real rosidl
/// via the Python venv, tests/interop/test_hodyn_msgs.py).
#[test]
fn type_hashes_equal_the_interop_suites_extraction() {
    let path = root().join("tests/fixtures/bag/expected_type_hashes.json");
    let Ok(text) = std::fs::read_to_string(&path) else {
        panic!("{} is missing", path.display());
    };
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let map = json
        .get("type_hashes")
        .unwrap_or(&json)
        .as_object()
        .expect("object of type → hash");
    let mut ours: BTreeMap<String, &str> = ALL_TYPES
        .iter()
        .map(|t| (t.type_name.to_string(), t.type_hash))
        .collect();
    for (name, hash, event_hash) in service_hashes() {
        ours.insert(name.to_string(), hash);
        ours.insert(format!("{name}_Event"), event_hash);
    }
    let mut compared = 0;
    for (name, hash) in map {
        let Some(hash) = hash.as_str() else { continue };
        if let Some(our) = ours.get(name) {
            assert_eq!(*our, hash, "{name}");
            compared += 1;
        }
    }
    // Every one of our types must be in the extraction (it also holds types we do not generate).
    assert_eq!(
        compared,
        ours.len(),
        "types missing from the interop extraction"
    );
}

fn delimiter(name: &str) -> String {
    format!("\n{}\nMSG: {name}\n", "=".repeat(80))
}

#[test]
fn schema_texts_follow_rosbag2s_concatenation() {
    let header = read(&root().join("src/msgs/ros/std_msgs/msg/Header.msg"));
    let time = read(&root().join("src/msgs/ros/builtin_interfaces/msg/Time.msg"));
    let expected = format!(
        "{}{}{header}{}{time}",
        read(&root().join("msg/msg/JointAccelerations.msg")),
        delimiter("std_msgs/Header"),
        delimiter("builtin_interfaces/Time")
    );
    assert_eq!(JointAccelerations::SCHEMA_TEXT, expected);

    // Same-package names get the package prefix; dependencies sorted per level, depth first,
    // each only once (Time is reached through Segment first, not repeated under Header).
    let expected = format!(
        "{}{}{}{}{time}{}{header}",
        read(&root().join("msg/msg/SegmentArray.msg")),
        delimiter("hodyn_msgs/Segment"),
        read(&root().join("msg/msg/Segment.msg")),
        delimiter("builtin_interfaces/Time"),
        delimiter("std_msgs/Header"),
    );
    assert_eq!(SegmentArray::SCHEMA_TEXT, expected);

    let diag = |n: &str| read(&root().join(format!("src/msgs/ros/diagnostic_msgs/msg/{n}.msg")));
    let expected = format!(
        "{}{}{}{}{}{}{header}{}{time}",
        diag("DiagnosticArray"),
        delimiter("diagnostic_msgs/DiagnosticStatus"),
        diag("DiagnosticStatus"),
        delimiter("diagnostic_msgs/KeyValue"),
        diag("KeyValue"),
        delimiter("std_msgs/Header"),
        delimiter("builtin_interfaces/Time"),
    );
    assert_eq!(
        hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray::SCHEMA_TEXT,
        expected
    );
}

#[test]
fn type_info_lookup_and_constants() {
    let info: &TypeInfo = hodyn::msgs::type_info("hodyn_msgs/msg/JointAccelerations").unwrap();
    assert_eq!(info.type_hash, JointAccelerations::TYPE_HASH);
    assert!(hodyn::msgs::type_info("hodyn_msgs/msg/Nope").is_none());
    use hodyn::msgs::diagnostic_msgs::msg::DiagnosticStatus;
    assert_eq!(
        [
            DiagnosticStatus::OK,
            DiagnosticStatus::WARN,
            DiagnosticStatus::ERROR,
            DiagnosticStatus::STALE
        ],
        [0, 1, 2, 3]
    );
}
