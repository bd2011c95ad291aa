"""Two `hodyn serve` nodes in two namespaces on one domain do not cross-talk: each computes from
its own input only. Node A takes its robot model from its latched (transient local) relative
robot description topic, /robot_a/robot_description, as robot_state_publisher in /robot_a
serves it (no remap); node B in /robot_b does not see it and runs spline-only (said once in
its log). ~/reset answers on each node separately. Both nodes are warmed up before the measured
samples (node_helpers: prime until seen)."""

from __future__ import annotations

from node_helpers import (
    FANUC_URDF,
    START_STAMP_NS,
    NodeProcess,
    call_with_retry,
    fanuc_samples,
    measured,
    node_args,
    node_env,
    prime_until_seen,
    start_in_turn,
    wait_for,
    warmup_stamp_ns,
    zero_sample,
)


def qos(depth: int, latched: bool = False):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def test_two_namespaces_no_cross_talk(hodyn_bin, rclpy_contexts, tmp_path):
    import rclpy
    from hodyn_msgs.msg import AccelerationEnergies, JointAccelerations, JointHigherDerivatives
    from hodyn_msgs.srv import Reset
    from rclpy.executors import SingleThreadedExecutor
    from sensor_msgs.msg import JointState
    from std_msgs.msg import String

    namespaces = ("/robot_a", "/robot_b")
    nodes: dict[str, NodeProcess] = {}
    try:
        # The peer and all its endpoints first, then the nodes (node_helpers: DISCOVERY_TIMEOUT_S).
        context = rclpy_contexts()
        peer = rclpy.create_node("ns_peer", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(peer)

        description = peer.create_publisher(String, "/robot_a/robot_description", qos(1, latched=True))
        description.publish(String(data=FANUC_URDF.read_text()))

        got = {ns: {"derivs": [], "energies": [], "states": []} for ns in namespaces}
        publishers = {}
        for ns in namespaces:
            peer.create_subscription(
                JointHigherDerivatives, f"{ns}/joint_higher_derivatives", lambda m, n=ns: got[n]["derivs"].append(m), qos(1000)
            )
            peer.create_subscription(
                AccelerationEnergies, f"{ns}/acceleration_energies", lambda m, n=ns: got[n]["energies"].append(m), qos(1000)
            )
            peer.create_subscription(
                JointState, f"{ns}/estimated_joint_states", lambda m, n=ns: got[n]["states"].append(m), qos(1000)
            )
            publishers[ns] = peer.create_publisher(JointAccelerations, f"{ns}/joint_accelerations", qos(100))
        executor.spin_once(timeout_sec=0.05)

        nodes["/robot_a"] = NodeProcess(
            hodyn_bin,
            # No remap: the node's relative robot_description resolves to /robot_a/robot_description.
            node_args("/robot_a", {"input.qos": "reliable"}),
            tmp_path / "a.log",
            node_env(),
            started=False,
        )
        nodes["/robot_b"] = NodeProcess(
            hodyn_bin, node_args("/robot_b", {"input.qos": "reliable"}), tmp_path / "b.log", node_env(), started=False
        )

        def discovery_status(ns: str) -> dict:
            return {
                **({"robot_description subscribers": description.get_subscription_count()} if ns == "/robot_a" else {}),
                f"{ns}/joint_accelerations subscribers": publishers[ns].get_subscription_count(),
                f"{ns}/joint_higher_derivatives publishers": peer.count_publishers(f"{ns}/joint_higher_derivatives"),
            }

        # One after the other (node_helpers.start_in_turn says why).
        took_s = start_in_turn(nodes, discovery_status, [executor])
        print(f"discovery of both nodes: {took_s:.2f} s after the first started")
        # The latched description reaches node A before its first sample (bounded generously:
        # a transient-local repair on a loaded 2-core machine).
        assert wait_for(lambda: "robot model from" in nodes["/robot_a"].log(), 15.0, [executor]), nodes["/robot_a"].log()
        # The match above is our side's view only: warm up both nodes until every output
        # checked below has arrived from each (node_helpers: prime until seen). The warm-up is
        # all zeros for both, so B = -2 A holds for the measured stream too.
        wanted = {"/robot_a": ("derivs", "energies", "states"), "/robot_b": ("derivs", "states")}
        prime_until_seen(
            lambda k: [p.publish(zero_sample(warmup_stamp_ns(START_STAMP_NS, k), ["j3"])) for p in publishers.values()],
            lambda: all(got[ns][key] for ns, keys in wanted.items() for key in keys),
            [executor],
            status=lambda: {ns: {k: len(v) for k, v in g.items()} for ns, g in got.items()},
        )

        # Node A gets fanuc-rotation, node B the same motion scaled by -2 (so each output shows
        # whose input it came from).
        scale = {"/robot_a": 1.0, "/robot_b": -2.0}
        samples = fanuc_samples()
        for stamp_ns, acceleration in samples:
            for ns, publisher in publishers.items():
                msg = JointAccelerations()
                msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
                msg.name = ["j3"]
                msg.acceleration = [scale[ns] * acceleration]
                publisher.publish(msg)
            executor.spin_once(timeout_sec=0.02)

        expected = len(samples) - 1  # lag_samples = 1
        # Every output checked below, not only the derivatives: the three topics are three
        # writers, and the last energies can still be in flight when the last derivative is in.

        def arrived() -> bool:
            return all(
                len(measured(got[ns][key], START_STAMP_NS)) >= expected for ns, keys in wanted.items() for key in keys
            )

        assert wait_for(arrived, 10.0, [executor]), {ns: {k: len(v) for k, v in g.items()} for ns, g in got.items()}
        wait_for(lambda: False, 0.2, [executor])  # anything extra (cross-talk) would land now
        # The warm-up's last outputs (held back by the lag) come with the first measured samples.
        got = {ns: {key: measured(v, START_STAMP_NS) for key, v in g.items()} for ns, g in got.items()}
        by_stamp = {ns: {(m.header.stamp.sec, m.header.stamp.nanosec): m for m in g["derivs"]} for ns, g in got.items()}
        for ns in nodes:
            # Exactly one output per knot: nothing from the other node's input arrived here.
            assert len(got[ns]["derivs"]) == len(by_stamp[ns]) == expected, ns
        for key, a in by_stamp["/robot_a"].items():
            b = by_stamp["/robot_b"][key]
            # The fit is linear in the samples (same stamps, zero initial state): B = -2 A, to
            # rounding of the solver (1e-9 relative).
            for field in ("acceleration", "jerk", "snap"):
                va, vb = getattr(a, field)[0], getattr(b, field)[0]
                assert abs(vb + 2.0 * va) <= 1e-9 * max(1.0, abs(va)), (field, va, vb)

        # A has a model (energies, efforts); B is spline-only and says so once.
        assert len(got["/robot_a"]["energies"]) >= expected
        assert got["/robot_b"]["energies"] == []
        assert all(len(m.effort) == 1 for m in got["/robot_a"]["states"])
        assert all(len(m.effort) == 0 for m in got["/robot_b"]["states"])
        assert nodes["/robot_b"].log().count("spline-only") == 1, nodes["/robot_b"].log()

        # ~/reset per node.
        for ns in nodes:
            client = peer.create_client(Reset, f"{ns}/hodyn/reset")
            request = Reset.Request()
            request.name, request.position, request.velocity = ["j3"], [0.25], [0.0]
            reply = call_with_retry(executor, client, request)
            assert reply.success, (ns, reply.message)
    finally:
        codes = {ns: node.stop() for ns, node in nodes.items()}
    assert codes == {"/robot_a": 0, "/robot_b": 0}, codes
