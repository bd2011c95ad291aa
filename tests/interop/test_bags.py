"""The sample bags and fresh replay outputs, read by two independent MCAP readers.

For every bag in bags/ (inputs and expected outputs), a fresh `hodyn replay` output, and a
`hodyn recover` output of a truncated copy:
- `mcap` + `mcap-ros2-support` and `rosbags` (bare .mcap, rosbag2 reader) open it;
- every message decodes in both, to the values hodyn itself wrote (its `--dump-json` of the
  replay output: floats compared exactly, they round-trip through JSON's shortest repr);
- every schema parses with rosbags' .msg parser, and the channel's `topic_type_hash` equals the
  RIHS01 that rosbags computes from that schema.
Run with `tests/interop/run.sh -k bags`.
"""

import dataclasses
import json
import math
import shutil
from pathlib import Path

import pytest

from conftest import REPO_ROOT, run_hodyn

BAGS = REPO_ROOT / "bags"


def manifest() -> list[tuple[str, str]]:
    entries = []
    for line in (BAGS / "manifest.txt").read_text().splitlines():
        if line.startswith("#") or not line.strip():
            continue
        # name, params file, then (optionally) the hodyn synth arguments that make the bag.
        scenario, params = line.split()[:2]
        entries.append((scenario, params))
    return entries


def to_plain(value):
    """A decoded message (mcap_ros2 slots object, rosbags dataclass) as plain Python data."""
    if dataclasses.is_dataclass(value):
        # rosbags lists a type's constants (OK, WARN, … : upper case by ROS convention) as fields.
        return {
            f.name: to_plain(getattr(value, f.name))
            for f in dataclasses.fields(value)
            if f.name != "__msgtype__" and not f.name.isupper()
        }
    if hasattr(value, "__slots__") and not isinstance(value, (str, bytes)):
        return {name: to_plain(getattr(value, name)) for name in value.__slots__}
    if hasattr(value, "tolist"):  # numpy arrays (rosbags)
        return to_plain(value.tolist())
    if isinstance(value, (list, tuple)):
        return [to_plain(v) for v in value]
    return value


def assert_same(ours, theirs, path="message"):
    """Exact equality, floats bit for bit (ints equal to floats allowed: 0 vs 0.0)."""
    if isinstance(ours, dict):
        assert isinstance(theirs, dict), path
        assert set(ours) == set(theirs), f"{path}: fields {sorted(ours)} vs {sorted(theirs)}"
        for key in ours:
            assert_same(ours[key], theirs[key], f"{path}.{key}")
    elif isinstance(ours, list):
        assert isinstance(theirs, list) and len(ours) == len(theirs), f"{path}: {ours!r} vs {theirs!r}"
        for i, (a, b) in enumerate(zip(ours, theirs)):
            assert_same(a, b, f"{path}[{i}]")
    elif isinstance(ours, float) or isinstance(theirs, float):
        assert float(ours) == float(theirs) or (math.isnan(float(ours)) and math.isnan(float(theirs))), (
            f"{path}: {ours!r} vs {theirs!r}"
        )
    else:
        assert ours == theirs, f"{path}: {ours!r} vs {theirs!r}"


def read_mcap_ros2(path: Path) -> list[dict]:
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = []
    with path.open("rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=True):
            out.append(
                {
                    "topic": channel.topic,
                    "log_time": message.log_time,
                    "type": schema.name,
                    "message": to_plain(decoded),
                    "schema_text": schema.data.decode(),
                    "type_hash": channel.metadata.get("topic_type_hash"),
                    "encoding": (schema.encoding, channel.message_encoding),
                }
            )
    return out


def read_rosbags(path: Path) -> list[dict]:
    from rosbags.rosbag2 import Reader
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.EMPTY)
    out = []
    with Reader(path) as reader:
        for connection in reader.connections:
            # The schema text as recorded: the definition plus its dependencies (rosbags' parser).
            store.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        by_id = {c.id: c for c in reader.connections}
        for connection, timestamp, raw in reader.messages():
            decoded = store.deserialize_cdr(raw, connection.msgtype)
            out.append(
                {
                    "topic": connection.topic,
                    "log_time": timestamp,
                    "type": connection.msgtype,
                    "message": to_plain(decoded),
                    "rihs01": store.hash_rihs01(connection.msgtype),
                }
            )
        assert len(by_id) == len(reader.connections)
    return out


def dump(hodyn_bin: Path, scenario: str, params: str, tmp: Path) -> tuple[Path, list[dict]]:
    """A fresh replay of a bag and hodyn's own JSON dump of it."""
    out = tmp / f"{scenario}.replay.mcap"
    dump_path = tmp / f"{scenario}.jsonl"
    done = run_hodyn(
        hodyn_bin, "replay", str(BAGS / f"{scenario}.mcap"), "--config", str(REPO_ROOT / params),
        "--out", str(out), "--dump-json", str(dump_path),
    )
    assert done.returncode == 0, done.stderr
    return out, [json.loads(line) for line in dump_path.read_text().splitlines()]


def check_against(path: Path, expected: list[dict]):
    """Both readers decode `path` to exactly `expected` (hodyn's dump), in log-time order per topic."""
    by_mcap = read_mcap_ros2(path)
    by_rosbags = read_rosbags(path)
    assert len(by_mcap) == len(expected) == len(by_rosbags), path
    topics = sorted({e["topic"] for e in expected})
    for topic in topics:
        ours = [e for e in expected if e["topic"] == topic]
        for reader_name, theirs in [("mcap", by_mcap), ("rosbags", by_rosbags)]:
            theirs = [t for t in theirs if t["topic"] == topic]
            assert len(theirs) == len(ours), (reader_name, topic)
            for i, (a, b) in enumerate(zip(ours, theirs)):
                assert a["log_time"] == b["log_time"], (reader_name, topic, i)
                assert a["type"] == b["type"], (reader_name, topic, i)
                assert_same(a["message"], b["message"], f"{reader_name} {topic}[{i}]")
    # Schemas: rosbag2 conventions and hashes rosbags agrees with.
    hashes = {}
    for m in by_mcap:
        assert m["encoding"] == ("ros2msg", "cdr")
        hashes[m["type"]] = m["type_hash"]
    for m in by_rosbags:
        assert hashes[m["type"]] == m["rihs01"], m["type"]


@pytest.mark.parametrize("scenario,params", manifest())
def test_bags_decode_identically_in_mcap_and_rosbags(hodyn_bin, tmp_path, scenario, params):
    fresh, expected = dump(hodyn_bin, scenario, params, tmp_path)
    # The committed expected output is byte-identical to a fresh replay (also checked in Rust).
    assert fresh.read_bytes() == (BAGS / f"{scenario}.expected.mcap").read_bytes()
    check_against(BAGS / f"{scenario}.expected.mcap", expected)
    check_against(fresh, expected)
    outputs = {
        "/joint_higher_derivatives", "/acceleration_energies", "/higher_order_torques",
        "/estimated_joint_states", "/segments", "/diagnostics",
    }
    # The input bag holds exactly the replay's input messages (JointAccelerations or a robot's
    # JointState: whatever is not on an output topic).
    inputs = [e for e in expected if e["topic"] not in outputs]
    assert inputs
    assert {e["type"] for e in inputs} <= {"hodyn_msgs/msg/JointAccelerations", "sensor_msgs/msg/JointState"}
    check_against(BAGS / f"{scenario}.mcap", inputs)
    # Outputs exist for every kind the config implies (a robot model in every manifest entry).
    kinds = {e["topic"] for e in expected}
    assert outputs <= kinds


def test_recovered_truncated_replay_opens_in_both_readers(hodyn_bin, tmp_path):
    fresh, expected = dump(hodyn_bin, "two-tr", "launch-configs/two_tr.params.yaml", tmp_path)
    data = fresh.read_bytes()
    # Cut before the summary section: the chunk survives, the index and footer do not.
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) - 600])
    recovered = tmp_path / "recovered.mcap"
    done = run_hodyn(hodyn_bin, "recover", str(cut), str(recovered))
    assert done.returncode == 0, done.stderr
    # Every message was in the complete chunk: the recovered file holds them all.
    check_against(recovered, expected)
    shutil.rmtree(tmp_path, ignore_errors=True)
