"""A node's status on /diagnostics, ROS-free: counters, values, the level and when to publish.

:class:`NodeStatus` is the bookkeeping; ``nodes/common.py``'s ``Diagnostics`` adds the
publisher and the DiagnosticArray it builds from :meth:`NodeStatus.snapshot`.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Iterable
from typing import Any

#: The levels of diagnostic_msgs/DiagnosticStatus (the same bytes, so they compare equal).
OK = b"\x00"
WARN = b"\x01"
ERROR = b"\x02"


class NodeStatus:
    """Counters and status of a node.

    Published every ``period_s`` (wall time, default 1 Hz) as a heartbeat, so that a reader
    that joins late sees the node; a change is published as soon as the node is idle (no
    callback since the previous check), so a run's final counters go out right after its last
    step, and otherwise with the next heartbeat: never per step. Errors are published at once;
    a warning (a refused message) with the next tick, and it holds for :attr:`WARN_HOLD_PERIODS`
    heartbeats after the last one before the level returns to OK.
    """

    WARN_HOLD_PERIODS = 5

    def __init__(self, period_s: float) -> None:
        self.period_s = period_s
        self.counters: Counter[str] = Counter()
        self.values: dict[str, Any] = {}
        self.level = OK
        self.message = "ok"
        self._changed = True
        self._urgent = False
        self._last_publish = -math.inf
        self._last_warning = -math.inf

    def count(self, name: str, amount: int = 1) -> None:
        self.counters[name] += amount
        self._changed = True

    def set(self, **values: Any) -> None:
        for key, value in values.items():
            if self.values.get(key, self) != value:
                self.values[key] = value
                self._changed = True

    def put(self, **values: Any) -> None:
        """Set per-step values (a step index that changes every call): as :meth:`set`, without
        comparing each with its old value first (they have changed; the publication is the same)."""
        self.values.update(values)
        self._changed = True

    def status(self, level: bytes, message: str) -> None:
        """Set the status; an error is published immediately."""
        self.level, self.message = level, message
        self._changed = True
        if level == ERROR:
            self.publish()

    def warn(self, message: str) -> None:
        """Level WARN with ``message`` (an ERROR stays), published at the next tick."""
        self._last_warning = time.monotonic()
        self.values["last_error"] = message
        if self.level != ERROR:
            self.level, self.message = WARN, message
        self._changed = self._urgent = True

    def clear(self) -> None:
        """Level back to OK (from WARN or ERROR): the condition that raised it has ended.
        Published at the next tick."""
        self.level, self.message = OK, "ok"
        self._changed = self._urgent = True

    def show_errors(self, errors: Iterable[str]) -> None:
        """The level of lasting conditions (the controller's monitors), set when one of them
        starts, changes or ends: ERROR with their texts ('; '-joined), OK without any.

        A text that changes while the level is ERROR goes out with the next publication, not at
        once (a stuck actuator would otherwise publish /diagnostics on every step)."""
        text = "; ".join(errors)
        if not text:
            self.clear()
        elif self.level != ERROR:
            self.status(ERROR, text)
        else:
            self.message = text

    def tick(self, idle: bool) -> None:
        now = time.monotonic()
        if self.level == WARN and now - self._last_warning >= self.WARN_HOLD_PERIODS * self.period_s:
            self.level, self.message = OK, "ok"
            self._changed = True
        if now - self._last_publish >= self.period_s or (self._changed and (idle or self._urgent)):
            self.publish()

    def snapshot(self) -> list[tuple[str, str]]:
        """The values and counters as sorted (key, text) pairs; marks them published."""
        values = {**self.values, **self.counters}
        self._changed = self._urgent = False
        self._last_publish = time.monotonic()
        return [(key, _text(value)) for key, value in sorted(values.items())]

    def publish(self) -> None:
        """Send :meth:`snapshot` with the level and message (the node layer's publisher)."""
        self.snapshot()


def _text(value: Any) -> str:
    if value is None:
        return ""
    return repr(value) if isinstance(value, float) else str(value)
