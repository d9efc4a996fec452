"""`edt echo TOPIC`: print the messages of any topic on the graph, like ``ros2 topic echo``.

- The type is the one the topic's publishers announce (``pkg/msg/Type``, imported from the
  ``pkg.msg`` module), so any message installed in this Python prints, not only the project's.
- The reader's QoS follows the publishers' (:func:`edt_tether.tools.graph.matching_qos`):
  reliable / transient-local only when every publisher offers it, so a best-effort or volatile
  publisher still matches, and a transient-local one hands over its history (the loop
  topics keep their last samples: echoing one after a run shows its last ten messages).
- Output: each message as YAML, nested fields indented, ``---`` after each (the text of
  ``ros2 topic echo``: same field order, same PyYAML rendering of numbers and strings), except
  that a ``byte`` field prints as its integer value (``level: 1``, not ``level: "\\x01"``).
  With ``--csv``: a header line of flattened field names (``header.stamp.sec``,
  ``status[0].values[1].key``) and one row per message; when the flattened layout changes (a
  sequence of another length) a new header line precedes the row.

Exit status: 0 (all requested messages printed, or Ctrl-C / closed pipe), 1 the type cannot
be imported, 2 bad arguments, 4 timeout (the message names the topic and ROS_DOMAIN_ID).
"""

from __future__ import annotations

import argparse
import array
import csv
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
    EXIT_OK,
    EXIT_TIMEOUT,
    GraphError,
    full_topic_name,
    graph_node,
    matching_qos,
    message_class,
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
    """(dotted name, value) of every leaf of :func:`message_fields` output; sequences as ``name[i]``."""
    for key, value in fields.items():
        yield from _flatten_value(f"{prefix}{key}", value)


def _flatten_value(name: str, value: Any) -> Iterator[tuple[str, Any]]:
    if isinstance(value, dict):
        yield from flatten(value, name + ".")
    elif isinstance(value, list):
        for index, item in enumerate(value):
            yield from _flatten_value(f"{name}[{index}]", item)
    else:
        yield name, value


def _cell(value: Any) -> str:
    return repr(value) if isinstance(value, float) else str(value)


class CsvPrinter:
    """Header of flattened field names, then one row per message; a new header if the layout changes."""

    def __init__(self, out: TextIO) -> None:
        self._writer = csv.writer(out, lineterminator="\n")
        self._out = out
        self._columns: list[str] | None = None

    def write(self, msg: Any) -> None:
        pairs = list(flatten(message_fields(msg)))
        columns = [name for name, _ in pairs]
        if columns != self._columns:
            self._writer.writerow(columns)
            self._columns = columns
        self._writer.writerow([_cell(value) for _, value in pairs])
        self._out.flush()


class YamlPrinter:
    def __init__(self, out: TextIO) -> None:
        self._out = out

    def write(self, msg: Any) -> None:
        self._out.write(message_yaml(msg) + SEPARATOR + "\n")
        self._out.flush()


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
                     "of this ROS_DOMAIN_ID) as YAML, or as CSV with --csv.")
    parser.add_argument("topic", metavar="TOPIC", help="topic name, e.g. /edt/tether_state")
    amount = parser.add_mutually_exclusive_group()
    amount.add_argument("--once", action="store_true", help="print one message and exit")
    amount.add_argument("--count", type=_count, default=None, metavar="N", help="print N messages and exit")
    parser.add_argument("--csv", action="store_true", help="a header of flattened field names, then one "
                        "row per message")
    parser.add_argument("--timeout", type=finite_number("--timeout", positive=True, unit="s"),
                        default=None, metavar="S",
                        help="exit with status 4 if the topic has no publisher after S seconds "
                        f"(default {DEFAULT_TOPIC_TIMEOUT_S:g}) or, with --once/--count, if the messages "
                        "have not all arrived after S seconds (default: no limit)")
    return parser


def echo(topic: str, count: int | None, as_csv: bool, timeout_s: float | None, out: TextIO) -> int:
    """Print ``count`` messages of ``topic`` (``None``: until interrupted); raises GraphError."""
    from rclpy.executors import SingleThreadedExecutor

    name = full_topic_name(topic)
    start = time.monotonic()
    printer = CsvPrinter(out) if as_csv else YamlPrinter(out)
    with graph_node("echo") as node:
        info = wait_for_publisher(node, name, DEFAULT_TOPIC_TIMEOUT_S if timeout_s is None else timeout_s)
        msg_type = message_class(info.publishers[0].type_name)
        received: deque[Any] = deque()
        qos = matching_qos(info.publishers, READER_DEPTH)
        node.create_subscription(msg_type, name, lambda msg: received.append(msg), qos)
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
        return echo(args.topic, 1 if args.once else args.count, args.csv, args.timeout, sys.stdout)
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
