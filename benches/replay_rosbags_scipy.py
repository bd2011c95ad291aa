#!/usr/bin/env python3
"""What a user would write instead of `hodyn replay`: rosbags + scipy, samples/s.

Reads every hodyn_msgs/msg/JointAccelerations message of an MCAP (rosbags, bare .mcap), and for
each sample refits an interpolating cubic spline of q'' (scipy CubicSpline, not-a-knot) through
the last WINDOW samples, evaluates it at the knot LAG samples behind the newest (q'', jerk, snap,
crackle) and integrates it from the previous output knot for q' and q (exact integrals of the
spline), then writes JointHigherDerivatives and sensor_msgs/JointState per sample to a rosbag2
MCAP (rosbags writer). This is the side-by-side figure of the replay benchmark (docs/benchmarks.md
quotes the ratio); it is not meant to match hodyn's values (a window refit is not the streaming
C4 quintic), only to do the same amount of work per sample the obvious way.

Usage: replay_rosbags_scipy.py IN.mcap OUT_DIR [--window 16] [--lag 1] [--limit N]
Prints one line: `rosbags+scipy: N samples in T s = R samples/s`.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import time
from pathlib import Path

import numpy as np
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from scipy.interpolate import CubicSpline

REPO = Path(__file__).resolve().parents[1]
INPUT_TYPE = "hodyn_msgs/msg/JointAccelerations"
DERIVATIVES_TYPE = "hodyn_msgs/msg/JointHigherDerivatives"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("input", type=Path)
    parser.add_argument("out", type=Path, help="output rosbag2 directory (replaced)")
    parser.add_argument("--window", type=int, default=16, help="samples per refit")
    parser.add_argument("--lag", type=int, default=1, help="output knot, samples behind the newest")
    parser.add_argument("--limit", type=int, default=0, help="stop after N samples (0 = all)")
    args = parser.parse_args()

    store = get_typestore(Stores.ROS2_JAZZY)
    for name in ("JointAccelerations", "JointHigherDerivatives"):
        text = (REPO / "msg" / "msg" / f"{name}.msg").read_text()
        store.register(get_types_from_msg(text, f"hodyn_msgs/msg/{name}"))
    Derivatives = store.types[DERIVATIVES_TYPE]
    JointState = store.types["sensor_msgs/msg/JointState"]
    Header = store.types["std_msgs/msg/Header"]
    Time = store.types["builtin_interfaces/msg/Time"]

    if args.out.exists():
        shutil.rmtree(args.out)
    started = time.perf_counter()
    samples = 0
    stamps: list[int] = []
    accelerations: list[np.ndarray] = []
    # Time origin: the first stamp (seconds since it keep float precision over long files).
    origin_ns = None
    # Time, q, q' at the previous output knot (start at rest).
    state = None
    with Reader(args.input) as reader, Writer(
        args.out, version=8, storage_plugin=StoragePlugin.MCAP
    ) as writer:
        derivatives_connection = writer.add_connection(
            "/joint_higher_derivatives", DERIVATIVES_TYPE, typestore=store
        )
        joint_state_connection = writer.add_connection(
            "/estimated_joint_states", "sensor_msgs/msg/JointState", typestore=store
        )
        connections = [c for c in reader.connections if c.msgtype == INPUT_TYPE]
        for connection, timestamp, raw in reader.messages(connections=connections):
            sample = store.deserialize_cdr(raw, INPUT_TYPE)
            stamp_ns = sample.header.stamp.sec * 1_000_000_000 + sample.header.stamp.nanosec
            if origin_ns is None:
                origin_ns = stamp_ns
            stamps.append(stamp_ns)
            accelerations.append(np.asarray(sample.acceleration, dtype=float))
            if len(stamps) > args.window:
                del stamps[0], accelerations[0]
            samples += 1
            if len(stamps) >= max(3, args.lag + 1):
                t = (np.array(stamps) - origin_ns) * 1e-9
                spline = CubicSpline(t, np.array(accelerations), axis=0, bc_type="not-a-knot")
                first = spline.antiderivative(1)
                second = spline.antiderivative(2)
                k = len(stamps) - 1 - args.lag
                tk = t[k]
                if state is None:
                    state = (tk, np.zeros(len(sample.name)), np.zeros(len(sample.name)))
                t_prev, q_prev, v_prev = state
                h = tk - t_prev
                velocity = v_prev + first(tk) - first(t_prev)
                position = q_prev + v_prev * h + second(tk) - second(t_prev) - first(t_prev) * h
                state = (tk, position, velocity)
                header = Header(
                    stamp=Time(sec=stamps[k] // 1_000_000_000, nanosec=stamps[k] % 1_000_000_000),
                    frame_id=sample.header.frame_id,
                )
                message = Derivatives(
                    header=header,
                    name=list(sample.name),
                    position=position,
                    velocity=velocity,
                    acceleration=spline(tk),
                    jerk=spline(tk, 1),
                    snap=spline(tk, 2),
                    crackle=spline(tk, 3),
                )
                writer.write(
                    derivatives_connection,
                    timestamp,
                    store.serialize_cdr(message, DERIVATIVES_TYPE),
                )
                state_message = JointState(
                    header=header,
                    name=list(sample.name),
                    position=position,
                    velocity=velocity,
                    effort=np.zeros(0),
                )
                writer.write(
                    joint_state_connection,
                    timestamp,
                    store.serialize_cdr(state_message, "sensor_msgs/msg/JointState"),
                )
            if args.limit and samples >= args.limit:
                break
    elapsed = time.perf_counter() - started
    print(f"rosbags+scipy: {samples} samples in {elapsed:.2f} s = {samples / elapsed:.0f} samples/s")
    return 0 if samples else 1


if __name__ == "__main__":
    sys.exit(main())
