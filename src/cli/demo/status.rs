//! The demo's live status line, from the node's own topics (the demo subscribes like any
//! other ROS 2 tool would).

use hodyn::msgs::RosMessage;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointHigherDerivatives,
};
use hodyn::pipeline::OutputKind;
use hodyn::ros::dds;
use ros2_client::{Name, Node, Subscription};

fn format_opt(value: Option<f64>, unit: &str) -> String {
    match value {
        Some(v) => format!("{v:>9.3} {unit}"),
        None => format!("{:>9} {unit}", "—"),
    }
}

/// What the status line shows, from the node's own topics (the demo subscribes like any
/// other ROS 2 tool would).
#[derive(Clone, Debug, Default)]
pub(super) struct Status {
    input_rate_hz: f64,
    latest_jerk: Option<f64>,
    latest_snap: Option<f64>,
    latest_e1: Option<f64>,
    latest_q_dot: Option<f64>,
    /// Largest |jerk| and |snap| of the first joint so far.
    pub(super) peak_jerk: f64,
    pub(super) peak_snap: f64,
    processing_p50_us: f64,
    processing_p99_us: f64,
}

/// The demo's subscriptions to the node's outputs.
pub(super) struct Watch {
    derivatives: Subscription<JointHigherDerivatives>,
    energies: Subscription<AccelerationEnergies>,
    torques: Subscription<HigherOrderTorques>,
    diagnostics: Subscription<DiagnosticArray>,
}

fn subscribe<T: RosMessage + ros2_client::Message>(
    node: &mut Node,
    kind: OutputKind,
) -> anyhow::Result<Subscription<T>> {
    let qos = hodyn::ros::output_qos(kind.spec().qos);
    let name = Name::parse(kind.recorded_topic()).map_err(|e| anyhow::anyhow!("{e:?}"))?;
    let topic = node
        .create_topic(&name, dds::message_type_name::<T>(), &qos)
        .map_err(|e| anyhow::anyhow!("topic {}: {e:?}", kind.recorded_topic()))?;
    node.create_subscription::<T>(&topic, Some(qos))
        .map_err(|e| anyhow::anyhow!("subscribing to {}: {e:?}", kind.recorded_topic()))
}

impl Watch {
    pub(super) fn new(node: &mut Node) -> anyhow::Result<Self> {
        Ok(Self {
            derivatives: subscribe(node, OutputKind::Derivatives)?,
            energies: subscribe(node, OutputKind::Energies)?,
            torques: subscribe(node, OutputKind::Torques)?,
            diagnostics: subscribe(node, OutputKind::Diagnostics)?,
        })
    }

    /// Takes everything that arrived since the last call into `s`.
    pub(super) fn update(&self, s: &mut Status) {
        while let Ok(Some((d, _))) = self.derivatives.take() {
            s.latest_jerk = d.jerk.first().copied();
            s.latest_snap = d.snap.first().copied();
            s.peak_jerk = s.peak_jerk.max(s.latest_jerk.unwrap_or(0.0).abs());
            s.peak_snap = s.peak_snap.max(s.latest_snap.unwrap_or(0.0).abs());
        }
        while let Ok(Some((e, _))) = self.energies.take() {
            s.latest_e1 = Some(e.first_order);
        }
        while let Ok(Some((t, _))) = self.torques.take() {
            s.latest_q_dot = t.effort_first_derivative.first().copied();
        }
        while let Ok(Some((array, _))) = self.diagnostics.take() {
            let node_status = array
                .status
                .iter()
                .find(|st| st.name.starts_with("hodyn: node"));
            for kv in node_status.into_iter().flat_map(|st| &st.values) {
                let value = kv.value.parse().unwrap_or(0.0);
                match kv.key.as_str() {
                    "input_rate_hz" => s.input_rate_hz = value,
                    "processing_p50_us" => s.processing_p50_us = value,
                    "processing_p99_us" => s.processing_p99_us = value,
                    _ => {}
                }
            }
        }
    }
}

pub(super) fn status_line(s: &Status) -> String {
    format!(
        "in {:>5.1} Hz | jerk {} | snap {} | E1 {} | Q' {} | processing p50 {:>6.1} µs, p99 {:>6.1} µs",
        s.input_rate_hz,
        format_opt(s.latest_jerk, "rad/s³"),
        format_opt(s.latest_snap, "rad/s⁴"),
        format_opt(s.latest_e1, "W"),
        format_opt(s.latest_q_dot, "N·m/s"),
        s.processing_p50_us,
        s.processing_p99_us,
    )
}
