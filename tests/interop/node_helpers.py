"""Helpers of the live-node interop tests (test_node_*.py): start/stop `hodyn serve` as a
subprocess (always stopped in teardown), the fanuc-rotation samples, service calls with retry,
and reading MCAP output with an independent reader (mcap + rclpy's deserializer)."""

from __future__ import annotations

import importlib
import math
import os
import signal
import subprocess
import time
from pathlib import Path

from conftest import REPO_ROOT

# fanuc-rotation (DESIGN.md / src/synth.rs): joint j3, 0 → π rest to rest in 1.7 s, 51 intervals.
FANUC_DURATION_S = 1.7
FANUC_INTERVALS = 51
START_STAMP_NS = 1_767_225_600_000_000_000
FANUC_URDF = REPO_ROOT / "robots" / "fanuc_arm.urdf"


def fanuc_acceleration(t_s: float) -> float:
    """q'' of π·p(t/T), p = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷."""
    x = min(max(t_s / FANUC_DURATION_S, 0.0), 1.0)
    p2 = 420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5
    return math.pi * p2 / FANUC_DURATION_S**2


def fanuc_samples() -> list[tuple[int, float]]:
    """(stamp_ns, acceleration) of the 52 samples."""
    out = []
    for i in range(FANUC_INTERVALS + 1):
        t_s = i * FANUC_DURATION_S / FANUC_INTERVALS
        out.append((START_STAMP_NS + round(t_s * 1e9), fanuc_acceleration(t_s)))
    return out


class NodeProcess:
    """A running `hodyn serve`; stop() sends SIGINT (the node finishes its recording) and waits."""

    def __init__(self, hodyn_bin: Path, args: list[str], log_path: Path, env: dict):
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(
            [str(hodyn_bin), "serve", *args],
            stdout=self._log,
            stderr=subprocess.STDOUT,
            env=env,
            cwd=REPO_ROOT,
        )

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text()

    def stop(self, timeout_s: float = 10.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(timeout=timeout_s)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=5)
        self._log.close()
        return self.proc.returncode


def node_args(namespace: str, params: dict[str, str], extra: list[str] | None = None) -> list[str]:
    args = ["--ros-args", "-r", f"__ns:={namespace}"]
    for name, value in params.items():
        args += ["-p", f"{name}:={value}"]
    return args + (extra or [])


def node_env(**overrides: str) -> dict:
    env = dict(os.environ)
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    env.update(overrides)
    return env


def wait_for(predicate, timeout_s: float, executors=(), step_s: float = 0.05) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        for executor in executors:
            executor.spin_once(timeout_sec=step_s)
        if not executors:
            time.sleep(step_s)
    return predicate()


def call_with_retry(executor, client, request, attempts: int = 10, per_call_s: float = 1.5):
    """The first call right after discovery is sometimes lost (DESIGN.md §5): retry."""
    assert client.wait_for_service(timeout_sec=10.0), f"service {client.srv_name} not discovered"
    for _ in range(attempts):
        future = client.call_async(request)
        deadline = time.monotonic() + per_call_s
        while not future.done() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.02)
        if future.done() and future.result() is not None:
            return future.result()
        client.remove_pending_request(future)
    raise AssertionError(f"{client.srv_name}: no answer after {attempts} attempts")


def read_mcap(path: Path) -> dict[str, list]:
    """topic → decoded messages (rclpy's deserializer, types looked up by schema name)."""
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message

    def get_message(type_name: str):
        package, kind, name = type_name.split("/")
        return getattr(importlib.import_module(f"{package}.{kind}"), name)

    out: dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f)
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            msg_type = get_message(schema.name)
            out.setdefault(channel.topic, []).append(deserialize_message(message.data, msg_type))
    return out


def by_suffix(messages: dict[str, list], suffix: str) -> list:
    topics = [t for t in messages if t.rstrip("/").endswith(suffix)]
    assert len(topics) == 1, f"one topic ending in {suffix} expected, found {topics}"
    return messages[topics[0]]


def qos(depth: int, latched: bool = False):
    """Reliable keep-last `depth`; `latched`: transient local (as /robot_description is served)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )
