//! The ROS 2 adapter: command-line conventions, parameters, and (with the live node) topics and
//! services over ros2-client.

pub mod affinity;
pub mod dds;
pub mod input;
pub mod node;
pub mod params;
pub mod pipeline_core;
pub mod qos;
pub mod recorder;
pub mod ros_args;
