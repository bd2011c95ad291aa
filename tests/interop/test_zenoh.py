"""The live node on Zenoh (`RMW_IMPLEMENTATION=rmw_zenoh_cpp hodyn serve`, docs/zenoh.md) against
an independent Zenoh peer (the eclipse-zenoh package), through a router of that package that the
fixture starts and stops: the peer finds the node's liveliness tokens (node, publishers,
subscription, services) with the RIHS01 hashes rosidl computes, subscribes to the data key of
joint_higher_derivatives exactly as rmw_zenoh names it, publishes JointAccelerations (CDR from
rosbags, the rmw_zenoh attachment) that the node processes, queries ~/evaluate, and the outputs,
decoded by rosbags from the .msg files, equal `hodyn replay` of the node's own recording."""

from __future__ import annotations

import os
import time

import pytest

from node_helpers import (
    DISCOVERY_TIMEOUT_S,
    FANUC_URDF,
    START_STAMP_NS,
    NodeProcess,
    fanuc_samples,
    node_args,
    node_env,
    warmup_stamp_ns,
)
from zenoh_helpers import (  # router: the fixture
    NEEDS_ZENOH_BACKEND,
    router,
    attachment,
    data_key,
    dds_type,
    liveliness_keys,
    open_peer,
    parse_attachment,
    plain,
    replay_outputs,
    rosidl_hash,
    session_overrides,
    typestore,
    wait_until,
)

pytestmark = NEEDS_ZENOH_BACKEND

NS = "/ztest"
DERIVATIVES = "hodyn_msgs/msg/JointHigherDerivatives"
INPUT = "hodyn_msgs/msg/JointAccelerations"


def zenoh_env(endpoint: str) -> dict:
    return node_env(
        RMW_IMPLEMENTATION="rmw_zenoh_cpp",
        ZENOH_CONFIG_OVERRIDE=session_overrides(endpoint),
        ZENOH_ROUTER_CHECK_ATTEMPTS="10",
    )


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def input_sample(store, stamp: int, acceleration: float) -> bytes:
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    JointAccelerations = store.types[INPUT]
    import numpy as np

    sec, nanosec = divmod(stamp, 1_000_000_000)
    msg = JointAccelerations(
        header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=""),
        name=["j3"],
        acceleration=np.array([acceleration], dtype=np.float64),
    )
    return bytes(store.serialize_cdr(msg, INPUT))


def test_a_zenoh_peer_sees_subscribes_publishes_and_queries(router, hodyn_bin, tmp_path):
    domain = int(os.environ["ROS_DOMAIN_ID"])
    store = typestore()
    peer = open_peer(router.endpoint)
    received: list[tuple[bytes, bytes | None]] = []
    derivatives_key = data_key(domain, f"{NS}/joint_higher_derivatives", DERIVATIVES)
    subscriber = peer.declare_subscriber(
        derivatives_key,
        lambda s: received.append(
            (s.payload.to_bytes(), s.attachment.to_bytes() if s.attachment is not None else None)
        ),
    )
    record = tmp_path / "live.mcap"
    node = NodeProcess(
        hodyn_bin,
        node_args(NS, {"robot_description_file": str(FANUC_URDF), "input.qos": "reliable", "record.path": str(record)}),
        tmp_path / "node.log",
        zenoh_env(router.endpoint),
    )
    try:
        # The graph: rmw_zenoh's liveliness tokens, '/' written '%', with rosidl's hashes.
        def token(kind: str, name: str, type_name: str) -> str:
            return f"/{kind}/%/%ztest/hodyn/%{name.strip('/').replace('/', '%')}/{dds_type(type_name)}/{rosidl_hash(type_name)}/"

        wanted = {
            "node": "/NN/%/%ztest/hodyn",
            "derivatives publisher": token("MP", f"{NS}/joint_higher_derivatives", DERIVATIVES),
            "input subscription": token("MS", f"{NS}/joint_accelerations", INPUT),
            "~/evaluate": token("SS", f"{NS}/hodyn/evaluate", "hodyn_msgs/srv/Evaluate"),
            "~/get_segments": token("SS", f"{NS}/hodyn/get_segments", "hodyn_msgs/srv/GetSegments"),
            "~/reset": token("SS", f"{NS}/hodyn/reset", "hodyn_msgs/srv/Reset"),
            "~/get_parameters": f"/SS/%/%ztest/hodyn/%ztest%hodyn%get_parameters/rcl_interfaces::srv::dds_::GetParameters_/RIHS01_",
        }
        keys: list[str] = []

        def all_seen() -> bool:
            keys[:] = liveliness_keys(peer, domain)
            return all(any(w in k for k in keys) for w in wanted.values())

        assert wait_until(all_seen, DISCOVERY_TIMEOUT_S), (
            {what: any(w in k for k in keys) for what, w in wanted.items()}, keys, node.log_tail()
        )
        assert all(k.startswith(f"@ros2_lv/{domain}/") for k in keys)

        # Input: warm-up until the first output arrives, then the fanuc rotation.
        input_key = data_key(domain, f"{NS}/joint_accelerations", INPUT)
        publisher = peer.declare_publisher(input_key)
        gid = bytes(range(1, 17))
        sequence = 0

        def send(stamp: int, acceleration: float) -> None:
            nonlocal sequence
            sequence += 1
            publisher.put(input_sample(store, stamp, acceleration), attachment=attachment(sequence, time.time_ns(), gid))

        warmup = 0
        deadline = time.monotonic() + 30.0
        while not received and time.monotonic() < deadline:
            send(warmup_stamp_ns(START_STAMP_NS, warmup), 0.0)
            warmup += 1
            time.sleep(0.05)
        assert received, node.log_tail()
        samples = fanuc_samples()
        for stamp, acceleration in samples:
            send(stamp, acceleration)

        def live_measured():
            msgs = [store.deserialize_cdr(payload, DERIVATIVES) for payload, _ in received]
            return [m for m in msgs if stamp_ns(m) >= START_STAMP_NS]

        assert wait_until(lambda: len(live_measured()) >= len(samples) - 1, 10.0), (len(live_measured()), node.log_tail())

        # rmw_zenoh's attachment on every output: increasing sequence numbers, one GID.
        parsed = [parse_attachment(a) for _, a in received]
        assert [p[0] for p in parsed] == sorted(p[0] for p in parsed) and len({p[0] for p in parsed}) == len(parsed)
        assert len({p[2] for p in parsed}) == 1

        # ~/get_segments and ~/evaluate by Zenoh queries (rmw_zenoh's request attachment; the
        # reply echoes its sequence number and GID): at knot stamps, the derivatives are those of
        # the settled segment that starts there.
        live = live_measured()
        probe = live[5:10]
        Time = store.types["builtin_interfaces/msg/Time"]
        stamps = [Time(sec=m.header.stamp.sec, nanosec=m.header.stamp.nanosec) for m in probe]

        def call(service: str, type_name: str, request, sequence_number: int):
            payload = bytes(store.serialize_cdr(request, f"{type_name}_Request"))
            key = data_key(domain, f"{NS}/hodyn/{service}", type_name)
            replies = [
                r.ok
                for r in peer.get(key, payload=payload, attachment=attachment(sequence_number, time.time_ns(), gid), timeout=5.0)
                if r.ok is not None
            ]
            assert len(replies) == 1, (key, node.log_tail())
            reply_sequence, _, reply_gid = parse_attachment(replies[0].attachment.to_bytes())
            assert (reply_sequence, reply_gid) == (sequence_number, gid), "the reply names our request"
            return store.deserialize_cdr(replies[0].payload.to_bytes(), f"{type_name}_Response")

        GetSegments_Request = store.types["hodyn_msgs/srv/GetSegments_Request"]
        segments = call(
            "get_segments", "hodyn_msgs/srv/GetSegments",
            GetSegments_Request(joints=["j3"], start=stamps[0], end=stamps[-1]), 1,
        )
        assert segments.success, segments.message
        starts = {s.start.sec * 1_000_000_000 + s.start.nanosec: s for s in segments.segments}
        assert len(starts) >= len(probe) - 1
        Evaluate_Request = store.types["hodyn_msgs/srv/Evaluate_Request"]
        response = call("evaluate", "hodyn_msgs/srv/Evaluate", Evaluate_Request(stamps=stamps), 2)
        assert response.success, response.message
        assert [stamp_ns(d) for d in response.derivatives] == [stamp_ns(m) for m in probe]
        assert len(response.energies) == len(probe) and len(response.torques) == len(probe)
        compared = 0
        for got in response.derivatives:
            segment = starts.get(stamp_ns(got))
            if segment is None:
                continue
            compared += 1
            # At the segment's start (s = 0) derivative k of sum(c_i s^i) is k! c_k.
            want = [factorial * c for factorial, c in zip((1, 1, 2, 6, 24), segment.coefficients.tolist())]
            for field, w in zip(("position", "velocity", "acceleration", "jerk", "snap"), want):
                g = getattr(got, field).tolist()[0]
                assert abs(g - w) <= 1e-9 * max(1.0, abs(w)), (field, g, w)
        assert compared >= len(probe) - 1
    finally:
        status = node.stop()
        subscriber.undeclare()
        peer.close()
    assert status == 0, node.log_tail()

    # Live equals replay, value by value (rosbags on both sides) and byte by byte.
    recorded_inputs, replayed_payloads = replay_outputs(hodyn_bin, record, tmp_path)
    assert recorded_inputs == warmup + len(samples), "the node recorded every sample the peer sent"
    want = [(p, store.deserialize_cdr(p, DERIVATIVES)) for p in replayed_payloads]
    want = [(p, m) for p, m in want if stamp_ns(m) >= START_STAMP_NS]
    got = [(p, store.deserialize_cdr(p, DERIVATIVES)) for p, _ in received]
    got = [(p, m) for p, m in got if stamp_ns(m) >= START_STAMP_NS]
    assert len(got) >= len(want) - 1 and len(got) >= len(samples) - 1
    assert [plain(m) for _, m in got] == [plain(m) for _, m in want[: len(got)]]
    assert [p for p, _ in got] == [p for p, _ in want[: len(got)]]
