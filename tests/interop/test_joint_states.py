"""A robot's sensor_msgs/JointState into the live node (`hodyn serve`, input.type: joint_states)
against real rclpy (Fast DDS, localhost discovery, this run's private domain).

- As joint_state_publisher publishes: every joint of a 7-joint arm in another order plus a
  gripper joint the model does not have, on /joint_states, 1 kHz stamps, 20-bit encoder
  positions, each joint the septic 0 → ±π in 1.7 s. rclpy receives JointHigherDerivatives for
  the model's joints only, in model order, and the jerk is within the documented accuracy for
  that motion (rms over the interior ≤ 1.5 % of the peak at 20 bits, 16 Hz, lag 160 ms;
  docs/design.md#the-joint-state-estimator).
- Bad input (a NaN position, duplicate names) is rejected with its reason counted in
  /diagnostics, and the node keeps serving the valid samples after it.
- A recording of /joint_states written by the mcap-ros2-support writer replays with no input
  flag, to the same accuracy.
"""

from __future__ import annotations

import math
import time

from node_helpers import (
    DISCOVERY_TIMEOUT_S,
    START_STAMP_NS,
    NodeProcess,
    header_stamp_ns,
    node_args,
    node_env,
    qos,
    read_mcap,
    spin_for,
    wait_for,
)
from conftest import REPO_ROOT, run_hodyn

NS = "/jstest"
ARM7_URDF = REPO_ROOT / "tests" / "fixtures" / "dynamics" / "arm7.urdf"
RATE_HZ = 1000
PERIOD_NS = 1_000_000
BITS = 20
QUANTUM = 2 * math.pi / 2**BITS
MODEL_JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
# Per joint (amplitude, duration) of a septic rest-to-rest: 0 → ±π in 1.7 s (j4 is prismatic:
# metres, a long linear axis).
MOTIONS = {name: ((-1) ** k * math.pi, 1.7) for k, name in enumerate(MODEL_JOINTS)}
# As joint_state_publisher sends them: its own order, plus a joint the model does not move.
PUBLISHED_NAMES = ["j7", "j6", "j5", "gripper_finger_joint", "j4", "j3", "j2", "j1"]
MEASURED_S = 2.2  # 1.7 s of motion, then rest long enough to emit its end at the lag
EDGE_S = 0.2
LAG_S = 0.16
WARMUP_LEAD_NS = 30_000_000_000  # the warm-up stream ends far more than input.max_gap before


def septic(amplitude: float, duration_s: float, t_s: float, order: int) -> float:
    """Derivative `order` of amplitude·(35x⁴ − 84x⁵ + 70x⁶ − 20x⁷), x = t/T (0 outside for order > 0)."""
    if order > 0 and not 0.0 <= t_s <= duration_s:
        return 0.0
    x = min(max(t_s / duration_s, 0.0), 1.0)
    coeffs = {4: 35.0, 5: -84.0, 6: 70.0, 7: -20.0}
    total = 0.0
    for k, c in coeffs.items():
        if k >= order:
            falling = math.prod(range(k - order + 1, k + 1))
            total += c * falling * x ** (k - order)
    return amplitude * total / duration_s**order


def encoder(q: float) -> float:
    return round(q / QUANTUM) * QUANTUM


def joint_state(stamp_ns: int, positions: dict[str, float], names=PUBLISHED_NAMES):
    from sensor_msgs.msg import JointState

    msg = JointState()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.name = list(names)
    msg.position = [positions.get(n, 0.01) for n in names]  # the gripper holds 1 cm
    return msg


def rest_positions() -> dict[str, float]:
    return {name: 0.0 for name in MOTIONS}


def start_node(hodyn_bin, tmp_path, extra: dict[str, str] | None = None) -> NodeProcess:
    params = {
        "robot_description_file": str(ARM7_URDF),
        "input.type": "joint_states",
        "input.qos": "reliable",
        "position.resolution_bits": str(BITS),
        "position.bandwidth_hz": "16.0",
        "position.lag": str(LAG_S),
    }
    params.update(extra or {})
    return NodeProcess(hodyn_bin, node_args(NS, params), tmp_path / "node.log", node_env(), started=False)


class Peer:
    """rclpy: a /joint_states publisher (as joint_state_publisher), subscribers on the node's
    derivatives and /diagnostics."""

    def __init__(self, rclpy_contexts):
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from hodyn_msgs.msg import JointHigherDerivatives
        from rclpy.executors import SingleThreadedExecutor
        from sensor_msgs.msg import JointState

        context = rclpy_contexts()
        self.node = rclpy.create_node("joint_state_publisher", context=context)
        self.executor = SingleThreadedExecutor(context=context)
        self.executor.add_node(self.node)
        self.derivatives = []
        self.diagnostics = []
        self.node.create_subscription(
            JointHigherDerivatives, f"{NS}/joint_higher_derivatives", self.derivatives.append, qos(5000)
        )
        self.node.create_subscription(DiagnosticArray, "/diagnostics", self.diagnostics.append, qos(100))
        self.publisher = self.node.create_publisher(JointState, "/joint_states", qos(1000))
        self.executor.spin_once(timeout_sec=0.05)

    def publish(self, msg) -> None:
        self.publisher.publish(msg)

    def spin(self, seconds: float) -> None:
        spin_for([self.executor], seconds)

    def counter(self, key: str) -> int:
        """The largest value of the pipeline counter `key` seen on /diagnostics (0 if none)."""
        values = [int(kv.value) for a in self.diagnostics for s in a.status for kv in s.values if kv.key == key]
        return max(values, default=0)

    def warm_up(self, node: NodeProcess, measured_start_ns: int) -> None:
        """At-rest samples at 1 kHz stamps, far before the measured stream, in bursts until the
        node's derivatives arrive (both directions matched; see node_helpers, prime until seen)."""
        assert wait_for(
            lambda: self.publisher.get_subscription_count() >= 1
            and self.node.count_publishers(f"{NS}/joint_higher_derivatives") >= 1,
            DISCOVERY_TIMEOUT_S,
            [self.executor],
        ), f"node not discovered:\n{node.log_tail()}"
        stamp_ns = measured_start_ns - WARMUP_LEAD_NS
        deadline = time.monotonic() + 30.0
        while not self.derivatives:
            assert time.monotonic() < deadline, f"warm-up: no derivatives:\n{node.log_tail()}"
            for _ in range(20):
                self.publish(joint_state(stamp_ns, rest_positions()))
                stamp_ns += PERIOD_NS
            self.spin(0.02)


def publish_motion(peer: Peer, start_ns: int, seconds: float) -> None:
    """The 2TR motion at 1 kHz stamps, 20-bit encoder positions; spins between bursts."""
    for k in range(round(seconds * RATE_HZ) + 1):
        t_s = k / RATE_HZ
        positions = {name: encoder(septic(a, d, t_s, 0)) for name, (a, d) in MOTIONS.items()}
        peer.publish(joint_state(start_ns + k * PERIOD_NS, positions))
        if k % 50 == 0:
            peer.spin(0.005)


def jerk_errors(messages, start_ns: int) -> dict[str, float]:
    """Per joint: rms jerk error over the interior of its motion, relative to its peak jerk."""
    out = {}
    for name, (amplitude, duration_s) in MOTIONS.items():
        peak = max(abs(septic(amplitude, duration_s, duration_s * i / 4000, 3)) for i in range(4001))
        errors = []
        for m in messages:
            t_s = (header_stamp_ns(m) - start_ns) * 1e-9
            if EDGE_S <= t_s <= duration_s - EDGE_S:
                j = list(m.name).index(name)
                errors.append(m.jerk[j] - septic(amplitude, duration_s, t_s, 3))
        assert len(errors) > 0.9 * (duration_s - 2 * EDGE_S) * RATE_HZ, (name, len(errors))
        out[name] = math.sqrt(sum(e * e for e in errors) / len(errors)) / peak
    return out


def test_joint_state_publisher_to_derivatives(hodyn_bin, tmp_path, rclpy_contexts):
    node = start_node(hodyn_bin, tmp_path)
    peer = Peer(rclpy_contexts)
    node.start()
    try:
        peer.warm_up(node, START_STAMP_NS)
        publish_motion(peer, START_STAMP_NS, MEASURED_S)
        expected = round((MEASURED_S - LAG_S) * RATE_HZ) - 5
        assert wait_for(
            lambda: len([m for m in peer.derivatives if header_stamp_ns(m) >= START_STAMP_NS]) >= expected,
            20.0,
            [peer.executor],
        ), (len(peer.derivatives), node.log_tail())
        measured = [m for m in peer.derivatives if header_stamp_ns(m) >= START_STAMP_NS]
        # The model's joints in model order; the gripper ignored.
        assert all(list(m.name) == MODEL_JOINTS for m in measured), measured[0].name
        errors = jerk_errors(measured, START_STAMP_NS)
        print("jerk rms error over the interior / peak:", {k: f"{100 * v:.2f} %" for k, v in errors.items()})
        assert all(e <= 0.015 for e in errors.values()), errors
        assert node.proc.poll() is None, node.log_tail()
    finally:
        assert node.stop() == 0, node.log_tail()


def test_bad_joint_states_are_rejected_and_the_node_keeps_serving(hodyn_bin, tmp_path, rclpy_contexts):
    node = start_node(hodyn_bin, tmp_path)
    peer = Peer(rclpy_contexts)
    node.start()
    try:
        peer.warm_up(node, START_STAMP_NS)
        # The first second of the motion, then a NaN position and a message naming q1 twice
        # (stamped between valid ones), then the rest of the motion.
        first_s = 1.0
        publish_motion(peer, START_STAMP_NS, first_s)
        bad_ns = START_STAMP_NS + round(first_s * 1e9) + PERIOD_NS // 2
        nan = joint_state(bad_ns, rest_positions())
        nan.position[PUBLISHED_NAMES.index("j2")] = float("nan")
        peer.publish(nan)
        duplicate = joint_state(bad_ns, rest_positions(), names=[*MODEL_JOINTS, "j1"])
        peer.publish(duplicate)
        rest_start_ns = START_STAMP_NS + round(first_s * 1e9) + PERIOD_NS
        for k in range(round((MEASURED_S - first_s) * RATE_HZ)):
            t_s = first_s + (k + 1) / RATE_HZ
            positions = {name: encoder(septic(a, d, t_s, 0)) for name, (a, d) in MOTIONS.items()}
            peer.publish(joint_state(rest_start_ns + k * PERIOD_NS, positions))
            if k % 50 == 0:
                peer.spin(0.005)

        def rejected() -> bool:
            return peer.counter("rejected.non_finite") >= 1 and peer.counter("rejected.duplicate_joint") >= 1

        assert wait_for(rejected, 10.0, [peer.executor]), (
            peer.counter("rejected.non_finite"),
            peer.counter("rejected.duplicate_joint"),
            node.log_tail(),
        )
        # Every valid sample of the motion gives its derivatives (the last lag's worth at the end).
        expected = round((MEASURED_S - LAG_S) * RATE_HZ) - 5
        assert wait_for(
            lambda: len([m for m in peer.derivatives if header_stamp_ns(m) >= START_STAMP_NS]) >= expected,
            20.0,
            [peer.executor],
        ), (len(peer.derivatives), node.log_tail())
        measured = [m for m in peer.derivatives if header_stamp_ns(m) >= START_STAMP_NS]
        assert all(header_stamp_ns(m) != bad_ns for m in measured), "a rejected sample gave outputs"
        errors = jerk_errors(measured, START_STAMP_NS)
        print("jerk rms error over the interior / peak:", {k: f"{100 * v:.2f} %" for k, v in errors.items()})
        assert all(e <= 0.015 for e in errors.values()), errors
        assert node.proc.poll() is None, node.log_tail()
    finally:
        assert node.stop() == 0, node.log_tail()


JOINT_STATE_SCHEMA = """std_msgs/Header header
string[] name
float64[] position
float64[] velocity
float64[] effort
""" + "\n".join(
    [
        "=" * 80,
        "MSG: std_msgs/Header",
        "builtin_interfaces/Time stamp",
        "string frame_id",
        "",
        "=" * 80,
        "MSG: builtin_interfaces/Time",
        "int32 sec",
        "uint32 nanosec",
        "",
    ]
)


def test_a_recording_of_joint_states_written_by_mcap_ros2_support_replays(hodyn_bin, tmp_path):
    """A /joint_states channel as rosbag2 writes it (ros2msg schema, CDR), by the independent
    Python writer: `hodyn replay` finds it with no input flag, gives one derivative per sample
    and the documented accuracy."""
    from mcap_ros2.writer import Writer

    recording = tmp_path / "robot.mcap"
    samples = round(MEASURED_S * RATE_HZ) + 1
    with recording.open("wb") as stream:
        writer = Writer(stream)
        schema = writer.register_msgdef("sensor_msgs/msg/JointState", JOINT_STATE_SCHEMA)
        for k in range(samples):
            stamp_ns = START_STAMP_NS + k * PERIOD_NS
            positions = {name: encoder(septic(a, d, k / RATE_HZ, 0)) for name, (a, d) in MOTIONS.items()}
            message = {
                "header": {"stamp": {"sec": stamp_ns // 1_000_000_000, "nanosec": stamp_ns % 1_000_000_000}, "frame_id": ""},
                "name": PUBLISHED_NAMES,
                "position": [positions.get(n, 0.01) for n in PUBLISHED_NAMES],
                "velocity": [],
                "effort": [],
            }
            writer.write_message(topic="/joint_states", schema=schema, message=message, log_time=stamp_ns, publish_time=stamp_ns)
        writer.finish()
    config = tmp_path / "robot.params.yaml"
    config.write_text(
        "/**:\n  ros__parameters:\n"
        f"    robot_description_file: {ARM7_URDF}\n"
        f"    position:\n      resolution_bits: {BITS}\n      bandwidth_hz: 16.0\n      lag: {LAG_S}\n"
    )
    out = tmp_path / "out.mcap"
    result = run_hodyn(hodyn_bin, "replay", str(recording), "--config", str(config), "--out", str(out))
    assert result.returncode == 0, result.stderr
    derivatives = read_mcap(out)["/joint_higher_derivatives"]
    assert len(derivatives) == samples, (len(derivatives), result.stderr)
    assert all(list(m.name) == MODEL_JOINTS for m in derivatives)
    errors = jerk_errors(derivatives, START_STAMP_NS)
    print("replay: jerk rms error over the interior / peak:", {k: f"{100 * v:.2f} %" for k, v in errors.items()})
    assert all(e <= 0.015 for e in errors.values()), errors
