"""Offline closed loop: controller -> potentiometer -> plant at a fixed control period.

At every control instant t_k the controller sees the plant state Z_k and commands Res_u; the
actuator turns the command into the applied Res_u, which is held while the plant integrates
to t_{k+1} (zero-order hold). The ROS lockstep mode runs the same sequence over DDS.

Events that end a run early, each with a sentence in ``failure``:
- the tether model leaves its validity (near-straight singularity, zero current, ...);
- divergence: A farther from the target equilibrium than its initial distance plus
  ``divergence_error_m``.
"""

from __future__ import annotations

import csv
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edt_tether.control.base import ControlMode
from edt_tether.model.errors import TetherModelError
from edt_tether.model.plant import ReferencePlant, TetherPlant
from edt_tether.scenario import Scenario, ScenarioSetup, build


@dataclass
class SimulationResult:
    """Samples at the control instants, and the run's outcome."""

    setup: ScenarioSetup
    time_s: list[float] = field(default_factory=list)
    states: list[tuple[float, float, float, float]] = field(default_factory=list)
    res_u_commanded_ohm: list[float] = field(default_factory=list)
    res_u_applied_ohm: list[float] = field(default_factory=list)
    x_ref_m: list[float] = field(default_factory=list)
    modes: list[int] = field(default_factory=list)
    authority_lost_count: int = 0
    failure: str | None = None
    wall_time_s: float = 0.0
    infeasible_command_count: int | None = None
    """Set by a run whose actuator is not ``setup.actuator`` (a ROS run); None: read it there."""
    hybrid_switch_time_s: float | None = None
    """Set by a run whose controller is not ``setup.controller``; None: read it there."""

    def record(self, time_s: float, state, command, applied: float) -> None:
        self.time_s.append(time_s)
        self.states.append(state)
        self.res_u_commanded_ohm.append(command.res_u_ohm)
        self.res_u_applied_ohm.append(applied)
        self.x_ref_m.append(command.x_ref_m)
        self.modes.append(int(command.mode))
        self.authority_lost_count += not command.authority

    @property
    def state_array(self) -> np.ndarray:
        return np.asarray(self.states, dtype=float).reshape(-1, 4)

    def summary(self) -> dict[str, Any]:
        """The JSON contract of ``edt simulate --json`` (extra keys may follow)."""
        scenario = self.setup.scenario
        target = self.setup.target
        res_i = self.setup.model.inherent_resistance_ohm
        states = self.state_array
        times = np.asarray(self.time_s)
        final = states[-1]
        after = states[times >= scenario.maneuver_time_s] if scenario.controller != "linear" else states
        y_after = after[:, 2]
        ok = self.failure is None
        converged = bool(
            ok and len(y_after) > 0 and abs(final[0] - target.x_m) <= scenario.convergence_x_tolerance_m
            and float(np.max(np.abs(y_after - target.y_m))) <= scenario.convergence_y_bound_m)
        applied_total = np.asarray(self.res_u_applied_ohm) + res_i
        switch = self.hybrid_switch_time_s
        if switch is None:
            switch = getattr(self.setup.controller, "switch_time_s", None)
        infeasible = self.infeasible_command_count
        if infeasible is None:
            infeasible = self.setup.actuator.infeasible_count
        return {
            "ok": ok,
            "converged": converged,
            "failure": self.failure,
            "final_error_m": float(math.hypot(final[0] - target.x_m, final[2] - target.y_m)),
            "y_peak_to_peak_after_maneuver_m": float(np.ptp(y_after)) if len(y_after) else None,
            "res_total_min_ohm": float(applied_total.min()),
            "res_total_max_ohm": float(applied_total.max()),
            # nanmin: a ROS run with faults records the steps without a command as NaN
            "res_u_commanded_min_ohm": float(np.nanmin(self.res_u_commanded_ohm)),
            "infeasible_command_count": int(infeasible),
            "wall_time_s": self.wall_time_s,
            "controller": scenario.controller,
            "target_x_m": target.x_m,
            "target_y_m": target.y_m,
            "final_state": [float(v) for v in final],
            "steps": len(self.time_s),
            "authority_lost_count": self.authority_lost_count,
            "hybrid_switch_time_s": switch,
        }

    def write_csv(self, path: str) -> None:
        """One row per control instant: t, x, x_dot, y, y_dot, x_ref, Res_u commanded/applied, mode."""
        with open(path, "w", newline="", encoding="utf-8") as handle:
            writer = csv.writer(handle)
            writer.writerow(["time_s", "x_m", "x_dot_m_s", "y_m", "y_dot_m_s", "x_ref_m",
                             "res_u_commanded_ohm", "res_u_applied_ohm", "mode"])
            for row in zip(self.time_s, self.states, self.x_ref_m, self.res_u_commanded_ohm,
                           self.res_u_applied_ohm, self.modes, strict=True):
                t, state, x_ref, commanded, applied, mode = row
                writer.writerow([repr(t), *map(repr, state), repr(x_ref), repr(commanded),
                                 repr(applied), ControlMode(mode).name])


def simulate(scenario: Scenario | ScenarioSetup, reference_integrator: bool = False) -> SimulationResult:
    """Run a scenario offline; never raises for model events (they end up in ``failure``).

    ``reference_integrator`` swaps the RK4 plant for :class:`ReferencePlant` (DOP853 + brentq).
    """
    setup = scenario if isinstance(scenario, ScenarioSetup) else build(scenario)
    cfg = setup.scenario
    res_i = setup.model.inherent_resistance_ohm
    if reference_integrator:
        plant: TetherPlant = ReferencePlant(setup.model, setup.initial_state)
    else:
        plant = TetherPlant(setup.model, setup.initial_state, cfg.substep_s)
    result = SimulationResult(setup)
    steps = int(round(cfg.duration_s / cfg.control_period_s))
    target = setup.target
    initial = setup.initial_state
    divergence_m = cfg.divergence_error_m + math.hypot(initial[0] - target.x_m, initial[2] - target.y_m)
    started = time.perf_counter()
    for step in range(steps + 1):
        time_s = step * cfg.control_period_s
        state = plant.state
        if math.hypot(state[0] - target.x_m, state[2] - target.y_m) > divergence_m:
            result.failure = (f"diverged: A is more than {divergence_m:.0f} m from the "
                              f"target equilibrium at t = {time_s:g} s")
            break
        try:
            command = setup.controller.command(time_s, state)
        except TetherModelError as error:
            result.failure = f"controller at t = {time_s:g} s: {error}"
            break
        applied = setup.actuator.update(command.res_u_ohm, cfg.control_period_s)
        result.record(time_s, state, command, applied.res_u_applied_ohm)
        if step == steps:
            break
        try:
            plant.advance(applied.res_u_applied_ohm + res_i, cfg.control_period_s)
        except TetherModelError as error:
            result.failure = f"plant at t = {time_s:g} s: {type(error).__name__}: {error}"
            break
    result.wall_time_s = time.perf_counter() - started
    return result
