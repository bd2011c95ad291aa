"""Faults of a live `hodyn serve` (docs/reliability.md), with real
processes: an rclpy publisher (its own DDS participant), the node as a subprocess, and the
recording read afterwards by hodyn (`hodyn recover`) and by the independent Python readers
(`mcap`, `rosbags`).

- SIGKILL mid-run: ≤ 200 ms of input lost (the bound; the recorder flushes every 100 ms),
  the recorded inputs are exactly a prefix of what was published, `hodyn recover` makes the file
  whole (complete for hodyn's reader, summary present for mcap, every message in both readers).
- SIGTERM / SIGINT: exit 0, the file is finished (summary + footer, no recovery needed) and holds
  every input and every output.
- A read-only and a full recording path (tmpfs mounts in a private mount namespace, made by the
  test; as root): the recording stops with an error in /diagnostics and the log, outputs continue.
- The input publisher's participant goes away and a new one comes back after a gap > input.max_gap:
  the gap rule restarts the fit (diagnostics count it), and the outputs after the return equal a
  fresh fit of the returned samples started from the carried q, q' (`hodyn replay`).
- robot_description (in the node's namespace) changing while running: applied from the next sample (efforts and energies
  from then on equal a replay with the new model, before it with the old one); a description whose
  joints do not match is rejected with a reason naming them and the old model stays.

Every test sends its measured samples only after the node's outputs have reached the peer
(node_helpers: prime until seen), so no first output or input is lost to a half-made match.

Figures (data lost at SIGKILL, …) are printed; run with `-s` to see them
(`tests/interop/run.sh -k faults -s`)."""

from __future__ import annotations

import gc
import math
import os
import re
import shutil
import signal
import subprocess
import time
from pathlib import Path

import pytest

from conftest import REPO_ROOT, run_hodyn
from node_helpers import (
    DISCOVERY_TIMEOUT_S,
    FANUC_URDF,
    START_STAMP_NS,
    by_suffix,
    fanuc_samples,
    measured,
    node_args,
    node_env,
    NodeProcess,
    prime_until_seen,
    qos,
    read_mcap,
    wait_discovered,
    wait_for,
    warmup_stamp_ns,
)

# The recorder's bound (docs/reliability.md): a SIGKILL loses at most this much of the input.
MAX_LOSS_MS = 200.0
LAG_SAMPLES = 1  # the default spline.lag_samples: outputs trail the input by one sample


def sample(stamp_ns: int, acceleration: float, joint: str = "j3"):
    from hodyn_msgs.msg import JointAccelerations

    msg = JointAccelerations()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.name = [joint]
    msg.acceleration = [acceleration]
    return msg


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def fields(msg):
    """A message as plain Python values (recursively), for exact comparison."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: fields(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if hasattr(msg, "tolist"):
        return msg.tolist()
    if isinstance(msg, (list, tuple)):
        return [fields(v) for v in msg]
    return msg


# Every participant a test opened, closed at its end: a participant left behind keeps its DDS
# participant id (ports) and its announcements, and later tests' nodes in this process then
# discover their peers late or not at all.
_OPEN_PARTICIPANTS: list = []


@pytest.fixture(autouse=True)
def _close_participants():
    yield
    while _OPEN_PARTICIPANTS:
        _OPEN_PARTICIPANTS.pop().close()
    gc.collect()


def new_context():
    """A fresh rclpy context (its own DDS participant), as conftest's rclpy_contexts makes them,
    but closed completely by this module (see close_participant)."""
    import rclpy
    from rclpy.context import Context

    assert os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    context = Context()
    rclpy.init(context=context)
    return context


def close_participant(executor, node, context):
    """Node, then context, then the context's handle (rmw: the DDS participant itself)."""
    executor.shutdown()
    node.destroy_node()
    context.try_shutdown()
    context.destroy()


class Peer:
    """An rclpy participant with subscribers on the node's outputs and /diagnostics."""

    def __init__(self, ns: str, name: str):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from hodyn_msgs.msg import AccelerationEnergies, HigherOrderTorques, JointHigherDerivatives
        from rclpy.executors import SingleThreadedExecutor

        self.ns = ns
        self.context = new_context()
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.got = {"derivs": [], "energies": [], "torques": []}
        self.diagnostics = []
        for key, msg_type, topic in [
            ("derivs", JointHigherDerivatives, "joint_higher_derivatives"),
            ("energies", AccelerationEnergies, "acceleration_energies"),
            ("torques", HigherOrderTorques, "higher_order_torques"),
        ]:
            self.node.create_subscription(msg_type, f"{ns}/{topic}", lambda m, k=key: self.got[k].append(m), qos(5000))
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, qos(100))
        self.closed = False
        _OPEN_PARTICIPANTS.append(self)

    def close(self):
        if not self.closed:
            self.closed = True
            close_participant(self.executor, self.node, self.context)

    def prime(self, node, pub: "Publisher", measured_start_ns: int) -> list[tuple[int, float]]:
        """Warm-up (node_helpers: prime until seen) before a measured stream starting at
        measured_start_ns: zero samples from `pub` until every output this peer watches has
        arrived, i.e. the node's reader has matched `pub` and its writers have matched this
        peer's readers (a match seen on our side says neither). Returns the (stamp, acceleration)
        pairs sent (all recorded by the node: the input is reliable)."""
        sent: list[tuple[int, float]] = []

        def publish(k: int) -> None:
            sent.append((warmup_stamp_ns(measured_start_ns, k), 0.0))
            pub.publish(sample(*sent[-1]))

        prime_until_seen(
            publish,
            lambda: all(self.got.values()),
            [self.executor, pub.executor],
            status=lambda: ({k: len(v) for k, v in self.got.items()}, node.log()[-2000:]),
        )
        return sent

    def spin(self, seconds: float):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.01)

    def node_status(self) -> list[dict]:
        """The node's 1 Hz wall-clock status entries (key → value), oldest first."""
        out = []
        for array in self.diagnostics:
            for status in array.status:
                if status.name == f"hodyn: node {self.ns}/hodyn":
                    entry = {kv.key: kv.value for kv in status.values}
                    entry["_level"] = int.from_bytes(status.level, "little") if isinstance(status.level, bytes) else int(status.level)
                    entry["_message"] = status.message
                    out.append(entry)
        return out

    def pipeline_value(self, key: str) -> list[str]:
        """Every value of `key` in the pipeline's counters (any status that carries it)."""
        return [kv.value for array in self.diagnostics for s in array.status for kv in s.values if kv.key == key]


class Publisher:
    """A publisher of joint accelerations in its own participant (a sensor driver process)."""

    def __init__(self, topic: str, name: str):
        import rclpy
        from hodyn_msgs.msg import JointAccelerations
        from rclpy.executors import SingleThreadedExecutor

        self.context = new_context()
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.publisher = self.node.create_publisher(JointAccelerations, topic, qos(1000))
        self.closed = False
        _OPEN_PARTICIPANTS.append(self)

    def matched(self) -> bool:
        return self.publisher.get_subscription_count() >= 1

    def publish(self, msg):
        self.publisher.publish(msg)

    def close(self):
        """The participant leaves (as when the driver process exits)."""
        if not self.closed:
            self.closed = True
            close_participant(self.executor, self.node, self.context)


class WrappedNode(NodeProcess):
    """`hodyn serve` started through a command prefix (e.g. a private mount namespace) that
    execs it, so signals still reach the node itself."""

    def __init__(self, prefix: list[str], hodyn_bin: Path, args: list[str], log_path: Path, env: dict):
        self.log_path = log_path
        self._log = open(log_path, "w")
        self.proc = subprocess.Popen(
            [*prefix, str(hodyn_bin), "serve", *args], stdout=self._log, stderr=subprocess.STDOUT, env=env, cwd=REPO_ROOT
        )


def connect(node, ns: str, name: str, measured_start_ns: int) -> tuple[Peer, Publisher, list[tuple[int, float]]]:
    """A peer and a publisher, matched with the node both ways (bounded waits), and the warm-up
    samples sent to prove it (Peer.prime) before a measured stream from measured_start_ns."""
    peer = Peer(ns, f"{name}_peer")
    pub = Publisher(f"{ns}/joint_accelerations", f"{name}_driver")
    if node.proc is None:
        node.start()
    wait_discovered(
        lambda: {
            f"{ns}/joint_accelerations subscribers": pub.publisher.get_subscription_count(),
            f"{ns}/higher_order_torques publishers": peer.node.count_publishers(f"{ns}/higher_order_torques"),
        },
        [pub.executor, peer.executor],
        {ns: node},
    )
    warmup = peer.prime(node, pub, measured_start_ns)
    return peer, pub, warmup


def new_node(hodyn_bin, tmp_path: Path, ns: str, params: dict[str, str], prefix: list[str] | None = None):
    args = node_args(ns, {"input.qos": "reliable", **params})
    log_path = tmp_path / f"{ns.strip('/')}.log"
    if prefix is None:
        # Started by the test once its peer and publisher are up (node_helpers: DISCOVERY_TIMEOUT_S).
        return NodeProcess(hodyn_bin, args, log_path, node_env(), started=False)
    return WrappedNode(prefix, hodyn_bin, args, log_path, node_env())


def replay_params(tmp_path: Path, name: str, urdf: Path | None, extra: str = "") -> Path:
    """A params file with what the live node was given (the rest are defaults on both sides)."""
    path = tmp_path / f"{name}.params.yaml"
    text = "/**:\n  ros__parameters:\n    input:\n      qos: reliable\n"
    if urdf is not None:
        text += f"    robot_description_file: {urdf}\n"
    path.write_text(text + extra)
    return path


def replay(hodyn_bin, bag: Path, params: Path, out: Path) -> dict[str, list]:
    done = run_hodyn(hodyn_bin, "replay", str(bag), "--out", str(out), "--config", str(params))
    assert done.returncode == 0, done.stderr[-3000:]
    return read_mcap(out)


def recover_report(hodyn_bin, src: Path, dst: Path) -> tuple[int, str]:
    """`hodyn recover`: (messages, its report line)."""
    done = run_hodyn(hodyn_bin, "recover", str(src), str(dst))
    assert done.returncode == 0, done.stderr[-2000:]
    match = re.search(r"recovered (\d+) messages", done.stdout)
    assert match, done.stdout
    return int(match.group(1)), done.stdout.strip()


def mcap_summary_and_count(path: Path) -> tuple[bool, int]:
    """(summary section present, messages) as the Python mcap reader sees the file."""
    from mcap.reader import make_reader

    with path.open("rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        count = sum(1 for _ in reader.iter_messages(log_time_order=False))
    return summary is not None, count


def rosbags_count(path: Path) -> int:
    from rosbags.rosbag2 import Reader

    with Reader(path) as reader:
        return sum(1 for _ in reader.messages())


# --- SIGKILL ---------------------------------------------------------------------------------


@pytest.mark.parametrize("kill_phase_ms", [0, 37, 71])
def test_sigkill_loses_at_most_200_ms_and_recover_makes_the_file_whole(
    hodyn_bin, tmp_path, kill_phase_ms
):
    ns = f"/fkill{kill_phase_ms}"
    record = tmp_path / "killed.mcap"
    node = new_node(hodyn_bin, tmp_path, ns, {"robot_description_file": str(FANUC_URDF), "record.path": str(record)})
    try:
        peer = Peer(ns, "kill_peer")
        pub = Publisher(f"{ns}/joint_accelerations", "kill_driver")
        node.start()
        assert wait_for(pub.matched, DISCOVERY_TIMEOUT_S, [pub.executor]), node.log()[-2000:]
        # 500 Hz, stamps = wall clock at publish: the loss is measured in the data's own time.
        # pub.matched() is our side's view only: a sample the node's reader missed before it
        # matched would be repaired only at the writer's next heartbeat, and the reliable reader
        # holds back everything after it until then, possibly past the kill. So the run's clock
        # starts when the first output has come back (prime until seen, here on the stream itself:
        # nothing below compares outputs), bounded by prime_s.
        published: list[tuple[int, float]] = []
        period_s = 0.002
        run_s = 1.5 + kill_phase_ms / 1000.0
        prime_s = 20.0
        primed_at = None
        begun = time.monotonic()
        next_t = begun
        while primed_at is None or time.monotonic() - primed_at < run_s:
            now_ns = time.time_ns()
            acceleration = 3.0 * math.sin(2.0 * (now_ns % 10**10) / 1e9)
            pub.publish(sample(now_ns, acceleration))
            published.append((now_ns, acceleration))
            if primed_at is None:
                peer.executor.spin_once(timeout_sec=0)
                if peer.got["torques"]:
                    primed_at = time.monotonic()
                else:
                    assert time.monotonic() - begun < prime_s, (
                        f"no output within {prime_s} s of publishing; log:\n{node.log()[-2000:]}"
                    )
            next_t += period_s
            time.sleep(max(0.0, next_t - time.monotonic()))
        kill_ns = time.time_ns()
        os.kill(node.proc.pid, signal.SIGKILL)
        node.proc.wait(timeout=5)
        assert node.proc.returncode == -signal.SIGKILL
    finally:
        node.stop()

    # The file was not finished: `hodyn recover` salvages every complete message.
    whole = tmp_path / "whole.mcap"
    recovered, report = recover_report(hodyn_bin, record, whole)
    assert "the input was complete" not in report, report
    # The recovered file is complete for hodyn's own reader ...
    again, report_again = recover_report(hodyn_bin, whole, tmp_path / "again.mcap")
    assert again == recovered and "the input was complete" in report_again, report_again
    # ... and for the independent readers: summary present, every message readable.
    has_summary, by_mcap = mcap_summary_and_count(whole)
    assert has_summary and by_mcap == recovered
    assert rosbags_count(whole) == recovered

    messages = read_mcap(whole)
    inputs = [(stamp_ns(m), m.acceleration[0]) for m in by_suffix(messages, "joint_accelerations")]
    assert inputs, "nothing recorded before the kill"
    # No holes: the recorded inputs are exactly the first len(inputs) published samples.
    assert inputs == published[: len(inputs)]
    lost_ms = (published[-1][0] - inputs[-1][0]) / 1e6
    since_kill_ms = (kill_ns - inputs[-1][0]) / 1e6
    outputs = len(by_suffix(messages, "higher_order_torques"))
    print(
        f"\nSIGKILL (phase {kill_phase_ms} ms): published {len(published)}, recorded {len(inputs)} inputs "
        f"+ {outputs} torque outputs; data lost {lost_ms:.1f} ms of input "
        f"({len(published) - len(inputs)} samples), last recorded stamp {since_kill_ms:.1f} ms before the kill"
    )
    assert outputs >= len(inputs) - LAG_SAMPLES - 1, "outputs are recorded along with the inputs"
    assert lost_ms <= MAX_LOSS_MS, f"{lost_ms:.1f} ms of input lost at SIGKILL (bound {MAX_LOSS_MS} ms)"


# --- SIGTERM / SIGINT ------------------------------------------------------------------------


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGINT], ids=["by_sigterm", "by_sigint"])
def test_sigterm_and_sigint_finish_the_file_with_nothing_lost(hodyn_bin, tmp_path, signum):
    ns = f"/fterm_{signal.Signals(signum).name.lower()}"
    record = tmp_path / "clean.mcap"
    node = new_node(hodyn_bin, tmp_path, ns, {"robot_description_file": str(FANUC_URDF), "record.path": str(record)})
    try:
        peer, pub, warmup = connect(node, ns, "term", START_STAMP_NS)
        samples = fanuc_samples()
        for stamp, acceleration in samples:
            pub.publish(sample(stamp, acceleration))
            peer.executor.spin_once(timeout_sec=0.005)
        expected_live = len(samples) - LAG_SAMPLES
        assert wait_for(
            lambda: len(measured(peer.got["torques"], START_STAMP_NS)) >= expected_live, 10.0, [peer.executor]
        ), {k: len(measured(v, START_STAMP_NS)) for k, v in peer.got.items()}
        node.proc.send_signal(signum)
        code = node.proc.wait(timeout=15)
        peer.spin(0.3)
        log = node.log()
    finally:
        node.stop()
    assert code == 0, log[-3000:]
    assert f"{len(warmup) + len(samples)} samples received" in log, log[-2000:]

    # Finished: hodyn's reader finds no truncation, mcap finds the summary; both read everything.
    recorded, report = recover_report(hodyn_bin, record, tmp_path / "copy.mcap")
    assert "the input was complete" in report, report
    has_summary, by_mcap = mcap_summary_and_count(record)
    assert has_summary and by_mcap == recorded == rosbags_count(record)
    with record.open("rb") as f:
        data = f.read()
    assert data.endswith(b"\x89MCAP0\r\n"), "the footer's end magic is there"

    messages = read_mcap(record)
    inputs = [(stamp_ns(m), m.acceleration[0]) for m in by_suffix(messages, "joint_accelerations")]
    assert inputs == warmup + samples, "every input the node received is in the file"
    # Outputs too: one per sample of each kind (the last ones emitted at shutdown), the ones the
    # peer received among them unchanged (compared on the measured samples' outputs: the live
    # warm-up outputs begin wherever the peer's readers matched).
    for key, topic in [("derivs", "joint_higher_derivatives"), ("energies", "acceleration_energies"), ("torques", "higher_order_torques")]:
        in_file = by_suffix(messages, topic)
        assert len(in_file) == len(warmup) + len(samples), (topic, len(in_file))
        in_file = measured(in_file, START_STAMP_NS)
        live = measured(peer.got[key], START_STAMP_NS)
        assert len(live) >= len(samples) - LAG_SAMPLES, (topic, len(live))
        assert [fields(m) for m in live] == [fields(m) for m in in_file[: len(live)]], topic
    assert len(by_suffix(messages, "estimated_joint_states")) == len(warmup) + len(samples)
    print(f"\n{signal.Signals(signum).name}: exit 0, {recorded} messages, {len(samples)} inputs, finished file")


# --- Unwritable and full recording paths -------------------------------------------------------


def mount_namespace_wrapper(mount_point: Path, options: str) -> list[str]:
    """A command prefix that runs the node in a private mount namespace with a tmpfs of
    `options` on `mount_point` (invisible outside). Needs root (CI runs the suite as root):
    anything else fails the test with the reason, it is never skipped."""
    missing = [tool for tool in ("unshare", "mount") if shutil.which(tool) is None]
    assert not missing, f"this fault test needs {missing} (util-linux) to make a size-limited file system"
    assert os.geteuid() == 0, (
        "this fault test makes a size-limited tmpfs in a private mount namespace and needs root "
        "(CI runs the interop suite as root)"
    )
    mount_point.mkdir(parents=True, exist_ok=True)
    script = 'mount -t tmpfs -o "$1" hodyn-fault "$2" && shift 2 && exec "$@"'
    probe = subprocess.run(
        ["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sh", options, str(mount_point), "true"],
        capture_output=True,
        text=True,
        timeout=10,
    )
    assert probe.returncode == 0, f"cannot mount a tmpfs ({options}) in a private mount namespace: {probe.stderr}"
    return ["unshare", "-m", "--propagation", "private", "sh", "-c", script, "sh", options, str(mount_point)]


def publish_and_check_outputs_continue(peer: Peer, pub: Publisher, start_ns: int, count: int, period_ns: int) -> int:
    """Publishes `count` samples; returns how many of their outputs (torques) the peer received."""
    before = len(peer.got["torques"])
    for i in range(count):
        t_ns = start_ns + i * period_ns
        pub.publish(sample(t_ns, 2.0 * math.sin(7.0 * i * period_ns / 1e9) + 0.3 * math.cos(131.0 * i)))
        peer.executor.spin_once(timeout_sec=0.001)
        time.sleep(period_ns / 1e9)
    wait_for(lambda: len(peer.got["torques"]) - before >= count - LAG_SAMPLES, 10.0, [peer.executor])
    return len(peer.got["torques"]) - before


@pytest.mark.parametrize("case", ["read-only", "full"])
def test_unwritable_or_full_recording_path_stops_recording_not_outputs(hodyn_bin, tmp_path, case):
    ns = f"/fdisk_{case.replace('-', '_')}"
    mount_point = tmp_path / "disk"
    options = "ro,size=64k" if case == "read-only" else "size=256k"
    wrap = mount_namespace_wrapper(mount_point, options)
    node = new_node(
        hodyn_bin,
        tmp_path,
        ns,
        {"robot_description_file": str(FANUC_URDF), "record.path": str(mount_point / "rec.mcap")},
        prefix=wrap,
    )
    try:
        t0 = time.time_ns()
        peer, pub, _ = connect(node, ns, "disk", t0)
        period_ns = 2_000_000  # 500 Hz
        # Until the node reports the recording error (full: when the 256 KiB are used up).
        sent = 0
        deadline = time.monotonic() + 30.0
        while time.monotonic() < deadline and not any("recording_error" in s for s in peer.node_status()):
            publish_and_check_outputs_continue(peer, pub, t0 + sent * period_ns, 250, period_ns)
            sent += 250
        statuses = [s for s in peer.node_status() if "recording_error" in s]
        assert statuses, f"no recording error on /diagnostics after {sent} samples; log:\n{node.log()[-3000:]}"
        failed = statuses[0]
        assert failed["_level"] == 2, failed  # ERROR
        assert "recording stopped" in failed["_message"], failed
        expected_cause = "Read-only file system" if case == "read-only" else "No space left on device"
        assert expected_cause in failed["recording_error"], failed
        recorded_at_error = int(failed["recorded"])
        # After the error: every new sample still gives its outputs.
        received_after = publish_and_check_outputs_continue(peer, pub, t0 + (sent + 50) * period_ns, 300, period_ns)
        assert received_after >= 300 - LAG_SAMPLES, f"outputs after the recording error: {received_after} of 300"
        peer.spin(1.2)
        last = peer.node_status()[-1]
        assert last["_level"] == 2 and int(last["recorded"]) == recorded_at_error, (failed, last)
        code = node.stop()
        log = node.log_path.read_text()
    finally:
        node.stop()
    assert log.count("recording stopped") >= 1 and expected_cause in log, log[-3000:]
    # Shutdown reports the failed recording (exit status 2, one line naming it).
    assert code == 2, (code, log[-2000:])
    print(
        f"\n{case} recording path: error reported after {sent} samples ({recorded_at_error} messages "
        f"recorded), {received_after}/300 outputs after it; exit status {code}"
    )


# --- The input publisher going away and coming back ---------------------------------------------


def test_publisher_gone_and_back_restarts_the_fit_via_the_gap_rule(hodyn_bin, tmp_path):
    ns = "/fgap"
    record = tmp_path / "gap.mcap"
    node = new_node(hodyn_bin, tmp_path, ns, {"robot_description_file": str(FANUC_URDF), "record.path": str(record)})
    period_ns = 10_000_000  # 100 Hz
    t0 = 1_767_225_600_000_000_000

    def accel(i: int) -> float:
        return 2.0 * math.sin(0.05 * i) + 0.5 * math.cos(0.11 * i)

    first = [(t0 + i * period_ns, accel(i)) for i in range(80)]
    try:
        peer = Peer(ns, "gap_peer")
        pub = Publisher(f"{ns}/joint_accelerations", "gap_driver")
        node.start()
        assert wait_for(pub.matched, DISCOVERY_TIMEOUT_S, [pub.executor]), node.log()[-2000:]
        peer.prime(node, pub, t0)
        for stamp, a in first:
            pub.publish(sample(stamp, a))
            peer.executor.spin_once(timeout_sec=0.002)
        assert wait_for(
            lambda: len(measured(peer.got["torques"], t0)) >= len(first) - LAG_SAMPLES, 10.0, [peer.executor]
        ), {k: len(measured(v, t0)) for k, v in peer.got.items()}
        # The driver goes away (its participant leaves) and a new one comes back 1.5 s later,
        # stamps continuing in real time: a gap of 1.5 s > input.max_gap (0.5 s default).
        pub.close()
        peer.spin(1.5)
        gap_ns = 1_500_000_000
        back_start = first[-1][0] + gap_ns
        second = [(back_start + i * period_ns, accel(200 + i)) for i in range(80)]
        pub2 = Publisher(f"{ns}/joint_accelerations", "gap_driver")
        # Our side's view of the match is enough here: pub2 and the node's reader are reliable,
        # pub2 keeps all 80 samples (keep last 1000), so what the node's reader misses before it
        # has matched pub2 is repaired (within a heartbeat period, well inside the wait below);
        # the peer's readers have been matched since the warm-up.
        assert wait_for(pub2.matched, DISCOVERY_TIMEOUT_S, [pub2.executor]), node.log()[-2000:]
        for stamp, a in second:
            pub2.publish(sample(stamp, a))
            peer.executor.spin_once(timeout_sec=0.002)
        total = len(first) + len(second)
        assert wait_for(
            lambda: len(measured(peer.got["torques"], t0)) >= total - LAG_SAMPLES, 20.0, [peer.executor]
        ), {k: len(measured(v, t0)) for k, v in peer.got.items()}
        peer.spin(1.2)  # a 1 Hz node status after the return
        code = node.stop()
        log = node.log_path.read_text()
    finally:
        node.stop()
    assert code == 0, log[-2000:]

    # Diagnostics: the pipeline counted two gap restarts (warm-up → first, and the return), and
    # no sample was rejected.
    restarts = peer.pipeline_value("gap_restarts")
    assert restarts and restarts[-1] == "2" and "3" not in restarts, restarts
    assert peer.node_status()[-1]["rejected"] == "0"

    derivs = {stamp_ns(m): m for m in measured(peer.got["derivs"], t0)}
    torques = {stamp_ns(m): m for m in measured(peer.got["torques"], t0)}
    assert sorted(derivs) == [s for s, _ in first + second][: len(derivs)]
    # The old fit was finished at the gap: its last knot's output exists, and the new fit starts
    # there with q, q' carried over.
    last_old = derivs[first[-1][0]]
    carried_q, carried_v = last_old.position[0], last_old.velocity[0]

    # A fresh fit of the returned samples alone, started from the carried state, gives exactly
    # the live outputs after the return (floats bit for bit).
    from mcap.reader import make_reader
    from mcap.writer import Writer

    back_only = tmp_path / "back_only.mcap"
    with record.open("rb") as src, back_only.open("wb") as dst:
        reader = make_reader(src)
        writer = Writer(dst)
        writer.start(profile="ros2", library="hodyn interop test")
        channel_ids = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            if not channel.topic.endswith("joint_accelerations") or message.log_time < back_start:
                continue
            if channel.id not in channel_ids:
                schema_id = writer.register_schema(schema.name, schema.encoding, schema.data)
                channel_ids[channel.id] = writer.register_channel(
                    channel.topic, channel.message_encoding, schema_id, dict(channel.metadata)
                )
            writer.add_message(channel_ids[channel.id], message.log_time, message.data, message.publish_time)
        writer.finish()
    params = replay_params(
        tmp_path,
        "fresh",
        FANUC_URDF,
        f"    initial:\n      position: [{carried_q!r}]\n      velocity: [{carried_v!r}]\n",
    )
    fresh = replay(hodyn_bin, back_only, params, tmp_path / "fresh.mcap")
    fresh_derivs = by_suffix(fresh, "joint_higher_derivatives")
    fresh_torques = by_suffix(fresh, "higher_order_torques")
    assert len(fresh_derivs) == len(second)
    compared = 0
    for want_d, want_t in zip(fresh_derivs, fresh_torques):
        key = stamp_ns(want_d)
        if key not in derivs:
            continue  # the last one, emitted at shutdown after the peer stopped listening
        assert fields(derivs[key]) == fields(want_d), key
        assert fields(torques[key]) == fields(want_t), key
        compared += 1
    assert compared >= len(second) - LAG_SAMPLES
    print(f"\npublisher gone for 1.5 s and back: 1 gap restart (after the warm-up's), {compared} outputs after the return equal a fresh fit")


# --- robot_description changing while running -------------------------------------------------


def heavier(urdf: str, factor: float) -> str:
    return re.sub(r'<mass value="([0-9.eE+-]+)"', lambda m: f'<mass value="{float(m.group(1)) * factor!r}"', urdf)


def test_robot_description_change_applies_at_the_next_sample_or_is_rejected(hodyn_bin, tmp_path):
    from std_msgs.msg import String

    ns = "/fdesc"
    record = tmp_path / "desc.mcap"
    node = new_node(
        hodyn_bin,
        tmp_path,
        ns,
        {"record.path": str(record)},
    )
    heavy_urdf = tmp_path / "fanuc_heavy.urdf"
    heavy_urdf.write_text(heavier(FANUC_URDF.read_text(), 2.0))
    samples = fanuc_samples()
    split_change, split_reject = 20, 35
    try:
        peer = Peer(ns, "desc_peer")
        # Relative to the node: robot_state_publisher in the same namespace publishes here.
        description = peer.node.create_publisher(String, f"{ns}/robot_description", qos(1, latched=True))
        description.publish(String(data=FANUC_URDF.read_text()))
        pub = Publisher(f"{ns}/joint_accelerations", "desc_driver")
        node.start()
        assert wait_for(lambda: pub.matched() and description.get_subscription_count() >= 1, DISCOVERY_TIMEOUT_S, [pub.executor, peer.executor])
        assert wait_for(lambda: f"robot model from {ns}/robot_description" in node.log(), 10.0, [peer.executor]), node.log()
        warmup = peer.prime(node, pub, START_STAMP_NS)

        def send(part):
            for stamp, a in part:
                pub.publish(sample(stamp, a))
                peer.executor.spin_once(timeout_sec=0.005)

        def live_count() -> int:
            return len(measured(peer.got["torques"], START_STAMP_NS))

        send(samples[:split_change])
        assert wait_for(lambda: live_count() >= split_change - LAG_SAMPLES, 10.0, [peer.executor])
        # robot_state_publisher republishes the latched description: a heavier arm.
        description.publish(String(data=heavy_urdf.read_text()))
        assert wait_for(lambda: "robot model changed" in node.log(), 10.0, [peer.executor]), node.log()[-2000:]
        send(samples[split_change:split_reject])
        assert wait_for(lambda: live_count() >= split_reject - LAG_SAMPLES, 10.0, [peer.executor])
        # A description of another robot (joints q1, q2, q3, not j3): rejected, the model stays.
        description.publish(String(data=(REPO_ROOT / "robots" / "two_tr.urdf").read_text()))
        assert wait_for(lambda: "rejected" in node.log(), 10.0, [peer.executor]), node.log()[-2000:]
        send(samples[split_reject:])
        assert wait_for(lambda: live_count() >= len(samples) - LAG_SAMPLES, 10.0, [peer.executor])
        peer.spin(1.2)
        status = peer.node_status()[-1]
        code = node.stop()
        log = node.log_path.read_text()
    finally:
        node.stop()
    assert code == 0, log[-2000:]

    rejection = [line for line in log.splitlines() if "rejected" in line]
    assert rejection and "the old model stays" in rejection[0] and "j3" in rejection[0] and "q1" in rejection[0], rejection
    assert status["model"] == "loaded" and status["model_changes"] == "1", status
    assert "q1" in status["model_rejected"] and "j3" in status["model_rejected"], status

    # Efforts and energies: the old model's up to the change, the new model's from the next
    # sample on. The change arrived after sample split_change-1 was processed; that sample's own
    # output (lag 1) is emitted with the next sample, so outputs [0, split_change - lag) are the
    # old model's and the rest the new one's. The kinematics do not depend on the model.
    # Compared on the measured samples' outputs (the warm-up ran with the first model).
    inputs = by_suffix(read_mcap(record), "joint_accelerations")
    assert [(stamp_ns(m), m.acceleration[0]) for m in inputs] == warmup + samples
    old = replay(hodyn_bin, record, replay_params(tmp_path, "old", FANUC_URDF), tmp_path / "old.mcap")
    new = replay(hodyn_bin, record, replay_params(tmp_path, "new", heavy_urdf), tmp_path / "new.mcap")
    boundary = split_change - LAG_SAMPLES
    for key, topic in [("torques", "higher_order_torques"), ("energies", "acceleration_energies"), ("derivs", "joint_higher_derivatives")]:
        live = [fields(m) for m in measured(peer.got[key], START_STAMP_NS)]
        want_old = [fields(m) for m in measured(by_suffix(old, topic), START_STAMP_NS)]
        want_new = [fields(m) for m in measured(by_suffix(new, topic), START_STAMP_NS)]
        assert len(live) >= len(samples) - LAG_SAMPLES
        for i, got in enumerate(live):
            want = want_old[i] if i < boundary else want_new[i]
            assert got == want, (topic, i, "old" if i < boundary else "new")
    # The two models really differ (the check above could not pass by accident).
    assert fields(measured(by_suffix(old, "higher_order_torques"), START_STAMP_NS)[boundary]) != fields(
        measured(by_suffix(new, "higher_order_torques"), START_STAMP_NS)[boundary]
    )
    print(f"\nrobot_description change: applied from output {boundary} (next sample); other joints rejected, old model kept")
