"""examples/query_node.py, the README's rclpy example, against a live `hodyn serve`: it feeds the
fanuc-rotation samples, reads joint_higher_derivatives, calls ~/evaluate and ~/get_segments, and
what it prints (--json) is checked against the motion it fed."""

from __future__ import annotations

import json
import math
import subprocess
import sys

from conftest import REPO_ROOT
from node_helpers import FANUC_DURATION_S, FANUC_INTERVALS, START_STAMP_NS, NodeProcess, node_env

NS = "/query_example"


def exact_position(t_s: float) -> float:
    """q of fanuc-rotation: π·p(t/T), p = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷."""
    x = min(max(t_s / FANUC_DURATION_S, 0.0), 1.0)
    return math.pi * (35 * x**4 - 84 * x**5 + 70 * x**6 - 20 * x**7)


def test_query_example_against_a_live_node(hodyn_bin, tmp_path):
    # input.qos reliable: the example publishes reliably, so every sample arrives and the counts
    # below are exact (with the default best-effort reader a loaded machine may drop one).
    node = NodeProcess(
        hodyn_bin,
        [
            "--config",
            "launch-configs/fanuc.params.yaml",
            "--ros-args",
            "-r",
            f"__ns:={NS}",
            "-p",
            "input.qos:=reliable",
        ],
        tmp_path / "node.log",
        node_env(),
    )
    try:
        done = subprocess.run(
            [sys.executable, str(REPO_ROOT / "examples" / "query_node.py"), "--feed", "--json", "--namespace", NS],
            capture_output=True,
            text=True,
            timeout=90,
            env=node_env(),
            cwd=REPO_ROOT,
        )
    finally:
        status = node.stop()
    assert done.returncode == 0, f"{done.stderr[-3000:]}\nnode log:\n{node.log()[-3000:]}"
    assert status == 0, f"hodyn serve exited {status} on SIGINT:\n{node.log()[-3000:]}"
    report = json.loads(done.stdout)

    # The topic: one output per sample but the newest (lag_samples = 1 in fanuc.params.yaml).
    assert report["topic_messages"] == FANUC_INTERVALS, report["topic_messages"]
    assert report["topic_latest"]["name"] == ["j3"]

    # ~/evaluate at a knot and between two knots, position against the exact law. Measured error
    # 4e-8 rad at these stamps (exact samples of a septic at h = 1/30 s); the bound 1e-6 rad
    # allows 25× that and still fails on a stamp off by 1 ms (q' ≈ 0.026 rad/s there: 2.6e-5 rad),
    # a wrong unit, integration constant or joint.
    derivatives = report["evaluate"]["derivatives"]
    assert len(derivatives) == 2
    for stamp_ns, got in zip(report["evaluate"]["stamps_ns"], derivatives):
        assert got["stamp_ns"] == stamp_ns and got["name"] == ["j3"]
        t_s = (stamp_ns - START_STAMP_NS) * 1e-9
        assert 0.0 < t_s < FANUC_DURATION_S, t_s
        assert abs(got["position"][0] - exact_position(t_s)) <= 1e-6, (t_s, got["position"], exact_position(t_s))
    # With the Fanuc model loaded: one energy and one effort set per stamp; moving → kinetic > 0.
    assert len(report["evaluate"]["energies"]) == 2 and report["evaluate"]["energies"][1] > 0.0
    assert [len(e) for e in report["evaluate"]["efforts"]] == [1, 1]

    # ~/get_segments over the first ten knots (the example's span): the settled pieces of j3 that
    # overlap it, contiguous from the first sample (10 start inside it; the one ending at the
    # span's end may be included too).
    segments = report["segments"]
    assert 9 <= len(segments) <= 11, len(segments)
    assert segments[0]["start_ns"] == START_STAMP_NS
    assert {s["joint"] for s in segments} == {"j3"}
    for a, b in zip(segments, segments[1:]):
        assert abs(a["start_ns"] + a["duration"] * 1e9 - b["start_ns"]) < 1e3, (a, b)
        assert len(a["coefficients"]) == 6
