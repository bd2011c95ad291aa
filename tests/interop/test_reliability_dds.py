"""The bad-input catalogue (docs/reliability.md) over DDS, from real rclpy, to running `hodyn serve`
nodes (loopback, private domain): the half that complements tests/reliability_replay.rs.

- Catalogue: two nodes side by side, /clean gets a clean stream (the 2TR robot, 3 joints, a real
  2 s gap), /dirty the same stream with every kind of bad sample in between (and valid samples
  with their joints in another order), reliable QoS so nothing is lost, both after the same
  warm-up (node_helpers: prime until seen). Every output message of
  /dirty equals /clean's (field by field, exact); /dirty's /diagnostics count each bad sample by
  reason; its log has a bounded number of warning lines; both nodes stop cleanly (exit 0).
- Burst: 100 000 samples published as fast as rclpy can (best-effort, the default sensor-data
  QoS): the node survives, counts what it got (losses allowed, visible as received < sent in
  /diagnostics), its RSS stays bounded, and it serves and processes afterwards.
"""

from __future__ import annotations

import math
import time

from node_helpers import (
    REPO_ROOT,
    NodeProcess,
    call_with_retry,
    measured,
    node_args,
    node_env,
    prime_until_seen,
    start_in_turn,
    wait_discovered,
    wait_for,
    warmup_stamp_ns,
    zero_sample,
)

TWO_TR_URDF = REPO_ROOT / "robots" / "two_tr.urdf"
JOINTS = ["q1", "q2", "q3"]
START_NS = 1_767_225_600_000_000_000
PERIOD_NS = 20_000_000  # 50 Hz
SAMPLES = 101
GAP_AT = 60  # samples from here on are 2 s later: a real gap (> input.max_gap 0.5 s)
GAP_SHIFT_NS = 2_000_000_000
OUTPUT_TOPICS = {
    "joint_higher_derivatives": ("hodyn_msgs.msg", "JointHigherDerivatives"),
    "acceleration_energies": ("hodyn_msgs.msg", "AccelerationEnergies"),
    "higher_order_torques": ("hodyn_msgs.msg", "HigherOrderTorques"),
    "estimated_joint_states": ("sensor_msgs.msg", "JointState"),
    "segments": ("hodyn_msgs.msg", "SegmentArray"),
}


def rest_to_rest_acceleration(amplitude: float, duration_s: float, t_s: float) -> float:
    """q'' of amplitude·p(t/T), p = 35x⁴ − 84x⁵ + 70x⁶ − 20x⁷ (the synth scenarios' law)."""
    x = min(max(t_s / duration_s, 0.0), 1.0)
    return amplitude * (420 * x**2 - 1680 * x**3 + 2100 * x**4 - 840 * x**5) / duration_s**2


def acceleration_at(t_s: float) -> list[float]:
    return [
        rest_to_rest_acceleration(0.4, 2.0, t_s),
        rest_to_rest_acceleration(0.25, 1.6, t_s),
        rest_to_rest_acceleration(math.pi / 2, 1.8, t_s),
    ]


def make_sample(stamp_ns: int, names: list[str], values: list[float]):
    from hodyn_msgs.msg import JointAccelerations

    msg = JointAccelerations()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(stamp_ns, 1_000_000_000)
    msg.header.frame_id = "base_link"
    msg.name = list(names)
    msg.acceleration = list(values)
    return msg


def clean_stream() -> list:
    out = []
    for i in range(SAMPLES):
        stamp = START_NS + i * PERIOD_NS + (GAP_SHIFT_NS if i >= GAP_AT else 0)
        out.append(make_sample(stamp, JOINTS, acceleration_at(i * PERIOD_NS * 1e-9)))
    return out


def stamp_ns(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def catalogue(good, previous_ns: int, outliers: bool) -> list[tuple[object, str]]:
    """Every bad variant of the valid sample `good`, with the reason hodyn must count. Raw
    bytes are published as a serialized message (malformed CDR)."""
    from builtin_interfaces.msg import Time
    from rclpy.serialization import serialize_message

    def variant(change):
        bad = make_sample(stamp_ns(good), list(good.name), list(good.acceleration))
        change(bad)
        return bad

    def set_accel(i, v):
        return lambda b: b.acceleration.__setitem__(i, v)

    def set_stamp(ns):
        def change(b):
            b.header.stamp.sec, b.header.stamp.nanosec = divmod(ns, 1_000_000_000)

        return change

    def names(new_names, new_values=None):
        def change(b):
            b.name = new_names
            if new_values is not None:
                b.acceleration = new_values

        return change

    acc = list(good.acceleration)
    cases = [
        (variant(set_accel(0, math.nan)), "non_finite"),
        (variant(set_accel(1, math.inf)), "non_finite"),
        (variant(set_accel(2, -math.inf)), "non_finite"),
        (variant(set_accel(0, 1.7976931348623157e308)), "out_of_range"),
        (variant(set_accel(1, -1e300)), "out_of_range"),
        (variant(set_accel(2, 2e6)), "out_of_range"),
        (variant(names(JOINTS, acc[:2])), "length_mismatch"),
        (variant(names(JOINTS, acc + [1.0])), "length_mismatch"),
        (variant(names([], None)), "length_mismatch"),
        (variant(names([], [])), "empty"),
        (variant(names(["q1", "elbow_of_another_robot", "q3"])), "unknown_joint"),
        (variant(names(JOINTS + ["extra"], acc + [0.0])), "unknown_joint"),
        (variant(names(["q1", "q3"], [acc[0], acc[2]])), "missing_joint"),
        (variant(names(["q1", "q2", "q1"])), "duplicate_joint"),
        (variant(set_stamp(previous_ns - 5_000_000)), "stamp_not_increasing"),
        (variant(lambda b: (set_stamp(previous_ns)(b), set_accel(0, acc[0] + 1.0)(b))), "stamp_not_increasing"),
        (variant(lambda b: setattr(b.header, "stamp", Time(sec=5, nanosec=1_000_000_000))), "invalid_stamp"),
    ]
    cdr = serialize_message(good)
    wrong_encapsulation = bytearray(cdr)
    wrong_encapsulation[1] = 0x07
    huge_length = bytearray(cdr)
    huge_length[12:16] = (0x8000_0000).to_bytes(4, "little")  # frame_id claims 2^31 bytes
    garbage = bytes((i * 2_654_435_761 >> 13) & 0xFF for i in range(200))
    # (An empty payload is not here: it stalls the node's reliable reader, see the test below.)
    for raw in (cdr[: len(cdr) // 2], cdr[:3], bytes(wrong_encapsulation), bytes(huge_length), garbage):
        cases.append((bytes(raw), "malformed_cdr"))
    if outliers:
        # 1 h ahead, or the largest ROS stamp: held, then the next valid sample continues the
        # old stream → stamp_outlier. Last: nothing bad after it before the next valid sample.
        far = previous_ns + 3_600_000_000_000
        bad = variant(set_stamp(far))
        if previous_ns % 2:
            bad.header.stamp = Time(sec=2**31 - 1, nanosec=999_999_999)
        cases.append((bad, "stamp_outlier"))
    return cases


CATALOGUE_BEFORE = (1, 20, 40, 58, 70, 95)
FLOOD_BEFORE = 30
FLOOD_ROUNDS = 30  # × 22 bad samples: 660 in a row


def dirty_stream(clean: list) -> tuple[list, list[str]]:
    out, reasons = [], []
    for i, good in enumerate(clean):
        previous = stamp_ns(clean[i - 1]) if i > 0 else stamp_ns(good) - PERIOD_NS
        bad = []
        if i in CATALOGUE_BEFORE:
            bad += catalogue(good, previous, True)
        if i == FLOOD_BEFORE:
            for _ in range(FLOOD_ROUNDS):
                bad += catalogue(good, previous, False)
        for item, reason in bad:
            out.append(item)
            reasons.append(reason)
        valid = good
        if i % 3 == 2:  # the same sample with its joints in another order: valid
            valid = make_sample(stamp_ns(good), list(reversed(good.name)), list(reversed(good.acceleration)))
        out.append(valid)
    return out, reasons


def reliable(depth: int):
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth, reliability=ReliabilityPolicy.RELIABLE)


def fields(msg):
    """A message as plain Python values (recursively), for exact comparison (NaN-free here)."""
    if hasattr(msg, "get_fields_and_field_types"):
        return {name: fields(getattr(msg, name)) for name in msg.get_fields_and_field_types()}
    if isinstance(msg, (list, tuple)) or hasattr(msg, "tolist"):
        return [fields(v) for v in (msg.tolist() if hasattr(msg, "tolist") else msg)]
    return msg


def msg_class(module: str, name: str):
    import importlib

    return getattr(importlib.import_module(module), name)


class Diagnostics:
    """The latest wall-clock /diagnostics array of each node (by its node status name)."""

    def __init__(self, peer):
        from diagnostic_msgs.msg import DiagnosticArray

        self.latest: dict[str, dict[str, dict[str, str]]] = {}
        peer.create_subscription(DiagnosticArray, "/diagnostics", self._on, reliable(100))

    def _on(self, array):
        statuses = {s.name: {kv.key: kv.value for kv in s.values} for s in array.status}
        for name in statuses:
            if name.startswith("hodyn: node "):
                self.latest[name[len("hodyn: node ") :]] = statuses

    def of(self, node_fqn: str) -> tuple[dict[str, str], dict[str, str]]:
        """(pipeline status values, node status values) of the latest report."""
        statuses = self.latest.get(node_fqn, {})
        return statuses.get("hodyn: pipeline", {}), statuses.get(f"hodyn: node {node_fqn}", {})


def rss_kb(pid: int, key: str = "VmRSS") -> int:
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith(key + ":"):
                return int(line.split()[1])
    raise AssertionError(f"no {key} for pid {pid}")


def test_bad_input_catalogue_over_dds(hodyn_bin, rclpy_contexts, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from hodyn_msgs.msg import JointAccelerations

    params = {"robot_description_file": str(TWO_TR_URDF), "input.qos": "reliable"}
    namespaces = ("/clean", "/dirty")
    nodes: dict[str, NodeProcess] = {}
    try:
        # The peer and all its endpoints first, then the nodes (node_helpers: DISCOVERY_TIMEOUT_S).
        context = rclpy_contexts()
        peer = rclpy.create_node("catalogue_peer", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(peer)
        received = {ns: {t: [] for t in OUTPUT_TOPICS} for ns in namespaces}
        for ns in namespaces:
            for topic, (module, name) in OUTPUT_TOPICS.items():
                peer.create_subscription(
                    msg_class(module, name),
                    f"{ns}/{topic}",
                    lambda m, ns=ns, t=topic: received[ns][t].append(m),
                    reliable(5000),
                )
        diagnostics = Diagnostics(peer)
        publishers = {
            ns: peer.create_publisher(JointAccelerations, f"{ns}/joint_accelerations", reliable(5000))
            for ns in namespaces
        }
        executor.spin_once(timeout_sec=0.05)
        for ns in namespaces:
            nodes[ns] = NodeProcess(
                hodyn_bin, node_args(ns, params), tmp_path / f"{ns[1:]}.log", node_env(RUST_LOG="info"), started=False
            )

        def discovery_status(ns: str) -> dict[str, int]:
            return {
                f"{ns}/joint_accelerations subscribers": publishers[ns].get_subscription_count(),
                **{f"{ns}/{t} publishers": peer.count_publishers(f"{ns}/{t}") for t in OUTPUT_TOPICS},
            }

        # One after the other (node_helpers.start_in_turn says why).
        took_s = start_in_turn(nodes, discovery_status, [executor])
        print(f"catalogue: both nodes discovered {took_s:.2f} s after the first started")
        # That is our side's match only: warm up both nodes alike until every output topic of
        # each has delivered (node_helpers: prime until seen), so that no first output is missed.
        warmup = prime_until_seen(
            lambda k: [p.publish(zero_sample(warmup_stamp_ns(START_NS, k), JOINTS)) for p in publishers.values()],
            lambda: all(received[ns][t] for ns in nodes for t in OUTPUT_TOPICS),
            [executor],
            status=lambda: {ns: {t: len(v) for t, v in r.items()} for ns, r in received.items()},
        )

        clean = clean_stream()
        dirty, reasons = dirty_stream(clean)
        assert len(reasons) > 750
        for ns, stream in (("/clean", clean), ("/dirty", dirty)):
            for k, item in enumerate(stream):
                publishers[ns].publish(item)  # bytes → published as a serialized message, as is
                if k % 20 == 19:
                    executor.spin_once(timeout_sec=0.005)

        # Every per-sample output but the last (lag 1) arrives while running; segments settle.
        expected = SAMPLES - 1

        def all_arrived() -> bool:
            return all(
                len(measured(received[ns][t], START_NS)) >= expected
                for ns in nodes
                for t in OUTPUT_TOPICS
                if t != "segments"
            ) and len(measured(received["/dirty"]["segments"], START_NS)) >= len(
                measured(received["/clean"]["segments"], START_NS)
            ) > 0

        assert wait_for(all_arrived, 30.0, [executor]), {
            ns: {t: len(measured(v, START_NS)) for t, v in r.items()} for ns, r in received.items()
        }
        # What is still in flight (a last segments message) lands before comparing.
        wait_for(lambda: False, 0.3, [executor])
        for topic in OUTPUT_TOPICS:
            # The warm-up's outputs are left out by stamp (all before START_NS).
            got = [fields(m) for m in measured(received["/dirty"][topic], START_NS)]
            want = [fields(m) for m in measured(received["/clean"][topic], START_NS)]
            assert got == want, f"{topic}: /dirty differs from /clean ({len(got)} vs {len(want)} messages)"
        # The real gap: the new fit starts from the old fit's last q, q' (carried).
        derivs = measured(received["/dirty"]["joint_higher_derivatives"], START_NS)
        assert stamp_ns(derivs[GAP_AT]) - stamp_ns(derivs[GAP_AT - 1]) > 2_000_000_000
        assert list(derivs[GAP_AT].position) == list(derivs[GAP_AT - 1].position)
        assert list(derivs[GAP_AT].velocity) == list(derivs[GAP_AT - 1].velocity)

        # /diagnostics (the 1 Hz wall-clock report): counted by reason; every warm-up sample
        # (reliable) is accepted too.
        accepted = SAMPLES + warmup
        want_counts = {r: reasons.count(r) for r in set(reasons)}

        def counted() -> bool:
            pipeline, node = diagnostics.of("/dirty/hodyn")
            # /clean's report too (checked below): it is its own 1 Hz timer and its own
            # /diagnostics writer, so /dirty's final report says nothing about it.
            clean_pipeline, _ = diagnostics.of("/clean/hodyn")
            return (
                pipeline.get("accepted") == str(accepted)
                and all(pipeline.get(f"rejected.{r}") == str(n) for r, n in want_counts.items())
                and clean_pipeline.get("accepted") == str(accepted)
            )

        assert wait_for(counted, 10.0, [executor]), (
            want_counts,
            diagnostics.of("/dirty/hodyn"),
            diagnostics.of("/clean/hodyn"),
        )
        pipeline, node = diagnostics.of("/dirty/hodyn")
        assert pipeline["rejected"] == str(len(reasons))
        # Two gap restarts: warm-up → measured stream, and the stream's real gap.
        assert pipeline["gap_restarts"] == "2", "the real gap is said in /diagnostics"
        assert node["received"] == str(len(dirty) + warmup), (node, warmup)
        clean_pipeline, _ = diagnostics.of("/clean/hodyn")
        assert clean_pipeline["rejected"] == "0" and clean_pipeline["gap_restarts"] == "2"

        # The log: rate-limited warnings (the first 5, then at powers of two), not one per sample.
        for ns, proc in nodes.items():
            assert proc.proc.poll() is None, f"{ns} died:\n{proc.log()[-3000:]}"
        log = nodes["/dirty"].log()
        warnings = [line for line in log.splitlines() if "rejected" in line]
        bound = 5 + math.ceil(math.log2(len(reasons))) + 1 + 5 + math.ceil(math.log2(6)) + 1
        assert 5 <= len(warnings) <= bound, (len(warnings), bound, log[-3000:])
        print(
            f"catalogue over DDS: {len(dirty)} inputs after {warmup} warm-up samples, {len(reasons)} bad, "
            f"{len(warnings)} warning lines"
        )
    finally:
        codes = {ns: n.stop() for ns, n in nodes.items()}
    assert codes == {"/clean": 0, "/dirty": 0}, codes


def test_burst_of_100k_samples_best_effort(hodyn_bin, rclpy_contexts, tmp_path):
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data
    from rclpy.serialization import serialize_message

    from hodyn_msgs.msg import JointAccelerations
    from hodyn_msgs.srv import Evaluate

    ns = "/burst"
    node = None
    try:
        # The peer and its endpoints first, then the node (node_helpers: DISCOVERY_TIMEOUT_S).
        context = rclpy_contexts()
        peer = rclpy.create_node("burst_peer", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(peer)
        diagnostics = Diagnostics(peer)
        derivs = []
        peer.create_subscription(
            msg_class("hodyn_msgs.msg", "JointHigherDerivatives"),
            f"{ns}/joint_higher_derivatives",
            derivs.append,
            qos_profile_sensor_data,
        )
        publisher = peer.create_publisher(JointAccelerations, f"{ns}/joint_accelerations", qos_profile_sensor_data)
        executor.spin_once(timeout_sec=0.05)
        node = NodeProcess(
            hodyn_bin, node_args(ns, {"robot_description_file": str(TWO_TR_URDF)}), tmp_path / "burst.log", node_env()
        )
        wait_discovered(lambda: {f"{ns}/joint_accelerations subscribers": publisher.get_subscription_count()}, [executor], {ns: node})
        count = 100_000
        spacing_ns = 1_000_000_000 // count
        # Serialized beforehand so the publishing loop is as fast as rclpy allows.
        payloads = [
            serialize_message(make_sample(START_NS + i * spacing_ns, JOINTS, acceleration_at(i / count)))
            for i in range(count)
        ]
        # Warm-up (best effort: a sample sent before the node's reader matched this writer is
        # gone): until the node has demonstrably processed input (derivatives arrive, /diagnostics
        # counts accepted samples), so it has built its pipeline and reached its steady RSS.
        warmup = prime_until_seen(
            lambda k: publisher.publish(zero_sample(warmup_stamp_ns(START_NS, k), JOINTS)),
            lambda: len(derivs) >= 1 and diagnostics.of(f"{ns}/hodyn")[0].get("accepted") not in (None, "0"),
            [executor],
            period_s=0.02,
            status=lambda: (len(derivs), diagnostics.of(f"{ns}/hodyn"), node.log()[-2000:]),
        )
        # At least 100 samples of warm-up in all, as before (steady state, not the first one).
        for k in range(warmup, max(warmup, 100)):
            publisher.publish(zero_sample(warmup_stamp_ns(START_NS, k), JOINTS))
            time.sleep(0.002)
        warmup = max(warmup, 100)
        rss_before = rss_kb(node.proc.pid)
        started = time.monotonic()
        for payload in payloads:
            publisher.publish(payload)
        send_s = time.monotonic() - started
        # Drain what the node still has queued, then let the 1 Hz report catch up.
        time.sleep(2.0)
        rss_after = rss_kb(node.proc.pid)
        peak = rss_kb(node.proc.pid, "VmHWM")
        assert node.proc.poll() is None, f"the node died:\n{node.log()[-3000:]}"

        def settled() -> bool:
            pipeline, status = diagnostics.of(f"{ns}/hodyn")
            return bool(status) and status.get("input_rate_hz") == "0.0"

        assert wait_for(settled, 10.0, [executor])
        pipeline, status = diagnostics.of(f"{ns}/hodyn")
        received = int(status["received"])
        accepted = int(pipeline["accepted"])
        # Counts what it got: every received sample accepted (valid, increasing stamps), none
        # invented; losses (best effort, keep last 5) visible as received < sent.
        assert 100 < received <= count + warmup, (status, warmup)
        assert accepted == received and pipeline["rejected"] == "0", (pipeline, status)
        # Bounded memory: if the node kept anything per message, 100 k messages (≥ 140 B in,
        # ≥ 1.3 KB out each) would add ≥ 140 MB. 40 MB covers DDS buffers and allocator noise.
        assert rss_after - rss_before < 40_000, (rss_before, rss_after, peak)
        # Still serving and processing afterwards.
        evaluate = peer.create_client(Evaluate, f"{ns}/hodyn/evaluate")
        request = Evaluate.Request()
        request.stamps = [derivs[-1].header.stamp] if derivs else []
        reply = call_with_retry(executor, evaluate, request)
        assert reply.success, reply.message
        before = len(derivs)
        next_ns = START_NS + count * spacing_ns
        for i in range(20):
            publisher.publish(make_sample(next_ns + i * 1_000_000, JOINTS, [0.0] * 3))
            executor.spin_once(timeout_sec=0.01)
        assert wait_for(lambda: len(derivs) > before, 10.0, [executor]), "no derivatives after the burst"
        print(
            f"burst over DDS: {count} sent in {send_s:.2f} s ({count / send_s:.0f}/s), node received {received} "
            f"({count + warmup - received} lost, best effort), RSS {rss_before} → {rss_after} kB (peak {peak} kB)"
        )
    finally:
        code = node.stop() if node is not None else None
    assert code == 0, node.log()[-3000:]


def test_an_empty_payload_does_not_stop_the_input(hodyn_bin, rclpy_contexts, tmp_path):
    """A zero-length serialized message (rclpy publishes b"" as is) between valid samples, with
    reliable and with best-effort input QoS: the samples after it must still be processed.

    Fast DDS sends b"" as a DATA submessage with neither the D nor the K flag and no key-hash
    inline QoS: no sample can be made of it, and nothing reaches hodyn (so hodyn cannot count
    it). RustDDS 0.15.1 (rtps/reader.rs:805-822, `data_to_dds_data` → Err("DATA with no
    contents"), only logged by `handle_data_msg` at 573-582) left its sequence number unmarked,
    so a Reliable DataReader withheld every later sample until the writer dropped it from its
    history (measured before the fix: KEEP_LAST 1000 → 9 of 59 outputs; KEEP_LAST 5 → all, 5
    samples late). The patched copy in vendor/rustdds (vendor/PATCHES.md, patch 1) marks it
    irrelevant, as a GAP would, and logs it (warning, rate-limited, with a count per reader):
    every case must now give every output, and the node's log must have one such warning."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.qos import qos_profile_sensor_data

    from hodyn_msgs.msg import JointAccelerations, JointHigherDerivatives

    results = {}
    skipped = {}
    # (case, the node's input.qos, the publisher's QoS)
    cases = [
        ("reliable", "reliable", reliable(1000)),
        ("reliable_keep5", "reliable", reliable(5)),
        ("sensor_data", "sensor_data", qos_profile_sensor_data),
    ]
    for case, qos_name, qos in cases:
        ns = f"/empty_{case}"
        node = None
        try:
            # The peer and its endpoints first, then the node (node_helpers: DISCOVERY_TIMEOUT_S).
            context = rclpy_contexts()
            peer = rclpy.create_node(f"empty_peer_{case}", context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(peer)
            derivs = []
            peer.create_subscription(JointHigherDerivatives, f"{ns}/joint_higher_derivatives", derivs.append, reliable(1000))
            publisher = peer.create_publisher(JointAccelerations, f"{ns}/joint_accelerations", qos)
            executor.spin_once(timeout_sec=0.05)
            node = NodeProcess(
                hodyn_bin,
                node_args(ns, {"robot_description_file": str(TWO_TR_URDF), "input.qos": qos_name}),
                tmp_path / f"{case}.log",
                # The default filter plus RustDDS's reader warnings (the skipped DATA's).
                node_env(RUST_LOG="error,hodyn=warn,ros2_client::rosout=info,rustdds::rtps::reader=warn"),
            )
            wait_discovered(
                lambda: {
                    f"{ns}/joint_accelerations subscribers": publisher.get_subscription_count(),
                    f"{ns}/joint_higher_derivatives publishers": peer.count_publishers(f"{ns}/joint_higher_derivatives"),
                },
                [executor],
                {ns: node},
            )
            # That is our side's match only. A sample sent before the node's reader has matched
            # this writer is dropped by DDS, never seen by hodyn: for good with best effort, and
            # with the keep-last-5 reliable writer too once 5 newer ones have pushed it out of the
            # writer's history before the repair (seen once under CI load: 0 of 59 outputs for
            # sensor_data after a 0.5 s pause). So warm up until the node's outputs arrive
            # (node_helpers: prime until seen), then send the measured samples.
            prime_until_seen(
                lambda k: publisher.publish(zero_sample(warmup_stamp_ns(START_NS, k), JOINTS)),
                lambda: len(derivs) >= 1,
                [executor],
                status=lambda: node.log()[-2000:],
            )
            clean = clean_stream()[:GAP_AT]
            for i, sample in enumerate(clean):
                if i == 10:
                    publisher.publish(b"")
                publisher.publish(sample)
                time.sleep(0.002)  # paced: best effort keeps last 5 on the node's side
                executor.spin_once(timeout_sec=0.001)
            wait_for(lambda: len(measured(derivs, START_NS)) >= len(clean) - 1, 10.0, [executor])
            results[case] = len(measured(derivs, START_NS))
            assert node.proc.poll() is None, node.log()[-3000:]
        finally:
            code = node.stop() if node is not None else None
        assert code == 0, node.log()[-3000:]
        skipped[case] = node.log_path.read_text().count("Skipping DATA that cannot be a sample")
    expected = GAP_AT - 1
    print(
        f"empty payload after sample 10 of {GAP_AT}: outputs {results} (expected {expected} each), "
        f"skip warnings {skipped}"
    )
    assert results == {case: expected for case, _, _ in cases}, results
    # Logged once per node: the repairs of the skipped DATA are ignored as already received.
    assert skipped == {case: 1 for case, _, _ in cases}, skipped
