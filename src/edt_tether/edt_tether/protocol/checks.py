"""Checks of an incoming loop message's fields and stamp (ROS-free: any object with the fields).

Every loop message carries its lockstep ``step`` and a stamp equal to the sim time ``step *
control_period_s`` (rounded to the nanosecond); a node refuses a message whose stamp differs
from it by more than :data:`STAMP_TOLERANCE_NS`, or whose fields are not finite, negative or
out of range (:func:`bad_fields`; :class:`FieldCheck` for the per-step messages). The node
layer (``nodes/common.py``) re-exports them.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Iterable
from typing import Any

#: A stamp may differ from step * period by this much (ns): rounding of other publishers.
STAMP_TOLERANCE_NS = 1000


def stamp_ns(stamp: Any) -> int:
    """A builtin_interfaces/Time (``sec``, ``nanosec``) in nanoseconds."""
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def stamp_matches(stamp: Any, time_s: float) -> bool:
    """Whether a message stamp is the sim time ``time_s`` of its step."""
    return abs(stamp_ns(stamp) - round(time_s * 1e9)) <= STAMP_TOLERANCE_NS


def bad_fields(msg: Any, finite: Iterable[str], non_negative: Iterable[str] = (),
               limit: float = math.inf) -> str | None:
    """The first field of ``msg`` that is non-finite, negative (if listed) or beyond ``limit``."""
    non_negative = set(non_negative)
    for name in finite:
        value = getattr(msg, name)
        if not math.isfinite(value):
            return f"{name} = {value!r} is not finite"
        if name in non_negative and value < 0.0:
            return f"{name} = {value!r} is negative"
        if abs(value) > limit:
            return f"{name} = {value!r} is beyond +-{limit:g}"
    return None


class FieldCheck:
    """:func:`bad_fields` of fixed field lists, for the per-step messages: the same refusals
    and reasons, with the common case (every field fine) decided in a few C calls.

    A sum of floats is finite only if every term is (an inf or NaN term makes it inf or NaN),
    so a finite sum, a non-negative minimum of the ``non_negative`` fields and a largest
    magnitude within ``limit`` accept exactly what :func:`bad_fields` accepts; anything else
    (a sum that only overflowed included) goes to :func:`bad_fields` for its reason. Measured
    on TetherState's 11 fields: 10 us a message for :func:`bad_fields`, ~2 us here.
    """

    def __init__(self, finite: tuple[str, ...], non_negative: tuple[str, ...] = ()) -> None:
        if not finite or not set(non_negative) <= set(finite):
            raise ValueError(f"non_negative {non_negative} must be among the finite fields {finite}")
        self.finite = finite
        self.non_negative = non_negative
        self._values = operator.attrgetter(*finite) if len(finite) > 1 else (
            lambda msg: (getattr(msg, finite[0]),))
        self._non_negative_at = tuple(finite.index(name) for name in non_negative)

    def __call__(self, msg: Any, limit: float = math.inf) -> str | None:
        values = self._values(msg)
        if (math.isfinite(sum(values))
                and (not self._non_negative_at or min(map(values.__getitem__, self._non_negative_at)) >= 0.0)
                and (limit == math.inf or max(map(abs, values)) <= limit)):
            return None
        return bad_fields(msg, self.finite, self.non_negative, limit)
