//! Every launch file (XML and YAML) and parameter file in launch-configs/ parses, its `hodyn`
//! command lines are valid `hodyn serve` invocations (after the launch substitutions
//! `$(dirname)` and `$(var …)`), they name only known parameters with valid values, their robot
//! models build, included files exist and receive only declared arguments, and the robots of one
//! launch run in distinct namespaces.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use hodyn::config::ParameterValue;
use hodyn::config::params_file;
use hodyn::ros::node::{model_from_urdf, startup_parameters};
use hodyn::ros::params::{ParameterSet, is_known};
use hodyn::ros::ros_args::RosArgs;
use quick_xml::events::Event;
use yaml_rust2::{Yaml, YamlLoader};

fn launch_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("launch-configs")
}

/// What a launch file declares.
#[derive(Default, Debug)]
struct Launch {
    /// Argument name → default (None: required).
    args: BTreeMap<String, Option<String>>,
    commands: Vec<String>,
    /// (file, [(arg, value)]).
    includes: Vec<(String, Vec<(String, String)>)>,
}

fn parse_xml(path: &Path) -> Launch {
    let text = std::fs::read_to_string(path).expect("readable");
    let mut reader = quick_xml::Reader::from_str(&text);
    let mut launch = Launch::default();
    let mut in_include: Option<(String, Vec<(String, String)>)> = None;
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
        match e.name().as_ref() {
            "launch" => saw_launch = true,
            "arg" if in_include.is_some() => {
                let (_, args) = in_include.as_mut().expect("include");
                args.push((attrs["name"].clone(), attrs["value"].clone()));
            }
            "arg" => {
                launch
                    .args
                    .insert(attrs["name"].clone(), attrs.get("default").cloned());
            }
            "executable" => launch.commands.push(attrs["cmd"].clone()),
            "include" => {
                let include = (attrs["file"].clone(), Vec::new());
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
                    .push(str_of(&body["cmd"]).expect("executable cmd")),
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
                    launch
                        .includes
                        .push((str_of(&body["file"]).expect("include file"), args));
                }
                other => panic!("{}: unexpected entry {other:?}", path.display()),
            }
        }
    }
    launch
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

/// Checks one launch file (recursively through includes) and returns the namespaces of the
/// nodes it starts.
fn check_launch(path: &Path, overrides: &[(String, String)]) -> Vec<String> {
    let launch = if path.extension().is_some_and(|e| e == "xml") {
        parse_xml(path)
    } else {
        parse_yaml(path)
    };
    let dir = path.parent().expect("dir");
    let vars = argument_values(&launch, overrides);
    let mut namespaces = Vec::new();
    for command in &launch.commands {
        let command = substitute(command, dir, &vars);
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
        let (_, config) = ParameterSet::new(&values)
            .unwrap_or_else(|e| panic!("{}: {command}: {e}", path.display()));
        let urdf = std::fs::read_to_string(&config.robot_description_file).unwrap_or_else(|e| {
            panic!("{}: {}: {e}", path.display(), config.robot_description_file)
        });
        model_from_urdf(&urdf, &config)
            .unwrap_or_else(|e| panic!("{}: model: {e}", path.display()));
        namespaces.push(resolver.namespace().to_owned());
    }
    for (file, args) in &launch.includes {
        let file = PathBuf::from(substitute(file, dir, &vars));
        assert!(
            file.is_file(),
            "{}: includes missing {}",
            path.display(),
            file.display()
        );
        namespaces.extend(check_launch(&file, args));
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
        let namespaces = check_launch(path, &[]);
        assert!(!namespaces.is_empty(), "{} starts no node", path.display());
        assert!(
            namespaces.iter().all(|ns| ns != "/"),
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
    }
    // The side-by-side launch really starts two robots.
    assert_eq!(
        check_launch(&launch_dir().join("two_robots.launch.xml"), &[]),
        vec!["/robot1".to_owned(), "/robot2".to_owned()]
    );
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
