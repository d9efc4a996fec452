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
maneuver. The rule and both laws are :func:`edt_tether.model.kernels.law_command`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from edt_tether.control.base import ControlOutput, control_output
from edt_tether.control.feedback_linearization import FeedbackLinearizationController
from edt_tether.control.linear import LinearController
from edt_tether.control.reference import QuinticReference
from edt_tether.model import kernels
from edt_tether.model.errors import ParameterError

DEFAULT_SWITCH_RADIUS_M = 500.0


class HybridController:
    """FL until the switching rule holds, then linear (never back).

    The nonlinear law must track a :class:`QuinticReference` ending at ``maneuver_end_time_s``.
    """

    def __init__(self, nonlinear: FeedbackLinearizationController, linear: LinearController,
                 maneuver_end_time_s: float, orbital_rate_rad_s: float,
                 switch_radius_m: float = DEFAULT_SWITCH_RADIUS_M) -> None:
        if not (math.isfinite(switch_radius_m) and switch_radius_m > 0.0):
            raise ParameterError(f"switch_radius_m = {switch_radius_m!r} must be > 0")
        reference = nonlinear.reference
        if not (isinstance(reference, QuinticReference)
                and abs(reference.end_time_s - maneuver_end_time_s) <= 1e-9 * max(1.0, maneuver_end_time_s)):
            raise ParameterError("the hybrid law needs a quintic reference ending at maneuver_end_time_s")
        self.nonlinear = nonlinear
        self.linear = linear
        self.maneuver_end_time_s = maneuver_end_time_s
        self.switch_radius_m = switch_radius_m
        self._constants = nonlinear.model.constants
        lin = linear.law
        self.law = nonlinear.law._replace(
            law=kernels.LAW_HYBRID, gain_x=lin.gain_x, gain_x_dot=lin.gain_x_dot, gain_y=lin.gain_y,
            gain_y_dot=lin.gain_y_dot, target_x_m=lin.target_x_m, target_y_m=lin.target_y_m,
            target_res_total_ohm=lin.target_res_total_ohm, switch_radius_m=switch_radius_m)

    @property
    def switch_time_s(self) -> float | None:
        """Time of the hand-over to the linear law (None: not yet)."""
        switch = self.nonlinear.state.switch_time_s
        return None if math.isnan(switch) else switch

    def in_switch_ball(self, state: Sequence[float]) -> bool:
        x, x_dot, y, y_dot = state
        return kernels.in_switch_ball(self._constants, self.law, x, x_dot, y, y_dot)

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        x, x_dot, y, y_dot = state
        out, self.nonlinear.state = kernels.law_command(self._constants, self.law, self.nonlinear.state,
                                                        time_s, x, x_dot, y, y_dot)
        if out.status != kernels.OK:
            raise self.nonlinear.model.error(out.status, x, y, out.detail, out.detail)
        return control_output(out)
