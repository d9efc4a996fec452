"""What every control law returns, and the modes it can be in."""

from __future__ import annotations

from collections.abc import Sequence
from enum import IntEnum
from typing import NamedTuple, Protocol


class ControlMode(IntEnum):
    """Values match the MODE_* constants of edt_interfaces/ResistanceCommand."""

    HOLD = 0
    LINEAR = 1
    FEEDBACK_LINEARIZATION = 2
    HYBRID_LINEAR = 3


class ControlOutput(NamedTuple):
    """One control decision."""

    res_u_ohm: float
    """Commanded control resistance Res_u (ohm). May be negative: the actuator clamps it and
    counts it as infeasible."""
    mode: ControlMode
    x_ref_m: float
    """Reference x_Ad (m) at this time (the target x_A* for the linear law)."""
    x_ref_dot_m_s: float
    authority: bool = True
    """False when the law asked for a tension the resistor cannot produce (T <= 0)."""
    current_limited: bool = False
    """True when the current limit (``max_current_a``) raised Res_u above the law's value."""


class Controller(Protocol):
    """A control law: state Z = [x, x_dot, y, y_dot] at sim time t -> resistor command."""

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput: ...


def control_output(out) -> ControlOutput:
    """The :class:`ControlOutput` of a kernel's ``LawOutput``."""
    return ControlOutput(out.res_u_ohm, ControlMode(out.mode), out.x_ref_m, out.x_ref_dot_m_s,
                         out.authority, out.current_limited)
