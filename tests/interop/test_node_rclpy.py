"""The live node (`hodyn serve`) against real rclpy (Fast DDS, localhost discovery, this run's
private domain): an rclpy publisher sends the fanuc-rotation samples (after a warm-up,
node_helpers: prime until seen), rclpy subscribers receive every output topic, and the values
equal what `hodyn replay` computes from the node's own recording of its input (live equals
replay, checked message by message and with --expect); the ~/evaluate and ~/get_segments answer
(first call retried; ~/reset is in test_node_namespaces.py, since it changes what a replay would
see), the parameter client lists/gets/sets/describes, and the graph API sees the node, its topics
and services."""

from __future__ import annotations

import pytest

from conftest import run_hodyn
from node_helpers import (
    DISCOVERY_TIMEOUT_S,
    FANUC_URDF,
    START_STAMP_NS,
    by_suffix,
    call_with_retry,
    fanuc_samples,
    header_stamp_ns,
    measured,
    node_args,
    node_env,
    NodeProcess,
    prime_until_seen,
    read_mcap,
    retry_future,
    wait_for,
    warmup_stamp_ns,
    zero_sample,
)

NS = "/itest"
OUTPUT_TOPICS = {
    "joint_higher_derivatives": ("hodyn_msgs.msg", "JointHigherDerivatives"),
    "acceleration_energies": ("hodyn_msgs.msg", "AccelerationEnergies"),
    "higher_order_torques": ("hodyn_msgs.msg", "HigherOrderTorques"),
    "estimated_joint_states": ("sensor_msgs.msg", "JointState"),
    "segments": ("hodyn_msgs.msg", "SegmentArray"),
}


def msg_class(module: str, name: str):
    import importlib

    return getattr(importlib.import_module(module), name)


def reliable(depth: int):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def fields(msg) -> dict:
    """A message as plain Python values (recursively), for exact comparison."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: fields(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or type(msg).__name__ == "ndarray" or hasattr(msg, "tolist"):
        return [fields(v) for v in (msg.tolist() if hasattr(msg, "tolist") else msg)]
    return msg


@pytest.fixture
def live_node(hodyn_bin, tmp_path):
    record = tmp_path / "live.mcap"
    node = NodeProcess(
        hodyn_bin,
        node_args(
            NS,
            {
                "robot_description_file": str(FANUC_URDF),
                "input.qos": "reliable",
                "record.path": str(record),
            },
        ),
        tmp_path / "node.log",
        node_env(),
        started=False,  # the test starts it once its peer is up (node_helpers: DISCOVERY_TIMEOUT_S)
    )
    yield node, record
    node.stop()


def test_topics_services_parameters_graph_and_replay(live_node, rclpy_contexts, hodyn_bin, tmp_path):
    import rclpy
    from builtin_interfaces.msg import Time
    from hodyn_msgs.msg import JointAccelerations
    from hodyn_msgs.srv import Evaluate, GetSegments
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.parameter import Parameter
    from rclpy.parameter_client import AsyncParameterClient

    node_proc, record = live_node
    context = rclpy_contexts()
    peer = rclpy.create_node("itest_peer", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(peer)

    received: dict[str, list] = {topic: [] for topic in OUTPUT_TOPICS}
    for topic, (module, name) in OUTPUT_TOPICS.items():
        peer.create_subscription(
            msg_class(module, name), f"{NS}/{topic}", lambda m, t=topic: received[t].append(m), reliable(1000)
        )
    publisher = peer.create_publisher(JointAccelerations, f"{NS}/joint_accelerations", reliable(100))
    executor.spin_once(timeout_sec=0.05)
    node_proc.start()

    # Discovery both ways before sending (bounded).
    def matched() -> bool:
        return publisher.get_subscription_count() >= 1 and all(
            peer.count_publishers(f"{NS}/{t}") >= 1 for t in OUTPUT_TOPICS
        )

    assert wait_for(matched, DISCOVERY_TIMEOUT_S, [executor]), f"node not discovered; log:\n{node_proc.log()[-3000:]}"
    # That is our side's view only: the node's volatile output writers may not have matched our
    # readers yet (their first outputs would never reach us). Warm up until every output topic
    # has delivered; the recording (and so the replay below) holds the warm-up too.
    warmup_sent = []

    def publish_warmup(k: int) -> None:
        warmup_sent.append(warmup_stamp_ns(START_STAMP_NS, k))
        publisher.publish(zero_sample(warmup_sent[-1], ["j3"]))

    prime_until_seen(
        publish_warmup,
        lambda: all(received[t] for t in OUTPUT_TOPICS),
        [executor],
        status=lambda: ({t: len(v) for t, v in received.items()}, node_proc.log()[-2000:]),
    )

    samples = fanuc_samples()
    for stamp_ns, acceleration in samples:
        msg = JointAccelerations()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
        msg.name = ["j3"]
        msg.acceleration = [acceleration]
        publisher.publish(msg)
        executor.spin_once(timeout_sec=0.02)

    # Per-sample outputs: all but the last `lag_samples` (= 1) arrive while the node runs.
    expected_live = len(samples) - 1
    assert wait_for(
        lambda: all(len(measured(received[t], START_STAMP_NS)) >= expected_live for t in OUTPUT_TOPICS if t != "segments"),
        10.0,
        [executor],
    ), {t: len(measured(v, START_STAMP_NS)) for t, v in received.items()}

    # ~/get_segments: contiguous, C4-continuous local quintics of q over the requested span.
    derivs = measured(received["joint_higher_derivatives"], START_STAMP_NS)
    probe = derivs[5:10]
    get_segments = peer.create_client(GetSegments, f"{NS}/hodyn/get_segments")
    request = GetSegments.Request()
    request.joints = ["j3"]
    request.start = probe[0].header.stamp
    request.end = probe[-1].header.stamp
    reply = call_with_retry(executor, get_segments, request)
    assert reply.success, reply.message
    segments = list(reply.segments)
    assert len(segments) >= len(probe) - 1

    def stamp_s(t) -> float:
        return t.sec + t.nanosec * 1e-9

    def derivatives_at(c, s: float) -> list[float]:
        """Derivatives 0..4 of the polynomial sum(c[k] s^k)."""
        out = []
        for order in range(5):
            total = 0.0
            for k in range(order, 6):
                factor = 1.0
                for m in range(order):
                    factor *= k - m
                total += factor * c[k] * s ** (k - order)
            out.append(total)
        return out

    for a, b in zip(segments, segments[1:]):
        assert abs(stamp_s(a.start) + a.duration - stamp_s(b.start)) < 1e-6
        # C4: derivatives 0..4 continuous across the knot, to rounding (the solver enforces it;
        # 1e-9 relative is far above double rounding of a degree-5 polynomial).
        end_a = derivatives_at(list(a.coefficients), a.duration)
        start_b = derivatives_at(list(b.coefficients), 0.0)
        for x, y in zip(end_a, start_b):
            assert abs(x - y) <= 1e-9 * max(1.0, abs(x)), (x, y)

    # ~/evaluate at knot stamps: the derivatives of the settled segment starting there.
    evaluate = peer.create_client(Evaluate, f"{NS}/hodyn/evaluate")
    request = Evaluate.Request()
    request.stamps = [m.header.stamp for m in probe]
    reply = call_with_retry(executor, evaluate, request)
    assert reply.success, reply.message
    assert len(reply.derivatives) == len(probe)
    assert len(reply.energies) == len(probe) and len(reply.torques) == len(probe)
    starts = {(seg.start.sec, seg.start.nanosec): seg for seg in segments}
    compared = 0
    for got in reply.derivatives:
        assert list(got.name) == ["j3"]
        seg = starts.get((got.header.stamp.sec, got.header.stamp.nanosec))
        if seg is None:
            continue
        compared += 1
        want = derivatives_at(list(seg.coefficients), 0.0)
        for field, w in zip(("position", "velocity", "acceleration", "jerk", "snap"), want):
            assert abs(getattr(got, field)[0] - w) <= 1e-9 * max(1.0, abs(w)), field
    assert compared >= len(probe) - 1

    # Parameters: list, get, describe, set (runtime-settable accepted, read-only refused).
    params = AsyncParameterClient(peer, f"{NS}/hodyn")
    assert params.wait_for_services(timeout_sec=10.0)

    # Each parameter service is called for the first time here: retried (docs/reliability.md).
    listed = retry_future(executor, params.list_parameters, "list_parameters").result.names
    for name in ("spline.lag_samples", "input.max_gap", "record.path", "use_sim_time", "robot_description_file"):
        assert name in listed, (name, listed)
    values = retry_future(
        executor, lambda: params.get_parameters(["spline.lag_samples", "input.qos"]), "get_parameters"
    ).values
    assert values[0].integer_value == 1 and values[1].string_value == "reliable"
    described = retry_future(
        executor, lambda: params.describe_parameters(["input.max_gap", "spline.lag_samples"]), "describe_parameters"
    ).descriptors
    assert described[1].read_only is True and described[1].description
    # Setting the same values again on a retry changes nothing.
    results = retry_future(
        executor,
        lambda: params.set_parameters(
            [Parameter("spline.lag_samples", value=3), Parameter("use_sim_time", value=False)]
        ),
        "set_parameters",
    ).results
    assert results[0].successful is False and "read-only" in results[0].reason
    assert results[1].successful is True

    # Graph API.
    assert ("hodyn", NS) in peer.get_node_names_and_namespaces()
    topics = dict(peer.get_topic_names_and_types())
    assert topics.get(f"{NS}/joint_higher_derivatives") == ["hodyn_msgs/msg/JointHigherDerivatives"]
    assert topics.get(f"{NS}/joint_accelerations") == ["hodyn_msgs/msg/JointAccelerations"]
    services = dict(peer.get_service_names_and_types_by_node("hodyn", NS))
    assert services.get(f"{NS}/hodyn/evaluate") == ["hodyn_msgs/srv/Evaluate"]
    assert f"{NS}/hodyn/get_parameters" in services and f"{NS}/hodyn/reset" in services

    # Live equals replay: stop the node (clean SIGINT: complete recording), replay its input.
    # Compared from the measured stream's first output on (the live warm-up outputs begin
    # wherever our readers matched; the replay has them all).
    live_received = {t: measured(v, START_STAMP_NS) for t, v in received.items()}
    assert node_proc.stop() == 0, node_proc.log()[-3000:]
    recorded = read_mcap(record)
    inputs = by_suffix(recorded, "joint_accelerations")
    assert [(header_stamp_ns(m), m.acceleration[0]) for m in inputs] == [(s, 0.0) for s in warmup_sent] + [
        (s, a) for s, a in samples
    ], "the recording holds exactly the samples rclpy sent (warm-up, then fanuc-rotation)"
    replayed_path = tmp_path / "replay.mcap"
    params_file = tmp_path / "fanuc.params.yaml"
    params_file.write_text(
        f"/**:\n  ros__parameters:\n    robot_description_file: {FANUC_URDF}\n    input:\n      qos: reliable\n"
    )
    done_replay = run_hodyn(
        hodyn_bin, "replay", str(record), "--out", str(replayed_path), "--config", str(params_file),
        "--expect", str(record),
    )
    assert done_replay.returncode == 0, done_replay.stderr[-3000:]
    replayed = read_mcap(replayed_path)
    # The premise of the warm-up (node_helpers): all-zero accelerations from rest fit to exactly
    # zero, so the measured fit starts from the same zero state as on a fresh node.
    warmup_derivs = [m for m in by_suffix(replayed, "joint_higher_derivatives") if header_stamp_ns(m) < START_STAMP_NS]
    assert len(warmup_derivs) == len(warmup_sent)
    assert all(list(m.position) == [0.0] and list(m.velocity) == [0.0] for m in warmup_derivs), warmup_derivs[-1]
    for topic in OUTPUT_TOPICS:
        want = [fields(m) for m in measured(by_suffix(replayed, topic), START_STAMP_NS)]
        got = [fields(m) for m in live_received[topic]]
        assert got == want[: len(got)], f"{topic}: live differs from replay"
        if topic != "segments":
            assert len(got) >= len(want) - 1, (topic, len(got), len(want))
