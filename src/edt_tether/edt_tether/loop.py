"""The closed-loop step, ROS-free: its phases, events, their sentences, and the run's summary.

A control step at t_k = k * control_period_s is, in this order:

1. divergence: A farther from the target equilibrium than its initial distance plus
   ``divergence_error_m`` ends the run (:func:`diverged_sentence`);
2. the law's command at (t_k, Z_k); a model event inside the law, or a Res_u that is not a
   finite number, ends the run (:func:`controller_failure`, :func:`law_output_failure`);
3. the actuator's update over one period (:meth:`edt_tether.actuator.Potentiometer.update`):
   the applied Res_u, held over the period;
4. unless k is the last step, the plant integrates one period with applied Res_u + Res_i;
   a model event there ends the run (:func:`plant_failure`) and the state stays Z_k.

The sample of step k (t_k, Z_k, the command, the applied value) is recorded after 3, so a
run that ends at step k has samples 0 .. k - 1 (divergence, controller) or 0 .. k (plant).

The phases are objects that return a value or the run's failure sentence, and each is called
by every path that runs the step, so that lockstep over ROS equals ``simulate()`` by
construction, not by parallel copies:

- 1, 2: :meth:`ControlPhase.step`, called by controller_node for each TetherState k;
- 3: :meth:`edt_tether.actuator.Potentiometer.update` (it never fails), called by
  actuator_node for each ResistanceCommand k;
- 4: :meth:`PlantPhase.advance`, called by plant_node for each ActuatorState k.

:func:`run_steps` composes them in one process in the order above; over ROS the order is the
message flow (state k -> command k -> actuator state k -> state k + 1). The batch kernel
(:func:`edt_tether.model.kernels.run_case`, compiled) runs the same sequence on the same
kernel functions, without phase 2's check of a non-finite Res_u (a guard against a defective
law), and is pinned to ``simulate()`` by tests.

The summary (``edt simulate --json``, the campaign's Parquet rows, ``edt launch``) is computed
from :class:`~edt_tether.model.kernels.RunTotals`, the running figures every path adds its
samples to with :func:`~edt_tether.model.kernels.add_sample`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from enum import IntEnum
from typing import TYPE_CHECKING, Any

from edt_tether.control.base import Controller, ControlOutput
from edt_tether.model import kernels
from edt_tether.model.errors import TetherModelError

if TYPE_CHECKING:
    from edt_tether.actuator import Potentiometer
    from edt_tether.model.plant import TetherPlant

State = tuple[float, float, float, float]


class Failure(IntEnum):
    """What ended a run early (NONE: it reached its duration)."""

    NONE = 0
    DIVERGED = 1
    CONTROLLER = 2
    PLANT = 3


def divergence_limit_m(initial_state: tuple[float, float, float, float], target_x_m: float,
                       target_y_m: float, divergence_error_m: float) -> float:
    """Distance from the target beyond which the run has diverged: initial distance + margin."""
    return divergence_error_m + math.hypot(initial_state[0] - target_x_m, initial_state[2] - target_y_m)


def diverged_sentence(limit_m: float, time_s: float) -> str:
    return f"diverged: A is more than {limit_m:.0f} m from the target equilibrium at t = {time_s:g} s"


def controller_failure(time_s: float, error: TetherModelError) -> str:
    return f"controller at t = {time_s:g} s: {error}"


def law_output_failure(time_s: float, res_u_ohm: float) -> str:
    return f"controller at t = {time_s:g} s: the law returned Res_u = {res_u_ohm!r}"


def plant_failure(time_s: float, error: TetherModelError) -> str:
    return f"plant at t = {time_s:g} s: {type(error).__name__}: {error}"


class ControlPhase:
    """Phases 1 and 2 of the step, the controller's part: the divergence rule, then the law.

    Parameters
    ----------
    controller
        The law (:func:`edt_tether.scenario.build_controller`).
    target_x_m, target_y_m
        The target equilibrium (m).
    divergence_error_m
        Margin over the initial distance from the target (m).
    limit_m
        The divergence limit (m); None: taken from the first state :meth:`step` sees (Z_0 in
        ``simulate()``; the state at which a maneuver starts on the node), with
        :func:`divergence_limit_m`.
    """

    __slots__ = ("controller", "target_x_m", "target_y_m", "divergence_error_m", "limit_m")

    def __init__(self, controller: Controller, target_x_m: float, target_y_m: float,
                 divergence_error_m: float, limit_m: float | None = None) -> None:
        self.controller = controller
        self.target_x_m = target_x_m
        self.target_y_m = target_y_m
        self.divergence_error_m = divergence_error_m
        self.limit_m = limit_m

    def step(self, time_s: float, state: State, hold: bool = False) -> ControlOutput | str | None:
        """The command of step k at (t_k, Z_k).

        Returns the law's :class:`~edt_tether.control.base.ControlOutput`; the failure
        sentence (a ``str``) when the run ends here: divergence (checked also for a held
        state: it needs no model), a :class:`TetherModelError` raised by the law, or a Res_u
        that is not finite; None when ``hold`` (the node's state outside the model's validity,
        docs/ros.md "Controller holds") keeps the state from the law.
        """
        limit_m = self.limit_m
        if limit_m is None:
            limit_m = self.limit_m = divergence_limit_m(state, self.target_x_m, self.target_y_m,
                                                        self.divergence_error_m)
        if kernels.diverged(self.target_x_m, self.target_y_m, state[0], state[2], limit_m):
            return diverged_sentence(limit_m, time_s)
        if hold:
            return None
        try:
            out = self.controller.command(time_s, state)
        except TetherModelError as error:
            return controller_failure(time_s, error)
        if not math.isfinite(out.res_u_ohm):
            return law_output_failure(time_s, out.res_u_ohm)
        return out


class PlantPhase:
    """Phase 4 of the step, the plant's part: one control period with the applied Res_u held.

    ``plant`` integrates (:meth:`~edt_tether.model.plant.TetherPlant.advance`, Eq. (28)) with
    ``res_u_applied_ohm + res_i_ohm`` over ``period_s``.
    """

    __slots__ = ("plant", "res_i_ohm", "period_s")

    def __init__(self, plant: TetherPlant, res_i_ohm: float, period_s: float) -> None:
        self.plant = plant
        self.res_i_ohm = res_i_ohm
        self.period_s = period_s

    def advance(self, time_s: float, res_u_applied_ohm: float) -> str | None:
        """Integrate from t_k = ``time_s`` to t_k + period; None, or the failure sentence of a
        model event, after which ``plant.state`` is still Z_k."""
        try:
            self.plant.advance(res_u_applied_ohm + self.res_i_ohm, self.period_s)
        except TetherModelError as error:
            return plant_failure(time_s, error)
        return None


def run_steps(control: ControlPhase, actuator: Potentiometer, plant: PlantPhase, steps: int,
              record: Callable[[float, State, ControlOutput, float], None]) -> str | None:
    """Steps 0 .. ``steps`` in one process, the phases in order; returns the failure sentence
    (None: the run reached step ``steps``).

    ``record(t_k, Z_k, command, applied Res_u)`` takes the sample of each step after phase 3.
    """
    period_s = plant.period_s
    for step in range(steps + 1):
        time_s = step * period_s
        state = plant.plant.state
        out = control.step(time_s, state)
        if isinstance(out, str):
            return out
        applied_ohm = actuator.update(out.res_u_ohm, period_s).res_u_applied_ohm
        record(time_s, state, out, applied_ohm)
        if step == steps:
            return None
        failure = plant.advance(time_s, applied_ohm)
        if failure is not None:
            return failure
    return None


def window_start_s(controller: str, maneuver_time_s: float) -> float:
    """Start of the window of ``converged`` and the y peak-to-peak: the end of the reference
    (a maneuver), or the whole run (the linear law)."""
    return -math.inf if controller == "linear" else maneuver_time_s


def summary_from_totals(totals: kernels.RunTotals, *, failure: str | None, controller: str,
                        target_x_m: float, target_y_m: float, x_tolerance_m: float,
                        y_bound_m: float, infeasible_command_count: int,
                        hybrid_switch_time_s: float | None, wall_time_s: float) -> dict[str, Any]:
    """The JSON contract of ``edt simulate --json`` (docs/cli.md; extra keys may follow).

    A run without a sample (a model event at t = 0) has null figures instead of numbers.
    """
    ok = failure is None
    samples = totals.samples
    window = totals.window_samples
    y_deviation = (max(abs(totals.window_y_max_m - target_y_m), abs(totals.window_y_min_m - target_y_m))
                   if window else math.inf)
    converged = bool(ok and samples and window
                     and abs(totals.final_x_m - target_x_m) <= x_tolerance_m and y_deviation <= y_bound_m)

    def number(value: float) -> float | None:
        return float(value) if samples else None

    return {
        "ok": ok,
        "converged": converged,
        "failure": failure,
        "final_error_m": number(math.hypot(totals.final_x_m - target_x_m, totals.final_y_m - target_y_m)),
        "y_peak_to_peak_after_maneuver_m": (float(totals.window_y_max_m - totals.window_y_min_m)
                                            if window else None),
        "res_total_min_ohm": number(totals.res_total_min_ohm),
        "res_total_max_ohm": number(totals.res_total_max_ohm),
        "res_u_commanded_min_ohm": (float(totals.res_u_commanded_min_ohm)
                                    if math.isfinite(totals.res_u_commanded_min_ohm) else None),
        "infeasible_command_count": int(infeasible_command_count),
        "wall_time_s": float(wall_time_s),
        "controller": controller,
        "target_x_m": float(target_x_m),
        "target_y_m": float(target_y_m),
        "final_state": ([float(totals.final_x_m), float(totals.final_x_dot_m_s), float(totals.final_y_m),
                         float(totals.final_y_dot_m_s)] if samples else None),
        "steps": int(samples),
        "authority_lost_count": int(totals.authority_lost),
        "hybrid_switch_time_s": hybrid_switch_time_s,
        "current_max_abs_a": number(totals.current_abs_max_a),
        "current_limited_count": int(totals.current_limited),
    }
