//! What a recording holds for plotting: hodyn's messages gathered per joint, with times in
//! seconds from the start of the recording.
//!
//! Topics are recognised by their schema (`hodyn_msgs/msg/…`), not by name, so a recording made
//! under any namespace plots the same. If one type appears on several topics, the first topic
//! (by name) is used and the others are reported in [`Recording::ignored_topics`].

use std::collections::BTreeMap;

use super::PlotError;
use crate::bag::{BagMessage, BagReader};
use crate::msgs::RosMessage;
use crate::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives,
    SegmentArray,
};

/// Derivative orders of a joint coordinate: position, velocity, …, crackle.
pub const DERIVATIVE_ORDERS: usize = 6;
/// Energy orders E⁽⁰⁾ (kinetic) … E⁽³⁾.
pub const ENERGY_ORDERS: usize = 4;
/// Effort orders Q, Q′, Q″.
pub const TORQUE_ORDERS: usize = 3;

/// A time series: (seconds from the start, value).
pub type Series = Vec<(f64, f64)>;

/// One settled quintic of one joint: q(t) = Σ coefficients[k]·(t − start_s)^k.
#[derive(Clone, Debug, PartialEq)]
pub struct SettledSegment {
    pub start_s: f64,
    pub duration_s: f64,
    pub coefficients: [f64; 6],
}

impl SettledSegment {
    /// The `order`-th derivative (0..=5) at `tau_s` seconds after the segment start.
    pub fn derivative(&self, order: usize, tau_s: f64) -> f64 {
        // Coefficient of tau^(k−order) in the derivative is c_k · k!/(k−order)!.
        let mut value = 0.0;
        for k in (order..6).rev() {
            let falling: f64 = ((k - order + 1)..=k).map(|f| f as f64).product();
            value = value * tau_s + self.coefficients[k] * falling;
        }
        value
    }
}

/// Everything one joint has in a recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct JointData {
    pub name: String,
    /// `joint_higher_derivatives` (emitted at the lag: provisional), per order.
    pub derivatives: [Series; DERIVATIVE_ORDERS],
    /// `segments` (settled), in start order.
    pub segments: Vec<SettledSegment>,
    /// `joint_accelerations` input samples.
    pub input_accelerations: Series,
    /// `higher_order_torques`: Q, Q′, Q″.
    pub torques: [Series; TORQUE_ORDERS],
}

/// Energies of one `acceleration_energies` message.
#[derive(Clone, Debug, PartialEq)]
pub struct EnergySample {
    pub time_s: f64,
    pub total: [f64; ENERGY_ORDERS],
    /// Per link, in the order of [`Recording::link_names`] (NaN where a message lacks the link).
    pub per_link: Vec<[f64; ENERGY_ORDERS]>,
}

/// The plottable content of a recording.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Recording {
    /// Stamp (ns) that is t = 0: the earliest stamp of any message used.
    pub origin_ns: i64,
    /// Joints in the order first seen.
    pub joints: Vec<JointData>,
    /// Input sample times (the knots), seconds.
    pub knots_s: Vec<f64>,
    pub link_names: Vec<String>,
    pub energies: Vec<EnergySample>,
    /// Topic used for each hodyn type.
    pub topics: BTreeMap<&'static str, String>,
    /// Further topics of a used type that were not plotted.
    pub ignored_topics: Vec<String>,
}

impl Recording {
    /// Latest time of any plotted sample, seconds (0 for an empty recording).
    pub fn end_s(&self) -> f64 {
        let mut end = self.knots_s.last().copied().unwrap_or(0.0);
        for joint in &self.joints {
            let series = joint.derivatives.iter().chain(&joint.torques);
            for s in series.chain(std::iter::once(&joint.input_accelerations)) {
                if let Some(&(t, _)) = s.last() {
                    end = end.max(t);
                }
            }
            if let Some(seg) = joint.segments.last() {
                end = end.max(seg.start_s + seg.duration_s);
            }
        }
        if let Some(e) = self.energies.last() {
            end = end.max(e.time_s);
        }
        end
    }

    pub fn has_outputs(&self) -> bool {
        self.topics
            .keys()
            .any(|t| *t != JointAccelerations::TYPE_NAME)
    }

    pub fn has_kinematics(&self) -> bool {
        self.topics.contains_key(JointHigherDerivatives::TYPE_NAME)
            || self.topics.contains_key(SegmentArray::TYPE_NAME)
    }

    pub fn has_energies(&self) -> bool {
        !self.energies.is_empty()
    }

    pub fn has_torques(&self) -> bool {
        self.joints.iter().any(|j| !j.torques[0].is_empty())
    }
}

/// The hodyn types a plot reads.
const PLOTTED_TYPES: [&str; 5] = [
    JointAccelerations::TYPE_NAME,
    JointHigherDerivatives::TYPE_NAME,
    SegmentArray::TYPE_NAME,
    AccelerationEnergies::TYPE_NAME,
    HigherOrderTorques::TYPE_NAME,
];

/// Decoded messages before times are made relative.
#[derive(Default)]
struct Collected {
    inputs: Vec<JointAccelerations>,
    derivatives: Vec<JointHigherDerivatives>,
    segments: Vec<SegmentArray>,
    energies: Vec<AccelerationEnergies>,
    torques: Vec<HigherOrderTorques>,
}

impl Collected {
    fn push(&mut self, message: &BagMessage) -> Result<(), crate::bag::BagError> {
        match message.schema_name() {
            JointAccelerations::TYPE_NAME => self.inputs.push(message.decode()?),
            JointHigherDerivatives::TYPE_NAME => self.derivatives.push(message.decode()?),
            SegmentArray::TYPE_NAME => self.segments.push(message.decode()?),
            AccelerationEnergies::TYPE_NAME => self.energies.push(message.decode()?),
            HigherOrderTorques::TYPE_NAME => self.torques.push(message.decode()?),
            _ => {}
        }
        Ok(())
    }

    /// Earliest stamp of anything collected.
    fn origin_ns(&self) -> Option<i64> {
        let stamps = self
            .inputs
            .iter()
            .map(|m| m.header.stamp.as_nanos())
            .chain(self.derivatives.iter().map(|m| m.header.stamp.as_nanos()))
            .chain(self.energies.iter().map(|m| m.header.stamp.as_nanos()))
            .chain(self.torques.iter().map(|m| m.header.stamp.as_nanos()))
            .chain(
                self.segments
                    .iter()
                    .flat_map(|m| m.segments.iter().map(|s| s.start.as_nanos())),
            );
        stamps.min()
    }
}

/// Joint index by name, adding joints in the order first seen.
#[derive(Default)]
struct Joints {
    data: Vec<JointData>,
    index: BTreeMap<String, usize>,
}

impl Joints {
    fn get(&mut self, name: &str) -> &mut JointData {
        let next = self.data.len();
        let i = *self.index.entry(name.to_owned()).or_insert(next);
        if i == next {
            self.data.push(JointData {
                name: name.to_owned(),
                ..JointData::default()
            });
        }
        &mut self.data[i]
    }
}

/// Pushes `(t, values[j])` onto the series of each joint named in `names`.
fn push_per_joint(
    joints: &mut Joints,
    names: &[String],
    values: &[f64],
    time_s: f64,
    series: impl Fn(&mut JointData) -> &mut Series,
) {
    for (name, value) in names.iter().zip(values) {
        series(joints.get(name)).push((time_s, *value));
    }
}

impl Recording {
    /// Reads every hodyn message of `reader`. `on_message` is called once per message read
    /// (for progress). Fails on an undecodable hodyn message (naming its topic) or when the file
    /// holds no hodyn topic at all.
    pub fn from_bag(
        reader: &BagReader,
        source: &str,
        on_message: &mut dyn FnMut(),
    ) -> Result<Self, PlotError> {
        let mut topics: BTreeMap<&'static str, String> = BTreeMap::new();
        let mut ignored_topics = Vec::new();
        for channel in reader.channels().values() {
            let Some(&type_name) = PLOTTED_TYPES.iter().find(|t| **t == channel.schema_name())
            else {
                continue;
            };
            match topics.get(type_name) {
                Some(used) if *used <= channel.topic => ignored_topics.push(channel.topic.clone()),
                Some(used) => {
                    ignored_topics.push(used.clone());
                    topics.insert(type_name, channel.topic.clone());
                }
                None => {
                    topics.insert(type_name, channel.topic.clone());
                }
            }
        }
        if topics.is_empty() {
            let found: Vec<String> = reader
                .channels()
                .values()
                .map(|c| format!("{} ({})", c.topic, c.schema_name()))
                .collect();
            return Err(PlotError::NoHodynTopics {
                source_name: source.to_owned(),
                found,
            });
        }
        let mut collected = Collected::default();
        for message in reader.messages() {
            let message = message.map_err(|cause| PlotError::Bag {
                source_name: source.to_owned(),
                cause,
            })?;
            on_message();
            let used = topics
                .get(message.schema_name())
                .is_some_and(|t| *t == message.topic());
            if used {
                collected.push(&message).map_err(|cause| PlotError::Bag {
                    source_name: source.to_owned(),
                    cause,
                })?;
            }
        }
        let mut recording = Self::from_collected(collected);
        recording.topics = topics;
        recording.ignored_topics = ignored_topics;
        Ok(recording)
    }

    fn from_collected(collected: Collected) -> Self {
        let origin_ns = collected.origin_ns().unwrap_or(0);
        let seconds = |stamp_ns: i64| (stamp_ns - origin_ns) as f64 * 1e-9;
        let mut joints = Joints::default();
        // Joints in the order the outputs name them, then any only the input has.
        for m in &collected.derivatives {
            for name in &m.name {
                joints.get(name);
            }
        }
        let mut knots_s = Vec::with_capacity(collected.inputs.len());
        for m in &collected.inputs {
            let t = seconds(m.header.stamp.as_nanos());
            knots_s.push(t);
            push_per_joint(&mut joints, &m.name, &m.acceleration, t, |j| {
                &mut j.input_accelerations
            });
        }
        for m in &collected.derivatives {
            let t = seconds(m.header.stamp.as_nanos());
            let orders = [
                &m.position,
                &m.velocity,
                &m.acceleration,
                &m.jerk,
                &m.snap,
                &m.crackle,
            ];
            for (order, values) in orders.into_iter().enumerate() {
                push_per_joint(&mut joints, &m.name, values, t, |j| {
                    &mut j.derivatives[order]
                });
            }
        }
        for m in &collected.segments {
            for s in &m.segments {
                joints.get(&s.joint).segments.push(SettledSegment {
                    start_s: seconds(s.start.as_nanos()),
                    duration_s: s.duration,
                    coefficients: s.coefficients,
                });
            }
        }
        for m in &collected.torques {
            let t = seconds(m.header.stamp.as_nanos());
            let orders = [
                &m.effort,
                &m.effort_first_derivative,
                &m.effort_second_derivative,
            ];
            for (order, values) in orders.into_iter().enumerate() {
                push_per_joint(&mut joints, &m.name, values, t, |j| &mut j.torques[order]);
            }
        }
        let (link_names, energies) = energies(&collected.energies, seconds);
        let mut data = joints.data;
        for joint in &mut data {
            joint
                .segments
                .sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        }
        Self {
            origin_ns,
            joints: data,
            knots_s,
            link_names,
            energies,
            topics: BTreeMap::new(),
            ignored_topics: Vec::new(),
        }
    }
}

/// Energy samples with per-link values in one link order (the order links are first seen).
fn energies(
    messages: &[AccelerationEnergies],
    seconds: impl Fn(i64) -> f64,
) -> (Vec<String>, Vec<EnergySample>) {
    let mut link_names: Vec<String> = Vec::new();
    for m in messages {
        for name in &m.link_name {
            if !link_names.contains(name) {
                link_names.push(name.clone());
            }
        }
    }
    let samples = messages
        .iter()
        .map(|m| {
            let mut per_link = vec![[f64::NAN; ENERGY_ORDERS]; link_names.len()];
            let orders = [
                &m.kinetic_per_link,
                &m.first_order_per_link,
                &m.second_order_per_link,
                &m.third_order_per_link,
            ];
            for (i, name) in m.link_name.iter().enumerate() {
                let Some(slot) = link_names.iter().position(|n| n == name) else {
                    continue;
                };
                for (order, values) in orders.iter().enumerate() {
                    if let Some(v) = values.get(i) {
                        per_link[slot][order] = *v;
                    }
                }
            }
            EnergySample {
                time_s: seconds(m.header.stamp.as_nanos()),
                total: [m.kinetic, m.first_order, m.second_order, m.third_order],
                per_link,
            }
        })
        .collect();
    (link_names, samples)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_derivatives_match_the_polynomial() {
        // q = 1 + 2τ + 3τ² + 4τ³ + 5τ⁴ + 6τ⁵ at τ = 0.5, derivatives by hand.
        let s = SettledSegment {
            start_s: 0.0,
            duration_s: 1.0,
            coefficients: [1.0, 2.0, 3.0, 4.0, 5.0, 6.0],
        };
        let t: f64 = 0.5;
        let expected = [
            1.0 + 2.0 * t + 3.0 * t * t + 4.0 * t.powi(3) + 5.0 * t.powi(4) + 6.0 * t.powi(5),
            2.0 + 6.0 * t + 12.0 * t * t + 20.0 * t.powi(3) + 30.0 * t.powi(4),
            6.0 + 24.0 * t + 60.0 * t * t + 120.0 * t.powi(3),
            24.0 + 120.0 * t + 360.0 * t * t,
            120.0 + 720.0 * t,
            720.0,
        ];
        for (order, want) in expected.iter().enumerate() {
            let got = s.derivative(order, t);
            // Exact arithmetic on small integers and halves: only rounding of a few ulps.
            assert!(
                (got - want).abs() <= 1e-12 * want.abs(),
                "order {order}: {got} vs {want}"
            );
        }
    }
}
