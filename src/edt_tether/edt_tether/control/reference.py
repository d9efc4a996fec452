"""Smooth reference trajectory x_Ad(t) for the maneuver (Sec. V, Eq. 32).

The paper does not give the shape of x_Ad. We use the quintic "minimum-jerk" rest-to-rest
polynomial: position, velocity and acceleration are continuous, and velocity and acceleration
vanish at both ends, so the feedback-linearizing law starts and ends without a jump in Res.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from edt_tether.model.errors import ParameterError
from edt_tether.model.kernels import REFERENCE_CUBIC, REFERENCE_QUINTIC, cubic_reference, quintic_reference


class ReferencePoint(NamedTuple):
    x_m: float
    x_dot_m_s: float
    x_ddot_m_s2: float


class QuinticReference:
    """x_Ad(t) from ``start_m`` at ``start_time_s`` to ``end_m`` after ``duration_s``.

    .. math:: x_{Ad} = x_0 + (x_1 - x_0)(10\\tau^3 - 15\\tau^4 + 6\\tau^5),\\quad
              \\tau = (t - t_0)/T_m \\in [0, 1]

    (:func:`edt_tether.model.kernels.quintic_reference`.)
    """

    #: The kernels' name of this shape (``LawSettings.reference_shape``).
    shape = REFERENCE_QUINTIC

    def __init__(self, start_m: float, end_m: float, duration_s: float,
                 start_time_s: float = 0.0) -> None:
        for name, value in (("start_m", start_m), ("end_m", end_m),
                            ("start_time_s", start_time_s)):
            if not math.isfinite(value):
                raise ParameterError(f"{name} = {value!r} must be finite")
        if not (math.isfinite(duration_s) and duration_s > 0.0):
            raise ParameterError(f"maneuver duration_s = {duration_s!r} must be > 0")
        self.start_m = start_m
        self.end_m = end_m
        self.duration_s = duration_s
        self.start_time_s = start_time_s

    @property
    def end_time_s(self) -> float:
        return self.start_time_s + self.duration_s

    def __call__(self, time_s: float) -> ReferencePoint:
        return ReferencePoint(*quintic_reference(self.start_m, self.end_m, self.duration_s,
                                                 self.start_time_s, time_s))


class CubicReference(QuinticReference):
    """Rest-to-rest cubic x_Ad(t): a less smooth alternative to the quintic (Eq. 32).

    .. math:: x_{Ad} = x_0 + (x_1 - x_0)(3\\tau^2 - 2\\tau^3),\\quad \\tau = (t - t_0) / T_m \\in [0, 1]

    Velocity is continuous and zero at both ends, but the acceleration jumps to
    +-6 (x_1 - x_0) / T_m^2 at the start and the end of the maneuver. The paper does not give
    the shape of x_Ad, so this bounds how much the y_A oscillation depends on that choice
    (:func:`edt_tether.model.kernels.cubic_reference`).
    """

    shape = REFERENCE_CUBIC

    def __call__(self, time_s: float) -> ReferencePoint:
        return ReferencePoint(*cubic_reference(self.start_m, self.end_m, self.duration_s, self.start_time_s,
                                               time_s))
