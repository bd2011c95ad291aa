//! The demo's live status line, from the node's own topics (the demo subscribes like any
//! other ROS 2 tool would).

use hodyn::msgs::RosMessage;
use hodyn::msgs::diagnostic_msgs::msg::DiagnosticArray;
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointHigherDerivatives,
};
use hodyn::pipeline::OutputKind;
use hodyn::ros::dds;

use super::peer::{DemoPeer, PeerSubscription};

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
    derivatives: PeerSubscription<JointHigherDerivatives>,
    energies: PeerSubscription<AccelerationEnergies>,
    torques: PeerSubscription<HigherOrderTorques>,
    diagnostics: PeerSubscription<DiagnosticArray>,
}

fn subscribe<T: RosMessage + ros2_client::Message + 'static>(
    peer: &mut DemoPeer,
    kind: OutputKind,
) -> anyhow::Result<PeerSubscription<T>> {
    let qos = hodyn::ros::output_qos(kind.spec().qos);
    peer.subscription(kind.recorded_topic(), dds::message_type_name::<T>(), &qos)
}

impl Watch {
    pub(super) fn new(peer: &mut DemoPeer) -> anyhow::Result<Self> {
        Ok(Self {
            derivatives: subscribe(peer, OutputKind::Derivatives)?,
            energies: subscribe(peer, OutputKind::Energies)?,
            torques: subscribe(peer, OutputKind::Torques)?,
            diagnostics: subscribe(peer, OutputKind::Diagnostics)?,
        })
    }

    /// Takes everything that arrived since the last call into `s`.
    pub(super) fn update(&self, s: &mut Status) {
        while let Some(d) = self.derivatives.take() {
            s.latest_jerk = d.jerk.first().copied();
            s.latest_snap = d.snap.first().copied();
            s.peak_jerk = s.peak_jerk.max(s.latest_jerk.unwrap_or(0.0).abs());
            s.peak_snap = s.peak_snap.max(s.latest_snap.unwrap_or(0.0).abs());
        }
        while let Some(e) = self.energies.take() {
            s.latest_e1 = Some(e.first_order);
        }
        while let Some(t) = self.torques.take() {
            s.latest_q_dot = t.effort_first_derivative.first().copied();
        }
        while let Some(array) = self.diagnostics.take() {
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
