"""`edt record`: MCAP files read back by independent readers (rosbags, mcap), also after a kill.

The test process publishes known messages (a probe node); ``edt record`` runs as a child process
in the test's own leased domain (the ``ros`` fixture) and is stopped with
SIGINT or SIGKILL. Every message is then decoded by ``rosbags`` with the types registered from
the schema text stored in the file, never with this project's message classes.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from edt_interfaces.msg import TetherState
from edt_tether.contract import TETHER_STATE_TOPIC as _RELATIVE_STATE_TOPIC
from edt_tether.contract import resolve
from edt_tether.nodes.common import LOOP_PUB_QOS, LOOP_WRITER_DEPTH, to_stamp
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

#: The state topic as recorded: its absolute name in the root namespace.
TETHER_STATE_TOPIC = resolve(_RELATIVE_STATE_TOPIC)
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


def start_recorder(bed: RosTestBed, path: Path, *args: str) -> subprocess.Popen:
    process = bed.processes.start("recorder", [sys.executable, "-m", "edt_tether.cli", "record", "-o",
                                               str(path), *args])
    return process.popen


def test_round_trip_through_rosbags(ros, tmp_path: Path) -> None:
    bed = ros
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
        bag = [yaml.safe_load(r.metadata["serialized_metadata"]) for r in reader.iter_metadata()
               if r.name == "rosbag2"]
    # log_time is when the recorder received it, publish_time when the publisher wrote it (the
    # middleware's source timestamp: this host's clock, between the first and last publish)
    assert all(start_ns <= publish <= log <= end_ns for log, publish in state_times)
    publish_times = [publish for _log, publish in state_times]
    assert publish_times == sorted(publish_times) and len(set(publish_times)) > STATE_COUNT // 2
    assert all(publish != 10 * step * 1_000_000_000 + 250_000_000  # not the header's sim time
               for step, publish in enumerate(publish_times))
    # the rosbag2 metadata record rosbag2's MCAP writer adds, here of a one-file bag
    assert len(bag) == 1
    info = bag[0]
    assert (info["version"], info["storage_identifier"]) == (9, "mcap")
    assert info["relative_file_paths"] == ["run.mcap"]
    assert info["message_count"] == STATE_COUNT + ARRAY_COUNT
    assert info["custom_data"] == {record.PUBLISH_TIME_KEY: "source_timestamp"}
    counts = {t["topic_metadata"]["name"]: (t["topic_metadata"]["type"], t["message_count"])
              for t in info["topics_with_message_count"]}
    assert counts == {TETHER_STATE_TOPIC: ("edt_interfaces/msg/TetherState", STATE_COUNT),
                      ARRAY_TOPIC: ("std_msgs/msg/Float64MultiArray", ARRAY_COUNT)}
    logs = [log for log, _publish in state_times]
    assert info["starting_time"]["nanoseconds_since_epoch"] <= min(logs)
    assert info["starting_time"]["nanoseconds_since_epoch"] + info["duration"]["nanoseconds"] >= max(logs)


def test_killed_recorder_loses_at_most_the_open_chunk(ros, tmp_path: Path) -> None:
    count = 400
    chunk_bytes = 4096
    # A chunk closes once its messages exceed chunk_bytes (CDR + 31 bytes of record fields each),
    # so no chunk holds more than per_chunk messages.
    record_bytes = len(serialize_message(make_state(0))) + 31  # the smallest: most per chunk
    per_chunk = chunk_bytes // record_bytes + 1
    bed = ros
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
    ([], "nothing to record: give TOPIC names, -a (every topic) or -e REGEX, as ros2 bag record"),
    (["a.mcap"], "nothing to record"),
    (["-o", "a.mcap", "b.mcap", "-a"], "argument -o: given, and 'b.mcap' names an output file too"),
    (["-o", "a.mcap", "bad topic"], "argument TOPIC: topic 'bad topic' is not a valid ROS topic name"),
    (["-o", "a.mcap", "-x", "x"], "argument -x: filters the topics of -a or -e, and neither is given"),
    (["-o", "a.mcap", "-e", "(("], "argument -e: '((' is not a regular expression"),
    (["-o", "a.mcap", "-a", "--chunk-age", "0"], "argument --chunk-age: must be > 0, got 0"),
    (["-o", "a.mcap", "-a", "--chunk-size", "0"], "argument --chunk-size: must be >= 1, got 0"),
    (["a.mcap", "--repair", "x", "y"], "--repair takes IN and OUT and no output, TOPIC, -a or -e"),
    (["-o", ".", "-a"], "argument -o: the bag directory '.' already exists"),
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


def test_topic_selection_is_ros2_bag_records() -> None:
    include, exclude = re.compile(r"^/edt/"), re.compile("command")
    names = ["/edt/tether_state", "/edt/resistance_command", "/clock", "/edt/_internal", "/_hidden/x"]
    picked = {
        "named": [t for t in names if record.topic_selected(t, ["/clock", "/_hidden/x"])],
        "all": [t for t in names if record.topic_selected(t, record_all=True)],
        "all hidden": [t for t in names if record.topic_selected(t, record_all=True, include_hidden=True)],
        "regex": [t for t in names if record.topic_selected(t, include=include)],
        "regex less exclude": [t for t in names
                               if record.topic_selected(t, include=include, exclude=exclude)],
        "named beats exclude": [t for t in names if record.topic_selected(t, ["/edt/resistance_command"],
                                                                          record_all=True, exclude=exclude)],
    }
    assert picked == {
        "named": ["/clock", "/_hidden/x"],
        "all": ["/edt/tether_state", "/edt/resistance_command", "/clock"],
        "all hidden": names,
        "regex": ["/edt/tether_state", "/edt/resistance_command"],
        "regex less exclude": ["/edt/tether_state"],
        "named beats exclude": ["/edt/tether_state", "/edt/resistance_command", "/clock"],
    }


def test_bag_directory_with_regex_selection_opens_with_rosbag2_metadata(ros, tmp_path: Path) -> None:
    """-o DIR -e REGEX -x REGEX: DIR/DIR_0.mcap and DIR/metadata.yaml, which rosbags' rosbag2 reader needs."""
    bed = ros
    probe = bed.probe("recording_selection_publisher")
    wanted = probe.publisher(ARRAY_TOPIC, Float64MultiArray, ARRAY_QOS)
    excluded = probe.publisher("/edt_test/array_skipped", Float64MultiArray, ARRAY_QOS)
    other = probe.publisher("/elsewhere/array", Float64MultiArray, ARRAY_QOS)
    bag = tmp_path / "selected"
    recorder = start_recorder(bed, bag, "-e", "^/edt_test/", "-x", "skipped", "--chunk-age", "0.2")
    wait_until(lambda: wanted.get_subscription_count() >= 1, WAIT_S, "the recorder's subscription",
               bed.processes)
    time.sleep(1.0)  # discovery polls every 0.1 s: a wrong subscription would exist by now
    assert (excluded.get_subscription_count(), other.get_subscription_count()) == (0, 0)
    for index in range(ARRAY_COUNT):
        for publisher in (wanted, excluded, other):
            publisher.publish(make_array(index))
    wait_until(lambda: complete_messages(bag / "selected_0.mcap") >= ARRAY_COUNT, WAIT_S,
               "the messages in the file", bed.processes)
    os.killpg(recorder.pid, signal.SIGINT)
    assert recorder.wait(20.0) == 0
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "selected_0.mcap"]
    with Reader(bag) as reader:  # a directory: rosbags reads metadata.yaml
        assert [(c.topic, c.msgtype, c.msgcount) for c in reader.connections] == [
            (ARRAY_TOPIC, "std_msgs/msg/Float64MultiArray", ARRAY_COUNT)]
        assert reader.message_count == ARRAY_COUNT
        offered = reader.connections[0].ext.offered_qos_profiles
        assert [q.reliability.name for q in offered] == ["RELIABLE"]
        assert reader.connections[0].digest.startswith("RIHS01_")


def test_message_info_is_taken_only_where_the_executor_passes_it(ros) -> None:
    """rclpy 7.1.6's EventsExecutor fails on a callback that takes the message info: the recorder
    then takes the message alone. This test fails once rclpy fixes that (then drop the fallback)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.experimental import EventsExecutor
    from std_msgs.msg import String

    assert record.takes_message_info(None) is False
    bed = ros
    context = Context()
    rclpy.init(context=context, domain_id=bed.domain_id)
    try:
        outcomes = {}
        for kind in (SingleThreadedExecutor, EventsExecutor):
            node = rclpy.create_node(f"info_{kind.__name__.lower()}", context=context)
            executor = kind(context=context)
            executor.add_node(node)
            assert record.takes_message_info(node.executor) is (kind is SingleThreadedExecutor)
            got: list[dict] = []
            node.create_subscription(String, "/edt_test/info",
                                     lambda msg, info, got=got: got.append(info), 10)
            publisher = node.create_publisher(String, "/edt_test/info", 10)
            wait_until(lambda publisher=publisher: publisher.get_subscription_count() >= 1, WAIT_S,
                       "the match", bed.processes)
            publisher.publish(String(data="x"))
            try:
                deadline = time.monotonic() + 10.0
                while not got and time.monotonic() < deadline:
                    executor.spin_once(timeout_sec=0.05)
                outcomes[kind.__name__] = sorted(got[0]) if got else "nothing"
            except SystemError as error:
                outcomes[kind.__name__] = str(error)
            executor.shutdown()
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert outcomes == {
        "SingleThreadedExecutor": ["publication_sequence_number", "received_timestamp",
                                   "reception_sequence_number", "source_timestamp"],
        "EventsExecutor": "null argument to internal routine"}


def test_record_takes_ros2_bag_records_flag_names() -> None:
    """ros2 bag record's short and long names: -o/--output, -a/--all, -e/--regex, -x/--exclude-regex,
    --include-hidden-topics (Jazzy's ros2bag record verb)."""
    parser = record.build_parser()
    short = parser.parse_args(["-o", "bag", "-a", "-e", "^/edt", "-x", "clock", "--include-hidden-topics"])
    long = parser.parse_args(["--output", "bag", "--all", "--regex", "^/edt", "--exclude-regex", "clock",
                              "--include-hidden-topics"])
    assert vars(short) == vars(long)
    assert (short.output, short.record_all, short.regex, short.exclude_regex,
            short.include_hidden_topics) == ("bag", True, "^/edt", "clock", True)
