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
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

from edt_tether.model.errors import ParameterError


@dataclass(frozen=True)
class PotentiometerConfig:
    """Hardware limits. Defaults model a motor-driven multi-turn potentiometer (assumed)."""

    min_ohm: float = 0.0
    max_ohm: float = 1000.0
    rate_limit_ohm_s: float = 10.0
    time_constant_s: float = 1.0
    quantization_ohm: float = 0.1

    def __post_init__(self) -> None:
        if not (math.isfinite(self.min_ohm) and self.min_ohm >= 0.0):
            raise ParameterError(f"min_ohm = {self.min_ohm!r} must be finite and >= 0")
        if not (self.max_ohm > self.min_ohm):
            raise ParameterError(f"max_ohm = {self.max_ohm!r} must be > min_ohm = {self.min_ohm!r}")
        if not self.rate_limit_ohm_s > 0.0:
            raise ParameterError(f"rate_limit_ohm_s = {self.rate_limit_ohm_s!r} must be > 0 (inf allowed)")
        for name in ("time_constant_s", "quantization_ohm"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ParameterError(f"{name} = {value!r} must be finite and >= 0")

    @classmethod
    def ideal(cls) -> PotentiometerConfig:
        return cls(min_ohm=0.0, max_ohm=math.inf, rate_limit_ohm_s=math.inf,
                   time_constant_s=0.0, quantization_ohm=0.0)


class ActuatorOutput(NamedTuple):
    res_u_applied_ohm: float
    range_limited: bool
    rate_limited: bool
    rejected: bool


class Potentiometer:
    """Stateful potentiometer; ``initial_ohm`` is the wiper position at start."""

    def __init__(self, config: PotentiometerConfig, initial_ohm: float) -> None:
        if not (math.isfinite(initial_ohm) and config.min_ohm <= initial_ohm <= config.max_ohm):
            raise ParameterError(
                f"initial_ohm = {initial_ohm!r} must lie in [{config.min_ohm}, {config.max_ohm}]")
        self.config = config
        self._wiper_ohm = float(initial_ohm)
        self.infeasible_count = 0
        self.rejected_count = 0
        self.range_limited_count = 0
        self.rate_limited_count = 0

    @property
    def applied_ohm(self) -> float:
        q = self.config.quantization_ohm
        return round(self._wiper_ohm / q) * q if q > 0.0 else self._wiper_ohm

    def update(self, command_ohm: float, dt_s: float) -> ActuatorOutput:
        """Move toward ``command_ohm`` for ``dt_s`` seconds and report the applied value."""
        cfg = self.config
        if not (isinstance(command_ohm, (int, float)) and math.isfinite(command_ohm)):
            self.rejected_count += 1
            return ActuatorOutput(self.applied_ohm, False, False, True)
        if command_ohm < cfg.min_ohm:
            self.infeasible_count += 1
        target = min(max(command_ohm, cfg.min_ohm), cfg.max_ohm)
        range_limited = target != command_ohm
        if cfg.time_constant_s > 0.0:
            blend = 1.0 - math.exp(-dt_s / cfg.time_constant_s)
            target = self._wiper_ohm + blend * (target - self._wiper_ohm)
        max_step = cfg.rate_limit_ohm_s * dt_s
        step = target - self._wiper_ohm
        rate_limited = abs(step) > max_step
        if rate_limited:
            step = math.copysign(max_step, step)
        self._wiper_ohm += step
        self.range_limited_count += range_limited
        self.rate_limited_count += rate_limited
        return ActuatorOutput(self.applied_ohm, range_limited, rate_limited, False)
