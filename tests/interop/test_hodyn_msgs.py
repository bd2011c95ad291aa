"""hodyn_msgs, built from msg/ with rosidl (setup.sh), as rclpy sees it: every type imports, its
fields are those of the interface contract (docs/interfaces.md), the RIHS01 type hashes equal the
committed reference (expected_type_hashes.json, which the Rust bag writer is checked against) and
an independent implementation (rosbags), and a JointAccelerations goes over DDS between two rclpy
participants (Fast DDS, localhost discovery only)."""

from __future__ import annotations

import importlib
import json
import os
import time
from pathlib import Path

import pytest

import extract_type_hashes
from conftest import INTEROP_DIR, REPO_ROOT, spin_until, venv_prefix

# The contract of docs/interfaces.md, in rosidl's spelling (get_fields_and_field_types()).
SEQ_F64, SEQ_STR = "sequence<double>", "sequence<string>"
HEADER, TIME = "std_msgs/Header", "builtin_interfaces/Time"
CONTRACT = {
    "msg/JointAccelerations": {"header": HEADER, "name": SEQ_STR, "acceleration": SEQ_F64},
    "msg/JointHigherDerivatives": {
        "header": HEADER,
        "name": SEQ_STR,
        **{k: SEQ_F64 for k in ("position", "velocity", "acceleration", "jerk", "snap", "crackle")},
    },
    "msg/AccelerationEnergies": {
        "header": HEADER,
        **{k: "double" for k in ("kinetic", "first_order", "second_order", "third_order")},
        "link_name": SEQ_STR,
        **{f"{k}_per_link": SEQ_F64 for k in ("kinetic", "first_order", "second_order", "third_order")},
    },
    "msg/HigherOrderTorques": {
        "header": HEADER,
        "name": SEQ_STR,
        **{k: SEQ_F64 for k in ("effort", "effort_first_derivative", "effort_second_derivative")},
    },
    "msg/Segment": {"joint": "string", "start": TIME, "duration": "double", "coefficients": "double[6]"},
    "msg/SegmentArray": {"header": HEADER, "segments": "sequence<hodyn_msgs/Segment>"},
    "srv/Evaluate.Request": {"stamps": f"sequence<{TIME}>"},
    "srv/Evaluate.Response": {
        "success": "boolean",
        "message": "string",
        "derivatives": "sequence<hodyn_msgs/JointHigherDerivatives>",
        "energies": "sequence<hodyn_msgs/AccelerationEnergies>",
        "torques": "sequence<hodyn_msgs/HigherOrderTorques>",
    },
    "srv/GetSegments.Request": {"joints": SEQ_STR, "start": TIME, "end": TIME},
    "srv/GetSegments.Response": {"success": "boolean", "message": "string", "segments": "sequence<hodyn_msgs/Segment>"},
    "srv/Reset.Request": {"name": SEQ_STR, "position": SEQ_F64, "velocity": SEQ_F64},
    "srv/Reset.Response": {"success": "boolean", "message": "string"},
}


def load_type(spec: str):
    kind_and_name, _, part = spec.partition(".")
    kind, name = kind_and_name.split("/")
    cls = getattr(importlib.import_module(f"hodyn_msgs.{kind}"), name)
    return getattr(cls, part) if part else cls


@pytest.mark.parametrize("spec", sorted(CONTRACT))
def test_fields_match_contract(spec: str):
    assert load_type(spec).get_fields_and_field_types() == CONTRACT[spec]


def test_every_interface_file_is_in_the_contract():
    """No .msg/.srv in msg/ that the contract (and so this test) does not know."""
    files = {f"{p.parent.name}/{p.stem}" for p in (REPO_ROOT / "msg").glob("*/*") if p.suffix in (".msg", ".srv")}
    assert files == {spec.partition(".")[0] for spec in CONTRACT}


def test_committed_type_hashes_match_rosidl():
    """expected_type_hashes.json is what rosidl generates now (regenerate it after changing msg/:
    see extract_type_hashes.py)."""
    committed = json.loads((INTEROP_DIR / "expected_type_hashes.json").read_text())
    assert committed == extract_type_hashes.collect(venv_prefix())
    for spec in CONTRACT:
        type_name = "hodyn_msgs/" + spec.partition(".")[0]
        assert committed["type_hashes"][type_name].startswith("RIHS01_")


def test_rosidl_hashes_equal_rosbags_rihs01():
    """An independent RIHS01 implementation (rosbags) agrees with rosidl on the messages of msg/
    and on the standard types (rosbags has no .srv parser, so services are rosidl's word only)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted((REPO_ROOT / "msg" / "msg").glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"hodyn_msgs/msg/{path.stem}"))
    store.register(types)
    expected = json.loads((INTEROP_DIR / "expected_type_hashes.json").read_text())["type_hashes"]
    # service_msgs/msg/ServiceEventInfo (only a dependency of the *_Event service types) has a
    # `char[16]` field, for which rosbags 0.11.9 computes a different RIHS01 than rosidl (same
    # definition text; they disagree on char's type id). rosidl is what ROS 2 and rosbag2 use.
    disputed = {"service_msgs/msg/ServiceEventInfo"}
    checked = [name for name in expected if "/msg/" in name and name not in disputed]
    assert len(checked) >= 6 + len(extract_type_hashes.STANDARD_TYPES)
    for name in checked:
        assert store.hash_rihs01(name) == expected[name], name


def test_msg_texts_installed_beside_hashes():
    """The .msg texts (what rosbag2 puts in an MCAP schema) are in the prefix's share/ folders."""
    for name in ["hodyn_msgs/msg/JointAccelerations", *extract_type_hashes.STANDARD_TYPES]:
        package, kind, type_name = name.split("/")
        assert (venv_prefix() / "share" / package / kind / f"{type_name}.msg").is_file(), name
    installed = (venv_prefix() / "share" / "hodyn_msgs" / "msg" / "JointAccelerations.msg").read_text()
    assert installed == (REPO_ROOT / "msg" / "msg" / "JointAccelerations.msg").read_text()


def test_publish_subscribe_between_two_rclpy_participants(rclpy_contexts):
    """A JointAccelerations sent by one rclpy context (own DDS participant) arrives intact in
    another, with localhost-only discovery. Bounded: gives up after 10 s."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    from hodyn_msgs.msg import JointAccelerations

    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    topic = f"interop_smoke_{os.getpid()}"
    talker_context, listener_context = rclpy_contexts(), rclpy_contexts()
    talker = rclpy.create_node("interop_talker", context=talker_context)
    listener = rclpy.create_node("interop_listener", context=listener_context)
    publisher = talker.create_publisher(JointAccelerations, topic, qos)
    received = []
    listener.create_subscription(JointAccelerations, topic, received.append, qos)
    executors = [SingleThreadedExecutor(context=talker_context), SingleThreadedExecutor(context=listener_context)]
    executors[0].add_node(talker)
    executors[1].add_node(listener)

    sent = JointAccelerations()
    sent.header.stamp.sec, sent.header.stamp.nanosec = 1234, 567_890_123
    sent.header.frame_id = "base_link"
    sent.name = ["joint_a", "joint_b", "joint_ç"]  # non-ASCII survives CDR strings
    sent.acceleration = [1.5, -2.25e-300, 6.02e23]
    last_publish = [0.0]

    def publish_every_100_ms():
        if time.monotonic() - last_publish[0] >= 0.1:
            publisher.publish(sent)
            last_publish[0] = time.monotonic()

    assert spin_until(executors, lambda: bool(received), 10.0, every=publish_every_100_ms), (
        "no JointAccelerations received within 10 s"
    )
    got = received[0]
    assert (got.header.stamp.sec, got.header.stamp.nanosec) == (1234, 567_890_123)
    assert got.header.frame_id == "base_link"
    assert list(got.name) == ["joint_a", "joint_b", "joint_ç"]
    assert list(got.acceleration) == [1.5, -2.25e-300, 6.02e23]  # bit-exact doubles
    for executor in executors:
        executor.shutdown()
    talker.destroy_node()
    listener.destroy_node()
