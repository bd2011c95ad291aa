//! The node's parameters as ROS parameter services see them: hodyn's table
//! ([`config::PARAMETERS`]) plus the adapter's own (`use_sim_time`, `services.mapping`), with
//! descriptions and read-only flags, answering the six `rcl_interfaces` services.
//!
//! ros2-client's built-in parameter services describe every parameter as writable and without
//! a description, so the node starts none of them and serves these instead.

mod services;
#[cfg(test)]
mod tests;

pub use services::{from_raw, to_raw};

use std::collections::BTreeMap;

use crate::config::{self, HodynConfig, ParameterError, ParameterValue};

/// Why a parameter service refused to set a parameter (the reason given to the caller).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SetError {
    #[error("parameter `{0}` does not exist")]
    Unknown(String),
    #[error("parameter `{0}` is read-only: set it at start-up (--params-file or -p)")]
    ReadOnly(String),
    #[error("parameter `{name}` is a {expected}, got a {found}")]
    WrongType {
        name: String,
        expected: &'static str,
        found: &'static str,
    },
    #[error("parameter `{0}`: deleting or byte arrays are not supported")]
    Unsupported(String),
    #[error(transparent)]
    Invalid(#[from] ParameterError),
}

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
    fn set_one(&mut self, name: &str, value: ParameterValue) -> Result<Option<Change>, SetError> {
        let Some(entry) = self.entries.get(name) else {
            return Err(SetError::Unknown(name.to_owned()));
        };
        if entry.read_only {
            return Err(SetError::ReadOnly(name.to_owned()));
        }
        if entry.value == value {
            return Ok(None);
        }
        let accepted_type = match (&entry.value, &value) {
            (ParameterValue::Double(_), ParameterValue::Integer(_)) => true,
            (a, b) => std::mem::discriminant(a) == std::mem::discriminant(b),
        };
        if !accepted_type {
            return Err(SetError::WrongType {
                name: name.to_owned(),
                expected: entry.value.type_name(),
                found: value.type_name(),
            });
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
                .ok_or_else(|| SetError::Unknown(name.to_owned()))?
                .value,
            value.clone(),
        );
        let checked = self.config().and_then(|_| self.check_adapter());
        if let Err(reason) = checked {
            if let Some(e) = self.entries.get_mut(name) {
                e.value = old;
            }
            return Err(SetError::Invalid(reason));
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
}
