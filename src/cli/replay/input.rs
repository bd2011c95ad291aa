//! Which messages of a recording are `hodyn replay`'s input: by type and topic.
//!
//! - `--input-topic T`: that topic; its schema decides the input type.
//! - `--input-type` or the config's `input.type: joint_states` (and `input.topic`): that type.
//! - Otherwise every `hodyn_msgs/msg/JointAccelerations` channel; a recording with none but
//!   with `sensor_msgs/msg/JointState` channels (a `ros2 bag record /joint_states`) replays those,
//!   as joint states, with no flag. With both kinds, accelerations win and a note says how to
//!   pick the joint states.
//!
//! hodyn's own output topics (e.g. `/estimated_joint_states`, a JointState) are never input.

use std::collections::BTreeMap;
use std::sync::Arc;

use anyhow::bail;
use hodyn::bag::ChannelInfo;
use hodyn::config::{HodynConfig, InputType};
use hodyn::pipeline::OutputKind;

/// The `--input-type` spellings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum InputTypeArg {
    JointAccelerations,
    JointStates,
}

impl From<InputTypeArg> for InputType {
    fn from(arg: InputTypeArg) -> Self {
        match arg {
            InputTypeArg::JointAccelerations => InputType::JointAccelerations,
            InputTypeArg::JointStates => InputType::JointStates,
        }
    }
}

/// The chosen input.
#[derive(Debug, Clone, PartialEq)]
pub struct InputChoice {
    pub input_type: InputType,
    /// Only this topic (else every channel of the type).
    pub topic: Option<String>,
    /// A line for stderr when the choice was not what the config said.
    pub note: Option<String>,
}

impl InputChoice {
    /// Whether a message on `channel` is input.
    pub fn takes(&self, channel: &ChannelInfo) -> bool {
        channel.schema_name() == self.input_type.message_type()
            && self.topic.as_deref().is_none_or(|t| t == channel.topic)
            && !is_output_topic(&channel.topic)
    }
}

fn is_output_topic(topic: &str) -> bool {
    OutputKind::ALL.iter().any(|k| k.recorded_topic() == topic)
}

/// Topics of the input kind `input_type` in `channels` (outputs excluded), sorted, distinct.
fn topics_of(channels: &BTreeMap<u16, Arc<ChannelInfo>>, input_type: InputType) -> Vec<String> {
    let mut topics: Vec<String> = channels
        .values()
        .filter(|c| c.schema_name() == input_type.message_type() && !is_output_topic(&c.topic))
        .map(|c| c.topic.clone())
        .collect();
    topics.sort();
    topics.dedup();
    topics
}

/// Chooses the input (see the module docs).
pub fn choose(
    channels: &BTreeMap<u16, Arc<ChannelInfo>>,
    config: &HodynConfig,
    input_topic: Option<&str>,
    input_type: Option<InputTypeArg>,
) -> anyhow::Result<InputChoice> {
    if let Some(topic) = input_topic {
        let kinds: Vec<InputType> = [InputType::JointAccelerations, InputType::JointStates]
            .into_iter()
            .filter(|&t| topics_of(channels, t).iter().any(|c| c == topic))
            .collect();
        let wanted = input_type.map(InputType::from);
        let chosen = match (kinds.as_slice(), wanted) {
            (_, Some(t)) => t,
            ([only], None) => *only,
            // Absent (a warning later) or, oddly, both types on one topic: the config's.
            _ => config.input_type,
        };
        return Ok(InputChoice {
            input_type: chosen,
            topic: Some(topic.to_owned()),
            note: None,
        });
    }
    let configured_topic = (!config.input_topic.is_empty()).then(|| config.input_topic.clone());
    let explicit = input_type.map(InputType::from).or(
        // `input.type: joint_states` (not the default) is a choice too.
        (config.input_type == InputType::JointStates).then_some(InputType::JointStates),
    );
    if let Some(input_type) = explicit {
        return Ok(InputChoice {
            input_type,
            topic: configured_topic,
            note: None,
        });
    }
    let accelerations = topics_of(channels, InputType::JointAccelerations);
    let joint_states = topics_of(channels, InputType::JointStates);
    if configured_topic.is_some() || !accelerations.is_empty() || joint_states.is_empty() {
        let note = (!accelerations.is_empty() && !joint_states.is_empty()).then(|| {
            format!(
                "hodyn replay: the recording also has sensor_msgs/msg/JointState on {}: \
                 replaying the JointAccelerations; --input-type joint-states (or input.type: \
                 joint_states) replays the joint states instead",
                joint_states.join(", ")
            )
        });
        return Ok(InputChoice {
            input_type: InputType::JointAccelerations,
            topic: configured_topic,
            note,
        });
    }
    if joint_states.len() > 1 && !joint_states.iter().any(|t| t == "/joint_states") {
        bail!(
            "the recording has sensor_msgs/msg/JointState on several topics ({}): pick one with \
             --input-topic",
            joint_states.join(", ")
        );
    }
    let topic = (joint_states.len() > 1).then(|| "/joint_states".to_owned());
    Ok(InputChoice {
        input_type: InputType::JointStates,
        note: Some(format!(
            "hodyn replay: input: sensor_msgs/msg/JointState on {} (input.type: joint_states)",
            topic.as_deref().unwrap_or(&joint_states[0])
        )),
        topic,
    })
}
