"""Helpers of the live-node interop tests (test_node_*.py): start/stop `hodyn serve` as a
subprocess (always stopped in teardown), the fanuc-rotation samples, service calls with retry,
warm-up before a measured sequence ("prime until seen", see below), and reading MCAP output with
an independent reader (mcap + rclpy's deserializer)."""

from __future__ import annotations

import importlib
import math
import os
import signal
import subprocess
import time
from pathlib import Path

from conftest import REPO_ROOT

# fanuc-rotation (src/synth.rs): joint j3, 0 → π rest to rest in 1.7 s, 51 intervals.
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
    """A running `hodyn serve`; stop() sends SIGINT (the node finishes its recording) and waits.
    With started=False it starts at start(): a test can create its rclpy peer first and then
    hand the node to a helper that starts it (see DISCOVERY_TIMEOUT_S)."""

    def __init__(self, hodyn_bin: Path, args: list[str], log_path: Path, env: dict, started: bool = True):
        self.log_path = log_path
        self._log = open(log_path, "w")
        self._command = [str(hodyn_bin), "serve", *args]
        self._env = env
        self.proc = None
        if started:
            self.start()

    def start(self) -> None:
        assert self.proc is None, "started twice"
        self.proc = subprocess.Popen(
            self._command, stdout=self._log, stderr=subprocess.STDOUT, env=self._env, cwd=REPO_ROOT
        )

    def log(self) -> str:
        self._log.flush()
        return self.log_path.read_text()

    def log_tail(self, lines: int = 25) -> str:
        """The last `lines` lines of the log, without RustDDS's own info lines (which would
        otherwise fill a failure message at RUST_LOG=info), after the node's state."""
        kept = [line for line in self.log().splitlines() if not (" rustdds::" in line and " INFO " in line)]
        if self.proc is None:
            alive = "not started"
        else:
            alive = "running" if self.proc.poll() is None else f"exited {self.proc.returncode}"
        return f"[{alive}] " + "\n".join(kept[-lines:])

    def stop(self, timeout_s: float = 10.0) -> int | None:
        """The exit status; None if the node was never started."""
        if self.proc is None:
            return None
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


# Discovery on loopback (docs/testing.md: no multicast, unicast announcements to 127.0.0.1 only).
# RustDDS 0.15 announces its participant (SPDP) 100 ms after it starts and then only every 10 s
# (SPDP_PUBLISH_PERIOD in rustdds/src/discovery/discovery.rs); when it first hears a new
# participant it answers once, 10 ms later. Fast DDS announces 5 times in its first ~0.5 s,
# then every few seconds. So a test creates its rclpy peer and all the peer's endpoints BEFORE it
# starts the nodes: each node's first announcement then reaches a participant that already
# listens, and the peer's own announcements reach the nodes as soon as they listen. A peer that
# comes up after the nodes misses their first announcement and depends on the one-shot answer;
# when that is lost on a loaded machine the next chance is the nodes' periodic announcement, 10 s
# after their start.
# The deadline covers one lost exchange: two RustDDS announcement periods (20 s) plus 5 s for
# endpoint discovery (SEDP). Two nodes start one after the other (start_in_turn says why: stops
# 11 and 12 failed so, not for a lost exchange).
DISCOVERY_TIMEOUT_S = 25.0


def wait_discovered(status, executors, nodes: dict, timeout_s: float = DISCOVERY_TIMEOUT_S) -> float:
    """Spins until every count in status() (a dict: endpoint description → match count) is ≥ 1;
    returns the seconds it took, or fails naming the unmatched endpoints, with each node's state
    and log tail (nodes: name → NodeProcess)."""
    started = time.monotonic()
    if wait_for(lambda: all(n >= 1 for n in status().values()), timeout_s, executors):
        return time.monotonic() - started
    unmatched = sorted(name for name, n in status().items() if n < 1)
    tails = "\n".join(f"--- {name}: {proc.log_tail()}" for name, proc in nodes.items())
    raise AssertionError(f"not matched after {timeout_s} s: {unmatched}\n{peer_graph(executors)}\n{tails}")


def peer_graph(executors) -> str:
    """What the rclpy peer's graph holds (the nodes and topics it knows, its own included), for a
    failure message: tells a peer that saw nothing of a node from one that saw part of it."""
    lines = []
    for executor in executors:
        for node in executor.get_nodes():
            known = sorted(f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces())
            topics = sorted(topic for topic, _ in node.get_topic_names_and_types())
            lines.append(f"--- graph of {node.get_name()}: nodes {known}; topics {topics}")
    return "\n".join(lines)


def start_in_turn(nodes: dict, status_of, executors) -> float:
    """Starts the nodes (name → NodeProcess, not started yet) one after another, each once the
    peer has matched every endpoint of the ones before (status_of(name): that node's endpoint
    description → match count, as for wait_discovered); returns the seconds from the first start
    to the last match. Why not all at once: two RustDDS participants that appear in the same
    instant before a Fast DDS 2.14 peer sometimes leave it with their SEDP data acknowledged but
    their endpoints never reported (a known limitation, README "Known limitations"), which would
    fail the test for a reason not its own."""
    started = time.monotonic()
    for name, proc in nodes.items():
        proc.start()
        wait_discovered(lambda name=name: status_of(name), executors, {name: proc})
    return time.monotonic() - started


def call_with_retry(executor, client, request, attempts: int = 10, per_call_s: float = 1.5):
    """The first call right after discovery is sometimes lost (docs/reliability.md): retry."""
    assert client.wait_for_service(timeout_sec=10.0), f"service {client.srv_name} not discovered"
    return retry_future(
        executor, lambda: client.call_async(request), client.srv_name, attempts, per_call_s, client.remove_pending_request
    )


def retry_future(executor, start, what: str, attempts: int = 10, per_call_s: float = 1.5, abandon=None):
    """An rclpy call that returns a Future (start(), e.g. a client's call_async or an
    AsyncParameterClient method), retried as docs/reliability.md says; abandon(future) (if given)
    drops an unanswered attempt. The result, or AssertionError naming `what`."""
    pending = []

    def send(_attempt: int) -> None:
        if pending and abandon is not None and not pending[-1].done():
            abandon(pending[-1])
        pending.append(start())

    def poll(_attempt: int):
        executor.spin_once(timeout_sec=0.02)
        future = pending[-1]
        return future.result() if future.done() else None

    try:
        return retry_request(send, poll, attempts, per_call_s, what)
    finally:
        if pending and abandon is not None and not pending[-1].done():
            abandon(pending[-1])


def retry_request(send, poll, attempts: int = 10, per_call_s: float = 1.5, what: str = "request"):
    """Any DDS stack's request/reply with the retry of docs/reliability.md (the first request right
    after discovery is sometimes lost): send(attempt) sends request number attempt (0, 1, …);
    poll(attempt) returns its reply or None (and does the spinning or sleeping). Each attempt
    waits per_call_s; no answer after `attempts` → AssertionError naming `what`."""
    for attempt in range(attempts):
        send(attempt)
        deadline = time.monotonic() + per_call_s
        while time.monotonic() < deadline:
            reply = poll(attempt)
            if reply is not None:
                return reply
    raise AssertionError(f"{what}: no answer after {attempts} attempts of {per_call_s} s")


# --- Prime until seen -----------------------------------------------------------------------
# A match seen on our side only (rclpy's publisher.get_subscription_count(), count_publishers(),
# cyclonedds' matched lists) says nothing about the node's side: its reader may not have matched
# our writer yet (a best-effort sample, or one a keep-last writer already dropped, is then gone
# for good), and its volatile output writers may not have matched our readers (their first
# outputs never reach us). The proof that both directions work is an output that arrived: so a
# test first publishes warm-up samples (all-zero accelerations) until the outputs it watches have
# each been seen, then its measured sequence. The warm-up lies in an earlier stamp range, more
# than input.max_gap before the measured one: the node finishes the warm-up fit there and starts
# the measured one afresh (a gap restart, counted in /diagnostics `gap_restarts`), carrying q, q'
# of the warm-up fit's last knot, which is the zero initial state again (the interpolating fit of
# all-zero accelerations from rest is exactly zero, checked in test_node_rclpy; with
# spline.smoothing on, λ would be chosen on the warm-up instead: no test here does). Outputs of the warm-up are told apart by their stamps
# (`measured`); a test that replays the node's recording replays the warm-up too.
WARMUP_LEAD_NS = 60_000_000_000  # the warm-up starts 60 s of stamp time before the measured start
WARMUP_PERIOD_NS = 20_000_000  # 50 Hz, well within any max_gap used here
WARMUP_GAP_NS = 10_000_000_000  # at least this much before the measured start (> input.max_gap)


def warmup_stamp_ns(measured_start_ns: int, k: int) -> int:
    """Stamp of warm-up sample k before a measured sequence starting at measured_start_ns."""
    stamp_ns = measured_start_ns - WARMUP_LEAD_NS + k * WARMUP_PERIOD_NS
    assert stamp_ns <= measured_start_ns - WARMUP_GAP_NS, f"warm-up sample {k} too close to the measured stream"
    return stamp_ns


def prime_until_seen(publish, seen, executors=(), timeout_s: float = 30.0, period_s: float = 0.05, status=None) -> int:
    """Publishes warm-up sample k = 0, 1, … (publish(k)) every period_s of wall time, spinning
    the executors in between, until seen() — or fails after timeout_s with status() in the
    message. Returns how many warm-up samples were published (every one of them, when the
    input is reliable, is processed by the node)."""
    deadline = time.monotonic() + timeout_s
    published = 0
    while time.monotonic() < deadline:
        if seen():
            return published
        publish(published)
        published += 1
        spin_for(executors, period_s)
    if seen():
        return published
    detail = status() if status is not None else ""
    raise AssertionError(
        f"warm-up: {published} samples over {timeout_s} s and the node's outputs were not seen: {detail}"
    )


def spin_for(executors, seconds: float, step_s: float = 0.01) -> None:
    """Spins the executors (or sleeps, without any) for `seconds` of wall time."""
    deadline = time.monotonic() + seconds
    while True:
        left = deadline - time.monotonic()
        if left <= 0:
            return
        if not executors:
            time.sleep(min(step_s, left))
        for executor in executors:
            executor.spin_once(timeout_sec=min(step_s, max(left, 0.0)))


def header_stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def measured(messages, start_ns: int) -> list:
    """The messages stamped at or after start_ns (the warm-up's outputs are stamped before)."""
    return [m for m in messages if header_stamp_ns(m) >= start_ns]


def zero_sample(stamp_ns: int, joints: list[str], frame_id: str = ""):
    """An rclpy JointAccelerations with all-zero accelerations (a warm-up sample)."""
    from hodyn_msgs.msg import JointAccelerations

    msg = JointAccelerations()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = frame_id
    msg.name = list(joints)
    msg.acceleration = [0.0] * len(joints)
    return msg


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
