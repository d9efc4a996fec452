"""Offline closed loop: controller -> potentiometer -> plant at a fixed control period.

At every control instant t_k the controller sees the plant state Z_k and commands Res_u; the
actuator turns the command into the applied Res_u, which is held while the plant integrates
to t_{k+1} (zero-order hold). The step's phases, events and their sentences are
:mod:`edt_tether.loop`'s (:func:`~edt_tether.loop.run_steps` composes them here); the three
ROS nodes call the same phases, and the batch kernel runs the same sequence.
"""

from __future__ import annotations

import csv
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from edt_tether.control.base import ControlMode
from edt_tether.loop import ControlPhase, PlantPhase, run_steps, summary_from_totals, window_start_s
from edt_tether.model import kernels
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
    authority: list[bool] = field(default_factory=list)
    current_limited: list[bool] = field(default_factory=list)
    failure: str | None = None
    wall_time_s: float = 0.0
    infeasible_command_count: int | None = None
    """Set by a run whose actuator is not ``setup.actuator`` (a ROS run); None: read it there."""
    hybrid_switch_time_s: float | None = None
    """Set by a run whose controller is not ``setup.controller``; None: read it there."""
    reported_authority_lost: int | None = None
    """Set by a run whose samples do not carry the law's authority flag (a ROS run: the
    controller's count); None: count the samples."""
    recorded_totals: kernels.RunTotals | None = None
    """Set by a run that accumulated its totals as it ran, from the same values as its samples
    (the batch kernel, :func:`edt_tether.batch.simulation_result`); None: :meth:`totals` adds up
    the samples."""

    def record(self, time_s: float, state, command, applied: float) -> None:
        self.time_s.append(time_s)
        self.states.append(state)
        self.res_u_commanded_ohm.append(command.res_u_ohm)
        self.res_u_applied_ohm.append(applied)
        self.x_ref_m.append(command.x_ref_m)
        self.modes.append(int(command.mode))
        self.authority.append(bool(command.authority))
        self.current_limited.append(bool(getattr(command, "current_limited", False)))

    @property
    def authority_lost_count(self) -> int:
        """Steps where the law asked for a tension the resistor cannot make."""
        if self.reported_authority_lost is not None:
            return self.reported_authority_lost
        return self.authority.count(False)

    @property
    def state_array(self) -> np.ndarray:
        return np.asarray(self.states, dtype=float).reshape(-1, 4)

    def totals(self) -> kernels.RunTotals:
        """The run's running figures over its samples (:func:`edt_tether.model.kernels.add_sample`)."""
        if self.recorded_totals is not None:
            return self.recorded_totals
        constants = self.setup.model.constants
        scenario = self.setup.scenario
        window = window_start_s(scenario.controller, scenario.maneuver_time_s)
        totals = kernels.empty_totals()
        for row in zip(self.time_s, self.states, self.res_u_commanded_ohm, self.res_u_applied_ohm,
                       self.authority, self.current_limited, strict=True):
            time_s, (x, x_dot, y, y_dot), commanded, applied, authority, limited = row
            totals = kernels.add_sample(totals, constants, window, time_s, x, x_dot, y, y_dot, commanded,
                                        applied, authority, limited)
        return totals

    def summary(self) -> dict[str, Any]:
        """The JSON contract of ``edt simulate --json`` (:func:`edt_tether.loop.summary_from_totals`)."""
        scenario = self.setup.scenario
        target = self.setup.target
        switch = self.hybrid_switch_time_s
        if switch is None:
            switch = getattr(self.setup.controller, "switch_time_s", None)
        infeasible = self.infeasible_command_count
        if infeasible is None:
            infeasible = self.setup.actuator.infeasible_count
        totals = self.totals()
        if self.reported_authority_lost is not None:
            totals = totals._replace(authority_lost=self.reported_authority_lost)
        return summary_from_totals(
            totals, failure=self.failure, controller=scenario.controller, target_x_m=target.x_m,
            target_y_m=target.y_m, x_tolerance_m=scenario.convergence_x_tolerance_m,
            y_bound_m=scenario.convergence_y_bound_m, infeasible_command_count=infeasible,
            hybrid_switch_time_s=switch, wall_time_s=self.wall_time_s)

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
    if reference_integrator:
        plant: TetherPlant = ReferencePlant(setup.model, setup.initial_state)
    else:
        plant = TetherPlant(setup.model, setup.initial_state, cfg.substep_s)
    result = SimulationResult(setup)
    target = setup.target
    control = ControlPhase(setup.controller, target.x_m, target.y_m, cfg.divergence_error_m)
    integration = PlantPhase(plant, setup.model.inherent_resistance_ohm, cfg.control_period_s)
    started = time.perf_counter()
    result.failure = run_steps(control, setup.actuator, integration, cfg.step_count, result.record)
    result.wall_time_s = time.perf_counter() - started
    return result
