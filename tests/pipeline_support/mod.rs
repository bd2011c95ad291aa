//! Shared helpers of the pipeline tests: configs, synthetic inputs, running a stream.
#![allow(dead_code)]

use hodyn::config::{HodynConfig, ParameterValue};
use hodyn::dynamics::{Model, ModelConfig};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::pipeline::{Output, Pipeline};
use hodyn::synth::{Scenario, Synthesis};

pub fn config(pairs: &[(&str, ParameterValue)]) -> HodynConfig {
    HodynConfig::from_parameters(pairs.iter().map(|(n, v)| (*n, v))).expect("valid test config")
}

pub fn model(urdf_file: &str) -> Model {
    let path = format!("{}/{urdf_file}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).expect("robot file");
    Model::from_urdf_str(&text, &ModelConfig::default()).expect("robot model")
}

pub fn message(stamp_ns: i64, names: &[String], accelerations: &[f64]) -> JointAccelerations {
    JointAccelerations {
        header: Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: "base_link".to_owned(),
        },
        name: names.to_vec(),
        acceleration: accelerations.to_vec(),
    }
}

pub fn messages(synthesis: &Synthesis) -> Vec<JointAccelerations> {
    synthesis
        .samples
        .iter()
        .map(|s| message(s.stamp_ns, &synthesis.joint_names, &s.acceleration))
        .collect()
}

pub fn scenario_messages(scenario: Scenario) -> Vec<JointAccelerations> {
    messages(&scenario.generate())
}

/// Every output of a stream of messages, finish included; rejections are ignored.
pub fn run(pipeline: &mut Pipeline, inputs: &[JointAccelerations]) -> Vec<Output> {
    let mut out = Vec::new();
    for input in inputs {
        let _ = pipeline.process(input, &mut out);
    }
    pipeline.finish(&mut out);
    out
}

pub fn without_diagnostics(outputs: &[Output]) -> Vec<Output> {
    outputs
        .iter()
        .filter(|o| !matches!(o, Output::Diagnostics(_)))
        .cloned()
        .collect()
}

pub fn of_kind(outputs: &[Output], kind: usize) -> Vec<&Output> {
    outputs
        .iter()
        .filter(|o| o.kind().index() == kind)
        .collect()
}
