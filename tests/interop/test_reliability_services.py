"""Service requests over DDS (docs/reliability.md), from real rclpy to a running `hodyn serve` (the
2TR robot, loopback, private domain): ~/evaluate with 0, 1, the maximum, 10^4 and 10^7 stamps,
stamps outside the buffered range, unsorted and invalid stamps; ~/get_segments over huge ranges;
~/reset with mismatched arrays. Expected: bounded replies (the pipeline refuses, with
success = false and a message naming the limit, anything whose reply would exceed
MAX_REPLY_BYTES = 60 000 B of CDR), the node never crashes and keeps serving.

The pipeline-level half is tests/reliability_services.rs."""

from __future__ import annotations

import os
import re
import time

import pytest

from node_helpers import NodeProcess, call_with_retry, node_args, node_env, wait_discovered, wait_for
from test_reliability_dds import (
    JOINTS,
    PERIOD_NS,
    START_NS,
    TWO_TR_URDF,
    acceleration_at,
    make_sample,
    reliable,
    rss_kb,
    stamp_ns,
)

NS = "/svc"
SAMPLES = 400  # 8 s at 50 Hz: 399 settled intervals × 3 joints, more than one reply may hold


def time_msg(ns: int):
    from builtin_interfaces.msg import Time

    sec, nanosec = divmod(ns, 1_000_000_000)
    return Time(sec=sec, nanosec=nanosec)


def new_node(hodyn_bin, tmp_path, name: str) -> NodeProcess:
    """The node, not started yet: peer_with_samples starts it once its peer is up."""
    return NodeProcess(
        hodyn_bin,
        node_args(NS, {"robot_description_file": str(TWO_TR_URDF), "input.qos": "reliable"}),
        tmp_path / f"{name}.log",
        node_env(),
        started=False,
    )


def peer_with_samples(rclpy_contexts, node: NodeProcess, name: str):
    """An rclpy peer that has started the node (after its own endpoints, node_helpers:
    DISCOVERY_TIMEOUT_S), fed it SAMPLES samples and seen their outputs."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from hodyn_msgs.msg import JointAccelerations, JointHigherDerivatives
    from hodyn_msgs.srv import Evaluate, GetSegments, Reset

    context = rclpy_contexts()
    peer = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(peer)
    derivs = []
    peer.create_subscription(JointHigherDerivatives, f"{NS}/joint_higher_derivatives", derivs.append, reliable(1000))
    publisher = peer.create_publisher(JointAccelerations, f"{NS}/joint_accelerations", reliable(1000))
    clients = {
        "evaluate": peer.create_client(Evaluate, f"{NS}/hodyn/evaluate"),
        "get_segments": peer.create_client(GetSegments, f"{NS}/hodyn/get_segments"),
        "reset": peer.create_client(Reset, f"{NS}/hodyn/reset"),
    }
    executor.spin_once(timeout_sec=0.05)
    node.start()
    wait_discovered(
        lambda: {
            f"{NS}/joint_accelerations subscribers": publisher.get_subscription_count(),
            f"{NS}/joint_higher_derivatives publishers": peer.count_publishers(f"{NS}/joint_higher_derivatives"),
        },
        [executor],
        {NS: node},
    )
    # That is our side's view of the match only, which is enough for the input here: our writer
    # and the node's reader are both reliable, and the writer keeps all SAMPLES (keep last 1000),
    # so whatever the node's reader misses before it has matched is repaired.
    # Before any sample: ~/evaluate is refused with a reason (no fit yet).
    request = Evaluate.Request()
    request.stamps = [time_msg(START_NS)]
    reply = call_with_retry(executor, clients["evaluate"], request)
    assert not reply.success and "no fit yet" in reply.message, reply.message
    for i in range(SAMPLES):
        publisher.publish(make_sample(START_NS + i * PERIOD_NS, JOINTS, acceleration_at(i * PERIOD_NS * 1e-9 % 2.0)))
        if i % 20 == 19:
            executor.spin_once(timeout_sec=0.005)
    # The node has processed every sample once the last live output (for sample SAMPLES - 2,
    # lag 1) is in: the input is reliable and in order. Not a count of outputs: the first ones
    # may never reach us (the node's output writer matches our reader when it does).
    last_live_ns = START_NS + (SAMPLES - 2) * PERIOD_NS
    assert wait_for(lambda: any(stamp_ns(m) == last_live_ns for m in derivs), 20.0, [executor]), (
        f"no derivative for the sample at {last_live_ns} ns ({len(derivs)} derivatives received)"
    )
    return peer, executor, clients


def call_once(executor, client, request, timeout_s: float):
    """One call (no retry); the reply, or None if none came within timeout_s."""
    future = client.call_async(request)
    deadline = time.monotonic() + timeout_s
    while not future.done() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    if future.done():
        return future.result()
    client.remove_pending_request(future)
    return None


def test_service_requests_are_bounded_over_dds(hodyn_bin, rclpy_contexts, tmp_path):
    from builtin_interfaces.msg import Time
    from hodyn_msgs.srv import Evaluate, GetSegments, Reset

    node = new_node(hodyn_bin, tmp_path, "svc")
    try:
        peer, executor, clients = peer_with_samples(rclpy_contexts, node, "svc_peer")

        def evaluate(stamps):
            request = Evaluate.Request()
            request.stamps = stamps
            return call_with_retry(executor, clients["evaluate"], request, per_call_s=5.0)

        newest = START_NS + (SAMPLES - 1) * PERIOD_NS
        at = lambda i: time_msg(START_NS + i * PERIOD_NS)  # noqa: E731

        reply = evaluate([])
        assert reply.success and len(reply.derivatives) == 0, reply.message
        reply = evaluate([at(SAMPLES - 3)])
        assert reply.success, reply.message
        assert (len(reply.derivatives), len(reply.energies), len(reply.torques)) == (1, 1, 1)

        # 10^4 stamps: an 80 KB request (fragmented by DDS), refused, saying the limit.
        reply = evaluate([at(SAMPLES - 3)] * 10_000)
        assert not reply.success, "10^4 stamps answered"
        match = re.search(r"at most (\d+)", reply.message)
        assert match, reply.message
        limit = int(match.group(1))
        assert 10 <= limit < 10_000
        # The maximum itself: answered over DDS (a reply just under 60 000 B).
        stamps = [at(SAMPLES - 2 - k) for k in range(limit)]
        reply = evaluate(stamps)
        assert reply.success, reply.message
        assert len(reply.derivatives) == limit and len(reply.torques) == limit
        assert [stamp_ns(d) for d in reply.derivatives] == [s.sec * 1_000_000_000 + s.nanosec for s in stamps]
        reply = evaluate([at(SAMPLES - 3)] * (limit + 1))
        assert not reply.success and f"at most {limit}" in reply.message, reply.message

        # Unsorted and repeated: answered in the order asked.
        order = [390, 100, 399, 100, 250]
        reply = evaluate([at(i) for i in order])
        assert reply.success, reply.message
        assert [stamp_ns(d) for d in reply.derivatives] == [START_NS + i * PERIOD_NS for i in order]
        assert reply.derivatives[1].position.tolist() == reply.derivatives[3].position.tolist()

        # Outside the buffered range, invalid: refused whole, naming the index.
        for bad, needle in [
            (time_msg(START_NS - 1), "outside the buffered range"),
            (time_msg(newest + 1), "outside the buffered range"),
            (time_msg(newest + 3_600_000_000_000), "outside the buffered range"),
            (time_msg(0), "outside the buffered range"),
            (Time(sec=5, nanosec=1_500_000_000), "invalid stamp"),
            (Time(sec=-1, nanosec=0), "invalid stamp"),
        ]:
            reply = evaluate([at(300), bad])
            assert not reply.success and "stamps[1]" in reply.message and needle in reply.message, (bad, reply.message)
            assert len(reply.derivatives) == 0

        # ~/get_segments: the whole time axis holds more than one reply may: refused, saying so.
        def segments(joints, start, end):
            request = GetSegments.Request()
            request.joints, request.start, request.end = joints, start, end
            return call_with_retry(executor, clients["get_segments"], request, per_call_s=5.0)

        huge = segments([], Time(sec=0, nanosec=0), Time(sec=2**31 - 1, nanosec=999_999_999))
        assert not huge.success and "at most" in huge.message and "shorter range" in huge.message, huge.message
        assert len(huge.segments) == 0
        max_segments = int(re.search(r"at most (\d+)", huge.message).group(1))
        intervals = max_segments // len(JOINTS)
        fits = segments([], at(100), at(100 + intervals - 2))
        assert fits.success, fits.message
        assert len(fits.segments) == intervals * len(JOINTS)
        one = segments(["q2"], at(10), at(12))
        assert one.success and [s.joint for s in one.segments] == ["q2"] * 4, one.message
        for joints, start, end, needle in [
            ([], at(10), at(5), "before start"),
            (["nope"], at(10), at(12), "unknown joint"),
            (["q1", "q1"], at(10), at(12), "twice"),
            ([], Time(sec=1, nanosec=2_000_000_000), at(5), "start"),
        ]:
            reply = segments(joints, start, end)
            assert not reply.success and needle in reply.message, (joints, reply.message)
        nothing = segments([], Time(sec=0, nanosec=0), time_msg(START_NS - 1_000_000_000))
        assert nothing.success and len(nothing.segments) == 0, nothing.message

        # ~/reset with mismatched arrays: refused with the sizes; then a good one.
        def reset(names, positions, velocities):
            request = Reset.Request()
            request.name, request.position, request.velocity = names, positions, velocities
            return call_with_retry(executor, clients["reset"], request, per_call_s=5.0)

        for names, positions, velocities, needle in [
            (["q1", "q2"], [0.0], [], "2 names but 1 positions"),
            (["q1"], [0.0, 1.0], [], "1 names but 2 positions"),
            (["q1", "q2"], [0.0, 0.0], [1.0], "velocities"),
            ([], [1.0], [], "0 names but 1 positions"),
            (["nope"], [0.0], [], "unknown joint"),
            (["q3", "q3"], [0.0, 0.0], [], "twice"),
            (["q1"], [float("nan")], [], "finite"),
            (["q1", "q2", "q3"], [0.0] * 100_000, [], "3 names but 100000 positions"),
        ]:
            reply = reset(names, positions, velocities)
            assert not reply.success and needle in reply.message, (needle, reply.message)
        reply = evaluate([at(SAMPLES - 3)])
        assert reply.success, "refused resets changed nothing: still the same fit"
        reply = reset(["q1", "q2", "q3"], [0.1, 0.2, 0.3], [])
        assert reply.success, reply.message
        assert node.proc.poll() is None, node.log()[-3000:]
    finally:
        code = node.stop()
    assert code == 0, node.log()[-3000:]


def test_a_ten_million_stamp_request_leaves_the_node_serving(hodyn_bin, rclpy_contexts, tmp_path):
    """10^7 stamps = an 80 MB request of CDR, sent three times (HODYN_HUGE_REQUEST_ROUNDS).
    Measured: DDS delivers it (Fast DDS fragments it, RustDDS reassembles it) and the node refuses
    it with the limit after ~7 s; it stays alive and answers a small request right after each.
    Its memory stays bounded: at most one such request resident, whatever their number."""
    from hodyn_msgs.srv import Evaluate

    node = new_node(hodyn_bin, tmp_path, "svc_huge")
    try:
        peer, executor, clients = peer_with_samples(rclpy_contexts, node, "svc_huge_peer")
        stamp = time_msg(START_NS + (SAMPLES - 3) * PERIOD_NS)
        rss_before = rss_kb(node.proc.pid)
        request = Evaluate.Request()
        built = time.monotonic()
        request.stamps = [stamp] * 10_000_000
        built_s = time.monotonic() - built
        small = Evaluate.Request()
        small.stamps = [stamp]
        rounds = []
        for _ in range(int(os.environ.get("HODYN_HUGE_REQUEST_ROUNDS", "3"))):
            sent = time.monotonic()
            reply = call_once(executor, clients["evaluate"], request, timeout_s=30.0)
            waited_s = time.monotonic() - sent
            assert node.proc.poll() is None, f"the node died:\n{node.log()[-3000:]}"
            if reply is not None:
                assert not reply.success and "at most" in reply.message, reply.message
                assert len(reply.derivatives) == 0
            # Still serving: a small request right after is answered.
            after = call_with_retry(executor, clients["evaluate"], small, per_call_s=5.0)
            assert after.success, after.message
            rounds.append((waited_s, None if reply is None else reply.message, rss_kb(node.proc.pid)))
        peak = rss_kb(node.proc.pid, "VmHWM")
        print(
            f"10^7 stamps: request built in {built_s:.1f} s; node RSS before {rss_before} kB, peak {peak} kB; rounds: "
            + "; ".join(
                (f"reply after {w:.1f} s ({m!r})" if m is not None else f"no reply in {w:.0f} s") + f", RSS {r} kB"
                for w, m, r in rounds
            )
        )
        # Memory: one 80 MB request must be held while it is reassembled and decoded, but later
        # ones should reuse that memory. Before the fix each request stayed resident (~78 MB more
        # RSS per request, 12 requests → 1.1 GB): RustDDS's topic cache kept max(64, depth)
        # samples without ResourceLimits, which ros2-client's QosProfile could not set. Now the
        # request readers keep one (src/ros/qos.rs, vendor/PATCHES.md patches 3 and 4), so:
        # (1) no growth from request to request: less than half a request each (the tolerance
        # the xfail used); (2) at most one request resident after each round, plus the same half
        # a request for the decoding's leftovers and the allocator.
        request_kb = 10_000_000 * 8 // 1000
        growth_kb = rounds[-1][2] - rounds[0][2]
        per_request_kb = growth_kb / max(1, len(rounds) - 1)
        assert per_request_kb < request_kb / 2, (
            f"node RSS grows {per_request_kb / 1000:.0f} MB per 80 MB request "
            f"({rounds[0][2]} → {rounds[-1][2]} kB over {len(rounds)} requests)"
        )
        resident_kb = max(r for _, _, r in rounds) - rss_before
        assert resident_kb < 1.5 * request_kb, (
            f"{resident_kb} kB more than before the requests: more than one 80 MB request resident"
        )
    finally:
        code = node.stop()
    assert code == 0, node.log()[-3000:]


def test_concurrent_requests_are_all_answered(hodyn_bin, rclpy_contexts, tmp_path):
    """The request readers keep last 1 (src/ros/qos.rs): bursts of concurrent small requests,
    past several of RustDDS's topic-cache collections (at every 64th small request of a client,
    and every 4 s), must all be answered, each with its own stamp. (Measured with a cache bound
    of one request instead, ResourceLimits max_samples 1: 10 of 320 got no reply.)"""
    from hodyn_msgs.srv import Evaluate

    node = new_node(hodyn_bin, tmp_path, "svc_burst")
    try:
        peer, executor, clients = peer_with_samples(rclpy_contexts, node, "svc_burst_peer")
        client = clients["evaluate"]
        # 320 requests: 5 collections at insert; paced over 6 s, so at least one 4 s collection
        bursts, per_burst, pause_s = 40, 8, 0.15
        unanswered = 0
        started = time.monotonic()
        for burst in range(bursts):
            futures = []
            for k in range(per_burst):
                index = 100 + (burst * per_burst + k) % 290
                request = Evaluate.Request()
                request.stamps = [time_msg(START_NS + index * PERIOD_NS)]
                futures.append((index, client.call_async(request)))
            deadline = time.monotonic() + 5.0
            while not all(f.done() for _, f in futures) and time.monotonic() < deadline:
                executor.spin_once(timeout_sec=0.01)
            for index, future in futures:
                if not future.done():
                    unanswered += 1
                    client.remove_pending_request(future)
                    continue
                reply = future.result()
                assert reply.success, reply.message
                assert [stamp_ns(d) for d in reply.derivatives] == [START_NS + index * PERIOD_NS]
            time.sleep(pause_s)
        print(
            f"{bursts} bursts of {per_burst} concurrent ~/evaluate calls in {time.monotonic() - started:.1f} s: "
            f"{unanswered} unanswered"
        )
        assert unanswered == 0, f"{unanswered} of {bursts * per_burst} concurrent requests got no reply"
    finally:
        code = node.stop()
    assert code == 0, node.log()[-3000:]


def test_fragmented_replies_reach_rclpy(hodyn_bin, rclpy_contexts, tmp_path):
    """Replies larger than one datagram, which RustDDS sends as DATA_FRAGs, reach an rclpy (Fast
    DDS) client. On loopback (MTU 65536) replies below 60 000 B are never fragmented, so this test
    lowers the loopback MTU of the suite's private network namespace to an Ethernet-like 1500 for
    its own node (restored after). Before vendor/PATCHES.md patch 4, RustDDS put a stray byte
    before a DATA_FRAG's inline QoS (a service reply's related_sample_identity) and Fast DDS
    dropped every fragmented reply: measured, replies of 1 868 B and more never arrived (1 260 B
    did), as seen before outside the namespace, where a real interface's MTU applies."""
    import subprocess

    from hodyn_msgs.srv import Evaluate, GetSegments

    if os.environ.get("HODYN_INTEROP_IN_NETNS") != "1":
        pytest.skip("changes the loopback MTU: only inside the suite's private network namespace (tests/interop/run.sh)")
    mtu_path = "/sys/class/net/lo/mtu"
    with open(mtu_path) as f:
        mtu_before = f.read().strip()
    subprocess.run(["ip", "link", "set", "lo", "mtu", "1500"], check=True)
    node = None
    try:
        node = new_node(hodyn_bin, tmp_path, "svc_frag")
        peer, executor, clients = peer_with_samples(rclpy_contexts, node, "svc_frag_peer")
        from rclpy.serialization import serialize_message

        reply_bytes = []
        for k in (1, 2, 3, 8, 32, 91):  # 652 B … 55 372 B of CDR for the 2TR robot
            request = Evaluate.Request()
            request.stamps = [time_msg(START_NS + (SAMPLES - 2 - i) * PERIOD_NS) for i in range(k)]
            reply = call_with_retry(executor, clients["evaluate"], request, attempts=3, per_call_s=3.0)
            assert reply.success and len(reply.derivatives) == k, (k, reply.message)
            reply_bytes.append(len(serialize_message(reply)))
        request = GetSegments.Request()
        request.joints = []
        request.start, request.end = time_msg(START_NS + 100 * PERIOD_NS), time_msg(START_NS + 120 * PERIOD_NS)
        segments = call_with_retry(executor, clients["get_segments"], request, attempts=3, per_call_s=3.0)
        assert segments.success and len(segments.segments) >= 20 * 3, segments.message
        reply_bytes.append(len(serialize_message(segments)))
        # Above one 1500-byte datagram: these went as DATA_FRAGs.
        assert max(reply_bytes) > 50_000 and reply_bytes[-1] > 1500, reply_bytes
        print(f"loopback MTU 1500: replies of {reply_bytes} bytes of CDR arrived")
    finally:
        if node is not None:
            code = node.stop()
        subprocess.run(["ip", "link", "set", "lo", "mtu", mtu_before], check=True)
    assert code == 0, node.log_path.read_text()[-3000:]
