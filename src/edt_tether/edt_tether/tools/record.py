"""`edt record`: rosbag2-compatible MCAP recordings without rosbag2.

File format (what ``ros2 bag record -s mcap`` of ROS 2 Jazzy writes, so that ``ros2 bag``,
Foxglove, PlotJuggler and the ``rosbags`` package read it):

- MCAP profile ``ros2``; one schema per message type, named ``pkg/msg/Type``, encoding
  ``ros2msg``: the type's ``.msg`` file followed by each dependency (recursively, each once), a
  dependency being introduced by a line of 80 ``=`` and ``MSG: <type as written in the field>``
  (``MSG: std_msgs/Header``), exactly as rosbag2's LocalMessageDefinitionSource builds it. The
  ``.msg`` files are read from ``share/<pkg>/msg/`` of the package's ament prefix
  (``AMENT_PREFIX_PATH``; the venv prefix when it is unset).
- one channel per topic, message encoding ``cdr`` (the bytes as received: raw subscriptions),
  metadata ``offered_qos_profiles`` (YAML list with one QoS dict per publisher, the keys and
  value names of rosbag2 Jazzy, durations as ``{sec, nsec}``) and ``topic_type_hash``
  (``RIHS01_...`` as the graph reports it);
- ``log_time`` = the receive time, ``publish_time`` = the source time: the middleware's
  ``received_timestamp`` and ``source_timestamp`` of the sample (ns since the Unix epoch, the
  system clocks of the recorder's and the publisher's hosts), which rclpy hands to a
  subscription callback that takes a second argument (its message info), raw subscriptions
  included. That is what rosbag2 writes since it records the middleware's timestamps (ros2/rosbag2
  pull request 1531; older rosbag2 wrote the receive time into both). A stamp the middleware
  leaves at 0 falls back to the wall clock at the callback (log_time) or to log_time.
- a Metadata record ``rosbag2`` whose ``serialized_metadata`` is the bag's rosbag2 metadata
  (version 9: topics with types, QoS, hashes and counts, start, duration, files), as rosbag2's
  MCAP writer adds it; a recording into a bag directory (``-o DIR``) also gets that text as
  ``DIR/metadata.yaml`` beside ``DIR/<DIR name>_0.mcap``, which rosbag2 needs to open a directory.

Crash safety: messages go into small chunks (:data:`CHUNK_BYTES` uncompressed, or older than
:data:`CHUNK_AGE_S`); a chunk closed is written and fsync'ed at once. A recorder killed
(SIGKILL, power loss) leaves a file whose complete chunks hold every message but those of the
open chunk, but without the summary and footer that seeking readers (``rosbags``, ``ros2 bag``)
need: :func:`repair` (``edt record --repair IN OUT``) rewrites every complete record into a
finished file. SIGINT / SIGTERM finish the file normally.

The recorder subscribes to a requested topic once the graph shows a publisher of it, with the
QoS rosbag2 chooses (reliable / transient-local only if every publisher offers it) and a deep
history, so that it matches the loop's observers (:data:`edt_tether.nodes.common.OBSERVER_QOS`).
Which topics (:func:`topic_selected`), as ``ros2 bag record``: the TOPICs named, and with ``-a``
every other topic, or with ``-e REGEX`` every topic the expression finds (``re.search``), less
those ``-x REGEX`` finds and, unless ``--include-hidden-topics``, hidden ones (a name part
starting with ``_``); a named TOPIC is always recorded.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import signal
import struct
import sys
import threading
import time
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Footer, Header, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from edt_tether.tools.graph import GraphError, full_topic_name, is_hidden, reader_qos
from edt_tether.tools.graph import message_class as graph_message_class
from edt_tether.tools.graph import split_type_name as graph_split_type_name

#: Uncompressed bytes after which a chunk is closed and written to disk.
CHUNK_BYTES = 64 * 1024
#: Age (wall time, s) after which a chunk with at least one message is closed.
CHUNK_AGE_S = 1.0
#: Period (s) of the graph polls that find requested topics and their publishers.
DISCOVERY_PERIOD_S = 0.1
#: History depth of the recorder's subscriptions (the loop observers' depth).
SUBSCRIPTION_DEPTH = 100_000
#: On SIGINT / SIGTERM, the longest time (s) spent writing messages already received.
DRAIN_TIMEOUT_S = 2.0
MCAP_PROFILE = "ros2"
#: rosbag2 metadata format written (Jazzy's: QoS profiles as YAML lists).
METADATA_VERSION = 9
ROS_DISTRO = "jazzy"
#: custom_data key of the bag metadata saying what publish_time holds.
PUBLISH_TIME_KEY = "edt_tether.publish_time"
SCHEMA_ENCODING = "ros2msg"
MESSAGE_ENCODING = "cdr"
SEPARATOR = "=" * 80
#: Field types of .msg files that are not messages (rosbag2's list plus wstring).
PRIMITIVE_TYPES = frozenset({
    "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
    "int32", "uint32", "int64", "uint64", "string", "wstring"})
_RMW_DURATION_INFINITE_NS = 2**63 - 1
EXIT_OK = 0
EXIT_USAGE = 2
EXIT_RUNTIME = 1


class RecordError(Exception):
    """A recording cannot be made or repaired (the message says why)."""


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``(package, namespace, type)`` of ``pkg/msg/Type`` or ``pkg/Type`` (namespace ``msg``)."""
    try:
        return graph_split_type_name(type_name)
    except GraphError as error:
        raise RecordError(str(error)) from None


def share_directory(package: str) -> Path:
    """``share/<package>`` from the ament index; the venv prefix if AMENT_PREFIX_PATH is unset."""
    prefixes = [p for p in os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep) if p]
    for prefix in prefixes or [sys.prefix]:
        if (Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / package).is_file():
            return Path(prefix) / "share" / package
    raise RecordError(f"package {package!r} not found in the ament index of "
                      f"{os.pathsep.join(prefixes) or sys.prefix} (AMENT_PREFIX_PATH)")


def msg_dependencies(text: str, package: str) -> list[str]:
    """Message types used by the fields of a .msg text, sorted; unqualified ones get ``package``."""
    found = set()
    for line in text.splitlines():
        stripped = line.strip()
        if not stripped or stripped.startswith("#"):
            continue
        field_type = re.split(r"[\s\[<=]", stripped, maxsplit=1)[0]
        if field_type in PRIMITIVE_TYPES:
            continue
        found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return sorted(found)


def message_definition(type_name: str) -> str:
    """The ros2msg schema text of ``type_name``: its .msg file and every dependency after it.

    Built as rosbag2's LocalMessageDefinitionSource (Jazzy) does: depth first, each dependency
    once, in sorted order, introduced by ``\\n`` + 80 ``=`` + ``\\nMSG: <type>\\n``.
    """
    seen: set[str] = set()

    def text_of(name: str) -> str:
        package, namespace, type_ = split_type_name(name)
        path = share_directory(package) / namespace / f"{type_}.msg"
        try:
            text = path.read_text(encoding="utf-8")
        except OSError as error:
            raise RecordError(f"no message definition for {name}: {path}: {error.strerror}") from None
        for dependency in msg_dependencies(text, package):
            if dependency not in seen:
                seen.add(dependency)
                text += f"\n{SEPARATOR}\nMSG: {dependency}\n" + text_of(dependency)
        return text

    return text_of(type_name)


def _duration(nanoseconds: int) -> dict[str, int]:
    nanoseconds = min(int(nanoseconds), _RMW_DURATION_INFINITE_NS)
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def qos_dict(profile: Any) -> dict[str, Any]:
    """One rclpy QoSProfile as rosbag2 (Jazzy, metadata version >= 9) writes it in YAML."""
    return {
        "history": profile.history.name.lower(),
        "depth": int(profile.depth),
        "reliability": profile.reliability.name.lower(),
        "durability": profile.durability.name.lower(),
        "deadline": _duration(profile.deadline.nanoseconds),
        "lifespan": _duration(profile.lifespan.nanoseconds),
        "liveliness": profile.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(profile.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": bool(profile.avoid_ros_namespace_conventions),
    }


def offered_qos_profiles(profiles: Sequence[Any]) -> str:
    """The ``offered_qos_profiles`` channel metadata: a YAML list of :func:`qos_dict`."""
    return yaml.safe_dump([qos_dict(p) for p in profiles], sort_keys=False, default_flow_style=False)


def subscription_qos(offered: Sequence[Any], depth: int = SUBSCRIPTION_DEPTH) -> Any:
    """The recorder's QoS for publishers offering ``offered`` (rosbag2's adapt_request_to_offers)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    reliable = bool(offered) and all(p.reliability == ReliabilityPolicy.RELIABLE for p in offered)
    latched = bool(offered) and all(p.durability == DurabilityPolicy.TRANSIENT_LOCAL for p in offered)
    return reader_qos(reliable, latched, depth)


def message_class(type_name: str) -> type:
    """The Python class of a message type ``pkg/msg/Type``; RecordError if it cannot be imported."""
    try:
        return graph_message_class("/".join(split_type_name(type_name)))
    except GraphError as error:
        raise RecordError(str(error)) from None


def topic_selected(topic: str, topics: Sequence[str] = (), record_all: bool = False,
                   include: re.Pattern[str] | None = None, exclude: re.Pattern[str] | None = None,
                   include_hidden: bool = False) -> bool:
    """Whether ``topic`` is recorded (module docstring): named, or (all / found by ``include``) and
    neither found by ``exclude`` nor hidden without ``include_hidden``."""
    if topic in topics:
        return True
    if not (record_all or (include is not None and include.search(topic))):
        return False
    if exclude is not None and exclude.search(topic):
        return False
    return include_hidden or not is_hidden(topic)


def takes_message_info(executor: Any) -> bool:
    """Whether subscription callbacks spun by ``executor`` may take the message info.

    rclpy's Python executors (``rclpy.executors.Executor``: single- and multi-threaded) pass it;
    rclpy 7.1.6's EventsExecutor (C++) raises ``SystemError: null argument to internal routine``
    on a subscription whose callback takes it (raw or not). Under that one, or an executor not
    known yet, the recorder takes the message alone: publish_time is then the receive time, as
    rosbag2 wrote before it recorded the middleware's timestamps.
    """
    from rclpy.executors import Executor

    return isinstance(executor, Executor)


def bag_file(directory: str | os.PathLike) -> Path:
    """The MCAP file of a bag directory: the one its metadata.yaml names, else its one ``.mcap``."""
    directory = Path(directory)
    metadata = directory / "metadata.yaml"
    if metadata.is_file():
        try:
            names = yaml.safe_load(metadata.read_text(encoding="utf-8"))["rosbag2_bagfile_information"][
                "relative_file_paths"]
        except (yaml.YAMLError, KeyError, TypeError) as error:
            raise RecordError(f"{metadata} is not rosbag2 metadata: {error}") from None
    else:
        names = sorted(p.name for p in directory.glob("*.mcap"))
    if len(names) != 1 or not str(names[0]).endswith(".mcap"):
        listed = ", ".join(map(str, names))
        raise RecordError(f"{directory} is a bag directory of {len(names)} files ({listed}), not of one "
                          ".mcap file")
    return directory / Path(names[0]).name


def _yaml(value: Any) -> str:
    return yaml.safe_dump(value, sort_keys=False, default_flow_style=False)


def bag_metadata(path: Path, topics: Sequence[dict[str, Any]], start_ns: int, end_ns: int,
                 count: int) -> dict[str, Any]:
    """rosbag2's metadata (version 9, Jazzy's keys) of the one-file bag ``path``.

    ``topics``: per topic ``name``, ``type``, ``offered`` (rclpy QoS profiles), ``hash`` and
    ``count``; ``start_ns`` / ``end_ns``: first and last log_time (ns).
    """
    duration = max(0, end_ns - start_ns) if count else 0
    start = start_ns if count else 0
    return {
        "version": METADATA_VERSION,
        "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": count,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t["name"], "type": t["type"],
                                "serialization_format": MESSAGE_ENCODING,
                                "offered_qos_profiles": [qos_dict(q) for q in t["offered"]],
                                "type_description_hash": t["hash"]},
             "message_count": t["count"]}
            for t in topics],
        "compression_format": "",
        "compression_mode": "",
        "relative_file_paths": [path.name],
        "files": [{"path": path.name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": count}],
        "custom_data": None,
        "ros_distro": ROS_DISTRO,
    }


@dataclass
class _Topic:
    channel_id: int
    subscription: Any
    type_name: str = ""
    offered: tuple[Any, ...] = ()
    type_hash: str = ""
    sequence: int = 0


class Recorder:
    """Records topics of the ROS graph seen by ``node`` into a rosbag2-compatible MCAP file.

    Parameters
    ----------
    node
        An rclpy node that the caller spins (any executor); the recorder adds subscriptions and
        two wall-clock timers to it.
    path
        Output file (``.mcap``); overwritten.
    topics
        Topic names to record; with neither ``topics`` nor ``include``: every topic with a
        publisher (``record_all``; as ``ros2 bag record -a``). A topic is subscribed once a
        publisher appears.
    chunk_bytes, chunk_age_s
        A chunk is closed (written, fsync'ed) when it holds more than ``chunk_bytes`` bytes or
        its first message is older than ``chunk_age_s`` (s).
    include, exclude, include_hidden, record_all
        The selection of :func:`topic_selected`.
    metadata_path
        Where to write the bag's metadata.yaml when the recording finishes (a bag directory's);
        None: none (the metadata is in the file's ``rosbag2`` record either way).
    """

    def __init__(self, node: Any, path: str | os.PathLike, topics: Sequence[str] = (),
                 chunk_bytes: int = CHUNK_BYTES, chunk_age_s: float = CHUNK_AGE_S,
                 include: re.Pattern[str] | None = None, exclude: re.Pattern[str] | None = None,
                 include_hidden: bool = False, record_all: bool | None = None,
                 metadata_path: str | os.PathLike | None = None) -> None:
        if chunk_bytes < 1:
            raise ValueError(f"chunk_bytes must be >= 1, got {chunk_bytes}")
        if not chunk_age_s > 0.0:
            raise ValueError(f"chunk_age_s must be > 0, got {chunk_age_s}")
        for topic in topics:
            if not topic.startswith("/"):
                raise ValueError(f"topic {topic!r} must be an absolute name (start with '/')")
        self.node = node
        self.path = Path(path)
        self.topics = tuple(topics)
        self.include, self.exclude, self.include_hidden = include, exclude, include_hidden
        self.record_all = (not topics and include is None) if record_all is None else record_all
        self.metadata_path = None if metadata_path is None else Path(metadata_path)
        self.chunk_bytes = chunk_bytes
        self.chunk_age_s = chunk_age_s
        #: Messages written, by topic.
        self.counts: Counter[str] = Counter()
        self._lock = threading.Lock()
        self._file: BinaryIO | None = None
        self._writer: Writer | None = None
        self._schemas: dict[str, int] = {}
        self._recorded: dict[str, _Topic] = {}
        self._timers: list[Any] = []
        self._chunk_bytes_open = 0
        self._chunk_opened = 0.0
        self._first_log_ns: int | None = None
        self._last_log_ns = 0
        #: Whether publish_time is the source time (:func:`takes_message_info`); set by start().
        self.source_timestamps = False

    @property
    def recording(self) -> bool:
        return self._writer is not None

    def start(self) -> None:
        """Open the file, write the MCAP header and start watching the graph."""
        from rclpy.clock import Clock, ClockType

        if self._writer is not None:
            raise RecordError(f"already recording to {self.path}")
        self.source_timestamps = takes_message_info(self.node.executor)
        self._file = open(self.path, "wb")  # noqa: SIM115 - closed in stop()
        # Chunks are closed by this class (size or age), never by the writer itself.
        self._writer = Writer(self._file, chunk_size=2**62, compression=CompressionType.NONE)
        self._writer.start(profile=MCAP_PROFILE, library="edt_tether record")
        self._sync()
        clock = Clock(clock_type=ClockType.STEADY_TIME)
        self._timers = [self.node.create_timer(DISCOVERY_PERIOD_S, self.discover, clock=clock),
                        self.node.create_timer(min(self.chunk_age_s, 0.1), self._close_old_chunk,
                                               clock=clock)]
        self.discover()

    def stop(self) -> None:
        """Stop subscribing, close the last chunk and finish the file (summary, footer)."""
        for timer in self._timers:
            self.node.destroy_timer(timer)
        self._timers = []
        for recorded in self._recorded.values():
            if recorded.subscription is not None:
                self.node.destroy_subscription(recorded.subscription)
        with self._lock:
            if self._writer is None:
                self._recorded = {}
                return
            metadata = self.metadata()
            self._recorded = {}
            self._writer.add_metadata("rosbag2", {"serialized_metadata": _yaml(metadata)})
            self._writer.finish()
            self._sync()
            assert self._file is not None
            self._file.close()
            self._writer = None
            self._file = None
        if self.metadata_path is not None:
            self.metadata_path.write_text(_yaml({"rosbag2_bagfile_information": metadata}), encoding="utf-8")

    def metadata(self) -> dict[str, Any]:
        """rosbag2's metadata of the recording so far (:func:`bag_metadata`)."""
        topics = [{"name": topic, "type": t.type_name, "offered": t.offered, "hash": t.type_hash,
                   "count": self.counts[topic]} for topic, t in sorted(self._recorded.items()) if t.type_name]
        metadata = bag_metadata(self.path, topics, self._first_log_ns or 0, self._last_log_ns,
                                sum(self.counts.values()))
        metadata["custom_data"] = {PUBLISH_TIME_KEY: "source_timestamp" if self.source_timestamps
                                   else "receive_time"}
        return metadata

    def discover(self) -> None:
        """Subscribe to every requested topic that now has a publisher."""
        if self._writer is None:
            return
        for topic, types in self.node.get_topic_names_and_types():
            if topic in self._recorded or not types:
                continue
            if not topic_selected(topic, self.topics, self.record_all, self.include, self.exclude,
                                  self.include_hidden):
                continue
            publishers = self.node.get_publishers_info_by_topic(topic)
            if not publishers:
                continue
            try:
                self._subscribe(topic, publishers[0].topic_type, publishers)
            except RecordError as error:
                self.node.get_logger().error(f"not recording {topic}: {error}")
                self._recorded[topic] = _Topic(0, None)

    def _subscribe(self, topic: str, type_name: str, publishers: Sequence[Any]) -> None:
        msg_type = message_class(type_name)
        offered = [info.qos_profile for info in publishers if info.topic_type == type_name]
        type_hash = str(publishers[0].topic_type_hash)
        with self._lock:
            assert self._writer is not None
            if type_name not in self._schemas:
                self._schemas[type_name] = self._writer.register_schema(
                    type_name, SCHEMA_ENCODING, message_definition(type_name).encode("utf-8"))
            channel_id = self._writer.register_channel(
                topic, MESSAGE_ENCODING, self._schemas[type_name],
                {"offered_qos_profiles": offered_qos_profiles(offered), "topic_type_hash": type_hash})
        recorded = _Topic(channel_id, None, type_name, tuple(offered), type_hash)
        if self.source_timestamps:
            # Two parameters: rclpy then passes the message info (the middleware's timestamps) too.
            callback = lambda data, info: self._on_message(topic, recorded, data, info)  # noqa: E731
        else:
            callback = lambda data: self._on_message(topic, recorded, data, {})  # noqa: E731
        recorded.subscription = self.node.create_subscription(
            msg_type, topic, callback, subscription_qos(offered), raw=True)
        self._recorded[topic] = recorded
        self.node.get_logger().info(f"recording {topic} ({type_name})")

    def _on_message(self, topic: str, recorded: _Topic, data: bytes, info: dict[str, int]) -> None:
        received_ns = info.get("received_timestamp") or time.time_ns()
        source_ns = info.get("source_timestamp") or received_ns
        with self._lock:
            if self._writer is None:
                return
            recorded.sequence += 1
            self._writer.add_message(recorded.channel_id, log_time=received_ns, data=data,
                                     publish_time=source_ns, sequence=recorded.sequence)
            self.counts[topic] += 1
            if self._first_log_ns is None:
                self._first_log_ns = received_ns
            self._first_log_ns = min(self._first_log_ns, received_ns)
            self._last_log_ns = max(self._last_log_ns, received_ns)
            if self._chunk_bytes_open == 0:
                self._chunk_opened = time.monotonic()
            self._chunk_bytes_open += len(data) + 31  # + the Message record's own fields
            if self._chunk_bytes_open > self.chunk_bytes:
                self._close_chunk()

    def _close_old_chunk(self) -> None:
        with self._lock:
            if (self._writer is not None and self._chunk_bytes_open
                    and time.monotonic() - self._chunk_opened >= self.chunk_age_s):
                self._close_chunk()

    def _close_chunk(self) -> None:
        """Write the open chunk and its message indexes, and fsync (the lock is held)."""
        assert self._writer is not None
        self._writer.flush()
        self._sync()
        self._chunk_bytes_open = 0

    def _sync(self) -> None:
        assert self._file is not None
        self._file.flush()
        os.fsync(self._file.fileno())


@dataclass
class RepairResult:
    messages: int
    channels: int
    #: Whether the input ended without a footer (an unfinished recording).
    truncated: bool


def repair(source: str | os.PathLike, target: str | os.PathLike) -> RepairResult:
    """Rewrite every complete record of a (possibly unfinished) recording into a finished file.

    Reads ``source`` front to back (chunks are checked against their CRC); schemas, channels
    and messages before the first incomplete or damaged record are written to ``target``
    (overwritten) with a summary and footer, in their original order.
    """
    source, target = Path(source), Path(target)
    if source.resolve() == target.resolve():
        raise RecordError("the repaired file must differ from the input")
    with open(source, "rb") as handle, open(target, "wb") as out:
        writer = Writer(out, chunk_size=CHUNK_BYTES, compression=CompressionType.NONE)
        schema_ids: dict[int, int] = {}
        channel_ids: dict[int, int] = {}
        profile_written = False
        messages = 0
        truncated = True
        try:
            for record in StreamReader(handle, validate_crcs=True).records:
                if isinstance(record, Header):
                    writer.start(profile=record.profile, library="edt_tether record --repair")
                    profile_written = True
                elif not profile_written:
                    break
                elif isinstance(record, Schema):
                    schema_ids[record.id] = writer.register_schema(record.name, record.encoding, record.data)
                elif isinstance(record, Channel):
                    channel_ids[record.id] = writer.register_channel(
                        record.topic, record.message_encoding, schema_ids.get(record.schema_id, 0),
                        dict(record.metadata))
                elif isinstance(record, Message) and record.channel_id in channel_ids:
                    writer.add_message(channel_ids[record.channel_id], record.log_time, record.data,
                                       record.publish_time, record.sequence)
                    messages += 1
                elif isinstance(record, Footer):
                    truncated = False
        except (McapError, EOFError, struct.error, ValueError):
            truncated = True
        if profile_written:
            writer.finish()
    if not profile_written:
        target.unlink()
        raise RecordError(f"{source} is not an MCAP file or holds no complete header")
    return RepairResult(messages, len(channel_ids), truncated)


def build_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser

    parser = _Parser(
        prog="edt record",
        description="Record topics to a rosbag2-compatible MCAP bag until Ctrl-C / SIGTERM (ros2 bag "
                    "record's -o, -a, -e, -x), or repair an unfinished recording.")
    parser.add_argument("topics", nargs="*", metavar="TOPIC",
                        help="topics to record (names without a leading '/' are taken from the root); "
                        "a first argument ending in .mcap is the output file, as -o FILE.mcap")
    parser.add_argument("-o", "--output", default=None, metavar="PATH",
                        help="a bag directory PATH (PATH/<name>_0.mcap and PATH/metadata.yaml, must not "
                        "exist), or with the suffix .mcap one file (overwritten); default: a directory "
                        "rosbag2_YYYY_MM_DD-HH_MM_SS")
    parser.add_argument("-a", "--all", dest="record_all", action="store_true",
                        help="every topic with a publisher (hidden ones with --include-hidden-topics)")
    parser.add_argument("-e", "--regex", default=None, metavar="REGEX",
                        help="also every topic the regular expression finds in its name")
    parser.add_argument("-x", "--exclude-regex", default=None, metavar="REGEX",
                        help="not the topics of -a or -e this regular expression finds")
    parser.add_argument("--include-hidden-topics", action="store_true",
                        help="-a and -e also take hidden topics (a name part starting with '_')")
    parser.add_argument("--repair", nargs=2, metavar=("IN", "OUT"),
                        help="rewrite the complete part of an unfinished recording IN into OUT")
    parser.add_argument("--duration", type=float, default=None, metavar="S",
                        help="stop after S seconds of wall time (> 0)")
    parser.add_argument("--chunk-size", type=int, default=CHUNK_BYTES, metavar="BYTES",
                        help=f"close a chunk beyond this size (>= 1; default {CHUNK_BYTES})")
    parser.add_argument("--chunk-age", type=float, default=CHUNK_AGE_S, metavar="S",
                        help=f"close a chunk this old (s, > 0; default {CHUNK_AGE_S:g})")
    parser.add_argument("--node-name", default="edt_recorder", help="name of the recorder node")
    return parser


def _regex(parser: argparse.ArgumentParser, flag: str, text: str | None) -> re.Pattern[str] | None:
    if text is None:
        return None
    try:
        return re.compile(text)
    except re.error as error:
        parser.error(f"argument {flag}: {text!r} is not a regular expression: {error}")


def _check_args(parser: argparse.ArgumentParser, args: argparse.Namespace) -> None:
    """Resolve the output (args.file, args.bag_directory) and the selection; exit 2 on bad arguments."""
    args.file = args.bag_directory = None
    if args.topics and args.topics[0].endswith(".mcap"):
        if args.output is not None:
            parser.error(f"argument -o: given, and {args.topics[0]!r} names an output file too")
        args.output, args.topics = args.topics[0], args.topics[1:]
    if args.repair is not None:
        if args.output is not None or args.topics or args.record_all or args.regex is not None:
            parser.error("--repair takes IN and OUT and no output, TOPIC, -a or -e")
        return
    if args.duration is not None and not args.duration > 0.0:
        parser.error(f"argument --duration: must be > 0, got {args.duration:g}")
    if args.chunk_size < 1:
        parser.error(f"argument --chunk-size: must be >= 1, got {args.chunk_size}")
    if not args.chunk_age > 0.0:
        parser.error(f"argument --chunk-age: must be > 0, got {args.chunk_age:g}")
    if args.exclude_regex is not None and not (args.record_all or args.regex is not None):
        parser.error("argument -x: filters the topics of -a or -e, and neither is given")
    if not (args.topics or args.record_all or args.regex is not None):
        parser.error("nothing to record: give TOPIC names, -a (every topic) or -e REGEX, as ros2 bag record")
    args.include = _regex(parser, "-e", args.regex)
    args.exclude = _regex(parser, "-x", args.exclude_regex)
    topics = []
    for topic in args.topics:
        try:
            topics.append(full_topic_name(topic))
        except GraphError as error:
            parser.error(f"argument TOPIC: {error}")
    args.topics = topics
    output = args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S")
    if output.endswith(".mcap"):
        args.file = output
        return
    directory = Path(output)
    if directory.exists():
        parser.error(f"argument -o: the bag directory {output!r} already exists")
    args.bag_directory = directory
    args.file = str(directory / f"{directory.name}_0.mcap")


def _drain(executor: Any, recorder: Recorder, timeout_s: float = DRAIN_TIMEOUT_S) -> None:
    """Write the messages already received but not yet taken (until none is left or timeout)."""
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        before = sum(recorder.counts.values())
        executor.spin_once(timeout_sec=0.05)
        if sum(recorder.counts.values()) == before:
            return


def _record(args: argparse.Namespace) -> int:
    """Record until SIGINT / SIGTERM / ``--duration``; the file is finished before rclpy stops."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    stop = threading.Event()
    for signum in (signal.SIGINT, signal.SIGTERM):
        signal.signal(signum, lambda _signum, _frame: stop.set())
    rclpy.init(args=["edt_record"], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(args.node_name)
    if args.bag_directory is not None:
        args.bag_directory.mkdir(parents=True)
    recorder = Recorder(node, args.file, args.topics, args.chunk_size, args.chunk_age, args.include,
                        args.exclude, args.include_hidden_topics, args.record_all,
                        None if args.bag_directory is None else args.bag_directory / "metadata.yaml")
    deadline = math.inf if args.duration is None else time.monotonic() + args.duration
    try:
        executor = SingleThreadedExecutor()
        executor.add_node(node)  # before start(): the recorder's callbacks depend on the executor
        recorder.start()
        print(f"recording to {args.file}; Ctrl-C to stop", flush=True)
        while not stop.is_set() and time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        _drain(executor, recorder)
    finally:
        recorder.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    total = sum(recorder.counts.values())
    per_topic = ", ".join(f"{topic}: {count}" for topic, count in sorted(recorder.counts.items()))
    print(f"wrote {args.file}: {total} messages" + (f" ({per_topic})" if per_topic else ""), flush=True)
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """``edt record [-o PATH] [-a] [-e REGEX] [-x REGEX] [TOPIC ...]``, ``--repair IN OUT``: exit status."""
    parser = build_parser()
    args = parser.parse_args(list(sys.argv[1:] if argv is None else argv))
    _check_args(parser, args)
    try:
        if args.repair is not None:
            result = repair(*args.repair)
            print(f"wrote {args.repair[1]}: {result.messages} messages on {result.channels} channels"
                  + (" (input was unfinished)" if result.truncated else ""))
            return EXIT_OK
        return _record(args)
    except (RecordError, OSError) as error:
        print(f"edt record: error: {error}", file=sys.stderr)
        return EXIT_RUNTIME
