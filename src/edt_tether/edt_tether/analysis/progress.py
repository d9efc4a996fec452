"""A dependency-free progress bar on stderr for the long reproduction sweeps.

On a terminal the bar is redrawn in place with a carriage return; when stderr is a file or a
pipe (CI logs) it prints a plain line only every ``log_every_fraction`` of the work, so logs
stay short.
"""

from __future__ import annotations

import sys
import time
from typing import TextIO

_BAR_WIDTH = 30


class Progress:
    """Counts finished work units of one named task and shows them on a stream.

    Parameters
    ----------
    total : number of work units of the task (>= 1).
    label : short name shown in front of the bar.
    enabled : False turns every call into a no-op.
    stream : where to write (default ``sys.stderr``).
    log_every_fraction : on a non-terminal stream, print a line each time this fraction of
        the work has been done.
    """

    def __init__(self, total: int, label: str, enabled: bool = True, stream: TextIO | None = None,
                 log_every_fraction: float = 0.25) -> None:
        self.total = max(1, int(total))
        self.label = label
        self.enabled = enabled
        self.stream = stream if stream is not None else sys.stderr
        self.done = 0
        self._started = time.perf_counter()
        self._tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self._log_step = max(1, round(self.total * log_every_fraction))
        self._closed = False

    def advance(self, units: int = 1) -> None:
        """Record ``units`` finished work units and refresh the display."""
        self.done = min(self.total, self.done + units)
        if not self.enabled:
            return
        if self._tty:
            self._draw("\r")
        elif self.done % self._log_step == 0 or self.done == self.total:
            self._draw("")
            self.stream.write("\n")
        self.stream.flush()

    def close(self) -> None:
        """Finish the line (terminal mode) once the task is over."""
        if self.enabled and self._tty and not self._closed:
            self._draw("\r")
            self.stream.write("\n")
            self.stream.flush()
        self._closed = True

    def _draw(self, prefix: str) -> None:
        filled = round(_BAR_WIDTH * self.done / self.total)
        elapsed_s = time.perf_counter() - self._started
        self.stream.write(f"{prefix}{self.label:<28} [{'#' * filled}{'.' * (_BAR_WIDTH - filled)}] "
                          f"{self.done}/{self.total} {elapsed_s:6.1f} s")

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()
