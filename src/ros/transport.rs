//! The middleware under the node, chosen once at start-up as ROS users choose it:
//! `RMW_IMPLEMENTATION=rmw_zenoh_cpp` puts the node on Zenoh (rmw_zenoh's wire protocol, with
//! the `zenoh` feature; docs/zenoh.md), anything else (unset, Fast DDS, Cyclone, Connext) on
//! DDS. The node's wiring holds the handles below and never asks which backend it runs on;
//! everything above them (the pipeline, services, parameters, recording) is one code path
//! (docs/design.md#architecture).

use std::sync::Arc;

use futures::StreamExt;
use futures::stream::BoxStream;
use ros2_client::builtin_interfaces::Time;
use ros2_client::log::LogLevel;
use ros2_client::rosout::RosoutRaw;
use ros2_client::{Log, MessageInfo, RmwRequestId};

use super::dds::EncodedCdr;
use super::error::NodeError;

/// The backend `RMW_IMPLEMENTATION` names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rmw {
    /// RustDDS (unset, `rmw_fastrtps_cpp`, `rmw_cyclonedds_cpp`, `rmw_connextdds`, …).
    Dds,
    /// ros2-client's Zenoh backend, speaking rmw_zenoh's protocol (`rmw_zenoh_cpp`).
    #[cfg(feature = "zenoh")]
    Zenoh,
}

impl Rmw {
    /// The value rmw_zenoh is selected by.
    pub const ZENOH_NAME: &'static str = "rmw_zenoh_cpp";

    /// From `RMW_IMPLEMENTATION`.
    pub fn from_env() -> Result<Self, NodeError> {
        Self::from_value(std::env::var("RMW_IMPLEMENTATION").ok().as_deref())
    }

    /// From a value of `RMW_IMPLEMENTATION`; Zenoh in a build without the `zenoh` feature is
    /// an error (not a silent fall back to DDS, where the user's peers would not be).
    pub fn from_value(value: Option<&str>) -> Result<Self, NodeError> {
        match value.map(str::trim) {
            #[cfg(feature = "zenoh")]
            Some(Self::ZENOH_NAME) => Ok(Self::Zenoh),
            #[cfg(not(feature = "zenoh"))]
            Some(Self::ZENOH_NAME) => Err(NodeError::Create {
                what: format!("RMW_IMPLEMENTATION={}", Self::ZENOH_NAME),
                message: "this hodyn was built without the `zenoh` feature \
                          (cargo build --release --features zenoh)"
                    .into(),
            }),
            _ => Ok(Self::Dds),
        }
    }

    pub fn name(self) -> &'static str {
        match self {
            Self::Dds => "DDS",
            #[cfg(feature = "zenoh")]
            Self::Zenoh => "Zenoh",
        }
    }
}

/// The node on either backend. Logs to /rosout through ros2-client's `rosout!`
/// ([`RosoutRaw`]) on both.
// Made at start-up and kept for the run (a handful per node): boxing the larger backend's
// handle would save nothing.
#[allow(clippy::large_enum_variant)]
pub enum RosNode {
    Dds(ros2_client::Node),
    #[cfg(feature = "zenoh")]
    Zenoh(super::zenoh_node::ZenohNode),
}

impl RosNode {
    /// The node `resolver` names, on the backend `rmw` chose: on DDS its own participant
    /// (`dds`), on Zenoh a session configured as rmw_zenoh does (the same domain id).
    pub fn create(
        rmw: Rmw,
        dds: &super::dds::DdsEnvironment,
        resolver: &super::dds::NameResolver,
    ) -> Result<Self, NodeError> {
        match rmw {
            Rmw::Dds => {
                let context = dds.new_context()?;
                let options = ros2_client::NodeOptions::new()
                    .enable_rosout(true)
                    .start_parameter_services(false);
                let node = context
                    .new_node(resolver.ros_node_name()?, options)
                    .map_err(|e| NodeError::Create {
                        what: format!("node {}", resolver.node_fqn()),
                        message: format!("{e:?}"),
                    })?;
                Ok(Self::Dds(node))
            }
            #[cfg(feature = "zenoh")]
            Rmw::Zenoh => {
                super::zenoh_node::ZenohNode::from_env(dds.domain_id, resolver.ros_node_name()?)
                    .map(Self::Zenoh)
            }
        }
    }

    /// The DDS node's spinner (discovery, parameter events, simulated time) as a tokio task;
    /// the Zenoh backend has none.
    pub fn spawn_spinner(
        &mut self,
    ) -> Result<Option<tokio::task::JoinHandle<ros2_client::CreateResult<()>>>, NodeError> {
        match self {
            Self::Dds(node) => {
                let spinner = node
                    .spinner()
                    .map_err(super::error::create_err("the node's spinner"))?;
                Ok(Some(tokio::spawn(spinner.spin())))
            }
            #[cfg(feature = "zenoh")]
            Self::Zenoh(_) => Ok(None),
        }
    }

    /// Sets `use_sim_time` (the only parameter the node hands to ros2-client).
    pub fn set_parameter(
        &self,
        name: &str,
        value: ros2_client::ParameterValue,
    ) -> Result<(), String> {
        match self {
            Self::Dds(node) => node.set_parameter(name, value),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(node) => match (name, value) {
                ("use_sim_time", ros2_client::ParameterValue::Boolean(on)) => {
                    node.set_use_sim_time(on)
                }
                ("use_sim_time", other) => Err(format!("not a boolean: {other:?}")),
                (name, _) => Err(format!("{name}: not a parameter of the Zenoh node")),
            },
        }
    }

    /// The node's clock (ROS time with `use_sim_time`, else the system clock), ns.
    pub fn time_now_ns(&self) -> i64 {
        match self {
            Self::Dds(node) => node.time_now().to_nanos(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(node) => node.time_now_ns(),
        }
    }
}

impl RosoutRaw for RosNode {
    fn rosout_writer(&self) -> Arc<Option<ros2_client::Publisher<Log>>> {
        match self {
            Self::Dds(node) => node.rosout_writer(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(_) => Arc::new(None),
        }
    }

    fn base_name(&self) -> &str {
        match self {
            Self::Dds(node) => RosoutRaw::base_name(node),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(node) => node.base_name(),
        }
    }

    fn rosout_raw(
        &self,
        stamp: Time,
        level: impl Into<LogLevel>,
        log_name: &str,
        log_msg: &str,
        source_file: &str,
        source_function: &str,
        source_line: u32,
    ) {
        match self {
            Self::Dds(node) => node.rosout_raw(
                stamp,
                level,
                log_name,
                log_msg,
                source_file,
                source_function,
                source_line,
            ),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(node) => node.log(
                level.into(),
                log_msg,
                source_file,
                source_function,
                source_line,
            ),
        }
    }
}

/// An output publisher; each message is the CDR the pipeline encoded once.
pub enum OutputWriter {
    Dds(ros2_client::Publisher<EncodedCdr>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Publisher<EncodedCdr>),
}

impl OutputWriter {
    /// Publishes `payload`; a failure is counted by the caller, never fatal.
    pub fn publish(&self, payload: EncodedCdr) -> Result<(), String> {
        match self {
            Self::Dds(w) => w.publish(payload).map_err(|e| format!("{e:?}")),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(w) => w.publish(payload).map_err(|e| format!("{e:?}")),
        }
    }
}

/// A request as a server's stream yields it: decoded, or why not (the node counts those).
pub type RequestItem<Req> = Result<(RmwRequestId, Req), String>;

/// A service server.
// Made at start-up and kept for the run (a handful per node): boxing the larger backend's
// handle would save nothing.
#[allow(clippy::large_enum_variant)]
pub enum ServiceServer<Req, Resp>
where
    Req: ros2_client::Message,
    Resp: ros2_client::Message,
{
    Dds(ros2_client::Server<Req, Resp>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Server<Req, Resp>),
}

impl<Req, Resp> ServiceServer<Req, Resp>
where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    /// The requests as they arrive.
    pub fn requests(&self) -> BoxStream<'_, RequestItem<Req>> {
        match self {
            Self::Dds(s) => s
                .receive_request_stream()
                .map(|item| item.map_err(|e| format!("{e:?}")))
                .boxed(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => futures::stream::unfold(s, |s| async move {
                let item = s.async_receive_request().await;
                Some((item.map_err(|e| format!("{e:?}")), s))
            })
            .boxed(),
        }
    }

    pub fn send_response(&self, id: RmwRequestId, response: Resp) -> Result<(), String> {
        match self {
            Self::Dds(s) => s.send_response(id, response).map_err(|e| format!("{e:?}")),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => s.send_response(id, response).map_err(|e| format!("{e:?}")),
        }
    }
}

/// A subscription the node's task reads as a stream (the robot description).
// Made at start-up and kept for the run (a handful per node): boxing the larger backend's
// handle would save nothing.
#[allow(clippy::large_enum_variant)]
pub enum TaskSubscription<M> {
    Dds(ros2_client::Subscription<M>),
    #[cfg(feature = "zenoh")]
    Zenoh(ros2_client::zenoh::Subscription<M>),
}

impl<M: ros2_client::Message + Send + Sync + 'static> TaskSubscription<M> {
    pub fn stream(&self) -> BoxStream<'_, Result<(M, MessageInfo), String>> {
        match self {
            Self::Dds(s) => s
                .async_stream()
                .map(|item| item.map_err(|e| format!("{e:?}")))
                .boxed(),
            #[cfg(feature = "zenoh")]
            Self::Zenoh(s) => s
                .async_stream()
                .map(|item| item.map_err(|e| format!("{e:?}")))
                .boxed(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rmw_implementation_chooses_the_backend() {
        for dds in [
            None,
            Some(""),
            Some("rmw_fastrtps_cpp"),
            Some("rmw_cyclonedds_cpp"),
            Some("rmw_connextdds"),
        ] {
            assert_eq!(Rmw::from_value(dds).ok(), Some(Rmw::Dds), "{dds:?}");
        }
        let zenoh = Rmw::from_value(Some(" rmw_zenoh_cpp "));
        #[cfg(feature = "zenoh")]
        assert_eq!(zenoh.ok(), Some(Rmw::Zenoh));
        #[cfg(not(feature = "zenoh"))]
        {
            let message = zenoh.err().map(|e| e.to_string()).unwrap_or_default();
            assert!(message.contains("without the `zenoh` feature"), "{message}");
        }
    }
}
