"""Maneuver goals of the controller (ROS-free): acceptance, progress, and the verdict.

The ``maneuver`` action (edt_interfaces/action/Maneuver) is served by the controller node;
here is what it decides, unit-tested without rclpy: :func:`goal_rejection` (whether a goal is
accepted) and :class:`GoalTracker` (feedback values and the end of an accepted goal). A goal
ends once the reference has reached its end plus ``goal_settle_time_s``, succeeding when A is
within ``convergence_x_tolerance_m`` (x) and ``convergence_y_bound_m`` (y) of the target.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from edt_tether.protocol.laws import Law
from edt_tether.scenario import CONTROLLERS


def goal_rejection(controller: str, quadrant: int, target_res_u_ohm: float,
                   maneuver_time_s: float) -> str | None:
    """Why a Maneuver goal with these fields is refused; None: accepted."""
    if controller not in ("", *CONTROLLERS):
        return f"controller {controller!r} must be empty or one of {', '.join(CONTROLLERS)}"
    if quadrant not in (0, 3, 4):
        return f"quadrant {quadrant} must be 0 (unchanged), 3 or 4"
    # the ranges of the parameters to_res_u_ohm and maneuver_time_s
    if not (math.isfinite(target_res_u_ohm) and 0.0 <= target_res_u_ohm <= 1.0e5):
        return f"target_res_u_ohm = {target_res_u_ohm!r} must be in [0, 1e5] ohm"
    if not (math.isfinite(maneuver_time_s) and 1.0e-3 <= maneuver_time_s <= 1.0e9):
        return f"maneuver_time_s = {maneuver_time_s!r} must be in [0.001, 1e9] s"
    return None


@dataclass(frozen=True)
class GoalEnd:
    """How a goal ended: the Maneuver result's fields."""

    success: bool | None
    """True: succeeded; False: aborted; None: canceled."""
    message: str
    final_error_m: float
    """|x - x*| at the end (NaN: the goal did not reach its end)."""
    y_peak_to_peak_m: float
    """Peak-to-peak y over the states the goal saw (0: none)."""


@dataclass
class GoalTracker:
    """The states an accepted goal has seen, from its first answered state on."""

    start_time_s: float | None = None
    """The start of the maneuver the goal flies (the law's start time at its first state)."""
    states: int = 0
    y_values: list[float] = field(default_factory=list)

    def track(self, time_s: float, x_m: float, y_m: float, law: Law,
              settle_time_s: float) -> GoalEnd | None:
        """A state the law answered; the goal's end if it ends here, else None."""
        if self.start_time_s is None:
            self.start_time_s = law.start_time_s
        self.states += 1
        self.y_values.append(y_m)
        if time_s < self.start_time_s + law.scenario.maneuver_time_s + settle_time_s:
            return None
        dx, dy = x_m - law.target.x_m, y_m - law.target.y_m
        success = (abs(dx) <= law.scenario.convergence_x_tolerance_m
                   and abs(dy) <= law.scenario.convergence_y_bound_m)
        return self.end(success, f"{'reached' if success else 'missed'} the target at t = {time_s:g} s: "
                        f"error ({dx:.3f}, {dy:.3f}) m", abs(dx))

    def feedback(self, time_s: float, x_m: float, y_m: float, x_ref_m: float,
                 law: Law) -> tuple[float, float, float, float]:
        """(progress in [0, 1], x - x_ref (m), y - y* (m), sim time since the start (s))."""
        elapsed_s = time_s - self.start_time_s
        return (min(1.0, elapsed_s / law.scenario.maneuver_time_s), x_m - x_ref_m, y_m - law.target.y_m,
                elapsed_s)

    def end(self, success: bool | None, message: str, final_error_m: float = math.nan) -> GoalEnd:
        y = self.y_values
        return GoalEnd(success, message, final_error_m, (max(y) - min(y)) if y else 0.0)
