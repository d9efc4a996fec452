"""Potentiometer model: the hardware between the controller's command and the circuit.

Pure Python, no ROS. Each update takes a command Res_u and the time since the previous update
and returns what the resistor actually is, in this order:

1. a non-finite command is rejected: the output is held and the rejection counted;
2. range: the command is clamped to [min_ohm, max_ohm]; a command below min_ohm is also
   counted as *infeasible* (the law asked for less resistance than exists);
3. first-order lag with time constant ``time_constant_s`` (exact discretisation);
4. rate limit ``rate_limit_ohm_s``;
5. quantization: the reported value is rounded to ``quantization_ohm`` steps (the internal
   wiper position stays continuous).

``ideal`` (range [0, inf), no lag, no rate limit, no quantization) reproduces the paper.

:class:`CommandWatchdog` decides, in sim time, when the commands have stopped and which control
steps then need a safe actuator state (the actuator node's watchdog, docs/ros.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from edt_tether.model.errors import ParameterError
from edt_tether.model.kernels import PotentiometerSettings, potentiometer_update, quantized


@dataclass(frozen=True)
class PotentiometerConfig:
    """Hardware limits. Defaults model a motor-driven multi-turn potentiometer (assumed)."""

    min_ohm: float = 0.0
    max_ohm: float = 1000.0
    rate_limit_ohm_s: float = 10.0
    time_constant_s: float = 1.0
    quantization_ohm: float = 0.1

    def __post_init__(self) -> None:
        # the physical invariants (the ideal actuator has inf limits); the allowed ranges of
        # a scenario's values are edt_tether.settings.POTENTIOMETER's
        if not (math.isfinite(self.min_ohm) and self.min_ohm >= 0.0):
            raise ParameterError(f"potentiometer.min_ohm = {self.min_ohm!r} must be finite and >= 0")
        if not (self.max_ohm > self.min_ohm):
            raise ParameterError(f"potentiometer.max_ohm = {self.max_ohm!r} must be > "
                                 f"potentiometer.min_ohm = {self.min_ohm!r}")
        if not self.rate_limit_ohm_s > 0.0:
            raise ParameterError(f"potentiometer.rate_limit_ohm_s = {self.rate_limit_ohm_s!r} must be > 0 "
                                 "(inf allowed)")
        for name in ("time_constant_s", "quantization_ohm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"potentiometer.{name} = {value!r} must be finite and >= 0")

    @classmethod
    def ideal(cls) -> PotentiometerConfig:
        return cls(min_ohm=0.0, max_ohm=math.inf, rate_limit_ohm_s=math.inf,
                   time_constant_s=0.0, quantization_ohm=0.0)

    def settings(self) -> PotentiometerSettings:
        """The kernels' view of the limits."""
        return PotentiometerSettings(self.min_ohm, self.max_ohm, self.rate_limit_ohm_s,
                                     self.time_constant_s, self.quantization_ohm)


class ActuatorOutput(NamedTuple):
    res_u_applied_ohm: float
    range_limited: bool
    rate_limited: bool
    rejected: bool


class Potentiometer:
    """Stateful potentiometer; ``initial_ohm`` is the wiper position at start.

    :meth:`update` is :func:`edt_tether.model.kernels.potentiometer_update` plus the counters.
    """

    def __init__(self, config: PotentiometerConfig, initial_ohm: float) -> None:
        if not (math.isfinite(initial_ohm) and config.min_ohm <= initial_ohm <= config.max_ohm):
            raise ParameterError(
                f"initial_ohm = {initial_ohm!r} must lie in [{config.min_ohm}, {config.max_ohm}]")
        self.config = config
        self._settings = config.settings()
        self._wiper_ohm = float(initial_ohm)
        self.infeasible_count = 0
        self.rejected_count = 0
        self.range_limited_count = 0
        self.rate_limited_count = 0

    @property
    def wiper_ohm(self) -> float:
        """The wiper's continuous position (the reported value is quantized)."""
        return self._wiper_ohm

    @property
    def applied_ohm(self) -> float:
        return quantized(self._settings, self._wiper_ohm)

    def update(self, command_ohm: float, dt_s: float) -> ActuatorOutput:
        """Move toward ``command_ohm`` for ``dt_s`` seconds and report the applied value."""
        if not isinstance(command_ohm, (int, float)):
            command_ohm = math.nan
        self._wiper_ohm, applied, range_limited, rate_limited, infeasible, rejected = (
            potentiometer_update(self._settings, self._wiper_ohm, float(command_ohm), dt_s))
        self.rejected_count += rejected
        self.infeasible_count += infeasible
        self.range_limited_count += range_limited
        self.rate_limited_count += rate_limited
        return ActuatorOutput(applied, range_limited, rate_limited, rejected)


#: Safe behaviours of the actuator watchdog: hold the applied value, or ramp to a safe resistance.
SAFE_BEHAVIOURS = ("hold", "ramp")


class CommandWatchdog:
    """Sim-time watchdog on an actuator's accepted commands.

    Parameters
    ----------
    timeout_s : float
        Sim time without an accepted command after which the watchdog trips (s, finite, >= 0;
        0 switches it off).
    period_s : float
        Control period (s, finite, > 0): step k is at sim time ``k * period_s``.

    Notes
    -----
    - It arms at the first accepted command (:meth:`accept`); before that it never trips.
    - :meth:`poll` trips it when ``now_s - k_c * period_s >= timeout_s``, ``k_c`` the step of
      the last accepted command.
    - While tripped, :meth:`poll` returns the control steps that need a safe state: every step
      whose command is a whole period overdue, ``k <= floor(now_s / period_s) - 1``, from the
      trip on, that has no actuator state yet (a clock that jumps several steps yields all of
      them, once). Not the step the clock has just reached: the plant publishes /clock just
      before that step's state, so a safe state for it would always beat the answer of a
      controller that is back, and refuse it as stale, step after step.
    - The next accepted command clears it. A command for a step that already has a safe state
      or an older one (after the last command) is stale (:meth:`answered`).

    Times within :attr:`TOLERANCE_S` count as equal: stamps are rounded to the nanosecond and
    ``k * period_s`` carries float round-off.

    Raises
    ------
    ParameterError
        If ``timeout_s`` or ``period_s`` is outside its range.
    """

    TOLERANCE_S = 1.0e-6

    def __init__(self, timeout_s: float, period_s: float) -> None:
        if not (math.isfinite(period_s) and period_s > 0.0):
            raise ParameterError(f"period_s = {period_s!r} must be finite and > 0")
        self.period_s = float(period_s)
        #: Step of the last accepted command (None: not armed yet).
        self.last_command_step: int | None = None
        #: Newest step that has an actuator state (from a command or from the watchdog).
        self.last_answered_step: int | None = None
        self.tripped = False
        #: How often the watchdog has tripped.
        self.trips = 0
        #: First step that needed a safe state in the latest trip.
        self.trip_step: int | None = None
        self.timeout_s = 0.0
        self.set_timeout(timeout_s)

    def set_timeout(self, timeout_s: float) -> None:
        """Change the timeout; 0 switches the watchdog off (and clears a trip)."""
        if not (math.isfinite(timeout_s) and timeout_s >= 0.0):
            raise ParameterError(f"watchdog_timeout_s = {timeout_s!r} must be finite and >= 0 (0: off)")
        self.timeout_s = float(timeout_s)
        if self.timeout_s == 0.0:
            self.tripped = False

    @property
    def armed(self) -> bool:
        return self.last_command_step is not None and self.timeout_s > 0.0

    @property
    def last_command_time_s(self) -> float | None:
        return None if self.last_command_step is None else self.last_command_step * self.period_s

    def step_at(self, now_s: float) -> int:
        """The control step ``floor(now_s / period_s)`` the sim time ``now_s`` has reached."""
        return math.floor((now_s + self.TOLERANCE_S) / self.period_s)

    def accept(self, step: int) -> float | None:
        """Record an accepted command of ``step`` (it gets an actuator state).

        Returns the sim time (s) since the previous command when this command ends a trip,
        else None.
        """
        outage_s = None
        if self.tripped:
            outage_s = (step - self.last_command_step) * self.period_s
            self.tripped = False
        self.last_command_step = self.last_answered_step = step
        return outage_s

    def answered(self, step: int) -> bool:
        """Whether ``step`` is newer than the last command but not newer than the newest safe
        state (the plant has moved past it: a command for it is stale)."""
        return (self.last_command_step is not None and self.last_answered_step is not None
                and self.last_command_step < step <= self.last_answered_step)

    def poll(self, now_s: float) -> range:
        """Trip if the timeout has passed at sim time ``now_s``; the steps that need a safe state.

        Each step is returned once: the caller publishes a state for every step of the range.
        """
        if not self.armed:
            return range(0)
        overdue = self.step_at(now_s) - 1  # the newest step whose command had a whole period
        if not self.tripped:
            if now_s - self.last_command_time_s < self.timeout_s - self.TOLERANCE_S:
                return range(0)
            self.tripped = True
            self.trips += 1
            # safe states start at the trip, not for the steps the clock passed before
            self.last_answered_step = max(self.last_answered_step, overdue - 1)
            self.trip_step = self.last_answered_step + 1
        due = range(self.last_answered_step + 1, overdue + 1)
        self.last_answered_step = max(self.last_answered_step, overdue)
        return due
