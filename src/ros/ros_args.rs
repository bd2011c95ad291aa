//! The ROS 2 command-line conventions: `--ros-args … [--]` with `-r`/`--remap`, `-p`/`--param`,
//! `--params-file`, `--log-level` and the special remaps `__ns:=` and `__node:=`.
//!
//! Pure parsing; the node applies the result. Several `--ros-args` sections may appear, as rcl
//! allows; values after `-p name:=` are read as YAML scalars or flow sequences, as rcl does.

use std::path::PathBuf;

use yaml_rust2::YamlLoader;

use crate::config::ParameterValue;
use crate::config::params_file::{self, ValueProblem};

/// What `--ros-args` sections said.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RosArgs {
    /// `__node:=` (or `__name:=`): the node's name.
    pub node_name: Option<String>,
    /// `__ns:=`: the node's namespace, always absolute.
    pub namespace: Option<String>,
    /// Topic and service remaps `from:=to`, in order (later rules apply only if earlier did not).
    pub remaps: Vec<(String, String)>,
    /// `--params-file` files, in order.
    pub params_files: Vec<PathBuf>,
    /// `-p name:=value`, in order (they override the files).
    pub parameters: Vec<(String, ParameterValue)>,
    /// `--log-level`, as given (`debug`, `info`, … or `name:=level`).
    pub log_levels: Vec<String>,
}

/// A malformed `--ros-args` section; names the argument.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RosArgsError {
    #[error("`{flag}` needs a value after it")]
    MissingValue { flag: String },
    #[error("`{flag} {value}`: expected the form from:=to")]
    NotAssignment { flag: String, value: String },
    #[error("`-p {text}`: {problem}")]
    BadParameter {
        text: String,
        problem: ParameterTextError,
    },
    #[error(
        "`{arg}` is not a ROS argument (use -r, -p, --params-file, --log-level, or end the section with --)"
    )]
    Unknown { arg: String },
}

impl RosArgs {
    /// Parses every `--ros-args` section in `args` (program arguments without the program name)
    /// and returns the result plus the arguments outside those sections.
    pub fn parse(args: &[String]) -> Result<(RosArgs, Vec<String>), RosArgsError> {
        let mut out = RosArgs::default();
        let mut rest = Vec::new();
        let mut iter = args.iter();
        while let Some(arg) = iter.next() {
            if arg != "--ros-args" {
                rest.push(arg.clone());
                continue;
            }
            while let Some(arg) = iter.next() {
                let mut value_of = |flag: &str| {
                    iter.next()
                        .cloned()
                        .ok_or_else(|| RosArgsError::MissingValue {
                            flag: flag.to_owned(),
                        })
                };
                match arg.as_str() {
                    "--" => break,
                    "--ros-args" => continue,
                    "-r" | "--remap" => {
                        let rule = value_of(arg)?;
                        out.add_remap(arg, &rule)?;
                    }
                    "-p" | "--param" => {
                        let text = value_of(arg)?;
                        let (name, value) = split_assignment(arg, &text)?;
                        let value =
                            parse_value(value).map_err(|problem| RosArgsError::BadParameter {
                                text: text.clone(),
                                problem,
                            })?;
                        out.parameters.push((name.to_owned(), value));
                    }
                    "--params-file" => out.params_files.push(PathBuf::from(value_of(arg)?)),
                    "--log-level" => out.log_levels.push(value_of(arg)?),
                    "-e" | "--enclave" => {
                        value_of(arg)?;
                    }
                    "--disable-rosout-logs"
                    | "--disable-stdout-logs"
                    | "--disable-external-lib-logs"
                    | "--enable-rosout-logs"
                    | "--enable-stdout-logs" => {}
                    other => {
                        return Err(RosArgsError::Unknown {
                            arg: other.to_owned(),
                        });
                    }
                }
            }
        }
        Ok((out, rest))
    }

    fn add_remap(&mut self, flag: &str, rule: &str) -> Result<(), RosArgsError> {
        let (from, to) = split_assignment(flag, rule)?;
        // `node:from:=to` applies to one node only; hodyn has one node, so accept its own or any.
        let from = from.rsplit_once(':').map_or(from, |(_, f)| f);
        match from {
            "__ns" => {
                self.namespace = Some(format!("/{}", to.trim_matches('/')));
            }
            "__node" | "__name" => self.node_name = Some(to.to_owned()),
            _ => self.remaps.push((from.to_owned(), to.to_owned())),
        }
        Ok(())
    }
}

fn split_assignment<'a>(flag: &str, text: &'a str) -> Result<(&'a str, &'a str), RosArgsError> {
    text.split_once(":=")
        .filter(|(from, _)| !from.is_empty())
        .ok_or_else(|| RosArgsError::NotAssignment {
            flag: flag.to_owned(),
            value: text.to_owned(),
        })
}

/// Reads a `-p` value the way rcl does: as YAML (`2` integer, `2.0` double, `true` bool,
/// `[a, b]` array, anything else a string).
pub fn parse_value(text: &str) -> Result<ParameterValue, ParameterTextError> {
    // One YAML document holding just the value: not YAML (e.g. an unbalanced bracket) is
    // refused, as rcl refuses it.
    let docs = YamlLoader::load_from_str(text).map_err(|e| ParameterTextError::Yaml {
        column: e.marker().col() + 1,
        message: e.info().to_owned(),
    })?;
    match docs.as_slice() {
        [] => Err(ValueProblem::NoValue.into()),
        [value] => Ok(params_file::leaf_value(value)?),
        [..] => Err(ParameterTextError::SeveralDocuments),
    }
}

/// Why the value of a `-p name:=value` is not a parameter value.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParameterTextError {
    #[error("not valid YAML at column {column}: {message}")]
    Yaml { column: usize, message: String },
    #[error("more than one YAML document")]
    SeveralDocuments,
    #[error(transparent)]
    Value(#[from] ValueProblem),
}

#[cfg(test)]
mod tests {
    use super::*;

    fn args(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_owned).collect()
    }

    #[test]
    fn sections_remaps_params() {
        let (ros, rest) = RosArgs::parse(&args(
            "--config a.yaml --ros-args -r __ns:=/arm -r __node:=dyn -r joint_accelerations:=/imu/acc \
             -p spline.lag_samples:=2 -p gravity:=[0,0,-9.8] -p joints:=[a,b] -p record.path:=x.mcap \
             --params-file p.yaml -- --seconds 3",
        ))
        .expect("parses");
        assert_eq!(rest, args("--config a.yaml --seconds 3"));
        assert_eq!(ros.namespace.as_deref(), Some("/arm"));
        assert_eq!(ros.node_name.as_deref(), Some("dyn"));
        assert_eq!(
            ros.remaps,
            vec![("joint_accelerations".to_owned(), "/imu/acc".to_owned())]
        );
        assert_eq!(ros.params_files, vec![PathBuf::from("p.yaml")]);
        assert_eq!(
            ros.parameters,
            vec![
                ("spline.lag_samples".to_owned(), ParameterValue::Integer(2)),
                (
                    "gravity".to_owned(),
                    ParameterValue::DoubleArray(vec![0.0, 0.0, -9.8])
                ),
                (
                    "joints".to_owned(),
                    ParameterValue::StringArray(vec!["a".into(), "b".into()])
                ),
                (
                    "record.path".to_owned(),
                    ParameterValue::String("x.mcap".into())
                ),
            ]
        );
    }

    #[test]
    fn errors_name_the_argument() {
        assert!(matches!(
            RosArgs::parse(&args("--ros-args -r")),
            Err(RosArgsError::MissingValue { .. })
        ));
        assert!(matches!(
            RosArgs::parse(&args("--ros-args -r a=b")),
            Err(RosArgsError::NotAssignment { .. })
        ));
        assert!(matches!(
            RosArgs::parse(&args("--ros-args --bogus")),
            Err(RosArgsError::Unknown { .. })
        ));
        let err = RosArgs::parse(&args("--ros-args -p a:=[1,")).unwrap_err();
        assert!(err.to_string().contains("a:=[1,"), "{err}");
        let (ros, _) = RosArgs::parse(&args("--ros-args -r __ns:=robot2/")).expect("parses");
        assert_eq!(ros.namespace.as_deref(), Some("/robot2"));
    }
}
