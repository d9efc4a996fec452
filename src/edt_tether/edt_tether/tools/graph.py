"""The ROS graph as the command-line tools see it: topic types, endpoints and their QoS.

``edt topics`` (this module's :func:`topics_main`) lists the topics with their types and
publisher / subscriber counts, like ``ros2 topic list -t`` plus ``ros2 topic info``; ``-v``
adds each endpoint's node and QoS. Discovery delivers the graph piece by piece (participants,
then endpoints, then their node names), over up to seconds on a loaded machine, so the list is
printed once it has not changed for :data:`SETTLE_S` with every endpoint's node named
(:class:`GraphSettler`), or after ``--wait S`` exactly; a list that may still be partial then
comes with a warning on stderr, never silently. :mod:`edt_tether.tools.echo` uses the helpers to find a
topic's type on the graph and a QoS that matches its publishers.

The tools' own node is hidden (its name starts with ``_``, as ros2cli's nodes) and its own
endpoints (``/parameter_events``) are not counted. Nothing here imports rclpy at module
level: ``edt --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os
import re
import sys
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

EXIT_OK = 0
#: The topic exists but cannot be read (its message type is not importable here).
EXIT_FAILED = 1
EXIT_USAGE = 2
#: Same status as ``edt launch`` on a timeout.
EXIT_TIMEOUT = 4
#: How often the graph is polled while waiting for a topic (s).
POLL_S = 0.05
#: ``edt topics``: the graph counts as complete once unchanged this long, every node named (s).
SETTLE_S = 1.0
#: ... or, while no topic at all has appeared, this long (discovery may take seconds under load).
EMPTY_SETTLE_S = 3.0
#: ... and the list is printed (with a warning) at the latest after this long without ``--wait``.
MAX_WAIT_S = 10.0
#: What rmw reports as the node of an endpoint whose node is not known yet.
UNKNOWN_NODE = "_NODE_NAME_UNKNOWN_"


class GraphError(Exception):
    """A tool cannot go on; ``exit_code`` is what the command exits with."""

    def __init__(self, message: str, exit_code: int) -> None:
        super().__init__(message)
        self.exit_code = exit_code


@dataclass(frozen=True)
class Endpoint:
    """One publisher or subscriber of a topic, as discovery reports it."""

    node: str
    type_name: str
    reliable: bool
    transient_local: bool

    @property
    def qos_text(self) -> str:
        return (f"{'reliable' if self.reliable else 'best_effort'}, "
                f"{'transient_local' if self.transient_local else 'volatile'}")


@dataclass(frozen=True)
class TopicInfo:
    name: str
    types: tuple[str, ...]
    publishers: tuple[Endpoint, ...]
    subscribers: tuple[Endpoint, ...]


def full_topic_name(topic: str) -> str:
    """``topic`` as an absolute name (``edt/x`` -> ``/edt/x``); GraphError (usage) if invalid."""
    from rclpy.validate_full_topic_name import validate_full_topic_name

    name = topic if topic.startswith("/") else "/" + topic
    try:
        validate_full_topic_name(name)
    except Exception as error:  # rclpy's InvalidTopicNameException; its 2nd and 3rd lines point at the spot
        reason = str(error).splitlines()[0].removeprefix("Invalid topic name: ").rstrip(":")
        raise GraphError(f"topic {topic!r} is not a valid ROS topic name: {reason}", EXIT_USAGE) from None
    return name


_NAME = r"[A-Za-z][A-Za-z0-9_]*"
_TYPE_NAME = re.compile(rf"^({_NAME})/(?:({_NAME})/)?({_NAME})$")


def split_type_name(type_name: str) -> tuple[str, str, str]:
    """``(package, namespace, type)`` of ``pkg/msg/Type`` or ``pkg/Type`` (namespace ``msg``)."""
    match = _TYPE_NAME.match(type_name)
    if match is None:
        raise GraphError(f"type name {type_name!r} is not of the form pkg/msg/Type or pkg/Type", EXIT_USAGE)
    package, namespace, name = match.groups()
    return package, namespace or "msg", name


def normalized_type_name(type_name: str) -> str:
    """``pkg/Type`` or ``pkg/msg/Type`` as ``pkg/msg/Type`` (the form the graph reports)."""
    return "/".join(split_type_name(type_name))


def message_class(type_name: str) -> type:
    """The Python class of ``pkg/msg/Type`` (imported from the ``pkg.msg`` module)."""
    parts = type_name.split("/")
    if len(parts) != 3 or not all(parts):
        raise GraphError(f"message type {type_name!r} is not of the form pkg/msg/Type", EXIT_FAILED)
    package, kind, name = parts
    try:
        return getattr(importlib.import_module(f"{package}.{kind}"), name)
    except (ImportError, AttributeError) as error:
        raise GraphError(f"message type {type_name} cannot be imported here ({error}); is its interface "
                         "package installed in this Python environment?", EXIT_FAILED) from None


@contextmanager
def graph_node(purpose: str) -> Iterator[Any]:
    """A hidden rclpy node in its own context on the environment's ROS_DOMAIN_ID."""
    import rclpy
    from rclpy.context import Context
    from rclpy.signals import SignalHandlerOptions

    from edt_tether.nodes.common import close_context

    context = Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        node = rclpy.create_node(f"_edt_{purpose}_{os.getpid()}", context=context, enable_rosout=False,
                                 start_parameter_services=False)
        yield node
    finally:
        close_context(context, [] if node is None else [node])


def _endpoints(node: Any, infos: Sequence[Any]) -> tuple[Endpoint, ...]:
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    own = (node.get_name(), node.get_namespace())
    found = []
    for info in infos:
        if (info.node_name, info.node_namespace) == own:
            continue
        namespace = info.node_namespace.rstrip("/")
        found.append(Endpoint(
            node=f"{namespace}/{info.node_name}", type_name=info.topic_type,
            reliable=info.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
            transient_local=info.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL))
    return tuple(sorted(found, key=lambda e: e.node))


def topic_info(node: Any, name: str, types: Sequence[str]) -> TopicInfo:
    return TopicInfo(name, tuple(types), _endpoints(node, node.get_publishers_info_by_topic(name)),
                     _endpoints(node, node.get_subscriptions_info_by_topic(name)))


def list_topics(node: Any, include_hidden: bool = False) -> list[TopicInfo]:
    """Every topic with at least one endpoint besides ``node``'s own, sorted by name."""
    found = []
    for name, types in node.get_topic_names_and_types():
        if not include_hidden and is_hidden(name):
            continue
        info = topic_info(node, name, types)
        if info.publishers or info.subscribers:
            found.append(info)
    return sorted(found, key=lambda info: info.name)


def wait_for_publisher(node: Any, topic: str, timeout_s: float) -> TopicInfo:
    """The topic once it has a publisher of one known type; GraphError (timeout) after ``timeout_s``."""
    deadline = time.monotonic() + timeout_s
    info = None
    while True:
        types = dict(node.get_topic_names_and_types()).get(topic)
        if types:
            info = topic_info(node, topic, types)
            if info.publishers:
                break
        if time.monotonic() >= deadline:
            domain = os.environ.get("ROS_DOMAIN_ID", "0")
            if info is None:
                what = "did not appear on the ROS graph"
            else:
                what = f"has subscribers but no publisher ({len(info.subscribers)} subscriber(s))"
            raise GraphError(f"topic {topic} {what} within {timeout_s:g} s (ROS_DOMAIN_ID={domain})",
                             EXIT_TIMEOUT)
        time.sleep(POLL_S)
    kinds = sorted({p.type_name for p in info.publishers})
    if len(kinds) != 1:
        raise GraphError(f"topic {topic} is published with several types: {', '.join(kinds)}", EXIT_FAILED)
    return info


def reader_qos(reliable: bool, transient_local: bool, depth: int) -> Any:
    """A keep-last reader QoS of ``depth`` with the given reliability and durability."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if transient_local else DurabilityPolicy.VOLATILE)


def matching_qos(publishers: Sequence[Endpoint], depth: int) -> Any:
    """A reader QoS every publisher can serve, keeping the strongest they all offer.

    Reliable only if all publishers are reliable (a reliable reader does not match a
    best-effort writer), transient-local only if all are (then a late reader gets their
    history), as ``ros2 topic echo`` and rosbag2 (adapt_request_to_offers) choose. Without a
    publisher yet: best effort and volatile, which every publisher that appears later matches.
    """
    return reader_qos(bool(publishers) and all(p.reliable for p in publishers),
                      bool(publishers) and all(p.transient_local for p in publishers), depth)


def qos_choices(policy: str) -> list[str]:
    """ros2cli's choices of ``--qos-reliability`` / ``--qos-durability`` (rclpy's short keys, less
    ``unknown``, which no reader can request)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    kind = {"reliability": ReliabilityPolicy, "durability": DurabilityPolicy}[policy]
    return [key for key in kind.short_keys() if key != "unknown"]


def override_qos(qos: Any, reliability: str | None = None, durability: str | None = None) -> Any:
    """``qos`` with the policies given by their short keys (``reliable``, ``transient_local``, ...)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy

    if reliability is not None:
        qos.reliability = ReliabilityPolicy.get_from_short_key(reliability)
    if durability is not None:
        qos.durability = DurabilityPolicy.get_from_short_key(durability)
    return qos


def is_hidden(name: str) -> bool:
    """A hidden topic or node name: one of its parts starts with ``_`` (ros2cli's rule)."""
    return any(part.startswith("_") for part in name.split("/"))


def format_topics(topics: Sequence[TopicInfo], verbose: bool = False) -> list[str]:
    """One line per topic (name, type, counts); with ``verbose`` one more per endpoint."""
    if not topics:
        return []
    name_width = max(len(t.name) for t in topics)
    type_width = max(len(", ".join(t.types)) for t in topics)
    lines = []
    for topic in topics:
        lines.append(f"{topic.name:<{name_width}}  {', '.join(topic.types):<{type_width}}  "
                     f"publishers: {len(topic.publishers)}  subscribers: {len(topic.subscribers)}")
        if verbose:
            for role, endpoints in (("publisher", topic.publishers), ("subscriber", topic.subscribers)):
                lines.extend(f"    {role:<10}  {e.node}  ({e.qos_text})" for e in endpoints)
    return lines


def _unnamed(topics: Sequence[TopicInfo]) -> bool:
    return any(UNKNOWN_NODE in e.node for t in topics for e in (*t.publishers, *t.subscribers))


class GraphSettler:
    """When a tool has seen enough of the graph: no change for a while, every endpoint's node named.

    No ROS here: :meth:`update` gets what the graph showed (any comparable value) and the time.

    Parameters
    ----------
    start_s : time of the first look (s, monotonic).
    wait_s : listen exactly this long (``--wait``); None: until settled, at most ``max_wait_s``.
    """

    def __init__(self, start_s: float, wait_s: float | None = None, settle_s: float = SETTLE_S,
                 empty_settle_s: float = EMPTY_SETTLE_S, max_wait_s: float = MAX_WAIT_S) -> None:
        self.start_s = start_s
        self.wait_s = wait_s
        self.settle_s = settle_s
        self.empty_settle_s = empty_settle_s
        self.max_wait_s = max_wait_s
        self._seen: Any = None
        self._complete = False
        self._empty = True
        self.changed_s = start_s

    def update(self, seen: Any, complete: bool, empty: bool, now_s: float) -> None:
        """What the graph shows at ``now_s``; ``complete``: every endpoint's node is named."""
        if seen != self._seen:
            self._seen = seen
            self.changed_s = now_s
        self._complete = complete
        self._empty = empty

    def settled(self, now_s: float) -> bool:
        """Unchanged for the settle time (longer while empty), and complete."""
        quiet = self.empty_settle_s if self._empty else self.settle_s
        return self._complete and now_s - self.changed_s >= quiet

    def done(self, now_s: float) -> bool:
        """Whether to stop listening and print."""
        if self.wait_s is not None:
            return now_s - self.start_s >= self.wait_s
        return self.settled(now_s) or now_s - self.start_s >= self.max_wait_s

    def warning(self, now_s: float) -> str | None:
        """Why the list printed at ``now_s`` may be partial, or None."""
        if self.settled(now_s):
            return None
        listened = now_s - self.start_s
        if not self._complete:
            why = "some endpoints' nodes were not named yet"
        else:
            why = f"it last changed {now_s - self.changed_s:.1f} s before the end"
        return (f"the graph was still changing after {listened:.1f} s of discovery ({why}); the list may be "
                "incomplete: run again, or give a longer --wait")


def topics_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser, finite_number

    parser = _Parser(prog="edt topics", description="List the topics of the ROS graph (this ROS_DOMAIN_ID) "
                     "with their types, publishers and subscribers.")
    parser.add_argument("-v", "--verbose", action="store_true",
                        help="also each publisher's and subscriber's node and QoS")
    parser.add_argument("--include-hidden", action="store_true", help="also topics with a name part "
                        "starting with '_' (e.g. action internals)")
    parser.add_argument("--wait", type=finite_number("--wait", high=86400.0, unit="s"),
                        default=None, metavar="S",
                        help=f"listen to discovery exactly S seconds (default: until the graph has not "
                        f"changed for {SETTLE_S:g} s, {EMPTY_SETTLE_S:g} s while empty, at most "
                        f"{MAX_WAIT_S:g} s); a list that may be partial is printed with a warning")
    return parser


def topics_main(argv: list[str] | None = None) -> int:
    args = topics_parser().parse_args(sys.argv[1:] if argv is None else argv)
    try:
        with graph_node("topics") as node:
            settler = GraphSettler(time.monotonic(), args.wait)
            while True:
                topics = list_topics(node, args.include_hidden)
                now = time.monotonic()
                settler.update(tuple(topics), not _unnamed(topics), not topics, now)
                if settler.done(now):
                    break
                time.sleep(POLL_S)
    except KeyboardInterrupt:
        return EXIT_OK
    lines = format_topics(topics, args.verbose)
    warning = settler.warning(now)
    if warning is not None:
        print(f"edt topics: warning: {warning}", file=sys.stderr)
    if not lines:
        print(f"edt topics: no topics found within {now - settler.start_s:.1f} s (ROS_DOMAIN_ID="
              f"{os.environ.get('ROS_DOMAIN_ID', '0')})", file=sys.stderr)
    for line in lines:
        print(line)
    sys.stdout.flush()
    return EXIT_OK
