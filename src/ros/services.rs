//! The node's services: one generic handler for every request stream (decode, answer, reply),
//! the undecodable-request count, and parameter changes applied to the node or the core.

use ros2_client::log::LogLevel;
use ros2_client::rosout;

use super::error::{ChangeError, NodeError};
use super::params::Change;
use super::transport::{RequestItem, RosNode as Node, ServiceServer};
use crate::config::{HodynConfig, ParameterValue};
use crate::driver::Core;

/// Service requests that arrived but could not be decoded (ros2-client's request stream
/// yields an error for them, with no request id to answer): counted (`undecodable_requests` in
/// /diagnostics and in the closing summary) and warned, rate-limited as rejected samples are.
#[derive(Default)]
pub(super) struct UndecodableRequests {
    pub(super) count: u64,
}

impl UndecodableRequests {
    /// The request in a request stream's item; an error is counted and its warning, when
    /// due, logged.
    fn request<T>(&mut self, node: &Node, service: &str, item: Result<T, String>) -> Option<T> {
        match item {
            Ok(request) => Some(request),
            Err(error) => {
                self.count += 1;
                if self.count <= 5 || self.count.is_power_of_two() {
                    rosout!(
                        *node,
                        LogLevel::Warn,
                        "{service}: a request could not be decoded ({} so far): {error}",
                        self.count
                    );
                }
                None
            }
        }
    }
}

/// Handles one item of `server`'s request stream: an undecodable request is counted, a
/// decoded one answered by `answer` and the reply sent (a failed reply is warned). An error
/// of `answer` stops the node.
pub(super) fn serve<Req, Resp>(
    node: &Node,
    server: &ServiceServer<Req, Resp>,
    service: &str,
    item: Option<RequestItem<Req>>,
    undecodable: &mut UndecodableRequests,
    answer: impl FnOnce(Req) -> Result<Resp, NodeError>,
) -> Result<(), NodeError>
where
    Req: ros2_client::Message + Send + Sync + 'static,
    Resp: ros2_client::Message + Send + Sync + 'static,
{
    let Some(item) = item else { return Ok(()) };
    let Some((id, request)) = undecodable.request(node, service, item) else {
        return Ok(());
    };
    let response = answer(request)?;
    if let Err(e) = server.send_response(id, response) {
        rosout!(*node, LogLevel::Warn, "{service}: reply failed: {e}");
    }
    Ok(())
}

/// Applies an accepted parameter change to the node, the configuration of a core not built
/// yet, or the running core; the error is the reason given to the caller.
pub(super) fn apply_change(
    node: &Node,
    change: &Change,
    config: &mut HodynConfig,
    core: Option<&mut (dyn Core + 'static)>,
) -> Result<(), ChangeError> {
    match (change.name.as_str(), &change.value) {
        ("use_sim_time", ParameterValue::Bool(b)) => node
            .set_parameter("use_sim_time", ros2_client::ParameterValue::Boolean(*b))
            .map_err(ChangeError::SimTime)?,
        ("input.max_gap", ParameterValue::Double(v)) => match core {
            Some(core) => core.set_max_gap(*v)?,
            None => config.input_max_gap_s = *v,
        },
        (name, _) => return Err(ChangeError::ReadOnly(name.to_owned())),
    }
    rosout!(
        *node,
        LogLevel::Info,
        "parameter {} := {}",
        change.name,
        change.value
    );
    Ok(())
}
