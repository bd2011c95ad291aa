"""The live node on Zenoh (docs/zenoh.md) against a second independent peer: zenoh-ros2-sdk (PyPI),
a pure-Python rmw_zenoh client with its own type-hash computation, key expressions, liveliness
tokens and attachment. Through a router of the eclipse-zenoh package, the SDK finds the node's
publisher, subscribes to joint_higher_derivatives and publishes JointAccelerations (hodyn_msgs from
the repository's msg/, Header and Time from the pinned ros-jazzy wheels: the SDK's Git fallback is
blocked and must stay unused), and what it receives equals `hodyn replay` of the node's own
recording."""

from __future__ import annotations

import os
import time

import numpy as np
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
    plain,
    replay_outputs,
    rosidl_hash,
    sdk_messages_dir,
    session_overrides,
    typestore,
    wait_until,
)

pytestmark = NEEDS_ZENOH_BACKEND

NS = "/ztest_sdk"
DERIVATIVES = "hodyn_msgs/msg/JointHigherDerivatives"
INPUT = "hodyn_msgs/msg/JointAccelerations"


@pytest.fixture
def sdk(router, tmp_path, monkeypatch):
    """zenoh-ros2-sdk on the router, with a fresh session and message registry (both are module
    singletons) reading definitions from tmp_path only; every Git access it would make is recorded
    instead (the test asserts there was none)."""
    import zenoh_ros2_sdk
    from zenoh_ros2_sdk import _cache, message_registry, session

    git_calls: list[tuple] = []

    def no_git(*args, **_kwargs):
        git_calls.append(args)
        raise RuntimeError("zenoh-ros2-sdk tried to fetch message definitions from Git")

    monkeypatch.setattr(_cache, "clone_to_cache", no_git)
    monkeypatch.setattr(message_registry, "clone_to_cache", no_git)
    monkeypatch.setattr(message_registry, "get_message_file_path", no_git)
    monkeypatch.setenv("ZENOH_ROS2_SDK_CACHE", str(tmp_path / "sdk-cache"))
    # The SDK starts from rmw_zenoh's peer defaults (tcp/localhost:0, gossip on) and applies
    # ZENOH_CONFIG_OVERRIDE as rmw_zenoh does: the node's loopback-only overrides, and client mode,
    # as test_zenoh.py's peer: two peers on one router with gossip off never see each other's
    # declarations (measured with eclipse-zenoh 1.10.2: neither tokens nor data), as the router
    # leaves peers to mesh by themselves.
    monkeypatch.setenv("ZENOH_CONFIG_OVERRIDE", session_overrides(router.endpoint) + ';mode="client"')
    monkeypatch.delenv("ZENOH_SESSION_CONFIG_URI", raising=False)
    monkeypatch.setattr(session.ZenohSession, "_instance", None)
    registry = message_registry.MessageRegistry(str(sdk_messages_dir(tmp_path / "sdk-msgs")))
    monkeypatch.setattr(message_registry, "_registry", registry)
    zenoh_session = session.ZenohSession.get_instance("127.0.0.1", router.port)
    conf = zenoh_session.conf
    assert conf.get_json("listen/endpoints") == '["tcp/127.0.0.1:0"]', conf.get_json("listen/endpoints")
    assert conf.get_json("connect/endpoints") == f'["{router.endpoint}"]'
    assert conf.get_json("scouting/multicast/enabled") == "false"
    assert conf.get_json("scouting/gossip/enabled") == "false"
    assert conf.get_json("mode") == '"client"'
    yield zenoh_ros2_sdk, zenoh_session, git_calls
    zenoh_session.close()
    assert not (tmp_path / "sdk-cache").exists()


def test_zenoh_ros2_sdk_subscribes_and_publishes(sdk, router, hodyn_bin, tmp_path):
    zenoh_ros2_sdk, sdk_session, git_calls = sdk
    domain = int(os.environ["ROS_DOMAIN_ID"])
    received = []
    # Types, hashes and keys all come from the SDK: its RIHS01 must equal rosidl's for the node
    # and the SDK to meet on one key at all.
    subscriber = zenoh_ros2_sdk.ROS2Subscriber(
        f"{NS}/joint_higher_derivatives", DERIVATIVES, received.append, domain_id=domain,
        router_port=router.port, node_name="sdk_listener",
    )
    publisher = zenoh_ros2_sdk.ROS2Publisher(
        f"{NS}/joint_accelerations", INPUT, domain_id=domain, router_port=router.port, node_name="sdk_talker",
    )
    assert subscriber.type_hash == rosidl_hash(DERIVATIVES)
    assert publisher.type_hash == rosidl_hash(INPUT)
    assert not git_calls, git_calls

    record = tmp_path / "live.mcap"
    node = NodeProcess(
        hodyn_bin,
        node_args(NS, {"robot_description_file": str(FANUC_URDF), "input.qos": "reliable", "record.path": str(record)}),
        tmp_path / "node.log",
        node_env(
            RMW_IMPLEMENTATION="rmw_zenoh_cpp",
            ZENOH_CONFIG_OVERRIDE=session_overrides(router.endpoint),
            ZENOH_ROUTER_CHECK_ATTEMPTS="10",
        ),
    )
    Header = sdk_session.store.types["std_msgs/msg/Header"]
    Time = sdk_session.store.types["builtin_interfaces/msg/Time"]

    def send(stamp: int, acceleration: float) -> None:
        sec, nanosec = divmod(stamp, 1_000_000_000)
        publisher.publish(
            header=Header(stamp=Time(sec=sec, nanosec=nanosec), frame_id=""),
            name=["j3"],
            acceleration=np.array([acceleration], dtype=np.float64),
        )

    def stamp_ns(msg) -> int:
        return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec

    try:
        # The SDK's own graph view (rmw_zenoh's liveliness tokens): the node's publisher, by node
        # name and namespace, with the hash the SDK computed.
        seen = []

        def node_publisher_seen() -> bool:
            info = zenoh_ros2_sdk.get_topic_info(
                f"{NS}/joint_higher_derivatives", domain_id=domain, router_port=router.port, verbose=True
            )
            seen[:] = [info]
            return info is not None and any(
                (p.node_name, p.node_namespace, p.topic_type, p.type_hash)
                == ("hodyn", NS, DERIVATIVES, subscriber.type_hash)
                for p in info.publishers
            )

        assert wait_until(node_publisher_seen, DISCOVERY_TIMEOUT_S), (seen, node.log_tail())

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
        def live() -> list:
            return [m for m in received if stamp_ns(m) >= START_STAMP_NS]

        # Every sample's output but the last one's, which the lag holds (lag_samples = 1).
        assert wait_until(lambda: len(live()) >= len(samples) - 1, 10.0), (len(live()), node.log_tail())
    finally:
        status = node.stop()
        subscriber.close()
        publisher.close()
    assert status == 0, node.log_tail()
    assert not git_calls, git_calls

    # Live (decoded by the SDK) equals replay (decoded by rosbags from the .msg files here), value
    # by value; the SDK's re-encoding of what it received is the replay's CDR byte for byte.
    recorded_inputs, replayed = replay_outputs(hodyn_bin, record, tmp_path)
    assert recorded_inputs == warmup + len(samples), "the node recorded every sample the SDK sent"
    store = typestore()
    want = [(p, store.deserialize_cdr(p, DERIVATIVES)) for p in replayed]
    want = [(p, m) for p, m in want if stamp_ns(m) >= START_STAMP_NS]
    got = [m for m in received if stamp_ns(m) >= START_STAMP_NS]
    assert len(got) >= len(samples) - 1 and len(got) >= len(want) - 1
    assert [plain(m) for m in got] == [plain(m) for _, m in want[: len(got)]]
    assert [bytes(sdk_session.store.serialize_cdr(m, DERIVATIVES)) for m in got] == [p for p, _ in want[: len(got)]]
