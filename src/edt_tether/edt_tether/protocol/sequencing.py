"""Step sequencing of the loop messages (ROS-free): which step indices a node accepts.

Every loop message carries the lockstep ``step``; a node accepts a step newer than the last
one by at most ``max_jump`` and refuses a stale or far one, so that a duplicate or one garbage
index cannot move the sequence (:class:`StepSequence`, verdicts :class:`Verdict`).
"""

from __future__ import annotations

from enum import StrEnum


class Verdict(StrEnum):
    """What :meth:`StepSequence.check` says about a step (the string is the counter prefix:
    ``stale_states``, ``jump_commands``)."""

    OK = "ok"
    RESYNC = "resync"
    STALE = "stale"
    JUMP = "jump"

    @property
    def accepted(self) -> bool:
        return self in (Verdict.OK, Verdict.RESYNC)


class StepSequence:
    """Which step indices to accept: each must be newer than the last, by at most ``max_jump``.

    A stale (not newer) or too-far step is refused, so a duplicate or one garbage index cannot
    move the sequence. After :attr:`RESYNC` refused steps that are themselves increasing by at
    most ``max_jump`` (a late start in realtime mode, a restarted plant), the sequence follows
    them.
    """

    RESYNC = 3

    def __init__(self, max_jump: int) -> None:
        self.max_jump = max_jump
        self.last: int | None = None
        self._refused: list[int] = []

    def check(self, step: int) -> Verdict:
        """:attr:`Verdict.OK` / :attr:`Verdict.RESYNC` (accepted: :attr:`last` becomes ``step``),
        :attr:`Verdict.STALE` or :attr:`Verdict.JUMP` (refused)."""
        previous = -1 if self.last is None else self.last
        if previous < step <= previous + self.max_jump:
            self.last = step
            self._refused.clear()
            return Verdict.OK
        if self._refused and 0 < step - self._refused[-1] <= self.max_jump:
            self._refused.append(step)
        else:
            self._refused = [step]
        if len(self._refused) >= self.RESYNC:
            self.last = step
            self._refused.clear()
            return Verdict.RESYNC
        return Verdict.STALE if step <= previous else Verdict.JUMP
