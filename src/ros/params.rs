//! The node's parameters as ROS parameter services see them: hodyn's table
//! ([`config::PARAMETERS`]) plus the adapter's own (`use_sim_time`, `services.mapping`), with
//! descriptions and read-only flags, answering the six `rcl_interfaces` services.
//!
//! ros2-client's built-in parameter services describe every parameter as writable and without
//! a description, so the node starts none of them and serves these instead.

use std::collections::BTreeMap;

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersRequest, SetParametersResponse,
};

use crate::config::{self, HodynConfig, ParameterError, ParameterValue};

/// A parameter of the ROS adapter itself (not part of [`HodynConfig`]).
pub struct AdapterParameter {
    pub name: &'static str,
    pub default: fn() -> ParameterValue,
    pub description: &'static str,
    pub read_only: bool,
}

/// `use_sim_time` (standard) and the service wire format.
pub const ADAPTER_PARAMETERS: &[AdapterParameter] = &[
    AdapterParameter {
        name: "use_sim_time",
        default: || ParameterValue::Bool(false),
        description: "take the node's clock (rosout stamps) from /clock",
        read_only: false,
    },
    AdapterParameter {
        name: "services.mapping",
        default: || ParameterValue::String("auto".into()),
        description: "wire format of ~/evaluate, ~/get_segments, ~/reset: auto (from \
                      RMW_IMPLEMENTATION) | enhanced (rmw_fastrtps) | cyclone (rmw_cyclonedds)",
        read_only: true,
    },
    AdapterParameter {
        name: "cpu_affinity",
        default: || ParameterValue::IntegerArray(Vec::new()),
        description: "CPUs the node's threads may run on, e.g. [3] (Linux, like taskset); one CPU \
                      keeps the DDS and input threads' wake-ups on an awake CPU; empty: the OS decides",
        read_only: true,
    },
];

/// The size of the kernel's CPU set (glibc's `CPU_SETSIZE`).
const MAX_CPUS: usize = 1024;

/// Whether `name` is a parameter hodyn knows (table or adapter).
pub fn is_known(name: &str) -> bool {
    config::spec(name).is_some() || ADAPTER_PARAMETERS.iter().any(|p| p.name == name)
}

struct Entry {
    value: ParameterValue,
    description: &'static str,
    read_only: bool,
}

/// The current parameter values, and the rules for changing them.
pub struct ParameterSet {
    entries: BTreeMap<String, Entry>,
}

/// A parameter change the node must act on.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// Position of the parameter in the request.
    pub index: usize,
    pub name: String,
    pub value: ParameterValue,
    /// The value before, to restore if the node cannot apply the change.
    pub old: ParameterValue,
}

impl ParameterSet {
    /// Defaults overridden by `values` (params files, then `-p`, in order); unknown names and
    /// invalid values are errors.
    pub fn new(values: &[(String, ParameterValue)]) -> Result<(Self, HodynConfig), ParameterError> {
        let mut entries = BTreeMap::new();
        for p in config::PARAMETERS {
            entries.insert(
                p.name.to_owned(),
                Entry {
                    value: (p.default)(),
                    description: p.description,
                    read_only: p.read_only,
                },
            );
        }
        for p in ADAPTER_PARAMETERS {
            entries.insert(
                p.name.to_owned(),
                Entry {
                    value: (p.default)(),
                    description: p.description,
                    read_only: p.read_only,
                },
            );
        }
        let mut set = Self { entries };
        for (name, value) in values {
            let Some(entry) = set.entries.get_mut(name) else {
                return Err(ParameterError {
                    name: name.clone(),
                    message: "unknown parameter (see `hodyn serve --help` for the list)".into(),
                });
            };
            entry.value = value.clone();
        }
        let config = set.config()?;
        set.check_adapter()?;
        Ok((set, config))
    }

    /// The typed configuration of the current values.
    pub fn config(&self) -> Result<HodynConfig, ParameterError> {
        HodynConfig::from_parameters(
            self.entries
                .iter()
                .filter(|(name, _)| config::spec(name).is_some())
                .map(|(name, e)| (name.as_str(), &e.value)),
        )
    }

    fn check_adapter(&self) -> Result<(), ParameterError> {
        match self.get("use_sim_time") {
            Some(ParameterValue::Bool(_)) => {}
            other => {
                return Err(ParameterError {
                    name: "use_sim_time".into(),
                    message: format!("expected a bool, got {other:?}"),
                });
            }
        }
        self.cpu_affinity()?;
        match self.get("services.mapping") {
            Some(ParameterValue::String(s))
                if matches!(s.as_str(), "auto" | "enhanced" | "cyclone") =>
            {
                Ok(())
            }
            other => Err(ParameterError {
                name: "services.mapping".into(),
                message: format!("expected auto, enhanced or cyclone, got {other:?}"),
            }),
        }
    }

    /// `cpu_affinity` as CPU indices (each below the kernel's CPU-set size, 1024).
    pub fn cpu_affinity(&self) -> Result<Vec<usize>, ParameterError> {
        let error = |message: String| ParameterError {
            name: "cpu_affinity".into(),
            message,
        };
        let cpus = match self.get("cpu_affinity") {
            Some(ParameterValue::IntegerArray(cpus)) => cpus.as_slice(),
            // One CPU written without brackets, as ros2_control accepts it.
            Some(ParameterValue::Integer(c)) => std::slice::from_ref(c),
            // `[]` in a params file has no element type.
            Some(ParameterValue::StringArray(v)) if v.is_empty() => &[],
            other => return Err(error(format!("expected a list of CPUs, got {other:?}"))),
        };
        cpus.iter()
            .map(|&c| {
                usize::try_from(c)
                    .ok()
                    .filter(|&c| c < MAX_CPUS)
                    .ok_or_else(|| error(format!("CPU {c} is not in 0..{MAX_CPUS}")))
            })
            .collect()
    }

    pub fn get(&self, name: &str) -> Option<&ParameterValue> {
        self.entries.get(name).map(|e| &e.value)
    }

    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.entries.keys().map(String::as_str)
    }

    /// Tries to set one parameter; the error is the reason given to the caller.
    fn set_one(&mut self, name: &str, value: ParameterValue) -> Result<Option<Change>, String> {
        let Some(entry) = self.entries.get(name) else {
            return Err(format!("parameter `{name}` does not exist"));
        };
        if entry.read_only {
            return Err(format!(
                "parameter `{name}` is read-only: set it at start-up (--params-file or -p)"
            ));
        }
        if entry.value == value {
            return Ok(None);
        }
        let accepted_type = match (&entry.value, &value) {
            (ParameterValue::Double(_), ParameterValue::Integer(_)) => true,
            (a, b) => std::mem::discriminant(a) == std::mem::discriminant(b),
        };
        if !accepted_type {
            return Err(format!(
                "parameter `{name}` is a {}, got a {}",
                entry.value.type_name(),
                value.type_name()
            ));
        }
        let value = match value {
            ParameterValue::Integer(i) if matches!(entry.value, ParameterValue::Double(_)) => {
                ParameterValue::Double(i as f64)
            }
            v => v,
        };
        let old = std::mem::replace(
            &mut self
                .entries
                .get_mut(name)
                .ok_or_else(|| format!("parameter `{name}` does not exist"))?
                .value,
            value.clone(),
        );
        let checked = self
            .config()
            .map_err(|e| e.to_string())
            .and_then(|_| self.check_adapter().map_err(|e| e.to_string()));
        if let Err(reason) = checked {
            if let Some(e) = self.entries.get_mut(name) {
                e.value = old;
            }
            return Err(reason);
        }
        Ok(Some(Change {
            index: 0,
            name: name.to_owned(),
            value,
            old,
        }))
    }

    /// Puts back a value the node could not apply.
    pub fn restore(&mut self, name: &str, value: ParameterValue) {
        if let Some(e) = self.entries.get_mut(name) {
            e.value = value;
        }
    }

    pub fn handle_list(&self, req: &ListParametersRequest) -> ListParametersResponse {
        let depth = req.depth;
        let within = |rest: &str| depth == 0 || (rest.matches('.').count() as u64) < depth;
        let mut names = Vec::new();
        for name in self.entries.keys() {
            let listed = if req.prefixes.is_empty() {
                within(name)
            } else {
                req.prefixes.iter().any(|prefix| {
                    name == prefix
                        || name
                            .strip_prefix(prefix.as_str())
                            .and_then(|r| r.strip_prefix('.'))
                            .is_some_and(within)
                })
            };
            if listed {
                names.push(name.clone());
            }
        }
        let mut prefixes: Vec<String> = names
            .iter()
            .filter_map(|n| n.rsplit_once('.').map(|(p, _)| p.to_owned()))
            .collect();
        prefixes.dedup();
        prefixes.sort();
        prefixes.dedup();
        ListParametersResponse {
            result: ListParametersResult { names, prefixes },
        }
    }

    pub fn handle_get(&self, req: &GetParametersRequest) -> GetParametersResponse {
        GetParametersResponse {
            values: req.names.iter().map(|n| to_raw(self.get(n))).collect(),
        }
    }

    pub fn handle_get_types(&self, req: &GetParameterTypesRequest) -> GetParameterTypesResponse {
        GetParameterTypesResponse {
            values: req
                .names
                .iter()
                .map(|n| to_raw(self.get(n)).ptype)
                .collect(),
        }
    }

    pub fn handle_describe(&self, req: &DescribeParametersRequest) -> DescribeParametersResponse {
        let values = req
            .names
            .iter()
            .map(|name| match self.entries.get(name) {
                Some(e) => raw::ParameterDescriptor {
                    name: name.clone(),
                    r#type: to_raw(Some(&e.value)).ptype,
                    description: e.description.to_owned(),
                    additional_constraints: if e.read_only {
                        "read-only: set at start-up".to_owned()
                    } else {
                        "may be changed while the node runs".to_owned()
                    },
                    read_only: e.read_only,
                    dynamic_typing: false,
                    floating_point_range: Vec::new(),
                    integer_range: Vec::new(),
                },
                None => raw::ParameterDescriptor {
                    name: name.clone(),
                    r#type: raw::ParameterType::NOT_SET,
                    description: "unknown parameter".to_owned(),
                    additional_constraints: String::new(),
                    read_only: true,
                    dynamic_typing: false,
                    floating_point_range: Vec::new(),
                    integer_range: Vec::new(),
                },
            })
            .collect();
        DescribeParametersResponse { values }
    }

    /// SetParameters: each parameter on its own; accepted changes are returned for the node.
    pub fn handle_set(
        &mut self,
        req: SetParametersRequest,
    ) -> (SetParametersResponse, Vec<Change>) {
        let mut results = Vec::new();
        let mut changes = Vec::new();
        for (index, p) in req.parameter.into_iter().enumerate() {
            let outcome = match from_raw(&p.value) {
                None => Err(format!(
                    "parameter `{}`: deleting or byte arrays are not supported",
                    p.name
                )),
                Some(value) => self.set_one(&p.name, value),
            };
            results.push(match outcome {
                Ok(change) => {
                    changes.extend(change.map(|c| Change { index, ..c }));
                    raw::SetParametersResult {
                        successful: true,
                        reason: String::new(),
                    }
                }
                Err(reason) => raw::SetParametersResult {
                    successful: false,
                    reason,
                },
            });
        }
        (SetParametersResponse { results }, changes)
    }

    /// SetParametersAtomically: all or nothing.
    pub fn handle_set_atomically(
        &mut self,
        req: SetParametersRequest,
    ) -> (raw::SetParametersResult, Vec<Change>) {
        let saved: Vec<(String, ParameterValue)> = self
            .entries
            .iter()
            .map(|(n, e)| (n.clone(), e.value.clone()))
            .collect();
        let (response, changes) = self.handle_set(req);
        if let Some(failed) = response.results.iter().find(|r| !r.successful) {
            for (name, value) in saved {
                if let Some(e) = self.entries.get_mut(&name) {
                    e.value = value;
                }
            }
            return (failed.clone(), Vec::new());
        }
        (
            raw::SetParametersResult {
                successful: true,
                reason: String::new(),
            },
            changes,
        )
    }
}

/// hodyn's value → the wire form (NOT_SET for unknown names).
pub fn to_raw(value: Option<&ParameterValue>) -> raw::ParameterValue {
    let v = match value {
        None => ros2_client::ParameterValue::NotSet,
        Some(ParameterValue::Bool(b)) => ros2_client::ParameterValue::Boolean(*b),
        Some(ParameterValue::Integer(i)) => ros2_client::ParameterValue::Integer(*i),
        Some(ParameterValue::Double(d)) => ros2_client::ParameterValue::Double(*d),
        Some(ParameterValue::String(s)) => ros2_client::ParameterValue::String(s.clone()),
        Some(ParameterValue::BoolArray(a)) => ros2_client::ParameterValue::BooleanArray(a.clone()),
        Some(ParameterValue::IntegerArray(a)) => {
            ros2_client::ParameterValue::IntegerArray(a.clone())
        }
        Some(ParameterValue::DoubleArray(a)) => ros2_client::ParameterValue::DoubleArray(a.clone()),
        Some(ParameterValue::StringArray(a)) => ros2_client::ParameterValue::StringArray(a.clone()),
    };
    v.into()
}

/// The wire form → hodyn's value (None for NOT_SET and byte arrays).
pub fn from_raw(value: &raw::ParameterValue) -> Option<ParameterValue> {
    match ros2_client::ParameterValue::from(value.clone()) {
        ros2_client::ParameterValue::NotSet | ros2_client::ParameterValue::ByteArray(_) => None,
        ros2_client::ParameterValue::Boolean(b) => Some(ParameterValue::Bool(b)),
        ros2_client::ParameterValue::Integer(i) => Some(ParameterValue::Integer(i)),
        ros2_client::ParameterValue::Double(d) => Some(ParameterValue::Double(d)),
        ros2_client::ParameterValue::String(s) => Some(ParameterValue::String(s)),
        ros2_client::ParameterValue::BooleanArray(a) => Some(ParameterValue::BoolArray(a)),
        ros2_client::ParameterValue::IntegerArray(a) => Some(ParameterValue::IntegerArray(a)),
        ros2_client::ParameterValue::DoubleArray(a) => Some(ParameterValue::DoubleArray(a)),
        ros2_client::ParameterValue::StringArray(a) => Some(ParameterValue::StringArray(a)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn set_request(name: &str, value: ParameterValue) -> SetParametersRequest {
        SetParametersRequest {
            parameter: vec![raw::Parameter {
                name: name.into(),
                value: to_raw(Some(&value)),
            }],
        }
    }

    #[test]
    fn read_only_refused_with_reason_runtime_accepted() {
        let (mut set, _) = ParameterSet::new(&[]).expect("defaults");
        let (resp, changes) = set.handle_set(set_request(
            "spline.lag_samples",
            ParameterValue::Integer(3),
        ));
        assert!(!resp.results[0].successful);
        assert!(
            resp.results[0].reason.contains("read-only"),
            "{:?}",
            resp.results
        );
        assert!(changes.is_empty());

        let (resp, changes) =
            set.handle_set(set_request("input.max_gap", ParameterValue::Double(0.25)));
        assert!(resp.results[0].successful, "{:?}", resp.results);
        assert_eq!(changes.len(), 1);
        assert_eq!(
            set.get("input.max_gap"),
            Some(&ParameterValue::Double(0.25))
        );

        // Invalid value: refused, old value kept.
        let (resp, _) = set.handle_set(set_request("input.max_gap", ParameterValue::Double(-1.0)));
        assert!(!resp.results[0].successful);
        assert!(
            resp.results[0].reason.contains("input.max_gap"),
            "{:?}",
            resp.results
        );
        assert_eq!(
            set.get("input.max_gap"),
            Some(&ParameterValue::Double(0.25))
        );

        // Wrong type.
        let (resp, _) = set.handle_set(set_request(
            "input.max_gap",
            ParameterValue::String("x".into()),
        ));
        assert!(!resp.results[0].successful);
    }

    #[test]
    fn list_describe_and_unknown() {
        let (set, _) =
            ParameterSet::new(&[("spline.lag_samples".into(), ParameterValue::Integer(2))])
                .expect("valid");
        let all = set.handle_list(&ListParametersRequest {
            prefixes: vec![],
            depth: 0,
        });
        for p in config::PARAMETERS {
            assert!(all.result.names.iter().any(|n| n == p.name), "{}", p.name);
        }
        assert!(all.result.names.iter().any(|n| n == "use_sim_time"));
        let spline = set.handle_list(&ListParametersRequest {
            prefixes: vec!["spline".into()],
            depth: 1,
        });
        assert!(spline.result.names.iter().all(|n| n.starts_with("spline.")));
        assert!(spline.result.names.len() >= 5);
        let d = set.handle_describe(&DescribeParametersRequest {
            names: vec!["input.max_gap".into(), "joints".into(), "nope".into()],
        });
        assert!(!d.values[0].read_only);
        assert!(d.values[1].read_only);
        assert_eq!(d.values[2].r#type, raw::ParameterType::NOT_SET);
        let g = set.handle_get(&GetParametersRequest {
            names: vec!["spline.lag_samples".into()],
        });
        assert_eq!(g.values[0].int_value, 2);
        assert!(ParameterSet::new(&[("bogus".into(), ParameterValue::Bool(true))]).is_err());
    }

    #[test]
    fn cpu_affinity_accepts_lists_and_one_cpu_and_names_bad_values() {
        let cpus = |value: ParameterValue| {
            ParameterSet::new(&[("cpu_affinity".into(), value)]).map(|(set, _)| set.cpu_affinity())
        };
        assert_eq!(ParameterSet::new(&[]).unwrap().0.cpu_affinity(), Ok(vec![]));
        assert_eq!(
            cpus(ParameterValue::IntegerArray(vec![1, 3])).unwrap(),
            Ok(vec![1, 3])
        );
        assert_eq!(cpus(ParameterValue::Integer(2)).unwrap(), Ok(vec![2]));
        assert_eq!(
            cpus(ParameterValue::StringArray(vec![])).unwrap(),
            Ok(vec![])
        );
        for bad in [
            ParameterValue::IntegerArray(vec![0, -1]),
            ParameterValue::IntegerArray(vec![1024]),
            ParameterValue::String("0-1".into()),
        ] {
            let err = cpus(bad.clone()).map(|_| ()).unwrap_err();
            assert_eq!(err.name, "cpu_affinity", "{bad:?}: {err}");
        }
    }
}
