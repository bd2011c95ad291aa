"""Shared fixtures of the interop suite (run it with tests/interop/run.sh, which sets up the venv,
builds the binary and exports HODYN_BIN)."""

import gc
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

# Network rule (docs/testing.md), enforced here too so that a hand-run `pytest` under env.sh cannot
# start an rclpy participant that discovers beyond this machine. Must precede any rclpy import.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_DOMAIN_ID", str(os.getpid() % 100 + 1))

INTEROP_DIR = Path(__file__).resolve().parent
REPO_ROOT = INTEROP_DIR.parent.parent


def venv_prefix() -> Path:
    """The venv prefix: where the ros-jazzy wheels and hodyn_msgs are installed (AMENT_PREFIX_PATH)."""
    return Path(sys.prefix)


def site_packages() -> Path:
    return venv_prefix() / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages"


def example_robot_data_dir() -> Path:
    """Robot descriptions of the PyPI package example-robot-data (a cmeel package: no Python module)."""
    robots = site_packages() / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
    if not robots.is_dir():
        raise FileNotFoundError(f"example-robot-data robots not found at {robots} (run tests/interop/setup.sh)")
    return robots


@pytest.fixture(scope="session")
def robots_dir() -> Path:
    return example_robot_data_dir()


@pytest.fixture(scope="session")
def hodyn_bin() -> Path:
    """The hodyn binary that run.sh built (HODYN_BIN). Missing → the test errors, never skips."""
    value = os.environ.get("HODYN_BIN")
    if not value:
        raise RuntimeError("HODYN_BIN is not set: run the suite with tests/interop/run.sh")
    path = Path(value)
    if not os.access(path, os.X_OK):
        raise RuntimeError(f"HODYN_BIN={path} is not an executable file")
    return path


def run_hodyn(hodyn_bin: Path, *args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run(
        [str(hodyn_bin), *args], capture_output=True, text=True, timeout=timeout, check=False
    )


def hodyn_json(hodyn_bin: Path, *args: str) -> dict:
    done = run_hodyn(hodyn_bin, *args)
    if done.returncode != 0:
        raise AssertionError(
            f"hodyn {' '.join(args)} exited {done.returncode}: {done.stderr.strip()[:2000]}"
        )
    try:
        return json.loads(done.stdout)
    except json.JSONDecodeError as err:
        raise AssertionError(f"hodyn {' '.join(args)} printed no JSON ({err}): {done.stdout[:500]!r}") from err


@pytest.fixture
def rclpy_contexts():
    """Factory of fresh rclpy contexts (each its own DDS participant: Fast DDS, localhost-only
    discovery, this run's ROS_DOMAIN_ID), all shut down after the test."""
    import rclpy
    from rclpy.context import Context

    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    made = []

    def make() -> Context:
        context = Context()
        rclpy.init(context=context)
        made.append(context)
        return context

    yield make
    # Shutting a context down does not end its DDS participant: rclpy destroys a node's rmw
    # handles (and the participant with the last of them) only in destroy_node() or when the
    # Node is collected, and the tests' nodes sit in reference cycles (subscription callbacks
    # that capture their owner). Such a participant outlives its test and keeps serving its
    # latched samples on this domain: test_faults' /robot_description (two_tr.urdf) reached the
    # spline-only /robot_b node of test_node_namespaces, which then rejected every j3 sample.
    # So destroy every node of these contexts (gc finds them wherever the test left them).
    from rclpy.node import Node

    gc.collect()
    for obj in gc.get_objects():
        if isinstance(obj, Node) and any(obj.context is context for context in made):
            obj.destroy_node()
    for context in made:
        context.try_shutdown()
        context.destroy()


def spin_until(executors, done, timeout_s: float, step_s: float = 0.02, every=None) -> bool:
    """Spin the executors until done() or timeout_s (monotonic) elapses; call every() (e.g. a
    publish) before each round. Returns done()."""
    import time

    deadline = time.monotonic() + timeout_s
    while not done() and time.monotonic() < deadline:
        if every is not None:
            every()
        for executor in executors:
            executor.spin_once(timeout_sec=step_s)
    return done()
