#!/usr/bin/env python3
"""Writes a JointAccelerations recording with the independent Python MCAP writer.

The input of the replay throughput benchmark (docs/benchmarks.md): N samples of the 7 joints of
tests/fixtures/dynamics/arm7.urdf at 1 kHz, written with `mcap-ros2-support` (schema text as
rosbag2 writes it: the .msg file, then each dependency after a line of 80 '='), so the file is
what a user's own tooling produces, not hodyn's writer. The motion is a sum of two sines per
joint (smooth, different per joint), accelerations exact.

With --joint-states it writes sensor_msgs/JointState on /joint_states instead: the same
motion's positions rounded to a 20-bit encoder (2 pi / 2^20), no velocities, as a robot's
`ros2 bag record /joint_states` holds them (input of the position estimator).

Usage: write_input_bag.py OUT.mcap [--samples 200000] [--rate-hz 1000] [--joint-states]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mcap_ros2.writer import Writer

REPO = Path(__file__).resolve().parents[1]
JOINTS = ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]
TOPIC = "/joint_accelerations"
SEPARATOR = "=" * 80


def schema_text() -> str:
    """JointAccelerations.msg followed by its dependencies, depth first, as rosbag2 writes it."""
    own = (REPO / "msg" / "msg" / "JointAccelerations.msg").read_text()
    header = "builtin_interfaces/Time stamp\nstring frame_id\n"
    time = "int32 sec\nuint32 nanosec\n"
    return (
        own
        + f"\n{SEPARATOR}\nMSG: std_msgs/Header\n{header}"
        + f"\n{SEPARATOR}\nMSG: builtin_interfaces/Time\n{time}"
    )


def joint_state_schema_text() -> str:
    """sensor_msgs/JointState.msg (its fields) followed by its dependencies."""
    own = (
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"
    )
    header = "builtin_interfaces/Time stamp\nstring frame_id\n"
    time = "int32 sec\nuint32 nanosec\n"
    return (
        own
        + f"\n{SEPARATOR}\nMSG: std_msgs/Header\n{header}"
        + f"\n{SEPARATOR}\nMSG: builtin_interfaces/Time\n{time}"
    )


ENCODER_STEP = 2 * math.pi / 2**20


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--samples", type=int, default=200_000)
    parser.add_argument("--rate-hz", type=float, default=1000.0)
    parser.add_argument("--joint-states", action="store_true")
    args = parser.parse_args()
    topic = "/joint_states" if args.joint_states else TOPIC

    start_ns = 1_767_225_600 * 1_000_000_000
    period_ns = round(1e9 / args.rate_hz)
    with args.out.open("wb") as stream:
        writer = Writer(stream)
        if args.joint_states:
            schema = writer.register_msgdef("sensor_msgs/msg/JointState", joint_state_schema_text())
        else:
            schema = writer.register_msgdef("hodyn_msgs/msg/JointAccelerations", schema_text())
        for k in range(args.samples):
            stamp_ns = start_ns + k * period_ns
            t = k * period_ns * 1e-9
            accelerations = []
            positions = []
            for j in range(len(JOINTS)):
                w1 = 2 * math.pi * (0.3 + 0.1 * j)
                w2 = 2 * math.pi * (1.1 + 0.2 * j)
                # q = 0.4 sin(w1 t) + 0.05 sin(w2 t + j): q'' below.
                accelerations.append(
                    -0.4 * w1 * w1 * math.sin(w1 * t) - 0.05 * w2 * w2 * math.sin(w2 * t + j)
                )
                q = 0.4 * math.sin(w1 * t) + 0.05 * math.sin(w2 * t + j)
                positions.append(round(q / ENCODER_STEP) * ENCODER_STEP)
            header = {
                "stamp": {"sec": stamp_ns // 1_000_000_000, "nanosec": stamp_ns % 1_000_000_000},
                "frame_id": "",
            }
            if args.joint_states:
                message = {
                    "header": header,
                    "name": JOINTS,
                    "position": positions,
                    "velocity": [],
                    "effort": [],
                }
            else:
                message = {"header": header, "name": JOINTS, "acceleration": accelerations}
            writer.write_message(
                topic=topic,
                schema=schema,
                message=message,
                log_time=stamp_ns,
                publish_time=stamp_ns,
            )
        writer.finish()
    print(f"wrote {args.samples} samples of {len(JOINTS)} joints to {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
