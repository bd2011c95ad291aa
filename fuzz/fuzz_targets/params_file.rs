//! The two ways parameters reach the node: a ROS params file (YAML) and `--ros-args` on the
//! command line, each followed by the typed check `HodynConfig::from_parameters`.
//!
//! Input without a NUL byte is params-file text; input with one is an argument vector (NUL
//! separates the arguments, as in /proc/PID/cmdline). Must hold: no panic, errors allowed.

#![no_main]

use hodyn::config::HodynConfig;
use hodyn::config::params_file;
use hodyn::ros::ros_args::RosArgs;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if data.contains(&0) {
        let args: Vec<String> = data
            .split(|&b| b == 0)
            .map(|arg| String::from_utf8_lossy(arg).into_owned())
            .collect();
        if let Ok((ros_args, _rest)) = RosArgs::parse(&args) {
            let _ = HodynConfig::from_parameters(
                ros_args
                    .parameters
                    .iter()
                    .map(|(name, value)| (name.as_str(), value)),
            );
        }
        return;
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    for node in ["/hodyn", "/arm/hodyn"] {
        if let Ok(flat) = params_file::parse(text, "fuzz.yaml", node) {
            let _ = HodynConfig::from_parameters(
                flat.iter().map(|(name, value)| (name.as_str(), value)),
            );
        }
    }
});
