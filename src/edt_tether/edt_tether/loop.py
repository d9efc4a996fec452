"""The closed-loop step's rules, ROS-free: events, their sentences, and the run's summary.

A control step at t_k = k * control_period_s is, in this order (``simulate()``, the batch
kernel and the three ROS nodes all follow it):

1. divergence: A farther from the target equilibrium than its initial distance plus
   ``divergence_error_m`` ends the run (:func:`diverged_sentence`);
2. the law's command at (t_k, Z_k); a model event inside the law ends the run
   (:func:`controller_failure`);
3. the actuator's update over one period: the applied Res_u, held over the period;
4. unless k is the last step, the plant integrates one period with applied Res_u + Res_i;
   a model event there ends the run (:func:`plant_failure`) and the state stays Z_k.

The sample of step k (t_k, Z_k, the command, the applied value) is recorded after 3, so a
run that ends at step k has samples 0 .. k - 1 (divergence, controller) or 0 .. k (plant).

The summary (``edt simulate --json``, the campaign's Parquet rows, ``edt launch``) is computed
from :class:`~edt_tether.model.kernels.RunTotals`, the running figures every path adds its
samples to with :func:`~edt_tether.model.kernels.add_sample`.
"""

from __future__ import annotations

import math
from enum import IntEnum
from typing import Any

from edt_tether.model import kernels
from edt_tether.model.errors import TetherModelError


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


def plant_failure(time_s: float, error: TetherModelError) -> str:
    return f"plant at t = {time_s:g} s: {type(error).__name__}: {error}"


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
