"""Zenoh for the interop tests (docs/zenoh.md): a router from the eclipse-zenoh package in its own
process (started and stopped by the fixture that uses it), an independent Python peer, rmw_zenoh's
key expressions and attachment, and the hodyn_msgs types for rosbags from the .msg/.srv files.

Network rule (docs/testing.md): the router listens on 127.0.0.1 only, every session has multicast
AND gossip scouting off and connects to that one endpoint; the suite runs in a loopback-only
network namespace where it can (run.sh)."""

from __future__ import annotations

import json
import os
import shutil
import socket
import struct
import subprocess
import sys
import time

import pytest

from conftest import INTEROP_DIR, REPO_ROOT, run_hodyn, venv_prefix
from node_helpers import FANUC_URDF

# tests/interop/run.sh builds the binary under test with the Zenoh backend unless HODYN_ZENOH=0
# (the feature is opt-in for users: docs/zenoh.md); the Zenoh tests are reported as skipped then.
NEEDS_ZENOH_BACKEND = pytest.mark.skipif(
    os.environ.get("HODYN_ZENOH") != "1",
    reason="the binary under test was built without the Zenoh backend (HODYN_ZENOH=0, docs/zenoh.md)",
)

ROUTER_SCRIPT = """
import json, sys, zenoh
endpoint = sys.argv[1]
conf = zenoh.Config()
conf.insert_json5("mode", '"router"')
conf.insert_json5("listen/endpoints", json.dumps([endpoint]))
conf.insert_json5("connect/endpoints", "[]")
conf.insert_json5("scouting/multicast/enabled", "false")
conf.insert_json5("scouting/gossip/enabled", "false")
session = zenoh.open(conf)
print("ready", flush=True)
sys.stdin.read()  # until the fixture closes our stdin (or kills us)
session.close()
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Router:
    """A Zenoh router (eclipse-zenoh, router mode) on tcp/127.0.0.1:port, in its own process."""

    def __init__(self, port: int | None = None):
        self.port = port or free_port()
        self.endpoint = f"tcp/127.0.0.1:{self.port}"
        self.proc = None

    def start(self, timeout_s: float = 10.0) -> float:
        """Starts the router; returns the seconds it took to say it is ready."""
        started = time.monotonic()
        self.proc = subprocess.Popen(
            [sys.executable, "-c", ROUTER_SCRIPT, self.endpoint],
            stdin=subprocess.PIPE, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
        )
        line = self.proc.stdout.readline()
        if line.strip() != "ready":
            self.stop()
            raise AssertionError(f"the Zenoh router did not start: {line!r}")
        assert time.monotonic() - started < timeout_s
        return time.monotonic() - started

    def stop(self) -> None:
        if self.proc is None:
            return
        try:
            self.proc.stdin.close()
            self.proc.wait(timeout=5)
        except (subprocess.TimeoutExpired, BrokenPipeError):
            self.proc.kill()
            self.proc.wait(timeout=5)
        self.proc = None


def session_overrides(endpoint: str) -> str:
    """ZENOH_CONFIG_OVERRIDE for the node: rmw_zenoh's peer defaults, but connected to this
    router only, listening on 127.0.0.1 and without gossip."""
    return ";".join(
        [
            f'connect/endpoints=["{endpoint}"]',
            'listen/endpoints=["tcp/127.0.0.1:0"]',
            "scouting/multicast/enabled=false",
            "scouting/gossip/enabled=false",
        ]
    )


def open_peer(endpoint: str):
    """An independent Zenoh peer: a client session of the eclipse-zenoh package on the router."""
    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", '"client"')
    conf.insert_json5("connect/endpoints", json.dumps([endpoint]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    return zenoh.open(conf)


def rosidl_hash(type_name: str) -> str:
    """The RIHS01 hash rosidl computes (expected_type_hashes.json, checked against rosidl by
    test_hodyn_msgs.py)."""
    hashes = json.loads((INTEROP_DIR / "expected_type_hashes.json").read_text())["type_hashes"]
    return hashes[type_name]


def dds_type(type_name: str) -> str:
    """`pkg/msg/Type` → rmw_zenoh's `pkg::msg::dds_::Type_`."""
    package, kind, name = type_name.split("/")
    return f"{package}::{kind}::dds_::{name}_"


def data_key(domain: int, name: str, type_name: str) -> str:
    """rmw_zenoh's key of a topic or service: `<domain>/<name>/<type>/<RIHS01>`."""
    return f"{domain}/{name.strip('/')}/{dds_type(type_name)}/{rosidl_hash(type_name)}"


def attachment(sequence_number: int, source_timestamp_ns: int, gid: bytes) -> bytes:
    """rmw_zenoh's attachment: i64 sequence number, i64 source timestamp (ns), 16-byte GID
    (its length first, as one byte)."""
    assert len(gid) == 16
    return struct.pack("<qqB", sequence_number, source_timestamp_ns, 16) + gid


def parse_attachment(data: bytes) -> tuple[int, int, bytes]:
    assert len(data) == 33 and data[16] == 16, data
    sequence_number, stamp_ns = struct.unpack_from("<qq", data)
    return sequence_number, stamp_ns, data[17:]


def typestore():
    """rosbags' Jazzy store with hodyn_msgs from msg/ (the .srv files split into their
    Request and Response parts)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted((REPO_ROOT / "msg" / "msg").glob("*.msg")):
        types.update(get_types_from_msg(path.read_text(), f"hodyn_msgs/msg/{path.stem}"))
    for path in sorted((REPO_ROOT / "msg" / "srv").glob("*.srv")):
        request, response = path.read_text().split("\n---\n")
        # Parsed as hodyn_msgs/msg/… (rosbags resolves names without a package against the
        # parent of the given name), registered under their service name.
        for part, text in (("Request", request), ("Response", response)):
            parsed = get_types_from_msg(text, f"hodyn_msgs/msg/{path.stem}_{part}")
            types[f"hodyn_msgs/srv/{path.stem}_{part}"] = parsed[f"hodyn_msgs/msg/{path.stem}_{part}"]
    store.register(types)
    return store


def plain(value):
    """A rosbags message as plain Python values, for exact comparison."""
    if hasattr(value, "__dataclass_fields__"):
        return {name: plain(getattr(value, name)) for name in value.__dataclass_fields__ if name != "__msgtype__"}
    if hasattr(value, "tolist"):
        return value.tolist()
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return value


def liveliness_keys(session, domain: int) -> list[str]:
    """The keys of every liveliness token on the domain (rmw_zenoh's graph)."""
    replies = session.liveliness().get(f"@ros2_lv/{domain}/**", timeout=2.0)
    return [str(reply.ok.key_expr) for reply in replies if reply.ok is not None]


def wait_until(predicate, timeout_s: float, step_s: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(step_s)
    return predicate()


def sdk_messages_dir(dest):
    """A message directory for zenoh-ros2-sdk (`<pkg>/msg/*.msg`, `<pkg>/srv/*.srv`): hodyn_msgs
    from msg/, and the two standard types they use from the share/ of the pinned ros-jazzy
    wheels (rosidl's own files). With every definition here the SDK never falls back to cloning
    its Git repositories."""
    for kind in ("msg", "srv"):
        shutil.copytree(REPO_ROOT / "msg" / kind, dest / "hodyn_msgs" / kind)
    for package, name in (("std_msgs", "Header"), ("builtin_interfaces", "Time")):
        (dest / package / "msg").mkdir(parents=True)
        shutil.copy(venv_prefix() / "share" / package / "msg" / f"{name}.msg", dest / package / "msg")
    return dest


def replay_outputs(hodyn_bin, record, out_dir, output: str = "joint_higher_derivatives") -> tuple[int, list[bytes]]:
    """`hodyn replay` of a live recording with the fanuc robot's URDF and reliable input (as the
    Zenoh tests run the node): the number of inputs the recording holds and the payloads of the
    replayed `output` topic."""
    from mcap.reader import make_reader

    replayed_path = out_dir / "replay.mcap"
    params_file = out_dir / "fanuc.params.yaml"
    params_file.write_text(
        f"/**:\n  ros__parameters:\n    robot_description_file: {FANUC_URDF}\n    input:\n      qos: reliable\n"
    )
    done = run_hodyn(
        hodyn_bin, "replay", str(record), "--out", str(replayed_path), "--config", str(params_file),
        "--expect", str(record),
    )
    assert done.returncode == 0, done.stderr[-3000:]
    recorded_inputs = 0
    with open(record, "rb") as f:
        for _, channel, _ in make_reader(f).iter_messages():
            recorded_inputs += channel.topic.endswith("joint_accelerations")
    payloads = []
    with open(replayed_path, "rb") as f:
        for _, channel, message in make_reader(f).iter_messages(log_time_order=False):
            if channel.topic.endswith(f"/{output}"):
                payloads.append(bytes(message.data))
    return recorded_inputs, payloads


@pytest.fixture
def router():
    """A router on 127.0.0.1 for one test, stopped after it."""
    r = Router()
    r.start()
    yield r
    r.stop()
