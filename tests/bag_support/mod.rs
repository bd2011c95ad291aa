//! Sample values of every generated message type, shared by the msgs_* and bag_* tests.
#![allow(dead_code)]

use hodyn::msgs::builtin_interfaces::msg::Time;
use hodyn::msgs::diagnostic_msgs::msg::{DiagnosticArray, DiagnosticStatus, KeyValue};
use hodyn::msgs::hodyn_msgs::msg::{
    AccelerationEnergies, HigherOrderTorques, JointAccelerations, JointHigherDerivatives, Segment,
    SegmentArray,
};
use hodyn::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use hodyn::msgs::sensor_msgs::msg::JointState;
use hodyn::msgs::service_msgs::msg::ServiceEventInfo;
use hodyn::msgs::std_msgs::msg::{Header, String as StringMsg};

pub const JOINTS: [&str; 3] = ["shoulder", "elbow", "wrist"];

pub fn names() -> Vec<String> {
    JOINTS.iter().map(|s| s.to_string()).collect()
}

/// Values that differ per joint and per `k`, with non-trivial floats (negative, tiny, huge).
pub fn values(k: f64) -> Vec<f64> {
    vec![k + 0.125, -k * 1e-9 - 3.5, 1e300 * (k + 1.0)]
}

pub fn header(stamp_ns: i64) -> Header {
    Header {
        stamp: Time::from_nanos(stamp_ns),
        frame_id: "base_link".into(),
    }
}

pub fn joint_accelerations(stamp_ns: i64) -> JointAccelerations {
    JointAccelerations {
        header: header(stamp_ns),
        name: names(),
        acceleration: values(stamp_ns as f64),
    }
}

pub fn joint_higher_derivatives(stamp_ns: i64) -> JointHigherDerivatives {
    JointHigherDerivatives {
        header: header(stamp_ns),
        name: names(),
        position: values(0.0),
        velocity: values(1.0),
        acceleration: values(2.0),
        jerk: values(3.0),
        snap: values(4.0),
        crackle: values(5.0),
    }
}

pub fn acceleration_energies(stamp_ns: i64) -> AccelerationEnergies {
    AccelerationEnergies {
        header: header(stamp_ns),
        kinetic: 1.5,
        first_order: 2.5,
        second_order: -0.0,
        third_order: f64::MIN_POSITIVE,
        link_name: vec!["link1".into(), "link2".into()],
        kinetic_per_link: vec![0.5, 1.0],
        first_order_per_link: vec![1.0, 1.5],
        second_order_per_link: vec![0.0, -0.0],
        third_order_per_link: vec![1e-300, 2e-300],
    }
}

pub fn higher_order_torques(stamp_ns: i64) -> HigherOrderTorques {
    HigherOrderTorques {
        header: header(stamp_ns),
        name: names(),
        effort: values(7.0),
        effort_first_derivative: values(8.0),
        effort_second_derivative: values(9.0),
    }
}

pub fn segment(k: i32) -> Segment {
    Segment {
        joint: format!("joint_{k}"),
        start: Time {
            sec: k,
            nanosec: 500_000_000,
        },
        duration: 1.0 / 30.0,
        coefficients: [0.0, 1.0, -2.0, 3.5, 1e-12, f64::MAX],
    }
}

pub fn segment_array(stamp_ns: i64) -> SegmentArray {
    SegmentArray {
        header: header(stamp_ns),
        segments: vec![segment(1), segment(2)],
    }
}

pub fn joint_state(stamp_ns: i64) -> JointState {
    JointState {
        header: header(stamp_ns),
        name: names(),
        position: values(1.0),
        velocity: values(2.0),
        effort: vec![],
    }
}

pub fn diagnostic_array(stamp_ns: i64) -> DiagnosticArray {
    DiagnosticArray {
        header: header(stamp_ns),
        status: vec![DiagnosticStatus {
            level: DiagnosticStatus::WARN,
            name: "hodyn: input".into(),
            message: "2 samples rejected".into(),
            hardware_id: "sensor-7".into(),
            values: vec![
                KeyValue {
                    key: "rejected_non_finite".into(),
                    value: "2".into(),
                },
                KeyValue {
                    key: "gaps".into(),
                    value: "0".into(),
                },
            ],
        }],
    }
}

pub fn string_msg() -> StringMsg {
    StringMsg {
        data: "hello, ünïcode ✓".into(),
    }
}

pub fn time() -> Time {
    Time {
        sec: -2,
        nanosec: 300_000_000,
    }
}

pub fn service_event_info() -> ServiceEventInfo {
    ServiceEventInfo {
        event_type: ServiceEventInfo::RESPONSE_SENT,
        stamp: time(),
        client_gid: [7; 16],
        sequence_number: -42,
    }
}

pub fn evaluate_request() -> Evaluate_Request {
    Evaluate_Request {
        stamps: vec![time(), Time { sec: 3, nanosec: 1 }],
    }
}

pub fn evaluate_response() -> Evaluate_Response {
    Evaluate_Response {
        success: true,
        message: "ok".into(),
        derivatives: vec![joint_higher_derivatives(1), joint_higher_derivatives(2)],
        energies: vec![acceleration_energies(1)],
        torques: vec![higher_order_torques(1)],
    }
}

pub fn get_segments_request() -> GetSegments_Request {
    GetSegments_Request {
        joints: names(),
        start: time(),
        end: Time { sec: 9, nanosec: 0 },
    }
}

pub fn get_segments_response() -> GetSegments_Response {
    GetSegments_Response {
        success: false,
        message: "no such joint: x".into(),
        segments: vec![segment(3)],
    }
}

pub fn reset_request() -> Reset_Request {
    Reset_Request {
        name: names(),
        position: values(0.5),
        velocity: values(-0.5),
    }
}

pub fn reset_response() -> Reset_Response {
    Reset_Response {
        success: true,
        message: String::new(),
    }
}

/// Calls `$check!(Type, value)` for one sample of every generated message type; evaluates
/// to the number of types checked.
#[macro_export]
macro_rules! for_every_sample {
    ($check:ident) => {{
        use hodyn::msgs::*;
        let mut checked = 0usize;
        $check!(
            hodyn_msgs::msg::JointAccelerations,
            bag_support::joint_accelerations(1_700_000_000_123_456_789)
        );
        checked += 1;
        $check!(
            hodyn_msgs::msg::JointHigherDerivatives,
            bag_support::joint_higher_derivatives(5)
        );
        checked += 1;
        $check!(
            hodyn_msgs::msg::AccelerationEnergies,
            bag_support::acceleration_energies(-5)
        );
        checked += 1;
        $check!(
            hodyn_msgs::msg::HigherOrderTorques,
            bag_support::higher_order_torques(0)
        );
        checked += 1;
        $check!(hodyn_msgs::msg::Segment, bag_support::segment(4));
        checked += 1;
        $check!(
            hodyn_msgs::msg::SegmentArray,
            bag_support::segment_array(77)
        );
        checked += 1;
        $check!(
            hodyn_msgs::srv::Evaluate_Request,
            bag_support::evaluate_request()
        );
        checked += 1;
        $check!(
            hodyn_msgs::srv::Evaluate_Response,
            bag_support::evaluate_response()
        );
        checked += 1;
        $check!(
            hodyn_msgs::srv::GetSegments_Request,
            bag_support::get_segments_request()
        );
        checked += 1;
        $check!(
            hodyn_msgs::srv::GetSegments_Response,
            bag_support::get_segments_response()
        );
        checked += 1;
        $check!(hodyn_msgs::srv::Reset_Request, bag_support::reset_request());
        checked += 1;
        $check!(
            hodyn_msgs::srv::Reset_Response,
            bag_support::reset_response()
        );
        checked += 1;
        $check!(std_msgs::msg::Header, bag_support::header(123));
        checked += 1;
        $check!(std_msgs::msg::String, bag_support::string_msg());
        checked += 1;
        $check!(builtin_interfaces::msg::Time, bag_support::time());
        checked += 1;
        $check!(sensor_msgs::msg::JointState, bag_support::joint_state(9));
        checked += 1;
        $check!(
            diagnostic_msgs::msg::DiagnosticArray,
            bag_support::diagnostic_array(10)
        );
        checked += 1;
        $check!(
            diagnostic_msgs::msg::DiagnosticStatus,
            bag_support::diagnostic_array(1).status[0].clone()
        );
        checked += 1;
        $check!(
            diagnostic_msgs::msg::KeyValue,
            bag_support::diagnostic_array(1).status[0].values[0].clone()
        );
        checked += 1;
        $check!(
            service_msgs::msg::ServiceEventInfo,
            bag_support::service_event_info()
        );
        checked += 1;
        $check!(
            rosgraph_msgs::msg::Clock,
            rosgraph_msgs::msg::Clock {
                clock: bag_support::time()
            }
        );
        checked += 1;
        checked
    }};
}

/// Number of types `for_every_sample!` covers; tests compare it with `ALL_TYPES.len()`.
pub const SAMPLED_TYPES: usize = 21;

/// A seekable in-memory stream whose bytes can be looked at while a writer owns it: a
/// snapshot is exactly what a reader would find if the writing process were killed then.
#[derive(Clone, Default)]
pub struct SharedBuffer(std::rc::Rc<std::cell::RefCell<std::io::Cursor<Vec<u8>>>>);

impl SharedBuffer {
    pub fn snapshot(&self) -> Vec<u8> {
        self.0.borrow().get_ref().clone()
    }
}

impl std::io::Write for SharedBuffer {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.borrow_mut().write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

impl std::io::Seek for SharedBuffer {
    fn seek(&mut self, pos: std::io::SeekFrom) -> std::io::Result<u64> {
        self.0.borrow_mut().seek(pos)
    }
}
