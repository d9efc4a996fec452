"""What a viewer draws of the tether: the arc through B and A, and how often to send it.

The tether is a circular arc (Sec. II.B): of radius R_t and half-angle alpha (Eq. 20), through
B at the origin of the orbital frame and A at (x_A, y_A), with chord d = |p_AB| = 2 R_t sin(alpha)
(Eq. 21). Its centre lies on the inward normal p_AB_perp = -sgn(I) p_AB_hat x k_hat (Eq. 19), the
side the tension pulls A towards (Eq. 18), so the arc bulges to the other side.

In the frame (e_1, e_2) with e_1 = p_AB / d and e_2 = k_hat x e_1 (e_1 turned +90 degrees), the
inward normal is sgn(I) e_2. By the tangent-chord angle, the chord from B to the point at
fraction t of the arc makes the angle -sgn(I) alpha (1 - t) with e_1 and has the length
2 R_t sin(alpha t) = d sin(alpha t) / sin(alpha), so

.. math::  P(t) = d \\frac{\\sin(\\alpha t)}{\\sin\\alpha} \\left(\\cos(\\alpha (1 - t))\\, e_1
           - \\operatorname{sgn}(I) \\sin(\\alpha (1 - t))\\, e_2\\right),
           \\qquad 0 \\le t \\le 1,

with P(0) = B, P(1) = A and P(1/2) = d/2 e_1 - sgn(I) R_t (1 - cos alpha) e_2. It needs no R_t,
so it stays accurate as alpha -> 0 (R_t -> infinity), where it tends to the chord; a tether
without current (I = 0: no curvature, Sec. II.B) is the straight chord.

Nothing here imports ROS: :mod:`edt_tether.nodes.standard_messages` turns these points into
messages.
"""

from __future__ import annotations

import math
from typing import NamedTuple

#: Name of the orbital frame (x along e_r, y along e_theta, z along the orbit normal; B at the origin).
ORBITAL_FRAME = "orbital"
#: Straight segments of the drawn arc (its points: one more).
ARC_SEGMENTS = 64
#: Default most viewer messages per wall-clock second, by plant mode (0: every state).
VIEWER_DEFAULT_RATE_HZ = {"lockstep": 0.0, "realtime": 10.0}


class ArcPoint(NamedTuple):
    """A point of the tether in the orbital frame (m)."""

    x_m: float
    y_m: float


def curvature_sign(current_a: float) -> int:
    """sgn(I) of Eqs. (12) and (19): +1, -1, or 0 for a tether without current (or a non-finite one)."""
    if not math.isfinite(current_a) or current_a == 0.0:
        return 0
    return 1 if current_a > 0.0 else -1


def arc_points(x_m: float, y_m: float, alpha_rad: float, current_sign: int,
               segments: int = ARC_SEGMENTS) -> list[ArcPoint]:
    """``segments + 1`` points of the tether from B (origin) to A = (x_m, y_m), Eqs. (19)-(21).

    Parameters
    ----------
    x_m, y_m : position of A relative to B in the orbital frame (m).
    alpha_rad : half-angle of the arc (rad), in [0, pi).
    current_sign : sgn(I): +1, -1, or 0 for no current (the straight chord).
    segments : number of straight pieces (>= 1).

    Returns
    -------
    list of ArcPoint
        P(t_k), t_k = k / segments (module docstring); the first is exactly B = (0, 0), the last
        A to round-off. A tether without current, or with alpha = 0, is drawn as the chord.

    Raises
    ------
    ValueError
        If a value is not finite, alpha is outside [0, pi), current_sign is not -1, 0 or 1, or
        segments < 1.
    """
    if not (math.isfinite(x_m) and math.isfinite(y_m)):
        raise ValueError(f"position of A must be finite, got ({x_m!r}, {y_m!r}) m")
    if not (math.isfinite(alpha_rad) and 0.0 <= alpha_rad < math.pi):
        raise ValueError(f"alpha_rad must be in [0, pi), got {alpha_rad!r}")
    if current_sign not in (-1, 0, 1):
        raise ValueError(f"current_sign must be -1, 0 or 1, got {current_sign!r}")
    if segments < 1:
        raise ValueError(f"segments must be >= 1, got {segments}")
    chord = math.hypot(x_m, y_m)
    bend = alpha_rad if current_sign != 0 else 0.0
    sin_bend = math.sin(bend)
    points = []
    for k in range(segments + 1):
        t = k / segments
        if bend == 0.0:
            points.append(ArcPoint(t * x_m, t * y_m))
            continue
        length = chord * math.sin(bend * t) / sin_bend  # chord from B to P(t), over d
        angle = -current_sign * bend * (1.0 - t)  # its direction from e_1
        along, across = length * math.cos(angle), length * math.sin(angle)
        # e_1 = (x, y) / d, e_2 = (-y, x) / d
        points.append(ArcPoint((along * x_m - across * y_m) / chord, (along * y_m + across * x_m) / chord))
    return points


def arc_center(x_m: float, y_m: float, alpha_rad: float, current_sign: int) -> ArcPoint:
    """Centre of the arc (m): on the inward normal sgn(I) e_2 at R_t cos(alpha) from the chord's middle.

    Undefined (ValueError) for a straight tether (current_sign 0 or alpha 0).
    """
    if current_sign == 0 or not alpha_rad > 0.0:
        raise ValueError("a straight tether (no current or alpha = 0) has no centre of curvature")
    chord = math.hypot(x_m, y_m)
    offset = current_sign * chord / (2.0 * math.tan(alpha_rad))  # R_t cos(alpha), signed
    return ArcPoint(0.5 * x_m - offset * y_m / chord, 0.5 * y_m + offset * x_m / chord)


class ViewerThrottle:
    """Which states also go to the viewer topics: all (rate 0) or at most ``rate_hz`` per wall second.

    Parameters
    ----------
    rate_hz : most messages per second of wall time (>= 0); 0 sends every state, as lockstep does
        by default (:data:`VIEWER_DEFAULT_RATE_HZ`).
    """

    def __init__(self, rate_hz: float) -> None:
        if not (math.isfinite(rate_hz) and rate_hz >= 0.0):
            raise ValueError(f"rate_hz must be finite and >= 0, got {rate_hz!r}")
        self.rate_hz = rate_hz
        self._last_s: float | None = None

    def due(self, now_s: float, force: bool = False) -> bool:
        """Whether the state at wall time ``now_s`` (s, monotonic) is sent; ``force`` sends it anyway
        (the first and last states of a run). A state sent restarts the period."""
        if not (force or self.rate_hz == 0.0 or self._last_s is None
                or now_s - self._last_s >= 1.0 / self.rate_hz):
            return False
        self._last_s = now_s
        return True
