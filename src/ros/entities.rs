//! The node's DDS entities: the input subscription, one publisher per output kind (from the
//! output table), the three hodyn services, the six parameter services and, without a model
//! at start-up, the robot description subscription.

use ros2_client::rcl_interfaces as rcl;
use ros2_client::{
    Node, Publisher, QosProfile, Server, ServiceMapping, ServiceTypeName, Subscription,
};

use super::dds::{self, EncodedCdr, NameResolver};
use super::error::{NodeError, create_err};
use super::input::InputSubscription;
use crate::config::{InputQos, InputType};
use crate::msgs::hodyn_msgs::srv::{
    Evaluate_Request, Evaluate_Response, GetSegments_Request, GetSegments_Response, Reset_Request,
    Reset_Response,
};
use crate::msgs::std_msgs::msg::String as RosString;
use crate::pipeline::output::ROBOT_DESCRIPTION_TOPIC;
use crate::pipeline::{OutputKind, OutputQos};

/// The DDS QoS of an output kind.
pub fn output_qos(qos: OutputQos) -> QosProfile {
    match qos {
        OutputQos::Reliable => dds::reliable_qos(),
    }
}

/// The input reader's QoS for `input.qos`.
pub fn input_qos(qos: InputQos) -> QosProfile {
    match qos {
        InputQos::SensorData => dds::sensor_data_qos(),
        // A deeper reader history than the outputs' 10 (see RELIABLE_INPUT_DEPTH).
        InputQos::Reliable => dds::reliable_qos().history(ros2_client::qos::History::KeepLast {
            depth: dds::RELIABLE_INPUT_DEPTH,
        }),
    }
}

/// The servers of the node.
pub(super) struct Servers {
    pub(super) evaluate: Server<Evaluate_Request, Evaluate_Response>,
    pub(super) get_segments: Server<GetSegments_Request, GetSegments_Response>,
    pub(super) reset: Server<Reset_Request, Reset_Response>,
    pub(super) list: Server<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    pub(super) get: Server<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    pub(super) types: Server<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    pub(super) set: Server<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    pub(super) set_atomic: Server<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
    pub(super) describe: Server<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
}

/// Creates the entities on `node`, names resolved by `resolver`.
pub(super) struct Entities<'a> {
    pub(super) node: &'a mut Node,
    pub(super) resolver: &'a NameResolver,
}

impl Entities<'_> {
    fn topic(
        &mut self,
        name: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic, NodeError> {
        let resolved = self.resolver.ros_name(name)?;
        let mut parts = type_name.split('/');
        let package = parts.next().unwrap_or_default();
        let message = parts.next_back().unwrap_or_default();
        self.node
            .create_topic(
                &resolved,
                ros2_client::MessageTypeName::new(package, message),
                qos,
            )
            .map_err(create_err(format!("topic {}", self.resolver.resolve(name))))
    }

    /// The input reader on `topic` (`input.topic` or the type's default) for `input.type`.
    pub(super) fn input(
        &mut self,
        topic: &str,
        input_type: InputType,
        qos: InputQos,
    ) -> Result<InputSubscription, NodeError> {
        let qos = input_qos(qos);
        let topic = self.topic(topic, input_type.message_type(), &qos)?;
        self.node
            .create_subscription::<()>(&topic, Some(qos))
            .map_err(create_err("the input subscription"))
    }

    /// One publisher per output kind, in table order.
    pub(super) fn outputs(&mut self) -> Result<[Publisher<EncodedCdr>; 6], NodeError> {
        let mut writers = Vec::with_capacity(OutputKind::ALL.len());
        for kind in OutputKind::ALL {
            let spec = kind.spec();
            let qos = output_qos(spec.qos);
            let topic = self.topic(spec.topic, spec.type_info.type_name, &qos)?;
            let publisher = self
                .node
                .create_publisher::<EncodedCdr>(&topic, Some(qos))
                .map_err(create_err(format!(
                    "publisher {}",
                    self.resolver.resolve(spec.topic)
                )))?;
            writers.push(publisher);
        }
        writers.try_into().map_err(|_| NodeError::Create {
            what: "the output publishers".into(),
            message: "one per output kind".into(),
        })
    }

    fn server<Req, Resp>(
        &mut self,
        mapping: ServiceMapping,
        name: &str,
        package: &str,
        service: &str,
    ) -> Result<Server<Req, Resp>, NodeError>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let resolved = self.resolver.ros_name(name)?;
        self.node
            .create_server::<Req, Resp>(
                mapping,
                &resolved,
                &ServiceTypeName::new(package, service),
                super::qos::service_request_qos(),
                dds::reliable_qos(),
            )
            .map_err(create_err(format!(
                "service {}",
                self.resolver.resolve(name)
            )))
    }

    pub(super) fn servers(&mut self, mapping: ServiceMapping) -> Result<Servers, NodeError> {
        let (h, r) = ("hodyn_msgs", "rcl_interfaces");
        Ok(Servers {
            evaluate: self.server(mapping, "~/evaluate", h, "Evaluate")?,
            get_segments: self.server(mapping, "~/get_segments", h, "GetSegments")?,
            reset: self.server(mapping, "~/reset", h, "Reset")?,
            list: self.server(mapping, "~/list_parameters", r, "ListParameters")?,
            get: self.server(mapping, "~/get_parameters", r, "GetParameters")?,
            types: self.server(mapping, "~/get_parameter_types", r, "GetParameterTypes")?,
            set: self.server(mapping, "~/set_parameters", r, "SetParameters")?,
            set_atomic: self.server(
                mapping,
                "~/set_parameters_atomically",
                r,
                "SetParametersAtomically",
            )?,
            describe: self.server(mapping, "~/describe_parameters", r, "DescribeParameters")?,
        })
    }

    /// The latched robot description subscription.
    pub(super) fn description(&mut self) -> Result<Subscription<RosString>, NodeError> {
        let qos = dds::latched_qos();
        let topic = self.topic(
            ROBOT_DESCRIPTION_TOPIC,
            <RosString as crate::msgs::RosMessage>::TYPE_NAME,
            &qos,
        )?;
        self.node
            .create_subscription::<RosString>(&topic, Some(qos))
            .map_err(create_err(format!(
                "the {} subscription",
                self.resolver.resolve(ROBOT_DESCRIPTION_TOPIC)
            )))
    }
}
