"""`edt record`: MCAP files read back by independent readers (rosbags, mcap), also after a kill.

The test process publishes known messages (a probe node); ``edt record`` runs as a child process
in the test's own domain (70-79 are this file's and test_install_tree.py's) and is stopped with
SIGINT or SIGKILL. Every message is then decoded by ``rosbags`` with the types registered from
the schema text stored in the file, never with this project's message classes.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from edt_interfaces.msg import TetherState
from edt_tether.nodes.common import LOOP_PUB_QOS, LOOP_WRITER_DEPTH, TETHER_STATE_TOPIC, to_stamp
from edt_tether.tools import record
from mcap.reader import make_reader
from mcap.records import Message
from mcap.stream_reader import StreamReader
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosbags.rosbag2 import Reader
from rosbags.rosbag2.errors import ReaderError
from rosbags.typesys import Stores, get_types_from_msg, get_typestore
from std_msgs.msg import Float64MultiArray, MultiArrayDimension
from system_harness import RosTestBed, wait_until

ARRAY_TOPIC = "/edt_test/array"
#: Volatile, deep enough that the writer never drops a sample before the recorder takes it.
ARRAY_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=100, reliability=ReliabilityPolicy.RELIABLE,
                       durability=DurabilityPolicy.VOLATILE)
STATE_COUNT = 600
ARRAY_COUNT = 25
WAIT_S = 60.0
assert STATE_COUNT <= LOOP_WRITER_DEPTH  # the loop's writer keeps every sample of this test


def make_state(step: int) -> TetherState:
    """A TetherState whose every field is a known function of ``step``."""
    msg = TetherState(
        x_m=-1200.0 - 0.5 * step, y_m=-3100.25 + step, x_dot_m_s=1e-3 * step, y_dot_m_s=-2.5e-4 * step,
        tension_n=0.0125 + 1e-6 * step, current_a=-0.75, emf_v=40.5, alpha_rad=0.25,
        radius_of_curvature_m=1.0e5 + step, res_total_ohm=53.6, res_u_ohm=10.0 + 0.01 * step,
        step=step, status=step % 4, status_message=f"step {step}")
    msg.header.stamp = to_stamp(10.0 * step + 0.25)
    msg.header.frame_id = "orbital"
    return msg


def make_array(index: int) -> Float64MultiArray:
    msg = Float64MultiArray(data=[float(index), index * 0.5, -1.0 * index])
    msg.layout.dim = [MultiArrayDimension(label="xyz", size=3, stride=3)]
    msg.layout.data_offset = index
    return msg


def complete_messages(path: Path) -> int:
    """Messages in the complete records of a (possibly unfinished) MCAP file (mcap's own reader)."""
    count = 0
    with open(path, "rb") as handle:
        try:
            for item in StreamReader(handle, validate_crcs=True).records:
                count += isinstance(item, Message)
        except Exception:  # noqa: BLE001 - the unfinished tail: count what came before it
            pass
    return count


def read_with_rosbags(path: Path) -> tuple[dict[str, list], dict[str, object], object]:
    """Topic -> decoded messages, topic -> rosbags connection, and the typestore built from the file."""
    typestore = get_typestore(Stores.EMPTY)
    messages: dict[str, list] = {}
    with Reader(path) as reader:
        connections = {c.topic: c for c in reader.connections}
        for connection in reader.connections:
            typestore.register(get_types_from_msg(connection.msgdef.data, connection.msgtype))
        for connection, _timestamp, data in reader.messages():
            messages.setdefault(connection.topic, []).append(
                typestore.deserialize_cdr(data, connection.msgtype))
    return messages, connections, typestore


def assert_state(decoded: object, step: int) -> None:
    expected = make_state(step)
    for field in ("x_m", "y_m", "x_dot_m_s", "y_dot_m_s", "tension_n", "current_a", "emf_v", "alpha_rad",
                  "radius_of_curvature_m", "res_total_ohm", "res_u_ohm", "step", "status", "status_message"):
        assert getattr(decoded, field) == getattr(expected, field), (step, field)
    assert (decoded.header.stamp.sec, decoded.header.stamp.nanosec) == (10 * step, 250_000_000)
    assert decoded.header.frame_id == "orbital"


@pytest.fixture()
def bed_factory(tmp_path: Path, _session_tag: str) -> Iterator:
    beds: list[RosTestBed] = []

    def make(domain_id: int) -> RosTestBed:
        bed = RosTestBed(domain_id, tmp_path, f"{_session_tag}record{domain_id}")
        beds.append(bed)
        return bed

    yield make
    left = [pid for bed in beds for pid in bed.close()]
    assert not left, f"processes still alive after SIGKILL: {left}"


def start_recorder(bed: RosTestBed, path: Path, *args: str) -> subprocess.Popen:
    process = bed.processes.start("recorder", [sys.executable, "-m", "edt_tether.cli", "record", str(path),
                                               *args])
    return process.popen


def test_round_trip_through_rosbags(bed_factory, tmp_path: Path) -> None:
    bed = bed_factory(71)
    probe = bed.probe("recording_test_publisher")
    states = probe.publisher(TETHER_STATE_TOPIC, TetherState, LOOP_PUB_QOS)
    arrays = probe.publisher(ARRAY_TOPIC, Float64MultiArray, ARRAY_QOS)
    path = tmp_path / "run.mcap"
    recorder = start_recorder(bed, path, TETHER_STATE_TOPIC, ARRAY_TOPIC, "--chunk-age", "0.2")
    wait_until(lambda: states.get_subscription_count() >= 1 and arrays.get_subscription_count() >= 1,
               WAIT_S, "the recorder's subscriptions", bed.processes)
    start_ns = time.time_ns()
    for step in range(STATE_COUNT):
        states.publish(make_state(step))
        if step % (STATE_COUNT // ARRAY_COUNT) == 0:
            arrays.publish(make_array(step // (STATE_COUNT // ARRAY_COUNT)))
    # Chunks older than 0.2 s are on disk: wait until every message is, then stop cleanly.
    wait_until(lambda: complete_messages(path) >= STATE_COUNT + ARRAY_COUNT, WAIT_S,
               "all messages in the file", bed.processes)
    end_ns = time.time_ns()
    os.killpg(recorder.pid, signal.SIGINT)
    assert recorder.wait(20.0) == 0
    assert f"{STATE_COUNT + ARRAY_COUNT} messages" in bed.processes.started[0].stdout_path.read_text()

    messages, connections, typestore = read_with_rosbags(path)
    assert sorted(messages) == sorted([TETHER_STATE_TOPIC, ARRAY_TOPIC])
    assert connections[TETHER_STATE_TOPIC].msgtype == "edt_interfaces/msg/TetherState"
    assert connections[ARRAY_TOPIC].msgtype == "std_msgs/msg/Float64MultiArray"
    assert len(messages[TETHER_STATE_TOPIC]) == STATE_COUNT
    for step, decoded in enumerate(messages[TETHER_STATE_TOPIC]):
        assert_state(decoded, step)
    assert len(messages[ARRAY_TOPIC]) == ARRAY_COUNT
    for index, decoded in enumerate(messages[ARRAY_TOPIC]):
        assert list(decoded.data) == [float(index), index * 0.5, -1.0 * index]
        assert decoded.layout.data_offset == index
        assert [(d.label, d.size, d.stride) for d in decoded.layout.dim] == [("xyz", 3, 3)]

    # The QoS the publishers offered, parsed by rosbags from offered_qos_profiles.
    offered = {topic: c.ext.offered_qos_profiles for topic, c in connections.items()}
    assert [(q.reliability.name, q.durability.name) for q in offered[TETHER_STATE_TOPIC]] == [
        ("RELIABLE", "TRANSIENT_LOCAL")]
    assert [(q.reliability.name, q.durability.name) for q in offered[ARRAY_TOPIC]] == [
        ("RELIABLE", "VOLATILE")]
    infinite = (9223372036, 854775807)  # RMW_DURATION_INFINITE as rosbag2 writes it
    assert (offered[ARRAY_TOPIC][0].deadline.sec, offered[ARRAY_TOPIC][0].deadline.nsec) == infinite

    with open(path, "rb") as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert reader.get_header().profile == "ros2"
        channels = {c.topic: c for c in summary.channels.values()}
        for topic, publisher_type in ((TETHER_STATE_TOPIC, "edt_interfaces/msg/TetherState"),
                                      (ARRAY_TOPIC, "std_msgs/msg/Float64MultiArray")):
            schema = summary.schemas[channels[topic].schema_id]
            assert (schema.name, schema.encoding, channels[topic].message_encoding) == (
                publisher_type, "ros2msg", "cdr")
            # The schema text is complete: its RIHS01 hash is the one the ROS graph reports.
            graph_hash = str(probe.node.get_publishers_info_by_topic(topic)[0].topic_type_hash)
            assert typestore.hash_rihs01(publisher_type) == graph_hash
            assert channels[topic].metadata["topic_type_hash"] == graph_hash
        state_times = [(m.log_time, m.publish_time) for _s, c, m in reader.iter_messages(
            topics=[TETHER_STATE_TOPIC])]
    assert [publish for _log, publish in state_times] == [
        10 * step * 1_000_000_000 + 250_000_000 for step in range(STATE_COUNT)]
    assert all(start_ns <= log <= end_ns for log, _publish in state_times)


def test_killed_recorder_loses_at_most_the_open_chunk(bed_factory, tmp_path: Path) -> None:
    count = 400
    chunk_bytes = 4096
    # A chunk closes once its messages exceed chunk_bytes (CDR + 31 bytes of record fields each),
    # so no chunk holds more than per_chunk messages.
    record_bytes = len(serialize_message(make_state(0))) + 31  # the smallest: most per chunk
    per_chunk = chunk_bytes // record_bytes + 1
    bed = bed_factory(72)
    probe = bed.probe("recording_kill_publisher")
    states = probe.publisher(TETHER_STATE_TOPIC, TetherState, LOOP_PUB_QOS)
    path = tmp_path / "killed.mcap"
    recorder = start_recorder(bed, path, TETHER_STATE_TOPIC, "--chunk-size", str(chunk_bytes),
                              "--chunk-age", "600")
    wait_until(lambda: states.get_subscription_count() >= 1, WAIT_S, "the recorder's subscription",
               bed.processes)
    for step in range(count):
        states.publish(make_state(step))
    wait_until(lambda: complete_messages(path) >= count - per_chunk, WAIT_S,
               "the recorder's closed chunks", bed.processes)
    os.killpg(recorder.pid, signal.SIGKILL)
    recorder.wait(10.0)
    on_disk = complete_messages(path)

    # Seeking readers need the summary a killed recorder never wrote.
    with pytest.raises(ReaderError, match="magic"), Reader(path):
        pass
    repaired = tmp_path / "repaired.mcap"
    result = subprocess.run([sys.executable, "-m", "edt_tether.cli", "record", "--repair", str(path),
                             str(repaired)], env=bed.env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert f"{on_disk} messages on 1 channels (input was unfinished)" in result.stdout

    messages, _connections, _typestore = read_with_rosbags(repaired)
    decoded = messages[TETHER_STATE_TOPIC]
    assert len(decoded) == on_disk
    assert count - per_chunk <= len(decoded) <= count
    for step, message in enumerate(decoded):
        assert_state(message, step)


@pytest.mark.parametrize(("args", "expected"), [
    ([], "FILE.mcap is required"),
    (["a.mcap", "edt/tether_state"], "TOPIC: 'edt/tether_state' must start with '/'"),
    (["a.mcap", "--chunk-age", "0"], "argument --chunk-age: must be > 0, got 0"),
    (["a.mcap", "--chunk-size", "0"], "argument --chunk-size: must be >= 1, got 0"),
    (["a.mcap", "--repair", "x", "y"], "--repair takes IN and OUT and no FILE or TOPIC"),
])
def test_bad_arguments_name_the_argument(args: list[str], expected: str, capsys) -> None:
    with pytest.raises(SystemExit) as exit_info:
        record.main(args)
    assert exit_info.value.code == 2
    assert expected in capsys.readouterr().err


def test_dependencies_of_a_msg_text() -> None:
    text = "\n".join([
        "# geometry_msgs/Pose in a comment is no field",
        "std_msgs/Header header",
        "geometry_msgs/Point[] points",
        "Sample[<=4] samples       # same package, bounded sequence",
        "string<=10 name",
        "int32[3] fixed",
        "uint8 MODE_HOLD=0",
        'string TEXT="a # b"',
        "wstring wide",
        "builtin_interfaces/Time[] times"])
    assert record.msg_dependencies(text, "edt_interfaces") == [
        "builtin_interfaces/Time", "edt_interfaces/Sample", "geometry_msgs/Point", "std_msgs/Header"]


def test_repair_refuses_a_file_that_is_not_mcap(tmp_path: Path, capsys) -> None:
    source = tmp_path / "not.mcap"
    source.write_bytes(b"this is not an MCAP file at all")
    assert record.main(["--repair", str(source), str(tmp_path / "out.mcap")]) == 1
    assert "is not an MCAP file" in capsys.readouterr().err
    assert not (tmp_path / "out.mcap").exists()
