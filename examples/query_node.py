#!/usr/bin/env python3
"""Query a running hodyn node from rclpy: read a topic, call ~/evaluate and ~/get_segments.

    hodyn serve --config launch-configs/fanuc.params.yaml &     # the node (or: ros2 launch …)
    python3 examples/query_node.py --feed                       # publish a test motion, then query

Needs rclpy and hodyn_msgs: a ROS 2 install with hodyn_msgs built from msg/ (colcon), or the
repository's venv (`tests/interop/setup.sh`, then `. tests/interop/env.sh`).

--feed resets the node's fit (~/reset, j3 at rest at 0) and publishes the fanuc-rotation motion
of the acceleration-energies paper (joint j3, 0 → π rest to rest in 1.7 s, 52 acceleration
samples) on joint_accelerations, as a sensor would; without it the script only
listens and queries (a robot feeds the node). It prints what it got, and with --json one JSON
object on stdout (tests/interop/test_example_query.py checks it).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from builtin_interfaces.msg import Time
from hodyn_msgs.msg import JointAccelerations, JointHigherDerivatives
from hodyn_msgs.srv import Evaluate, GetSegments, Reset

# fanuc-rotation: q(t) = π·p(t/T), p = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ (rest to rest), sampled at 30 Hz.
DURATION_S = 1.7
INTERVALS = 51
START_STAMP_NS = 1_767_225_600_000_000_000  # 2026-01-01T00:00:00Z


def fanuc_acceleration(t_s: float) -> float:
    x = min(max(t_s / DURATION_S, 0.0), 1.0)
    return math.pi * (420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5) / DURATION_S**2


def stamp(stamp_ns: int) -> Time:
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def stamp_ns(t: Time) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


def spin_until(executor, predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def call(executor, client, request, attempts: int = 10, per_call_s: float = 1.5):
    """A service call; the first one right after discovery is sometimes lost on DDS, so retry."""
    if not client.wait_for_service(timeout_sec=10.0):
        raise SystemExit(f"service {client.srv_name} not found: is `hodyn serve` running (same ROS_DOMAIN_ID)?")
    for _ in range(attempts):
        future = client.call_async(request)
        if spin_until(executor, future.done, per_call_s) and future.result() is not None:
            return future.result()
        client.remove_pending_request(future)
    raise SystemExit(f"service {client.srv_name}: no answer after {attempts} attempts")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--namespace", default="", help="the node's namespace, e.g. /fanuc (default: /)")
    parser.add_argument("--node", default="hodyn", help="the node's name (default: hodyn)")
    parser.add_argument("--feed", action="store_true", help="publish the fanuc-rotation test motion first")
    parser.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    args = parser.parse_args()
    ns = args.namespace.rstrip("/")

    rclpy.init()
    node = rclpy.create_node("hodyn_query_example")
    executor = SingleThreadedExecutor()
    executor.add_node(node)

    # 1. A topic: the per-sample derivatives (hodyn publishes its outputs reliable, keep last 10).
    received: list[JointHigherDerivatives] = []
    reliable = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE)
    node.create_subscription(JointHigherDerivatives, f"{ns}/joint_higher_derivatives", received.append, reliable)

    if args.feed:
        # The node's input is sensor-data QoS (best effort) by default; a reliable publisher
        # matches it too, and does not drop samples when the node is busy.
        publisher = node.create_publisher(JointAccelerations, f"{ns}/joint_accelerations", reliable)
        if not spin_until(executor, lambda: publisher.get_subscription_count() > 0, 15.0):
            raise SystemExit(f"no subscriber on {ns}/joint_accelerations: is `hodyn serve` running?")
        spin_until(executor, lambda: node.count_publishers(f"{ns}/joint_higher_derivatives") > 0, 5.0)
        # Restart the fit at rest at q = 0 (where the motion starts). Its answer is also the
        # handshake that the node sees us: to reply, the node must have matched this client's
        # reply reader, and DDS announces our endpoints in creation order over a reliable
        # channel, so it has matched the derivatives subscription above too (created earlier) —
        # its writers are volatile, an output sent before that match would never reach us.
        reset = node.create_client(Reset, f"{ns}/{args.node}/reset")
        request = Reset.Request()
        request.name, request.position, request.velocity = ["j3"], [0.0], [0.0]
        answer = call(executor, reset, request)
        if not answer.success:
            print(f"~/reset: {answer.message} (continuing)", file=sys.stderr)
        for i in range(INTERVALS + 1):
            t_s = i * DURATION_S / INTERVALS
            msg = JointAccelerations()
            msg.header.stamp = stamp(START_STAMP_NS + round(t_s * 1e9))
            msg.name = ["j3"]
            msg.acceleration = [fanuc_acceleration(t_s)]
            publisher.publish(msg)
            executor.spin_once(timeout_sec=1.0 / 30)  # about the sensor's 30 Hz
    if not spin_until(executor, lambda: len(received) >= 10, 10.0):
        raise SystemExit(f"fewer than 10 messages on {ns}/joint_higher_derivatives within 10 s")
    # Then read until the topic is quiet for 0.5 s (a fed motion has ended) or for at most 5 s.
    deadline = time.monotonic() + 5.0
    while time.monotonic() < deadline:
        count = len(received)
        spin_until(executor, lambda: len(received) > count, 0.5)
        if len(received) == count:
            break
    latest = received[-1]
    print(
        f"{ns}/joint_higher_derivatives: {len(received)} messages; latest at {stamp_ns(latest.header.stamp)} ns: "
        f"{latest.name[0]} jerk {latest.jerk[0]:.4f} rad/s³, snap {latest.snap[0]:.4f} rad/s⁴",
        file=sys.stderr,
    )

    # 2. ~/evaluate: the spline (and the dynamics, with a robot model) at stamps of our choosing,
    #    here between the knots of the first received messages.
    evaluate = node.create_client(Evaluate, f"{ns}/{args.node}/evaluate")
    first, second = received[2].header.stamp, received[3].header.stamp
    midpoint_ns = (stamp_ns(first) + stamp_ns(second)) // 2
    request = Evaluate.Request()
    request.stamps = [first, stamp(midpoint_ns)]
    reply = call(executor, evaluate, request)
    if not reply.success:
        raise SystemExit(f"~/evaluate refused: {reply.message}")
    mid = reply.derivatives[1]
    print(
        f"~/evaluate at {midpoint_ns} ns: q {mid.position[0]:.6f} rad, q' {mid.velocity[0]:.6f} rad/s, "
        f"jerk {mid.jerk[0]:.4f} rad/s³; energies: {len(reply.energies)}, torques: {len(reply.torques)}",
        file=sys.stderr,
    )

    # 3. ~/get_segments: the settled quintic pieces q(t) = Σ c_k (t − start)^k over a span, here
    #    the first ten knots. Ask for long spans piecewise: replies over ~1.2 KB (≈ 17 segments of
    #    one joint) were seen not to reach an rclpy client outside a network namespace (open).
    get_segments = node.create_client(GetSegments, f"{ns}/{args.node}/get_segments")
    request = GetSegments.Request()
    request.joints = []  # all joints
    request.start = received[0].header.stamp
    request.end = received[min(9, len(received) - 1)].header.stamp
    segments = call(executor, get_segments, request)
    if not segments.success:
        raise SystemExit(f"~/get_segments refused: {segments.message}")
    print(f"~/get_segments: {len(segments.segments)} segments", file=sys.stderr)

    if args.json:
        print(
            json.dumps(
                {
                    "topic_messages": len(received),
                    "topic_latest": {
                        "stamp_ns": stamp_ns(latest.header.stamp),
                        "name": list(latest.name),
                        "jerk": list(latest.jerk),
                        "snap": list(latest.snap),
                    },
                    "evaluate": {
                        "stamps_ns": [stamp_ns(first), midpoint_ns],
                        "derivatives": [
                            {
                                "stamp_ns": stamp_ns(d.header.stamp),
                                "name": list(d.name),
                                "position": list(d.position),
                                "velocity": list(d.velocity),
                                "acceleration": list(d.acceleration),
                                "jerk": list(d.jerk),
                            }
                            for d in reply.derivatives
                        ],
                        "energies": [e.kinetic for e in reply.energies],
                        "efforts": [list(t.effort) for t in reply.torques],
                    },
                    "segments": [
                        {
                            "joint": s.joint,
                            "start_ns": stamp_ns(s.start),
                            "duration": s.duration,
                            "coefficients": list(s.coefficients),
                        }
                        for s in segments.segments
                    ],
                }
            )
        )
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
