//! The demo's simulated sensor: the scenario's motion looped at real time, published as joint
//! accelerations or as a robot's encoder positions.

use std::time::Duration;

use super::peer::{DemoPeer, PeerPublisher};
use super::{DemoInput, DemoRobot, ENCODER_BITS, JOINT_STATE_RATE_HZ};
use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::hodyn_msgs::msg::JointAccelerations;
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::std_msgs::msg::Header;
use hodyn::ros::dds;
use hodyn::synth::{self, Scenario};

/// The motion the sensor publishes: one loop of the scenario, repeated.
pub(super) struct SensorMotion {
    pub(super) scenario: Scenario,
    pub(super) joint_names: Vec<String>,
    /// One loop of accelerations, without its last sample (equal to the first: rest).
    cycle: Vec<Vec<f64>>,
    cycle_s: f64,
    /// The publishing interval.
    pub(super) period_s: f64,
}

impl SensorMotion {
    pub(super) fn new(robot: DemoRobot, input: DemoInput) -> Self {
        let (scenario, joint_names) = match robot {
            // The Fanuc model's joint is `j3`; the scenario's single joint is that one.
            DemoRobot::Fanuc => (Scenario::FanucRotation, vec!["j3".to_owned()]),
            DemoRobot::TwoTr => (Scenario::TwoTr, Scenario::TwoTr.joint_names()),
        };
        let synthesis = scenario.generate();
        let cycle: Vec<Vec<f64>> = synthesis.samples[..synthesis.samples.len() - 1]
            .iter()
            .map(|s| s.acceleration.clone())
            .collect();
        let acceleration_period_s = match scenario {
            Scenario::TwoTr => 0.02,
            _ => synth::FANUC_DURATION_S / synth::FANUC_INTERVALS as f64,
        };
        let period_s = match input {
            DemoInput::JointAccelerations => acceleration_period_s,
            DemoInput::JointStates => 1.0 / JOINT_STATE_RATE_HZ,
        };
        Self {
            scenario,
            joint_names,
            cycle_s: cycle.len() as f64 * acceleration_period_s,
            cycle,
            period_s,
        }
    }

    /// Publishes sample number `k` (at `k` periods after the start); whether it went out.
    pub(super) fn publish(&self, publisher: &SensorPublisher, k: u64) -> bool {
        let t_s = k as f64 * self.period_s;
        let stamp_ns = synth::START_STAMP_NS + (t_s * 1e9).round() as i64;
        let header = Header {
            stamp: Time::from_nanos(stamp_ns),
            frame_id: String::new(),
        };
        match publisher {
            SensorPublisher::Accelerations(p) => p.publish(JointAccelerations {
                header,
                name: self.joint_names.clone(),
                acceleration: self.cycle[k as usize % self.cycle.len()].clone(),
            }),
            SensorPublisher::JointStates(p) => p.publish(JointState {
                header,
                name: self.joint_names.clone(),
                position: encoder_positions(self.scenario, self.cycle_s, t_s),
                velocity: Vec::new(),
                effort: Vec::new(),
            }),
        }
    }
}

/// The simulated sensor's publisher, by `--input`.
pub(super) enum SensorPublisher {
    Accelerations(PeerPublisher<JointAccelerations>),
    JointStates(PeerPublisher<JointState>),
}

impl SensorPublisher {
    pub(super) fn new(sensor: &mut DemoPeer, input: DemoInput) -> anyhow::Result<Self> {
        let qos = dds::sensor_data_qos();
        Ok(match input {
            DemoInput::JointAccelerations => Self::Accelerations(sensor.publisher(
                "/joint_accelerations",
                dds::message_type_name::<JointAccelerations>(),
                &qos,
            )?),
            DemoInput::JointStates => Self::JointStates(sensor.publisher(
                "/joint_states",
                dds::message_type_name::<JointState>(),
                &qos,
            )?),
        })
    }

    /// Whether the node's reader matched within `timeout`.
    pub(super) async fn wait_for_subscription(&self, sensor: &DemoPeer, timeout: Duration) -> bool {
        match self {
            Self::Accelerations(p) => sensor.wait_for_subscription(p, timeout).await,
            Self::JointStates(p) => sensor.wait_for_subscription(p, timeout).await,
        }
    }
}

/// The scenario's joint positions at `t_s`, the motion repeated every `cycle_s` from where the
/// last repetition ended (so positions stay continuous), read by a 20-bit encoder.
fn encoder_positions(scenario: Scenario, cycle_s: f64, t_s: f64) -> Vec<f64> {
    let repetitions = (t_s / cycle_s).floor();
    let (start, end) = (scenario.motion(0.0), scenario.motion(cycle_s));
    let quantum = std::f64::consts::TAU / 2f64.powi(ENCODER_BITS as i32);
    scenario
        .motion(t_s - repetitions * cycle_s)
        .iter()
        .zip(start.iter().zip(&end))
        .map(|(now, (first, last))| {
            let q = now[0] + repetitions * (last[0] - first[0]);
            (q / quantum).round() * quantum
        })
        .collect()
}

/// The largest |derivative `order`| of the scenario's first joint over one motion (dense scan).
pub(super) fn peak_of(scenario: Scenario, order: usize) -> f64 {
    let duration = match scenario {
        Scenario::TwoTr => 2.0,
        _ => synth::FANUC_DURATION_S,
    };
    (0..=10_000)
        .map(|i| scenario.motion(duration * i as f64 / 10_000.0)[0][order].abs())
        .fold(0.0, f64::max)
}
