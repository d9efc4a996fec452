"""The join gate (ROS-free): a node's first loop samples, held until it may answer, then sorted out.

See :class:`JoinGate`; the node layer (``nodes/common.py``) wires it between a subscription
and its callback.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from edt_tether.contract import LOOP_WRITER_DEPTH


class JoinGate:
    """A node's first samples on a loop topic, held until the node may answer, then sorted out.

    Two conditions open the gate; until both hold, every sample is held:

    - ``settle_s`` (wall) since the first sample. The loop writers are transient-local with a
      history of :data:`LOOP_WRITER_DEPTH`: a node that (re)joins a running loop, a respawned
      controller or actuator, first receives up to 1000 old samples in one burst. Answering
      each would replay the past: the controller would command old states, the actuator would
      drive its wiper through old commands. ``settle_s = 0``: no window.
    - ``ready()``, if given: the node's own loop writer has matched every reader it expects
      (the loop's next node; observers are the lifecycle manager's to wait for before it
      activates the loop, see :mod:`edt_tether.tools.lifecycle`). A DDS writer sends a sample only to
      the readers it has matched; what it wrote before a reader matched reaches that reader
      only through the transient-local history, which Fast DDS does not deliver reliably
      (Fast-DDS issue 3822). Seen under load: the controller's writer matched the launcher's
      reader 2.2 s after the actuator's, and none of the 172 commands written in between
      ever reached the launcher.

    Then (:meth:`release`, from the node's main loop) each invalid held sample goes to the
    callback (which refuses and counts it, as always; after the window it does not wait for
    the readers), only the valid one with the newest step is processed, and the older valid
    ones are counted as superseded, never applied. At a normal start the gate holds just
    step 0, which is then answered once both conditions hold.
    """

    #: A gate that holds its first sample this long (wall) for its writer's readers says so
    #: (:meth:`wait_report_due`), again every ``WAIT_LOG_PERIOD_S``.
    WAIT_LOG_AFTER_S = 2.0
    WAIT_LOG_PERIOD_S = 10.0

    def __init__(self, settle_s: float, ready: Callable[[], bool] | None = None) -> None:
        self.settle_s = settle_s
        self.ready = ready
        self._wait_reports = 0
        self.is_open = settle_s <= 0.0 and ready is None
        self._held: list[Any] = []
        #: Leading held samples already found valid while the readers were missing.
        self._checked = 0
        self._first_wall: float | None = None

    def admit(self, msg: Any) -> bool:
        """True: process ``msg`` now; False: held until :meth:`release`."""
        if self.is_open:
            return True
        if self._first_wall is None:
            self._first_wall = time.monotonic()
        if len(self._held) < 2 * LOOP_WRITER_DEPTH:
            self._held.append(msg)
        return False

    def held_for_s(self) -> float:
        """Wall time since the first sample of the window (0 if none is held)."""
        return 0.0 if not self._held or self._first_wall is None else time.monotonic() - self._first_wall

    def wait_report_due(self) -> bool:
        """Whether the node should now say (once) that it still holds its first sample for its
        writer's readers: after :attr:`WAIT_LOG_AFTER_S`, then every :attr:`WAIT_LOG_PERIOD_S`."""
        if self.ready is None or self.is_open:
            return False
        if self.held_for_s() < self.WAIT_LOG_AFTER_S + self._wait_reports * self.WAIT_LOG_PERIOD_S:
            return False
        if self.ready():
            return False
        self._wait_reports += 1
        return True

    def newest_held_step(self) -> int | None:
        return max((msg.step for msg in self._held), default=None)

    def release(self, is_valid: Callable[[Any], bool], process: Callable[[Any], None]) -> int:
        """Once both conditions hold: ``process`` the invalid samples and the newest valid one;
        returns how many valid ones were superseded (0 before). After the window, while the
        readers are missing, invalid samples are processed (refused and counted) at once: a
        refusal sends nothing, so it need not wait for them."""
        if self.is_open or self.held_for_s() < self.settle_s:
            return 0
        if self.ready is not None and not self.ready():
            # Only the samples that came since the last call are checked (a respawn's burst
            # holds up to 2000, and this runs every tick while the readers are missing).
            new = self._held[self._checked:]
            validity = [is_valid(msg) for msg in new]
            self._held[self._checked:] = [msg for msg, ok in zip(new, validity, strict=True) if ok]
            self._checked = len(self._held)
            for msg, ok in zip(new, validity, strict=True):
                if not ok:
                    process(msg)
            return 0
        self.is_open = True
        held, self._held = self._held, []
        validity = [is_valid(msg) for msg in held]
        valid = [msg for msg, ok in zip(held, validity, strict=True) if ok]
        newest = max(valid, key=lambda msg: msg.step, default=None)
        for msg, ok in zip(held, validity, strict=True):
            if msg is newest or not ok:
                process(msg)
        return len(valid) - (newest is not None)
