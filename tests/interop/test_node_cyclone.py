"""An rmw_cyclonedds-style peer (Python `cyclonedds`, loopback-only config, the rmw_cyclonedds
wire conventions: `rt/`/`rq/`/`rr/` topics, `pkg::msg::dds_::Type_` names, requests and replies
prefixed by the client guid and sequence number) against `hodyn serve` started with
RMW_IMPLEMENTATION=rmw_cyclonedds_cpp: it publishes fanuc-rotation (after a warm-up,
node_helpers: prime until seen), subscribes to the outputs and calls ~/evaluate."""

# No `from __future__ import annotations`: cyclonedds resolves the field types at run time.
import os
import time
from dataclasses import dataclass, field

import pytest

from node_helpers import (
    DISCOVERY_TIMEOUT_S,
    FANUC_URDF,
    START_STAMP_NS,
    fanuc_samples,
    measured,
    node_args,
    node_env,
    NodeProcess,
    prime_until_seen,
    retry_request,
    wait_for,
    warmup_stamp_ns,
)

NS = "/cyc"
# docs/testing.md: loopback only, no multicast, unicast discovery to 127.0.0.1.
CYCLONE_LOOPBACK = (
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface address='127.0.0.1' multicast='false'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)


@pytest.fixture
def cyclone_env():
    saved = os.environ.get("CYCLONEDDS_URI")
    os.environ["CYCLONEDDS_URI"] = CYCLONE_LOOPBACK
    yield
    if saved is None:
        os.environ.pop("CYCLONEDDS_URI", None)
    else:
        os.environ["CYCLONEDDS_URI"] = saved


from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import float64, int32, int64, sequence, uint32, uint64

@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: int32 = 0
    nanosec: uint32 = 0

@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""

@dataclass
class JointAccelerations(IdlStruct, typename="hodyn_msgs::msg::dds_::JointAccelerations_"):
    header: Header
    name: sequence[str]
    acceleration: sequence[float64]

@dataclass
class JointHigherDerivatives(IdlStruct, typename="hodyn_msgs::msg::dds_::JointHigherDerivatives_"):
    header: Header
    name: sequence[str]
    position: sequence[float64]
    velocity: sequence[float64]
    acceleration: sequence[float64]
    jerk: sequence[float64]
    snap: sequence[float64]
    crackle: sequence[float64]

@dataclass
class AccelerationEnergies(IdlStruct, typename="hodyn_msgs::msg::dds_::AccelerationEnergies_"):
    header: Header
    kinetic: float64
    first_order: float64
    second_order: float64
    third_order: float64
    link_name: sequence[str]
    kinetic_per_link: sequence[float64]
    first_order_per_link: sequence[float64]
    second_order_per_link: sequence[float64]
    third_order_per_link: sequence[float64]

@dataclass
class HigherOrderTorques(IdlStruct, typename="hodyn_msgs::msg::dds_::HigherOrderTorques_"):
    header: Header
    name: sequence[str]
    effort: sequence[float64]
    effort_first_derivative: sequence[float64]
    effort_second_derivative: sequence[float64]

# rmw_cyclonedds puts the request header (client guid, sequence number) before the fields.
@dataclass
class EvaluateRequest(IdlStruct, typename="hodyn_msgs::srv::dds_::Evaluate_Request_"):
    client_guid: uint64
    sequence_number: int64
    stamps: sequence[Time]

@dataclass
class EvaluateResponse(IdlStruct, typename="hodyn_msgs::srv::dds_::Evaluate_Response_"):
    client_guid: uint64
    sequence_number: int64
    success: bool
    message: str
    derivatives: sequence[JointHigherDerivatives]
    energies: sequence[AccelerationEnergies]
    torques: sequence[HigherOrderTorques]


def test_cyclone_peer_topics_and_evaluate(hodyn_bin, tmp_path, cyclone_env):
    from cyclonedds.core import Policy, Qos
    from cyclonedds.domain import DomainParticipant
    from cyclonedds.pub import DataWriter
    from cyclonedds.sub import DataReader
    from cyclonedds.topic import Topic
    from cyclonedds.util import duration

    node = NodeProcess(
        hodyn_bin,
        node_args(NS, {"robot_description_file": str(FANUC_URDF), "input.qos": "reliable"}),
        tmp_path / "node.log",
        node_env(RMW_IMPLEMENTATION="rmw_cyclonedds_cpp"),
        started=False,
    )
    try:
        qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1000))
        participant = DomainParticipant(int(os.environ["ROS_DOMAIN_ID"]))
        input_writer = DataWriter(participant, Topic(participant, f"rt{NS}/joint_accelerations", JointAccelerations), qos=qos)
        derivs_reader = DataReader(
            participant, Topic(participant, f"rt{NS}/joint_higher_derivatives", JointHigherDerivatives), qos=qos
        )
        request_writer = DataWriter(participant, Topic(participant, f"rq{NS}/hodyn/evaluateRequest", EvaluateRequest), qos=qos)
        reply_reader = DataReader(participant, Topic(participant, f"rr{NS}/hodyn/evaluateReply", EvaluateResponse), qos=qos)
        # The peer and its endpoints first, then the node (node_helpers: DISCOVERY_TIMEOUT_S).
        node.start()

        def matched() -> bool:
            return all(
                len(e.get_matched_subscriptions() if isinstance(e, DataWriter) else e.get_matched_publications()) >= 1
                for e in (input_writer, derivs_reader, request_writer, reply_reader)
            )

        assert wait_for(matched, DISCOVERY_TIMEOUT_S), f"cyclone peer did not match the node; log:\n{node.log()[-3000:]}"

        def write(stamp_ns: int, acceleration: float) -> None:
            sec, nanosec = divmod(stamp_ns, 1_000_000_000)
            input_writer.write(JointAccelerations(Header(Time(sec, nanosec), ""), ["j3"], [acceleration]))

        derivs: list = []

        def take_derivs() -> list:
            derivs.extend(derivs_reader.take(N=1000))
            return derivs

        # The matched lists are this participant's view only: the node's output writer may not
        # have matched our reader yet (its first outputs would never reach us). Warm up until a
        # derivative arrives.
        prime_until_seen(
            lambda k: write(warmup_stamp_ns(START_STAMP_NS, k), 0.0),
            lambda: bool(take_derivs()),
            status=lambda: node.log()[-2000:],
        )

        samples = fanuc_samples()
        for stamp_ns, acceleration in samples:
            write(stamp_ns, acceleration)
            time.sleep(0.005)

        def got_all() -> bool:
            return len(measured(take_derivs(), START_STAMP_NS)) >= len(samples) - 1  # lag_samples = 1

        assert wait_for(got_all, 10.0), (len(measured(derivs, START_STAMP_NS)), node.log()[-2000:])
        derivs = measured(derivs, START_STAMP_NS)  # the warm-up's are stamped before the samples
        stamps = [(m.header.stamp.sec, m.header.stamp.nanosec) for m in derivs]
        assert stamps == [divmod(s, 1_000_000_000) for s, _ in samples[: len(stamps)]]
        assert all(list(m.name) == ["j3"] for m in derivs)
        # Jerk of the rest-to-rest motion peaks at 33.6 rad/s^3 (src/synth.rs); the fit is within
        # a few percent of it at 30 Hz.
        peak_jerk = max(abs(m.jerk[0]) for m in derivs)
        assert 30.0 < peak_jerk < 37.0, peak_jerk

        # ~/evaluate over the Cyclone service mapping (retry: the first request may be lost).
        want = derivs[10:13]
        client_guid = 0x1234_5678_9ABC_DEF0

        def send(attempt: int) -> None:
            request_writer.write(EvaluateRequest(client_guid, attempt + 1, [m.header.stamp for m in want]))

        def poll(attempt: int):
            for r in reply_reader.take(N=10):
                if r.sequence_number == attempt + 1 and r.client_guid == client_guid:
                    return r
            time.sleep(0.02)
            return None

        reply = retry_request(send, poll, attempts=10, per_call_s=1.0, what=f"~/evaluate over the Cyclone mapping ({NS})")
        assert reply.success, reply.message
        assert len(reply.derivatives) == len(want)
        assert len(reply.energies) == len(want) and len(reply.torques) == len(want)
        for got, live in zip(reply.derivatives, want):
            assert (got.header.stamp.sec, got.header.stamp.nanosec) == (live.header.stamp.sec, live.header.stamp.nanosec)
            # Settled spline vs the lag-1 live estimate at the same knot: equal to 1e-4 relative
            # (the live output is provisional by the leading-edge condition; measured ~5e-6).
            assert abs(got.position[0] - live.position[0]) <= 1e-4 * max(1.0, abs(live.position[0]))
    finally:
        code = node.stop()
    assert code == 0, node.log()[-2000:]
