"""Checks of an incoming loop message's fields and stamp (ROS-free: any object with the fields).

Every loop message carries its lockstep ``step`` and a stamp equal to the sim time ``step *
control_period_s`` (rounded to the nanosecond); a node refuses a message whose stamp differs
from it by more than :data:`STAMP_TOLERANCE_NS`, or whose fields are not finite, negative or
out of range (:func:`bad_fields`). The node layer (``nodes/common.py``) re-exports both.
"""

from __future__ import annotations

import math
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
