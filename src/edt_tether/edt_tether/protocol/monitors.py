"""The controller's monitors (ROS-free): holds on invalid states and the actuator-following check.

docs/ros.md, "Controller holds and actuator check", says what the node does with them; here is
only the bookkeeping and the sentences, so that it is unit-tested without rclpy and the node
file is plumbing (log, /diagnostics, the held command).
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class HoldUpdate:
    """What one held state means for the node."""

    text: str
    """The WARN of this held state (also its log line when the hold starts)."""
    started: bool
    """The first held state of this hold."""
    error: str | None
    """The ERROR while the hold lasts longer than ``max_hold_s`` (None: not too long)."""
    error_started: bool
    """The hold has just become too long (log the error once)."""
    level_changed: bool
    """The ERROR appeared, changed or went: the node recomputes its level."""


class HoldMonitor:
    """A hold: consecutive states outside the model's validity, for which the last command is
    sent again as MODE_HOLD; ``max_hold_s`` of sim time (0: never) makes it an ERROR."""

    def __init__(self, max_hold_s: float) -> None:
        self.max_hold_s = max_hold_s
        self.start_s: float | None = None
        self.states = 0
        self.error: str | None = None

    @property
    def holding(self) -> bool:
        return self.start_s is not None

    def hold(self, time_s: float, res_u_ohm: float, status: str, status_message: str) -> HoldUpdate:
        """The held state at ``time_s`` (status name and message of the state)."""
        text = (f"holding Res_u = {res_u_ohm!r} ohm at t = {time_s:g} s: state status "
                f"{status} ({status_message})")
        started = self.start_s is None
        if started:
            self.start_s = time_s
            self.states = 0
        self.states += 1
        held_s = time_s - self.start_s
        error_started = level_changed = False
        if 0.0 < self.max_hold_s < held_s:
            error_started = self.error is None
            self.error = (f"holding Res_u = {res_u_ohm!r} ohm for {held_s:g} s (longer than "
                          f"max_hold_time_s = {self.max_hold_s:g} s, since t = {self.start_s:g} s): "
                          f"state status {status} ({status_message})")
            level_changed = True
        elif self.error is not None:  # max_hold_s was raised (or set to 0) meanwhile
            self.error = None
            level_changed = True
        return HoldUpdate(text, started, self.error, error_started, level_changed)

    def end(self, time_s: float) -> str:
        """A valid state at ``time_s`` ends the hold; the log line."""
        text = (f"state status OK at t = {time_s:g} s: the law runs again after {self.states} held "
                f"states ({time_s - self.start_s:g} s of sim time held)")
        self.start_s = None
        self.error = None
        return text


@dataclass(frozen=True)
class FollowingUpdate:
    """What one state's applied Res_u means for the actuator check."""

    error: str | None
    """The ERROR while the actuator does not follow (None: within ``mismatch_time_s``)."""
    error_started: bool
    error_cleared: bool
    """The ERROR went (``mismatch_time_s`` was raised meanwhile)."""


class ActuatorCheck:
    """Whether the applied Res_u (a state's ``res_u_ohm``, applied over the step before) follows
    the command of the step before: farther than ``mismatch_ohm`` for ``mismatch_time_s`` of
    sim time (0: off), from the time of the first command not followed, is an ERROR."""

    def __init__(self, mismatch_ohm: float, mismatch_time_s: float) -> None:
        self.mismatch_ohm = mismatch_ohm
        self.mismatch_time_s = mismatch_time_s
        self.since_s: float | None = None
        self.error: str | None = None

    @property
    def on(self) -> bool:
        return self.mismatch_time_s > 0.0

    def mismatched(self, commanded_ohm: float, applied_ohm: float) -> bool:
        return abs(commanded_ohm - applied_ohm) > self.mismatch_ohm

    def mismatch(self, time_s: float, previous_step_time_s: float, commanded_ohm: float,
                 applied_ohm: float) -> FollowingUpdate:
        """A state at ``time_s`` whose applied value is not the command of the step before
        (at ``previous_step_time_s``)."""
        if self.since_s is None:
            self.since_s = previous_step_time_s
        lasting_s = time_s - self.since_s
        if lasting_s >= self.mismatch_time_s:
            started = self.error is None
            self.error = (f"actuator not following: commanded {commanded_ohm!r} ohm, applied "
                          f"{applied_ohm!r} ohm for {lasting_s:g} s (since t = {self.since_s:g} s)")
            return FollowingUpdate(self.error, started, False)
        if self.error is not None:  # mismatch_time_s was raised meanwhile
            self.error = None
            return FollowingUpdate(None, False, True)
        return FollowingUpdate(None, False, False)

    def follows(self) -> bool:
        """The applied value follows (again); True if that ends an ERROR."""
        self.since_s = None
        had_error, self.error = self.error is not None, None
        return had_error


def monitor_errors(check: ActuatorCheck, holds: HoldMonitor) -> list[str]:
    """The ERROR texts of the controller's monitors that have one, the actuator check's first
    (:meth:`edt_tether.protocol.status.NodeStatus.show_errors` sets the level from them)."""
    return [text for text in (check.error, holds.error) if text is not None]
