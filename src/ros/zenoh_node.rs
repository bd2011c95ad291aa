//! The node on Zenoh (rmw_zenoh's wire protocol through ros2-client's Zenoh backend): the
//! session configured as rmw_zenoh configures it, the router check, the entities, the type
//! hashes and the input thread (docs/zenoh.md).
//!
//! rmw_zenoh's conventions, followed here:
//! - `ZENOH_SESSION_CONFIG_URI`: a JSON5 session config file replacing the defaults below;
//! - `ZENOH_CONFIG_OVERRIDE`: `key=value` JSON5 assignments, `;`-separated, applied on top;
//! - defaults: peer mode, connect `tcp/localhost:7447` (the router), listen on a loopback port,
//!   multicast scouting off (discovery comes from the router's gossip);
//! - `ZENOH_ROUTER_CHECK_ATTEMPTS`: how often to look for a router before going on without
//!   one (1 s apart): unset or 0 waits until one answers, a negative value does not check.

use std::time::Duration;

use ros2_client::log::LogLevel;
use ros2_client::{MessageTypeName, Name, NodeName, NodeOptions, QosProfile};
use zenoh::Wait;

use super::error::NodeError;
use crate::msgs::hodyn_msgs::msg::JointAccelerations;

/// The router rmw_zenoh's sessions connect to by default.
pub const DEFAULT_ROUTER_ENDPOINT: &str = "tcp/localhost:7447";

fn config_error(what: impl Into<String>) -> impl FnOnce(zenoh::Error) -> NodeError {
    let what = what.into();
    move |e| NodeError::Create {
        what,
        message: e.to_string(),
    }
}

/// rmw_zenoh's default session: peer, connected to the local router, listening on loopback,
/// no multicast scouting.
fn default_session_config() -> Result<zenoh::Config, NodeError> {
    let mut config = zenoh::Config::default();
    for (key, value) in [
        ("mode", "\"peer\"".to_owned()),
        (
            "connect/endpoints",
            format!("[\"{DEFAULT_ROUTER_ENDPOINT}\"]"),
        ),
        ("listen/endpoints", "[\"tcp/localhost:0\"]".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
    ] {
        config
            .insert_json5(key, &value)
            .map_err(config_error(format!("the Zenoh session config ({key})")))?;
    }
    Ok(config)
}

/// `ZENOH_CONFIG_OVERRIDE` applied to `config`; an entry that is not `key=value` or that
/// Zenoh refuses is an error naming it.
fn apply_overrides(config: &mut zenoh::Config, overrides: &str) -> Result<(), NodeError> {
    for entry in overrides
        .split(';')
        .map(str::trim)
        .filter(|e| !e.is_empty())
    {
        let what = format!("ZENOH_CONFIG_OVERRIDE entry {entry:?}");
        let Some((key, value)) = entry.split_once('=') else {
            return Err(NodeError::Create {
                what,
                message: "expected key=value".into(),
            });
        };
        config
            .insert_json5(key.trim(), value.trim())
            .map_err(config_error(what))?;
    }
    Ok(())
}

/// The session config from the environment, as rmw_zenoh reads it.
pub fn session_config_from_vars(
    var: impl Fn(&str) -> Option<String>,
) -> Result<zenoh::Config, NodeError> {
    let mut config = match var("ZENOH_SESSION_CONFIG_URI").filter(|u| !u.trim().is_empty()) {
        Some(uri) => zenoh::Config::from_file(uri.trim())
            .map_err(config_error(format!("ZENOH_SESSION_CONFIG_URI={uri:?}")))?,
        None => default_session_config()?,
    };
    if let Some(overrides) = var("ZENOH_CONFIG_OVERRIDE") {
        apply_overrides(&mut config, &overrides)?;
    }
    Ok(config)
}

/// `ZENOH_ROUTER_CHECK_ATTEMPTS`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RouterCheck {
    /// Negative: go on without looking.
    Skip,
    /// Look this many times, 1 s apart.
    Attempts(u64),
    /// Unset or 0: wait until a router answers.
    UntilFound,
}

impl RouterCheck {
    pub const ENV: &'static str = "ZENOH_ROUTER_CHECK_ATTEMPTS";

    pub fn from_value(value: Option<&str>) -> Result<Self, NodeError> {
        let Some(value) = value.map(str::trim).filter(|v| !v.is_empty()) else {
            return Ok(Self::UntilFound);
        };
        match value.parse::<i64>() {
            Ok(n) if n < 0 => Ok(Self::Skip),
            Ok(0) => Ok(Self::UntilFound),
            Ok(n) => Ok(Self::Attempts(n.unsigned_abs())),
            Err(_) => Err(NodeError::Create {
                what: format!("{}={value:?}", Self::ENV),
                message: "expected an integer".into(),
            }),
        }
    }

    /// True once `session` is connected to a router; false when the attempts ran out
    /// (`Skip`: at once, without looking).
    pub fn wait(self, session: &zenoh::Session) -> bool {
        let attempts = match self {
            Self::Skip => return false,
            Self::Attempts(n) => n,
            Self::UntilFound => u64::MAX,
        };
        for attempt in 0..attempts {
            if session.info().routers_zid().wait().next().is_some() {
                return true;
            }
            if attempt + 1 < attempts {
                std::thread::sleep(Duration::from_secs(1));
            }
        }
        false
    }
}

/// A Zenoh router inside this process: listening on `endpoint` only, no scouting (neither
/// multicast nor gossip), for the demo when no router answers. Dropping it closes it.
pub fn start_router(endpoint: &str) -> Result<zenoh::Session, NodeError> {
    let mut config = zenoh::Config::default();
    let what = format!("a Zenoh router on {endpoint}");
    for (key, value) in [
        ("mode", "\"router\"".to_owned()),
        ("listen/endpoints", format!("[\"{endpoint}\"]")),
        ("connect/endpoints", "[]".to_owned()),
        ("scouting/multicast/enabled", "false".to_owned()),
        ("scouting/gossip/enabled", "false".to_owned()),
    ] {
        config
            .insert_json5(key, &value)
            .map_err(config_error(what.clone()))?;
    }
    zenoh::open(config).wait().map_err(config_error(what))
}

/// The node's handles on Zenoh.
pub struct ZenohNode {
    pub(super) node: ros2_client::zenoh::Node,
    /// ROS time (`use_sim_time`).
    clock: super::zenoh_clock::SimClock,
    // The session stays open as long as the node (the node holds a clone too).
    _context: ros2_client::zenoh::Context,
}

impl ZenohNode {
    /// Opens the session (`config`, key prefix `domain_id`), waits for a router as `check`
    /// says, and creates the node with /rosout and without ros2-client's parameter services
    /// (the node serves its own).
    pub fn new(
        domain_id: u16,
        config: zenoh::Config,
        check: RouterCheck,
        name: NodeName,
    ) -> Result<Self, NodeError> {
        let fqn = name.fully_qualified_name();
        let context = ros2_client::zenoh::Context::with_options(
            ros2_client::zenoh::ContextOptions::new()
                .domain_id(domain_id)
                .zenoh_config(config),
        )
        .map_err(|e| NodeError::Create {
            what: "the Zenoh session".into(),
            message: format!("{e:?}"),
        })?;
        if !check.wait(context.session()) && check != RouterCheck::Skip {
            tracing::warn!(
                "no Zenoh router answered ({check:?}); going on without one (start one, e.g. \
                 `ros2 run rmw_zenoh_cpp rmw_zenohd`, for peers to find this node)"
            );
        }
        let node = context
            .new_node(
                name,
                NodeOptions::new()
                    .enable_rosout(true)
                    .start_parameter_services(false),
            )
            .map_err(|e| NodeError::Create {
                what: format!("node {fqn}"),
                message: format!("{e:?}"),
            })?;
        Ok(Self {
            node,
            clock: super::zenoh_clock::SimClock::default(),
            _context: context,
        })
    }

    /// As [`new`](Self::new), configured from the environment as rmw_zenoh is, with the
    /// node's own type hashes registered first.
    pub fn from_env(domain_id: u16, name: NodeName) -> Result<Self, NodeError> {
        register_type_hashes()?;
        let config = session_config_from_vars(|v| std::env::var(v).ok())?;
        let check = RouterCheck::from_value(std::env::var(RouterCheck::ENV).ok().as_deref())?;
        Self::new(domain_id, config, check, name)
    }

    /// `use_sim_time`: true reads `/clock`, false the system clock (src/ros/zenoh_clock.rs).
    pub(super) fn set_use_sim_time(&self, on: bool) -> Result<(), String> {
        self.clock.set_use_sim_time(&self.node, on)
    }

    /// The node's clock, ns: ROS time with `use_sim_time`, else the system clock.
    pub(super) fn time_now_ns(&self) -> i64 {
        self.clock.now_ns()
    }

    pub(super) fn base_name(&self) -> &str {
        self.node.name().base_name()
    }

    pub(super) fn log(&self, level: LogLevel, msg: &str, file: &str, function: &str, line: u32) {
        if let Some(logger) = self.node.logger() {
            logger.log_at(level, msg, file, function, line);
        }
    }

    pub(super) fn topic(
        &self,
        name: &Name,
        type_name: MessageTypeName,
        qos: &QosProfile,
    ) -> ros2_client::zenoh::Topic {
        self.node.create_topic(name, type_name, qos)
    }
}

/// Registers the RIHS01 hashes of the types the node uses and ros2-client does not know, so
/// that data keys and liveliness tokens carry them as rmw_zenoh peers expect.
pub fn register_type_hashes() -> Result<(), NodeError> {
    use crate::msgs::{RosService, TypeInfo};
    use crate::pipeline::OutputKind;
    let dds_msg = |type_name: &str| {
        let mut parts = type_name.split('/');
        let package = parts.next().unwrap_or_default();
        let name = parts.next_back().unwrap_or_default();
        MessageTypeName::new(package, name).dds_msg_type()
    };
    let mut types: Vec<(String, &'static str)> = OutputKind::ALL
        .iter()
        .map(|kind| kind.spec().type_info)
        .chain([
            TypeInfo::of::<JointAccelerations>(),
            TypeInfo::of::<crate::msgs::std_msgs::msg::String>(),
            // Read with `use_sim_time`; its liveliness token names the type's hash.
            TypeInfo::of::<crate::msgs::rosgraph_msgs::msg::Clock>(),
        ])
        .map(|info| (dds_msg(info.type_name), info.type_hash))
        .collect();
    fn service<S: RosService>() -> (String, &'static str) {
        let mut parts = S::TYPE_NAME.split('/');
        let package = parts.next().unwrap_or_default();
        let name = parts.next_back().unwrap_or_default();
        (format!("{package}::srv::dds_::{name}_"), S::TYPE_HASH)
    }
    use crate::msgs::hodyn_msgs::srv::{Evaluate, GetSegments, Reset};
    types.extend([
        service::<Evaluate>(),
        service::<GetSegments>(),
        service::<Reset>(),
    ]);
    for (dds_type, hash) in types {
        ros2_client::zenoh::register_type_hash(&dds_type, hash).map_err(|e| NodeError::Create {
            what: format!("the type hash of {dds_type}"),
            message: e.to_string(),
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn vars(pairs: &'static [(&'static str, &'static str)]) -> impl Fn(&str) -> Option<String> {
        move |name| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| (*v).to_owned())
        }
    }

    #[test]
    fn the_session_config_follows_rmw_zenoh() {
        let config = session_config_from_vars(vars(&[])).expect("defaults");
        let json = format!("{config}");
        assert!(json.contains("tcp/localhost:7447"), "{json}");
        assert_eq!(config.mode(), &Some(zenoh::config::WhatAmI::Peer));
        let config = session_config_from_vars(vars(&[(
            "ZENOH_CONFIG_OVERRIDE",
            "mode=\"client\"; connect/endpoints=[\"tcp/127.0.0.1:17447\"]",
        )]))
        .expect("overrides");
        assert_eq!(config.mode(), &Some(zenoh::config::WhatAmI::Client));
        assert!(format!("{config}").contains("tcp/127.0.0.1:17447"));
        let bad = session_config_from_vars(vars(&[("ZENOH_CONFIG_OVERRIDE", "mode")]));
        assert!(
            bad.err()
                .map(|e| e.to_string())
                .unwrap_or_default()
                .contains("\"mode\"")
        );
        let missing = session_config_from_vars(vars(&[(
            "ZENOH_SESSION_CONFIG_URI",
            "/nonexistent/zenoh.json5",
        )]));
        let message = missing.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(message.contains("ZENOH_SESSION_CONFIG_URI"), "{message}");
    }

    #[test]
    fn router_check_attempts_as_rmw_zenoh_reads_them() {
        assert_eq!(
            RouterCheck::from_value(None).ok(),
            Some(RouterCheck::UntilFound)
        );
        assert_eq!(
            RouterCheck::from_value(Some("0")).ok(),
            Some(RouterCheck::UntilFound)
        );
        assert_eq!(
            RouterCheck::from_value(Some("-1")).ok(),
            Some(RouterCheck::Skip)
        );
        assert_eq!(
            RouterCheck::from_value(Some(" 3 ")).ok(),
            Some(RouterCheck::Attempts(3))
        );
        assert!(RouterCheck::from_value(Some("three")).is_err());
    }
}
