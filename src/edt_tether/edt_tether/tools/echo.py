"""`edt echo TOPIC [TYPE]`: print the messages of any topic on the graph, like ``ros2 topic echo``.

- The type is the one the topic's publishers announce (``pkg/msg/Type``, imported from the
  ``pkg.msg`` module), so any message installed in this Python prints, not only the project's;
  or TYPE (``pkg/msg/Type`` or ``pkg/Type``), as ``ros2 topic echo`` takes it: then echo does
  not wait for a publisher, and refuses a TYPE other than the one publishers announce.
- The reader's QoS follows the publishers' (:func:`edt_tether.tools.graph.matching_qos`):
  reliable / transient-local only when every publisher offers it, so a best-effort or volatile
  publisher still matches, and a transient-local one hands over its history (the loop
  topics keep their last samples: echoing one after a run shows its last ten messages).
  ``--qos-reliability`` / ``--qos-durability`` (ros2cli's names and choices) replace that
  choice for their policy only; a publisher the request cannot match is reported on stderr.
- Output, as ``ros2 topic echo`` (rosidl_runtime_py's message_to_yaml / message_to_csv): each
  message as YAML, nested fields indented, ``---`` after each (same field order, same PyYAML
  rendering of numbers and strings). ``--field a.b`` prints that field of each message: a
  message as YAML, a value as its text, each followed by ``---``. ``--csv``: one line per message,
  every leaf field in .msg order separated by commas, no quoting, an empty sequence as one empty
  value. Differences from ros2cli: a ``byte`` prints as its integer value (``level: 1``, not
  ``level: "\\x01"``; ``1``, not ``b'\\x01'``), a sequence chosen with ``--field`` as a list
  (``[1.0, 2.0]``, not ``array('d', ...)``), and ``--csv-header`` (not in ros2cli) adds a line of
  flattened field names (``header.stamp.sec``, ``status[0].values[1].key``), again whenever the
  layout changes (a sequence of another length).

Exit status: 0 (all requested messages printed, or Ctrl-C / closed pipe), 1 the type cannot
be imported or differs from the topic's, 2 bad arguments (a ``--field`` the type lacks too),
4 timeout (the message names the topic and ROS_DOMAIN_ID).
"""

from __future__ import annotations

import argparse
import array
import math
import os
import signal
import sys
import time
from collections import deque
from collections.abc import Iterator
from typing import Any, TextIO

import numpy as np
import yaml

from edt_tether.tools.graph import (
    EXIT_FAILED,
    EXIT_OK,
    EXIT_TIMEOUT,
    EXIT_USAGE,
    GraphError,
    full_topic_name,
    graph_node,
    matching_qos,
    message_class,
    normalized_type_name,
    override_qos,
    qos_choices,
    topic_info,
    wait_for_publisher,
)

#: How long to wait for the topic to have a publisher when --timeout is not given (s).
DEFAULT_TOPIC_TIMEOUT_S = 10.0
#: Reader history depth (as ``ros2 topic echo``).
READER_DEPTH = 10
SEPARATOR = "---"


def message_fields(msg: Any) -> dict[str, Any]:
    """``msg`` as plain Python values: field name -> value, nested messages as dicts, in .msg order."""
    return {name: _plain(getattr(msg, name)) for name in msg.get_fields_and_field_types()}


def _plain(value: Any) -> Any:
    if isinstance(value, np.generic):  # first: numpy.float64 is also a float, but not for PyYAML
        return value.item()
    if isinstance(value, (bool, int, float, str)):
        return value
    if isinstance(value, bytes):
        return value[0] if len(value) == 1 else list(value)
    if isinstance(value, (list, tuple, array.array, np.ndarray)):
        return [_plain(item) for item in value]
    if hasattr(value, "get_fields_and_field_types"):
        return message_fields(value)
    raise TypeError(f"cannot print a value of type {type(value).__name__}")


def message_yaml(msg: Any) -> str:
    """The YAML block of ``msg`` (ends with a newline), as ``ros2 topic echo`` prints it."""
    return yaml.safe_dump(message_fields(msg), sort_keys=False, allow_unicode=True, width=sys.maxsize,
                          default_flow_style=False)


def flatten(fields: dict[str, Any], prefix: str = "") -> Iterator[tuple[str, Any]]:
    """(dotted name, value) of every leaf of :func:`message_fields` output; sequences as ``name[i]``.

    An empty sequence is one leaf ``(name, "")``: ros2cli's message_to_csv prints it as one
    empty value.
    """
    for key, value in fields.items():
        yield from _flatten_value(f"{prefix}{key}", value)


def _flatten_value(name: str, value: Any) -> Iterator[tuple[str, Any]]:
    if isinstance(value, dict):
        yield from flatten(value, name + ".")
    elif isinstance(value, list):
        if not value:
            yield name, ""
        for index, item in enumerate(value):
            yield from _flatten_value(f"{name}[{index}]", item)
    else:
        yield name, value


def csv_line(msg: Any) -> str:
    """``msg`` as ros2cli's ``--csv`` prints it: leaf values joined by commas, ``str`` of each."""
    return ",".join(str(value) for _, value in flatten(message_fields(msg)))


class CsvPrinter:
    """One line per message (:func:`csv_line`); with ``header`` a line of field names first, and
    again whenever the flattened layout changes."""

    def __init__(self, out: TextIO, header: bool = False) -> None:
        self._out = out
        self._header = header
        self._columns: list[str] | None = None

    def write(self, msg: Any) -> None:
        pairs = list(flatten(message_fields(msg)))
        columns = [name for name, _ in pairs]
        if self._header and columns != self._columns:
            self._out.write(",".join(columns) + "\n")
            self._columns = columns
        self._out.write(",".join(str(value) for _, value in pairs) + "\n")
        self._out.flush()


class YamlPrinter:
    def __init__(self, out: TextIO) -> None:
        self._out = out

    def write(self, msg: Any) -> None:
        self._out.write(message_yaml(msg) + SEPARATOR + "\n")
        self._out.flush()


class FieldPrinter:
    """``--field``: the selected part of each message, a message through ``printer``, a value as text."""

    def __init__(self, path: list[str], printer: CsvPrinter | YamlPrinter, out: TextIO) -> None:
        self._path = path
        self._printer = printer
        self._out = out

    def write(self, msg: Any) -> None:
        for name in self._path:
            msg = getattr(msg, name)
        if hasattr(msg, "get_fields_and_field_types"):
            self._printer.write(msg)
            return
        self._out.write(f"{_plain(msg)}\n{SEPARATOR}\n")
        self._out.flush()


def field_path(msg_type: type, field: str) -> list[str]:
    """``--field a.b`` as ``["a", "b"]`` after checking that ``msg_type`` has it; GraphError (usage)."""
    path = [part for part in field.split(".") if part]
    if not path:
        raise GraphError(f"argument --field: {field!r} names no field", EXIT_USAGE)
    value: Any = msg_type()
    for depth, name in enumerate(path):
        fields = value.get_fields_and_field_types() if hasattr(value, "get_fields_and_field_types") else {}
        if name not in fields:
            where = ".".join(path[:depth]) or type(value).__name__
            known = ", ".join(fields) or "none: it is not a message"
            raise GraphError(f"argument --field: {where} has no field {name!r} (fields: {known})", EXIT_USAGE)
        value = getattr(value, name)
    return path


def _count(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from edt_tether.cli import _Parser, finite_number

    parser = _Parser(prog="edt echo", description="Print the messages of a topic (any type on the graph "
                     "of this ROS_DOMAIN_ID) as YAML, or as CSV with --csv, like ros2 topic echo.")
    parser.add_argument("topic", metavar="TOPIC", help="topic name, e.g. /edt/tether_state")
    parser.add_argument("message_type", nargs="?", metavar="TYPE", default=None,
                        help="message type, e.g. edt_interfaces/msg/TetherState (default: the type the "
                        "topic's publishers announce; given, echo does not wait for a publisher)")
    parser.add_argument("--qos-reliability", choices=qos_choices("reliability"), default=None,
                        help="reader reliability (default: what every publisher offers)")
    parser.add_argument("--qos-durability", choices=qos_choices("durability"), default=None,
                        help="reader durability (default: what every publisher offers)")
    parser.add_argument("--field", default=None, metavar="NAME",
                        help="print only this field of each message; '.' selects sub-fields "
                        "(e.g. header.stamp)")
    amount = parser.add_mutually_exclusive_group()
    amount.add_argument("--once", action="store_true", help="print one message and exit")
    amount.add_argument("--count", type=_count, default=None, metavar="N", help="print N messages and exit")
    parser.add_argument("--csv", action="store_true", help="one line per message: every field's value, "
                        "comma-separated (ros2 topic echo --csv)")
    parser.add_argument("--csv-header", action="store_true", help="with --csv: first a line of the "
                        "flattened field names, again whenever they change")
    parser.add_argument("--timeout", type=finite_number("--timeout", positive=True, unit="s"),
                        default=None, metavar="S",
                        help="exit with status 4 if the topic has no publisher after S seconds "
                        f"(default {DEFAULT_TOPIC_TIMEOUT_S:g}; not waited for when TYPE is given) or, "
                        "with --once/--count, if the messages have not all arrived after S seconds "
                        "(default: no limit)")
    return parser


def _incompatible(name: str, out: TextIO) -> Any:
    def report(status: Any) -> None:
        policy = str(getattr(status.last_policy_kind, "name", status.last_policy_kind))
        policy = policy.removeprefix("RMW_QOS_POLICY_")
        out.write(f"edt echo: warning: a publisher of {name} offers a QoS this reader cannot match "
                  f"(policy {policy}); no message of it will arrive\n")
        out.flush()
    return report


def _publishers_of_type(node: Any, name: str, wanted: str) -> tuple[Any, ...]:
    """The publishers of ``name``; GraphError if one publishes another type than ``wanted``."""
    publishers = topic_info(node, name, ()).publishers
    others = sorted({p.type_name for p in publishers} - {wanted})
    if others:
        raise GraphError(f"topic {name} is published as {', '.join(others)}, not {wanted}", EXIT_FAILED)
    return publishers


def echo(topic: str, count: int | None, as_csv: bool, timeout_s: float | None, out: TextIO,
         type_name: str | None = None, reliability: str | None = None, durability: str | None = None,
         field: str | None = None, csv_header: bool = False, err: TextIO = sys.stderr) -> int:
    """Print ``count`` messages of ``topic`` (``None``: until interrupted); raises GraphError."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    from rclpy.executors import SingleThreadedExecutor

    name = full_topic_name(topic)
    start = time.monotonic()
    printer: Any = CsvPrinter(out, csv_header) if as_csv else YamlPrinter(out)
    with graph_node("echo") as node:
        if type_name is None:
            info = wait_for_publisher(node, name, DEFAULT_TOPIC_TIMEOUT_S if timeout_s is None else timeout_s)
            msg_type = message_class(info.publishers[0].type_name)
            publishers = info.publishers
        else:
            wanted = normalized_type_name(type_name)
            msg_type = message_class(wanted)
            publishers = _publishers_of_type(node, name, wanted)
        if field is not None:
            printer = FieldPrinter(field_path(msg_type, field), printer, out)
        received: deque[Any] = deque()

        def subscribe(publishers: tuple[Any, ...]) -> Any:
            qos = override_qos(matching_qos(publishers, READER_DEPTH), reliability, durability)
            # a lambda: rclpy reads the callback's signature, which a builtin method lacks
            return node.create_subscription(msg_type, name, lambda msg: received.append(msg), qos,
                                            event_callbacks=SubscriptionEventCallbacks(
                                                incompatible_qos=_incompatible(name, err)))

        subscription = subscribe(publishers)
        # TYPE given before any publisher was seen: adapt the QoS to the first ones (a transient-local
        # publisher's history needs a transient-local reader), unless a message came meanwhile.
        adapt = not publishers
        executor = SingleThreadedExecutor(context=node.context)
        executor.add_node(node)
        deadline = math.inf if timeout_s is None or count is None else start + timeout_s
        printed = 0
        try:
            while count is None or printed < count:
                remaining = deadline - time.monotonic()
                if remaining <= 0.0:
                    raise GraphError(f"received {printed} of {count} message(s) on {name} within "
                                     f"{timeout_s:g} s", EXIT_TIMEOUT)
                executor.spin_once(timeout_sec=min(0.1, remaining))
                if type_name is not None:
                    publishers = _publishers_of_type(node, name, wanted)  # they may appear after the start
                    if adapt and publishers and not received and printed == 0:
                        node.destroy_subscription(subscription)
                        subscription = subscribe(publishers)
                        adapt = False
                while received and (count is None or printed < count):
                    printer.write(received.popleft())
                    printed += 1
        finally:
            executor.shutdown(timeout_sec=1.0)
    return EXIT_OK


def _raise_interrupt(_signum: int, _frame: Any) -> None:
    raise KeyboardInterrupt


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(sys.argv[1:] if argv is None else argv)
    # SIGINT too: a shell starts background jobs with SIGINT ignored, and Ctrl-C / kill -INT must end echo.
    previous = {sig: signal.signal(sig, _raise_interrupt) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        if args.csv_header and not args.csv:
            raise GraphError("argument --csv-header: only with --csv", EXIT_USAGE)
        return echo(args.topic, 1 if args.once else args.count, args.csv, args.timeout, sys.stdout,
                    args.message_type, args.qos_reliability, args.qos_durability, args.field, args.csv_header)
    except GraphError as error:
        print(f"edt echo: error: {error}", file=sys.stderr)
        return error.exit_code
    except KeyboardInterrupt:
        return EXIT_OK
    except BrokenPipeError:
        # The reader (e.g. `| head`) is gone: stop quietly, and keep Python's exit-time flush quiet too.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return EXIT_OK
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
