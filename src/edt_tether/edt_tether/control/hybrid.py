"""Feedback linearization for the maneuver, then the linear law about the target.

This is the paper's closing suggestion (Sec. V, last paragraph): the nonlinear law brings
A near the target equilibrium, the linear law removes the residual y_A oscillation.

Switching rule (latched, evaluated at every control step): switch once the reference has
reached its end (t >= end of maneuver) AND the weighted state error is inside the switching
ball, ``|x - x*| / r + |y - y*| / r + (|x_dot| + |y_dot|) / (w r) <= 1`` with
r = ``switch_radius_m`` and w the orbital rate. By the end of the maneuver the feedback
linearization has brought x_A within metres of x*, so the ball mostly bounds the residual
y_A oscillation. It is not a stability guarantee: the linear law's domain of attraction
depends on the equilibrium (about 1 km at 10 ohm, about 1 m at 120 ohm, see
docs/reproduction/REPORT.md, Fig. 7 rows); the hand-over is checked on the paper's Fig. 8
maneuver.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from edt_tether.control.base import ControlMode, ControlOutput
from edt_tether.control.feedback_linearization import FeedbackLinearizationController
from edt_tether.control.linear import LinearController
from edt_tether.model.errors import ParameterError

DEFAULT_SWITCH_RADIUS_M = 500.0


class HybridController:
    """FL until the switching rule holds, then linear (never back)."""

    def __init__(self, nonlinear: FeedbackLinearizationController, linear: LinearController,
                 maneuver_end_time_s: float, orbital_rate_rad_s: float,
                 switch_radius_m: float = DEFAULT_SWITCH_RADIUS_M) -> None:
        if not (math.isfinite(switch_radius_m) and switch_radius_m > 0.0):
            raise ParameterError(f"switch_radius_m = {switch_radius_m!r} must be > 0")
        self.nonlinear = nonlinear
        self.linear = linear
        self.maneuver_end_time_s = maneuver_end_time_s
        self.switch_radius_m = switch_radius_m
        self._omega = orbital_rate_rad_s
        self.switch_time_s: float | None = None

    def in_switch_ball(self, state: Sequence[float]) -> bool:
        x, x_dot, y, y_dot = state
        eq = self.linear.equilibrium
        radius = self.switch_radius_m
        measure = (abs(x - eq.x_m) + abs(y - eq.y_m)) / radius + (abs(x_dot) + abs(y_dot)) / (
            self._omega * radius)
        return measure <= 1.0

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        if self.switch_time_s is None and time_s >= self.maneuver_end_time_s and self.in_switch_ball(state):
            self.switch_time_s = time_s
        if self.switch_time_s is None:
            return self.nonlinear.command(time_s, state)
        out = self.linear.command(time_s, state)
        return out._replace(mode=ControlMode.HYBRID_LINEAR)
