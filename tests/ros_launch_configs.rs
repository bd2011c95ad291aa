//! Every launch file (XML and YAML) and parameter file in launch-configs/ parses, its `hodyn`
//! command lines are valid `hodyn serve` invocations (after the launch substitutions
//! `$(dirname)` and `$(var …)`), they name only known parameters with valid values, their robot
//! models build, included files exist and receive only declared arguments, and the robots of one
//! launch run in distinct namespaces and start at least `MIN_START_SPACING_S` apart (`<timer>`).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hodyn::config::params_file;
use hodyn::config::{HodynConfig, InputType, ParameterValue};
use hodyn::ros::node::{model_from_urdf, startup_parameters};
use hodyn::ros::params::{ParameterSet, is_known};
use hodyn::ros::ros_args::RosArgs;
use quick_xml::events::Event;
use yaml_rust2::{Yaml, YamlLoader};

/// Two hodyn nodes that start in the same instant next to a running rclpy (Fast DDS) participant
/// sometimes stay invisible to it (README "Live node", known limitation); 1.5 s apart never did
/// in 16 of 16 starts measured, so a launch of several robots staggers them by at least that.
const MIN_START_SPACING_S: f64 = 1.5;

fn launch_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("launch-configs")
}

/// What a launch file declares. Every command and include carries its start delay in seconds
/// (the sum of the `<timer>` periods around it).
#[derive(Default, Debug)]
struct Launch {
    /// Argument name → default (None: required).
    args: BTreeMap<String, Option<String>>,
    commands: Vec<(String, f64)>,
    includes: Vec<Include>,
    /// Other ROS nodes (`<node>`, e.g. robot_state_publisher) next to hodyn.
    nodes: Vec<OtherNode>,
}

/// A `<node>` element: package, executable, namespace, its `<param>`s and `<remap>`s.
#[derive(Default, Debug)]
struct OtherNode {
    pkg: String,
    exec: String,
    namespace: Option<String>,
    params: Vec<(String, String)>,
    remaps: Vec<(String, String)>,
}

#[derive(Debug)]
struct Include {
    file: String,
    /// (argument, value).
    args: Vec<(String, String)>,
    delay_s: f64,
}

fn timer_period(path: &Path, period: Option<&String>) -> f64 {
    let period = period.unwrap_or_else(|| panic!("{}: <timer> without a period", path.display()));
    period
        .parse()
        .unwrap_or_else(|e| panic!("{}: timer period {period:?}: {e}", path.display()))
}

fn parse_xml(path: &Path) -> Launch {
    let text = std::fs::read_to_string(path).expect("readable");
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut launch = Launch::default();
    let mut in_include: Option<Include> = None;
    let mut in_node: Option<OtherNode> = None;
    // Start delays of the open <timer> elements, innermost last (each the sum up to it).
    let mut timers: Vec<f64> = Vec::new();
    let mut saw_launch = false;
    loop {
        let event = reader
            .read_event()
            .unwrap_or_else(|e| panic!("{}: not well-formed XML: {e}", path.display()));
        let (element, is_empty) = match &event {
            Event::Start(e) => (Some(e.clone()), false),
            Event::Empty(e) => (Some(e.clone()), true),
            Event::End(e) if e.name().as_ref() == "include" => {
                launch.includes.extend(in_include.take());
                (None, false)
            }
            Event::End(e) if e.name().as_ref() == "node" => {
                launch.nodes.extend(in_node.take());
                (None, false)
            }
            Event::End(e) if e.name().as_ref() == "timer" => {
                timers.pop();
                (None, false)
            }
            Event::Eof => break,
            _ => (None, false),
        };
        let Some(e) = element else { continue };
        let attrs: BTreeMap<String, String> = e
            .attributes()
            .map(|a| {
                let a = a.expect("attribute");
                (
                    a.key.as_ref().to_owned(),
                    a.normalized_value(quick_xml::XmlVersion::Implicit1_0)
                        .expect("attribute value")
                        .into_owned(),
                )
            })
            .collect();
        let delay_s = timers.last().copied().unwrap_or(0.0);
        match e.name().as_ref() {
            "launch" => saw_launch = true,
            "timer" => {
                assert!(!is_empty, "{}: empty <timer>", path.display());
                timers.push(delay_s + timer_period(path, attrs.get("period")));
            }
            "arg" if in_include.is_some() => {
                let include = in_include.as_mut().expect("include");
                include
                    .args
                    .push((attrs["name"].clone(), attrs["value"].clone()));
            }
            "arg" => {
                launch
                    .args
                    .insert(attrs["name"].clone(), attrs.get("default").cloned());
            }
            "executable" => launch.commands.push((attrs["cmd"].clone(), delay_s)),
            "node" => {
                let node = OtherNode {
                    pkg: attrs["pkg"].clone(),
                    exec: attrs["exec"].clone(),
                    namespace: attrs.get("namespace").cloned(),
                    ..OtherNode::default()
                };
                if is_empty {
                    launch.nodes.push(node);
                } else {
                    in_node = Some(node);
                }
            }
            element @ ("param" | "remap") => {
                let node = in_node
                    .as_mut()
                    .unwrap_or_else(|| panic!("{}: <{element}> outside a <node>", path.display()));
                if element == "param" {
                    node.params
                        .push((attrs["name"].clone(), attrs["value"].clone()));
                } else {
                    node.remaps
                        .push((attrs["from"].clone(), attrs["to"].clone()));
                }
            }
            "include" => {
                let include = Include {
                    file: attrs["file"].clone(),
                    args: Vec::new(),
                    delay_s,
                };
                if is_empty {
                    launch.includes.push(include);
                } else {
                    in_include = Some(include);
                }
            }
            other => panic!("{}: unexpected element <{other}>", path.display()),
        }
    }
    assert!(saw_launch, "{}: no <launch> root", path.display());
    launch
}

fn parse_yaml(path: &Path) -> Launch {
    let text = std::fs::read_to_string(path).expect("readable");
    let docs = YamlLoader::load_from_str(&text)
        .unwrap_or_else(|e| panic!("{}: not YAML: {e}", path.display()));
    let entries = docs[0]["launch"]
        .as_vec()
        .unwrap_or_else(|| panic!("{}: no `launch:` list", path.display()));
    let mut launch = Launch::default();
    parse_yaml_entries(path, entries, 0.0, &mut launch);
    launch
}

/// The entries of a `launch:` list (or of a `timer:`'s `children:`), started after `delay_s`.
fn parse_yaml_entries(path: &Path, entries: &[Yaml], delay_s: f64, launch: &mut Launch) {
    let str_of = |y: &Yaml| y.as_str().map(str::to_owned);
    for entry in entries {
        let Yaml::Hash(map) = entry else {
            panic!("{}: launch entries must be maps", path.display())
        };
        for (key, body) in map {
            match key.as_str() {
                Some("arg") => {
                    launch.args.insert(
                        str_of(&body["name"]).expect("arg name"),
                        str_of(&body["default"]),
                    );
                }
                Some("executable") => launch
                    .commands
                    .push((str_of(&body["cmd"]).expect("executable cmd"), delay_s)),
                Some("include") => {
                    let args = body["arg"]
                        .as_vec()
                        .map(|v| {
                            v.iter()
                                .map(|a| {
                                    (
                                        str_of(&a["name"]).expect("name"),
                                        str_of(&a["value"]).expect("value"),
                                    )
                                })
                                .collect()
                        })
                        .unwrap_or_default();
                    launch.includes.push(Include {
                        file: str_of(&body["file"]).expect("include file"),
                        args,
                        delay_s,
                    });
                }
                Some("timer") => {
                    // A YAML period may be an integer or a float; the launch file keeps it as text.
                    let period = match &body["period"] {
                        Yaml::Real(text) => Some(text.clone()),
                        Yaml::Integer(n) => Some(n.to_string()),
                        _ => None,
                    };
                    let children = body["children"]
                        .as_vec()
                        .unwrap_or_else(|| panic!("{}: timer without children", path.display()));
                    let delay_s = delay_s + timer_period(path, period.as_ref());
                    parse_yaml_entries(path, children, delay_s, launch);
                }
                other => panic!("{}: unexpected entry {other:?}", path.display()),
            }
        }
    }
}

/// `$(dirname)` and `$(var name)` as ros2 launch substitutes them.
fn substitute(text: &str, dir: &Path, vars: &BTreeMap<String, String>) -> String {
    let mut out = text.replace("$(dirname)", &dir.display().to_string());
    while let Some(start) = out.find("$(var ") {
        let end = start + out[start..].find(')').expect("closed $(var …)");
        let name = &out[start + 6..end];
        let value = vars
            .get(name)
            .unwrap_or_else(|| panic!("$(var {name}) has no value"))
            .clone();
        out.replace_range(start..=end, &value);
    }
    out
}

/// Values for required arguments, as a user would pass them.
fn argument_values(launch: &Launch, overrides: &[(String, String)]) -> BTreeMap<String, String> {
    let seven_dof = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/dynamics/arm7.urdf");
    let mut vars = BTreeMap::new();
    for (name, default) in &launch.args {
        let value = match (name.as_str(), default) {
            (_, Some(d)) => d.clone(),
            ("urdf", None) => seven_dof.display().to_string(),
            (other, None) => panic!("required argument {other} without a test value"),
        };
        vars.insert(name.clone(), value);
    }
    for (name, value) in overrides {
        assert!(
            launch.args.contains_key(name),
            "argument {name} is passed but not declared"
        );
        vars.insert(name.clone(), value.clone());
    }
    vars
}

/// Checks one `hodyn serve` command line of a launch file (after substitution): valid
/// arguments, known parameters with valid values, a robot model that builds. Returns the
/// node's namespace and its configuration.
fn serve_command(path: &Path, command: &str) -> (String, HodynConfig) {
    let tokens: Vec<String> = command.split_whitespace().map(str::to_owned).collect();
    assert_eq!(
        tokens.first().map(String::as_str),
        Some("hodyn"),
        "{command}"
    );
    assert_eq!(
        tokens.get(1).map(String::as_str),
        Some("serve"),
        "{command}"
    );
    let mut config_files = Vec::new();
    let mut rest = Vec::new();
    let mut iter = tokens[2..].iter();
    while let Some(t) = iter.next() {
        if t == "--config" {
            config_files.push(PathBuf::from(iter.next().expect("--config FILE")));
        } else {
            rest.push(t.clone());
        }
    }
    let (ros_args, leftover) =
        RosArgs::parse(&rest).unwrap_or_else(|e| panic!("{}: {command}: {e}", path.display()));
    assert!(leftover.is_empty(), "{command}: stray {leftover:?}");
    for (name, _) in &ros_args.parameters {
        assert!(
            is_known(name),
            "{}: unknown parameter {name}",
            path.display()
        );
    }
    let (resolver, values) = startup_parameters(&ros_args, &config_files, &[])
        .unwrap_or_else(|e| panic!("{}: {command}: {e}", path.display()));
    let (_, config) =
        ParameterSet::new(&values).unwrap_or_else(|e| panic!("{}: {command}: {e}", path.display()));
    let urdf = std::fs::read_to_string(&config.robot_description_file)
        .unwrap_or_else(|e| panic!("{}: {}: {e}", path.display(), config.robot_description_file));
    model_from_urdf(&urdf, &config).unwrap_or_else(|e| panic!("{}: model: {e}", path.display()));
    (resolver.namespace().to_owned(), config)
}

/// Checks one launch file (recursively through includes) and returns the namespaces of the
/// nodes it starts, each with its start delay in seconds (`delay_s`: that of the include).
fn check_launch(path: &Path, overrides: &[(String, String)], delay_s: f64) -> Vec<(String, f64)> {
    let launch = if path.extension().is_some_and(|e| e == "xml") {
        parse_xml(path)
    } else {
        parse_yaml(path)
    };
    let dir = path.parent().expect("dir");
    let vars = argument_values(&launch, overrides);
    let mut namespaces = Vec::new();
    for (command, command_delay_s) in &launch.commands {
        let (namespace, _) = serve_command(path, &substitute(command, dir, &vars));
        namespaces.push((namespace, delay_s + command_delay_s));
    }
    for include in &launch.includes {
        let file = PathBuf::from(substitute(&include.file, dir, &vars));
        assert!(
            file.is_file(),
            "{}: includes missing {}",
            path.display(),
            file.display()
        );
        namespaces.extend(check_launch(
            &file,
            &include.args,
            delay_s + include.delay_s,
        ));
    }
    namespaces
}

fn files_ending(suffix: &str) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(launch_dir())
        .expect("launch-configs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.to_string_lossy().ends_with(suffix))
        .collect();
    files.sort();
    files
}

#[test]
fn every_launch_file_starts_valid_namespaced_nodes() {
    let launches: Vec<PathBuf> = files_ending(".launch.xml")
        .into_iter()
        .chain(files_ending(".launch.yaml"))
        .collect();
    assert!(launches.len() >= 8, "{launches:?}");
    for path in &launches {
        let starts = check_launch(path, &[], 0.0);
        let namespaces: Vec<&String> = starts.iter().map(|(ns, _)| ns).collect();
        assert!(!namespaces.is_empty(), "{} starts no node", path.display());
        assert!(
            namespaces.iter().all(|ns| *ns != "/"),
            "{}: un-namespaced node",
            path.display()
        );
        let mut unique = namespaces.clone();
        unique.sort();
        unique.dedup();
        assert_eq!(
            unique.len(),
            namespaces.len(),
            "{}: two nodes share a namespace",
            path.display()
        );
        let mut delays_s: Vec<f64> = starts.iter().map(|&(_, d)| d).collect();
        delays_s.sort_by(f64::total_cmp);
        for pair in delays_s.windows(2) {
            assert!(
                pair[1] - pair[0] >= MIN_START_SPACING_S,
                "{}: nodes start {} s apart (at {starts:?} s), under {MIN_START_SPACING_S} s",
                path.display(),
                pair[1] - pair[0]
            );
        }
    }
    // The side-by-side launches really start two robots, the second one 1.5 s after the first.
    for name in ["two_robots.launch.xml", "two_robots.launch.yaml"] {
        assert_eq!(
            check_launch(&launch_dir().join(name), &[], 0.0),
            vec![("/robot1".to_owned(), 0.0), ("/robot2".to_owned(), 1.5)],
            "{name}"
        );
    }
}

#[test]
fn every_params_file_names_only_known_parameters() {
    let files = files_ending(".params.yaml");
    assert!(files.len() >= 3, "{files:?}");
    for path in files {
        let values = params_file::read(&path, "/hodyn")
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        assert!(
            !values.is_empty(),
            "{}: no parameters for /hodyn",
            path.display()
        );
        for name in values.keys() {
            assert!(
                is_known(name),
                "{}: unknown parameter {name}",
                path.display()
            );
        }
        let pairs: Vec<(String, ParameterValue)> = values.into_iter().collect();
        ParameterSet::new(&pairs).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    }
}

/// The launch for a robot as it is: hodyn reads the robot's `sensor_msgs/JointState` on the
/// same topic as the robot_state_publisher it starts, in the same namespace, from the same URDF.
#[test]
fn joint_states_launch_runs_next_to_robot_state_publisher() {
    let path = launch_dir().join("joint_states.launch.xml");
    for (joint_states, expected_topic) in [
        (None, "/joint_states"),
        (Some("/panda/joint_states"), "/panda/joint_states"),
    ] {
        let overrides: Vec<(String, String)> = joint_states
            .map(|t| vec![("joint_states".to_owned(), t.to_owned())])
            .unwrap_or_default();
        let launch = parse_xml(&path);
        let vars = argument_values(&launch, &overrides);
        let dir = path.parent().expect("dir");
        assert_eq!(launch.commands.len(), 1, "{:?}", launch.commands);
        let (namespace, config) =
            serve_command(&path, &substitute(&launch.commands[0].0, dir, &vars));
        assert_eq!(config.input_type, InputType::JointStates);
        assert_eq!(config.input_topic(), expected_topic);

        let [publisher] = launch.nodes.as_slice() else {
            panic!("one robot_state_publisher: {:?}", launch.nodes)
        };
        assert_eq!(
            (publisher.pkg.as_str(), publisher.exec.as_str()),
            ("robot_state_publisher", "robot_state_publisher")
        );
        let publisher_namespace = substitute(
            publisher.namespace.as_deref().expect("a namespace"),
            dir,
            &vars,
        );
        assert_eq!(format!("/{publisher_namespace}"), namespace);
        let remaps: Vec<(String, String)> = publisher
            .remaps
            .iter()
            .map(|(from, to)| (from.clone(), substitute(to, dir, &vars)))
            .collect();
        assert_eq!(
            remaps,
            vec![("joint_states".to_owned(), expected_topic.to_owned())]
        );
        // The description it publishes is the file hodyn reads ($(command …) is left as is).
        let description = publisher
            .params
            .iter()
            .find(|(name, _)| name == "robot_description")
            .map(|(_, value)| value.replace("$(var urdf)", &vars["urdf"]));
        assert_eq!(
            description,
            Some(format!(
                "$(command 'cat {}')",
                config.robot_description_file
            ))
        );
    }
}
