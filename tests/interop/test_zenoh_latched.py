"""A latched robot_description on Zenoh (TRANSIENT_LOCAL, docs/zenoh.md) from an independent peer:
the eclipse-zenoh package publishes std_msgs/String with the arm's URDF as rmw_zenoh maps a
reliable TRANSIENT_LOCAL KEEP_LAST 1 publisher (zenoh-ext's advanced publisher: a 1-sample cache,
publisher detection, sporadic sample-miss heartbeats; the rmw_zenoh key, attachment and
liveliness tokens), once, before `hodyn serve` starts with no robot_description_file or
parameter. The node can only get its model from that cache: it publishes higher_order_torques,
equal to `hodyn replay` of its own recording with the URDF file. hodyn publishes nothing latched
itself (its one TRANSIENT_LOCAL entity is this subscription, src/ros/entities.rs), so there is
no other direction to check."""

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
    plain,
    replay_outputs,
    rosidl_hash,
    session_overrides,
    typestore,
    wait_until,
)

pytestmark = NEEDS_ZENOH_BACKEND

NS = "/ztest_latched"
STRING = "std_msgs/msg/String"
INPUT = "hodyn_msgs/msg/JointAccelerations"
TORQUES = "hodyn_msgs/msg/HigherOrderTorques"
# rmw_zenoh's QoS field of a liveliness token for reliable, TRANSIENT_LOCAL (1), KEEP_LAST 1:
# defaults left empty, the depth always written (vendor/ros2-client/src/zenoh_backend/qos_encoding.rs).
LATCHED_QOS = ":1:,1:,:,:,,"
# rmw_zenoh's sample-miss heartbeat period of a reliable TRANSIENT_LOCAL publisher (vendor/PATCHES.md,
# ros2-client patch 3).
HEARTBEAT_PERIOD_S = 0.5


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def input_sample(store, stamp: int, acceleration: float) -> bytes:
    import numpy as np

    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]
    sec, nanosec = divmod(stamp, 1_000_000_000)
    msg = store.types[INPUT](
        header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=""),
        name=["j3"],
        acceleration=np.array([acceleration], dtype=np.float64),
    )
    return bytes(store.serialize_cdr(msg, INPUT))


def test_a_description_latched_before_the_node_started_reaches_it(router, hodyn_bin, tmp_path):
    import zenoh.ext

    domain = int(os.environ["ROS_DOMAIN_ID"])
    store = typestore()
    peer = open_peer(router.endpoint)
    zid = str(peer.info.zid())
    gid = bytes(range(16, 32))

    # The description publisher, as rmw_zenoh declares one: its node's token, the publisher's
    # token (type, rosidl's hash, the latched QoS), then the advanced publisher on the data key.
    node_name = "description_publisher"
    mangled_ns = NS.replace("/", "%")
    tokens = [
        peer.liveliness().declare_token(f"@ros2_lv/{domain}/{zid}/0/0/NN/%/{mangled_ns}/{node_name}"),
        peer.liveliness().declare_token(
            f"@ros2_lv/{domain}/{zid}/0/1/MP/%/{mangled_ns}/{node_name}/{mangled_ns}%robot_description/"
            f"{dds_type(STRING)}/{rosidl_hash(STRING)}/{LATCHED_QOS}"
        ),
    ]
    description = zenoh.ext.declare_advanced_publisher(
        peer,
        data_key(domain, f"{NS}/robot_description", STRING),
        cache=zenoh.ext.CacheConfig(max_samples=1),
        publisher_detection=True,
        sample_miss_detection=zenoh.ext.MissDetectionConfig(sporadic_heartbeat=HEARTBEAT_PERIOD_S),
    )
    urdf = FANUC_URDF.read_text()
    description.put(
        bytes(store.serialize_cdr(store.types[STRING](data=urdf), STRING)),
        attachment=attachment(1, time.time_ns(), gid),
    )

    torques: list[bytes] = []
    torques_sub = peer.declare_subscriber(
        data_key(domain, f"{NS}/higher_order_torques", TORQUES), lambda s: torques.append(s.payload.to_bytes())
    )
    input_pub = peer.declare_publisher(data_key(domain, f"{NS}/joint_accelerations", INPUT))
    record = tmp_path / "live.mcap"
    # No robot_description_file, no robot_description parameter: the topic is the only source.
    node = NodeProcess(
        hodyn_bin,
        node_args(NS, {"input.qos": "reliable", "record.path": str(record)}),
        tmp_path / "node.log",
        node_env(
            RMW_IMPLEMENTATION="rmw_zenoh_cpp",
            ZENOH_CONFIG_OVERRIDE=session_overrides(router.endpoint),
            ZENOH_ROUTER_CHECK_ATTEMPTS="10",
        ),
    )
    sequence = 0

    def send(stamp: int, acceleration: float) -> None:
        nonlocal sequence
        sequence += 1
        input_pub.put(input_sample(store, stamp, acceleration), attachment=attachment(sequence, time.time_ns(), gid))

    try:
        # The node's description subscription is TRANSIENT_LOCAL in its own token too.
        wanted = (
            f"/MS/%/{mangled_ns}/hodyn/{mangled_ns}%robot_description/{dds_type(STRING)}/"
            f"{rosidl_hash(STRING)}/{LATCHED_QOS}"
        )
        keys: list[str] = []

        def subscription_seen() -> bool:
            keys[:] = liveliness_keys(peer, domain)
            return any(k.endswith(wanted) for k in keys)

        assert wait_until(subscription_seen, DISCOVERY_TIMEOUT_S), (keys, node.log_tail())

        # Warm-up until torques arrive: the node computes none without a model.
        warmup = 0
        deadline = time.monotonic() + 10.0
        while not torques and time.monotonic() < deadline:
            send(warmup_stamp_ns(START_STAMP_NS, warmup), 0.0)
            warmup += 1
            time.sleep(0.05)
        assert torques, f"no torques after {warmup} samples: the node has no model\n{node.log_tail()}"
        samples = fanuc_samples()
        for stamp, acceleration in samples:
            send(stamp, acceleration)

        def live() -> list:
            msgs = [store.deserialize_cdr(p, TORQUES) for p in torques]
            return [m for m in msgs if stamp_ns(m) >= START_STAMP_NS]

        # Every sample's output but the last one's, which the lag holds (lag_samples = 1).
        assert wait_until(lambda: len(live()) >= len(samples) - 1, 10.0), (len(live()), node.log_tail())
    finally:
        status = node.stop()
        torques_sub.undeclare()
        input_pub.undeclare()
        description.undeclare()
        for token in tokens:
            token.undeclare()
        peer.close()
    assert status == 0, node.log_tail()

    # The model the node got from the cache is the URDF file's: its torques equal a replay of
    # its recording with that file, value by value and byte by byte.
    recorded_inputs, replayed = replay_outputs(hodyn_bin, record, tmp_path, "higher_order_torques")
    assert recorded_inputs == warmup + len(samples), "the node recorded every sample the peer sent"
    want = [(p, store.deserialize_cdr(p, TORQUES)) for p in replayed]
    want = [(p, m) for p, m in want if stamp_ns(m) >= START_STAMP_NS]
    got = [(p, store.deserialize_cdr(p, TORQUES)) for p in torques]
    got = [(p, m) for p, m in got if stamp_ns(m) >= START_STAMP_NS]
    assert len(got) >= len(samples) - 1 and len(got) >= len(want) - 1
    assert all(m.name == ["j3"] and len(m.effort) == 1 for _, m in got)
    assert [plain(m) for _, m in got] == [plain(m) for _, m in want[: len(got)]]
    assert [p for p, _ in got] == [p for p, _ in want[: len(got)]]
