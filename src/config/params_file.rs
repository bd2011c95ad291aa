//! ROS 2 parameter files (`--params-file`, `--config`): YAML with `<node>: ros__parameters:`.
//!
//! Nested maps flatten with '.' (`spline: {lag_samples: 2}` is `spline.lag_samples`), as rcl
//! does. A file may hold several nodes; the entries for `/**`, then for the node's name (with or
//! without namespace), are applied in that order, so node-specific values win.

use std::collections::BTreeMap;
use std::path::Path;

use yaml_rust2::{Yaml, YamlLoader};

use super::ParameterValue;

/// Why a parameter file could not be read; every variant names the file.
#[derive(Debug, thiserror::Error)]
pub enum ParamsFileError {
    #[error("{file}: cannot read")]
    Io {
        file: String,
        #[source]
        source: std::io::Error,
    },
    #[error("{file}:{line}:{column}: not valid YAML: {message}")]
    Yaml {
        file: String,
        line: usize,
        column: usize,
        message: String,
    },
    #[error("{file}: {problem}")]
    Structure {
        file: String,
        problem: StructureProblem,
    },
}

/// What is wrong with the shape of a parameter file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StructureProblem {
    #[error("the top level must map node names to `ros__parameters`")]
    TopLevel,
    #[error("node key {0} is not a string")]
    NodeKey(String),
    #[error("node `{0}` has no `ros__parameters` map")]
    NoParameters(String),
    #[error("node `{node}`: parameter name {key} under `{prefix}` is not a string")]
    Name {
        node: String,
        key: String,
        prefix: String,
    },
    #[error("node `{node}`: parameter `{name}`: {problem}")]
    Value {
        node: String,
        name: String,
        problem: ValueProblem,
    },
}

/// Why one YAML value is not a parameter value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ValueProblem {
    #[error("cannot read {0} as a number")]
    NotANumber(String),
    #[error("has no value")]
    NoValue,
    #[error("unsupported value {0}")]
    Unsupported(String),
    #[error("has an element that is not a number")]
    ElementNotANumber,
    #[error("arrays must hold values of one type (bool, integer, double or string)")]
    MixedArray,
}

/// Where [`flatten`] failed, before the node's name is known to it.
enum FlattenError {
    Name { key: String, prefix: String },
    Value { name: String, problem: ValueProblem },
}

/// Parameters found for one node, flattened, in the order of the file.
pub type FlatParameters = BTreeMap<String, ParameterValue>;

/// Reads `path` and returns the parameters that apply to the node `node_fqn` (e.g. `/hodyn` or
/// `/arm/hodyn`).
pub fn read(path: &Path, node_fqn: &str) -> Result<FlatParameters, ParamsFileError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|source| ParamsFileError::Io {
        file: file.clone(),
        source,
    })?;
    parse(&text, &file, node_fqn)
}

/// Parses parameter-file text; `file` is only used in messages.
pub fn parse(text: &str, file: &str, node_fqn: &str) -> Result<FlatParameters, ParamsFileError> {
    let docs = YamlLoader::load_from_str(text).map_err(|e| ParamsFileError::Yaml {
        file: file.to_owned(),
        line: e.marker().line(),
        column: e.marker().col() + 1,
        message: e.info().to_owned(),
    })?;
    let structure = |problem: StructureProblem| ParamsFileError::Structure {
        file: file.to_owned(),
        problem,
    };
    let mut out = FlatParameters::new();
    let Some(root) = docs.first() else {
        return Ok(out);
    };
    let Yaml::Hash(nodes) = root else {
        return Err(structure(StructureProblem::TopLevel));
    };
    let node_name = node_fqn.rsplit('/').next().unwrap_or(node_fqn);
    let matches = |key: &str| {
        let key = key.trim();
        key == node_fqn
            || key == node_name
            || key.trim_start_matches('/') == node_fqn.trim_start_matches('/')
    };
    // Wildcards first, then the node's own entries, so the specific values override.
    for pass_wildcard in [true, false] {
        for (key, body) in nodes {
            let Some(key) = key.as_str() else {
                return Err(structure(StructureProblem::NodeKey(format!("{key:?}"))));
            };
            let is_wildcard = key.trim() == "/**" || key.trim() == "**";
            if is_wildcard != pass_wildcard || !(is_wildcard || matches(key)) {
                continue;
            }
            let params = match body {
                Yaml::Hash(h) => h
                    .iter()
                    .find(|(k, _)| k.as_str() == Some("ros__parameters"))
                    .map(|(_, v)| v),
                _ => None,
            };
            let Some(params) = params else {
                return Err(structure(StructureProblem::NoParameters(key.to_owned())));
            };
            flatten(params, "", &mut out).map_err(|e| {
                let node = key.to_owned();
                structure(match e {
                    FlattenError::Name { key, prefix } => {
                        StructureProblem::Name { node, key, prefix }
                    }
                    FlattenError::Value { name, problem } => StructureProblem::Value {
                        node,
                        name,
                        problem,
                    },
                })
            })?;
        }
    }
    Ok(out)
}

fn flatten(value: &Yaml, prefix: &str, out: &mut FlatParameters) -> Result<(), FlattenError> {
    match value {
        Yaml::Hash(map) => {
            for (key, child) in map {
                let name = match key {
                    Yaml::String(s) => s.clone(),
                    Yaml::Integer(i) => i.to_string(),
                    other => {
                        return Err(FlattenError::Name {
                            key: format!("{other:?}"),
                            prefix: prefix.to_owned(),
                        });
                    }
                };
                let full = if prefix.is_empty() {
                    name
                } else {
                    format!("{prefix}.{name}")
                };
                flatten(child, &full, out)?;
            }
            Ok(())
        }
        Yaml::Null if prefix.is_empty() => Ok(()),
        leaf => {
            let parsed = leaf_value(leaf).map_err(|problem| FlattenError::Value {
                name: prefix.to_owned(),
                problem,
            })?;
            out.insert(prefix.to_owned(), parsed);
            Ok(())
        }
    }
}

pub(crate) fn leaf_value(leaf: &Yaml) -> Result<ParameterValue, ValueProblem> {
    Ok(match leaf {
        Yaml::Boolean(b) => ParameterValue::Bool(*b),
        Yaml::Integer(i) => ParameterValue::Integer(*i),
        Yaml::Real(_) => ParameterValue::Double(
            leaf.as_f64()
                .ok_or_else(|| ValueProblem::NotANumber(format!("{leaf:?}")))?,
        ),
        Yaml::String(s) => ParameterValue::String(s.clone()),
        Yaml::Array(items) => array_value(items)?,
        Yaml::Null => return Err(ValueProblem::NoValue),
        other => return Err(ValueProblem::Unsupported(format!("{other:?}"))),
    })
}

/// Arrays must be homogeneous, except that integers in a list of numbers are widened to doubles:
/// people write `gravity: [0, 0, -9.81]`, and widening an integer loses nothing.
fn array_value(items: &[Yaml]) -> Result<ParameterValue, ValueProblem> {
    let all = |pred: fn(&Yaml) -> bool| items.iter().all(pred);
    if items.is_empty() {
        // An empty YAML list has no element type; rcl rejects it, we take it as "unset" strings.
        return Ok(ParameterValue::StringArray(Vec::new()));
    }
    if all(|y| matches!(y, Yaml::Boolean(_))) {
        return Ok(ParameterValue::BoolArray(
            items.iter().filter_map(Yaml::as_bool).collect(),
        ));
    }
    if all(|y| matches!(y, Yaml::Integer(_))) {
        return Ok(ParameterValue::IntegerArray(
            items.iter().filter_map(Yaml::as_i64).collect(),
        ));
    }
    if all(|y| matches!(y, Yaml::Integer(_) | Yaml::Real(_))) {
        let values = items
            .iter()
            .map(|y| match y {
                Yaml::Integer(i) => Some(*i as f64),
                _ => y.as_f64(),
            })
            .collect::<Option<Vec<f64>>>()
            .ok_or(ValueProblem::ElementNotANumber)?;
        return Ok(ParameterValue::DoubleArray(values));
    }
    if all(|y| matches!(y, Yaml::String(_))) {
        return Ok(ParameterValue::StringArray(
            items
                .iter()
                .filter_map(|y| y.as_str().map(str::to_owned))
                .collect(),
        ));
    }
    Err(ValueProblem::MixedArray)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FILE: &str = "
/**:
  ros__parameters:
    spline:
      lag_samples: 3
    gravity: [0, 0, -9.81]
hodyn:
  ros__parameters:
    spline:
      lag_samples: 2
      start: not-a-knot
    joints: [a, b]
other:
  ros__parameters:
    spline:
      lag_samples: 9
";

    #[test]
    fn node_entries_override_wildcard_and_flatten() {
        let p = parse(FILE, "f.yaml", "/hodyn").expect("parses");
        assert_eq!(p["spline.lag_samples"], ParameterValue::Integer(2));
        assert_eq!(
            p["spline.start"],
            ParameterValue::String("not-a-knot".into())
        );
        assert_eq!(
            p["gravity"],
            ParameterValue::DoubleArray(vec![0.0, 0.0, -9.81])
        );
        assert_eq!(
            p["joints"],
            ParameterValue::StringArray(vec!["a".into(), "b".into()])
        );
        let q = parse(FILE, "f.yaml", "/ns/unrelated").expect("parses");
        assert_eq!(q["spline.lag_samples"], ParameterValue::Integer(3));
        assert!(!q.contains_key("joints"));
    }

    #[test]
    fn errors_name_file_and_place() {
        let err = parse(
            "hodyn:\n  ros__parameters:\n    a: [1, \"x\"]\n",
            "p.yaml",
            "/hodyn",
        )
        .unwrap_err();
        assert!(
            err.to_string().contains("p.yaml") && err.to_string().contains("`a`"),
            "{err}"
        );
        let err = parse("hodyn: [\n", "q.yaml", "/hodyn").unwrap_err();
        assert!(err.to_string().starts_with("q.yaml:"), "{err}");
        let err = parse("hodyn:\n  params: {}\n", "r.yaml", "/hodyn").unwrap_err();
        assert!(err.to_string().contains("ros__parameters"), "{err}");
    }
}
