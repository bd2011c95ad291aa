//! What the node reads before any DDS entity exists: its name and parameters, the service
//! wire format, and the robot model with the core built on it (so a bad path or URDF is one
//! clear error, not one after the participant's shutdown messages); and the line it logs
//! once it is ready.

use std::path::PathBuf;

use ros2_client::ServiceMapping;

use super::dds::NameResolver;
use super::error::NodeError;
use super::params::ParameterSet;
use super::ros_args::RosArgs;
use crate::config::{HodynConfig, InputQos, InputType, ParameterValue, params_file};
use crate::driver::{Core, CoreFactory, model_from_urdf};

/// A robot model's origin and URDF text.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelText {
    pub source: String,
    pub urdf: String,
}

/// Node name, namespace and the merged parameter values from params files and `-p`.
pub fn startup_parameters(
    ros_args: &RosArgs,
    config_files: &[PathBuf],
    extra: &[(String, ParameterValue)],
) -> Result<(NameResolver, Vec<(String, ParameterValue)>), NodeError> {
    let node_name = ros_args.node_name.clone().unwrap_or_else(|| "hodyn".into());
    let namespace = ros_args.namespace.clone().unwrap_or_else(|| "/".into());
    let resolver = NameResolver::new(&namespace, &node_name, &ros_args.remaps);
    let fqn = resolver.node_fqn();
    let mut values: Vec<(String, ParameterValue)> = extra.to_vec();
    for file in config_files.iter().chain(&ros_args.params_files) {
        values.extend(params_file::read(file, &fqn)?);
    }
    values.extend(ros_args.parameters.iter().cloned());
    Ok((resolver, values))
}

/// The service wire format: the parameter, else RMW_IMPLEMENTATION.
pub fn service_mapping(parameter: &str, rmw_implementation: Option<&str>) -> ServiceMapping {
    match parameter {
        "enhanced" => ServiceMapping::Enhanced,
        "cyclone" => ServiceMapping::Cyclone,
        _ if rmw_implementation.is_some_and(|r| r.trim() == "rmw_cyclonedds_cpp") => {
            ServiceMapping::Cyclone
        }
        _ => ServiceMapping::Enhanced,
    }
}

/// The service wire format from the `services.mapping` parameter and RMW_IMPLEMENTATION.
pub(super) fn service_mapping_of(parameters: &ParameterSet) -> ServiceMapping {
    let parameter = match parameters.get("services.mapping") {
        Some(ParameterValue::String(s)) => s.clone(),
        _ => "auto".into(),
    };
    service_mapping(
        &parameter,
        std::env::var("RMW_IMPLEMENTATION").ok().as_deref(),
    )
}

/// What the node's "ready" log line says.
pub(super) struct ReadyLine<'a> {
    pub node_fqn: &'a str,
    /// The middleware, as `Rmw::name` spells it.
    pub rmw: &'static str,
    pub input_topic: &'a str,
    pub input_type: InputType,
    pub input_qos: InputQos,
    pub input_path: &'a str,
    pub evaluate: &'a str,
    pub mapping: ServiceMapping,
    pub domain_id: u16,
}

pub(super) fn ready_line(r: &ReadyLine<'_>) -> String {
    format!(
        "{} ready on {}: input {} ({}, {}, {}), services {} ({:?} mapping), domain {}",
        r.node_fqn,
        r.rmw,
        r.input_topic,
        r.input_type.message_type(),
        match r.input_qos {
            InputQos::SensorData => "sensor_data",
            InputQos::Reliable => "reliable",
        },
        r.input_path,
        r.evaluate,
        r.mapping,
        r.domain_id
    )
}

/// The robot model from `robot_description_file` or the `robot_description` parameter; None
/// when neither is set (the latched topic may bring one).
pub(super) fn startup_model_text(config: &HodynConfig) -> Result<Option<ModelText>, NodeError> {
    if !config.robot_description_file.is_empty() {
        let source = config.robot_description_file.clone();
        let urdf = std::fs::read_to_string(&source).map_err(|cause| NodeError::ModelFile {
            source_name: source.clone(),
            cause,
        })?;
        Ok(Some(ModelText { source, urdf }))
    } else if !config.robot_description.is_empty() {
        Ok(Some(ModelText {
            source: "parameter robot_description".into(),
            urdf: config.robot_description.clone(),
        }))
    } else {
        Ok(None)
    }
}

/// The processing core for the configuration, on the model of `text` if any.
pub(super) fn build_core(
    factory: &CoreFactory,
    config: &HodynConfig,
    text: Option<&ModelText>,
) -> Result<Box<dyn Core>, NodeError> {
    let model = match text {
        Some(text) => {
            Some(
                model_from_urdf(&text.urdf, config).map_err(|cause| NodeError::Model {
                    source_name: text.source.clone(),
                    cause,
                })?,
            )
        }
        None => None,
    };
    factory(config, model).map_err(NodeError::Core)
}
