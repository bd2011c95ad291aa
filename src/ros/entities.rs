//! The node's entities on its backend ([`super::transport`]): the input subscription, one
//! publisher per output kind (from the output table), the three hodyn services, the six
//! parameter services and, without a model at start-up, the robot description subscription.

use ros2_client::rcl_interfaces as rcl;
use ros2_client::{QosProfile, ServiceMapping, ServiceTypeName};

use super::dds::{self, EncodedCdr, NameResolver};
use super::error::{NodeError, create_err};
use super::input_backend::Input;
use super::transport::{OutputWriter, RosNode, ServiceServer, TaskSubscription};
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
    pub(super) evaluate: ServiceServer<Evaluate_Request, Evaluate_Response>,
    pub(super) get_segments: ServiceServer<GetSegments_Request, GetSegments_Response>,
    pub(super) reset: ServiceServer<Reset_Request, Reset_Response>,
    pub(super) list: ServiceServer<rcl::ListParametersRequest, rcl::ListParametersResponse>,
    pub(super) get: ServiceServer<rcl::GetParametersRequest, rcl::GetParametersResponse>,
    pub(super) types: ServiceServer<rcl::GetParameterTypesRequest, rcl::GetParameterTypesResponse>,
    pub(super) set: ServiceServer<rcl::SetParametersRequest, rcl::SetParametersResponse>,
    pub(super) set_atomic:
        ServiceServer<rcl::SetParametersRequest, rcl::SetParametersAtomicallyResponse>,
    pub(super) describe:
        ServiceServer<rcl::DescribeParametersRequest, rcl::DescribeParametersResponse>,
}

/// Creates the entities on `node`, names resolved by `resolver`.
pub(super) struct Entities<'a> {
    pub(super) node: &'a mut RosNode,
    pub(super) resolver: &'a NameResolver,
}

impl Entities<'_> {
    fn type_name(type_name: &str) -> ros2_client::MessageTypeName {
        let mut parts = type_name.split('/');
        let package = parts.next().unwrap_or_default();
        let message = parts.next_back().unwrap_or_default();
        ros2_client::MessageTypeName::new(package, message)
    }

    fn dds_topic(
        node: &mut ros2_client::Node,
        resolver: &NameResolver,
        name: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<rustdds::Topic, NodeError> {
        let resolved = resolver.ros_name(name)?;
        node.create_topic(&resolved, Self::type_name(type_name), qos)
            .map_err(create_err(format!("topic {}", resolver.resolve(name))))
    }

    #[cfg(feature = "zenoh")]
    fn zenoh_topic(
        node: &super::zenoh_node::ZenohNode,
        resolver: &NameResolver,
        name: &str,
        type_name: &str,
        qos: &QosProfile,
    ) -> Result<ros2_client::zenoh::Topic, NodeError> {
        let resolved = resolver.ros_name(name)?;
        Ok(node.topic(&resolved, Self::type_name(type_name), qos))
    }

    /// The input reader on `topic` (`input.topic` or the type's default) for `input.type`.
    pub(super) fn input(
        &mut self,
        topic: &str,
        input_type: InputType,
        qos: InputQos,
    ) -> Result<Input, NodeError> {
        let qos = input_qos(qos);
        let type_name = input_type.message_type();
        let failed = create_err("the input subscription");
        match &mut *self.node {
            RosNode::Dds(node) => {
                let topic = Self::dds_topic(node, self.resolver, topic, type_name, &qos)?;
                node.create_subscription::<()>(&topic, Some(qos))
                    .map(|subscription| Input::Dds(subscription, input_type))
                    .map_err(failed)
            }
            #[cfg(feature = "zenoh")]
            RosNode::Zenoh(node) => {
                let topic = Self::zenoh_topic(node, self.resolver, topic, type_name, &qos)?;
                match input_type {
                    InputType::JointAccelerations => node
                        .node
                        .create_subscription(&topic, Some(qos))
                        .map(Input::ZenohAccelerations)
                        .map_err(failed),
                    InputType::JointStates => node
                        .node
                        .create_subscription(&topic, Some(qos))
                        .map(Input::ZenohJointStates)
                        .map_err(failed),
                }
            }
        }
    }

    /// One publisher per output kind, in table order.
    pub(super) fn outputs(&mut self) -> Result<[OutputWriter; 6], NodeError> {
        let mut writers = Vec::with_capacity(OutputKind::ALL.len());
        for kind in OutputKind::ALL {
            let spec = kind.spec();
            let qos = output_qos(spec.qos);
            let (name, type_name) = (spec.topic, spec.type_info.type_name);
            let failed = create_err(format!("publisher {}", self.resolver.resolve(name)));
            let writer = match &mut *self.node {
                RosNode::Dds(node) => {
                    let topic = Self::dds_topic(node, self.resolver, name, type_name, &qos)?;
                    node.create_publisher::<EncodedCdr>(&topic, Some(qos))
                        .map(OutputWriter::Dds)
                        .map_err(failed)?
                }
                #[cfg(feature = "zenoh")]
                RosNode::Zenoh(node) => {
                    let topic = Self::zenoh_topic(node, self.resolver, name, type_name, &qos)?;
                    node.node
                        .create_publisher::<EncodedCdr>(&topic, Some(qos))
                        .map(OutputWriter::Zenoh)
                        .map_err(failed)?
                }
            };
            writers.push(writer);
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
    ) -> Result<ServiceServer<Req, Resp>, NodeError>
    where
        Req: ros2_client::Message + Clone + 'static,
        Resp: ros2_client::Message + 'static,
    {
        let resolved = self.resolver.ros_name(name)?;
        let service_type = ServiceTypeName::new(package, service);
        let failed = create_err(format!("service {}", self.resolver.resolve(name)));
        match &mut *self.node {
            RosNode::Dds(node) => node
                .create_server::<Req, Resp>(
                    mapping,
                    &resolved,
                    &service_type,
                    super::qos::service_request_qos(),
                    dds::reliable_qos(),
                )
                .map(ServiceServer::Dds)
                .map_err(failed),
            #[cfg(feature = "zenoh")]
            RosNode::Zenoh(node) => node
                .node
                .create_server::<Req, Resp>(&resolved, &service_type)
                .map(ServiceServer::Zenoh)
                .map_err(failed),
        }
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

    /// The latched robot description subscription (transient local: on Zenoh it queries
    /// the history of each publisher it detects, docs/zenoh.md).
    pub(super) fn description(&mut self) -> Result<TaskSubscription<RosString>, NodeError> {
        let qos = dds::latched_qos();
        let name = ROBOT_DESCRIPTION_TOPIC;
        let type_name = <RosString as crate::msgs::RosMessage>::TYPE_NAME;
        let failed = create_err(format!("the {} subscription", self.resolver.resolve(name)));
        match &mut *self.node {
            RosNode::Dds(node) => {
                let topic = Self::dds_topic(node, self.resolver, name, type_name, &qos)?;
                node.create_subscription::<RosString>(&topic, Some(qos))
                    .map(TaskSubscription::Dds)
                    .map_err(failed)
            }
            #[cfg(feature = "zenoh")]
            RosNode::Zenoh(node) => {
                let topic = Self::zenoh_topic(node, self.resolver, name, type_name, &qos)?;
                node.node
                    .create_subscription::<RosString>(&topic, Some(qos))
                    .map(TaskSubscription::Zenoh)
                    .map_err(failed)
            }
        }
    }
}
