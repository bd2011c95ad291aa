//! The six `rcl_interfaces` parameter services over a [`ParameterSet`], and the conversions
//! between hodyn's values and the wire form.

use ros2_client::parameters::raw;
use ros2_client::rcl_interfaces::{
    DescribeParametersRequest, DescribeParametersResponse, GetParameterTypesRequest,
    GetParameterTypesResponse, GetParametersRequest, GetParametersResponse, ListParametersRequest,
    ListParametersResponse, ListParametersResult, SetParametersRequest, SetParametersResponse,
};

use super::{Change, ParameterSet, SetError};
use crate::config::ParameterValue;

impl ParameterSet {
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
                None => Err(SetError::Unsupported(p.name.clone())),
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
                    reason: reason.to_string(),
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
