"""Closed-loop runs behind the paper's Figs. 5, 6 and 8-10, and their sensitivity studies.

Every run goes through the campaign engine's batch kernel (:func:`edt_tether.batch.run_recorded`:
the compiled kernels of ``simulate()``, samples recorded), many at a time; only runs with a
reference the kernels do not have (the cubic x_Ad) go through :func:`edt_tether.simulation.simulate`.
The analysis runs hundreds of scenarios that share a handful of equilibria, so
:class:`ScenarioRunner` caches the equilibria and assembles the
:class:`~edt_tether.scenario.ScenarioSetup` from the core's own pieces
(:func:`~edt_tether.scenario.build_controller`, the ideal potentiometer).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from edt_tether.actuator import ActuatorOutput, Potentiometer, PotentiometerConfig
from edt_tether.control.feedback_linearization import FeedbackLinearizationController
from edt_tether.control.reference import CubicReference, QuinticReference, ReferencePoint
from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium, equilibrium_in_quadrant
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario, ScenarioSetup, build_controller
from edt_tether.simulation import SimulationResult, simulate

#: A linear-control run counts as settled when A ends this close to the target (m).
SETTLED_POSITION_TOLERANCE_M = 1.0

ReferenceFactory = Callable[[float, float, float], Callable[[float], ReferencePoint]]
"""(start_m, end_m, duration_s) -> reference x_Ad(t), like :class:`QuinticReference`."""


@dataclass(frozen=True)
class RunRequest:
    """One run for :meth:`ScenarioRunner.run_many`."""

    label: str
    scenario: Scenario
    reference: ReferenceFactory | None = None
    """Replaces the quintic x_Ad of the FL law (FL scenarios only)."""
    pass_through: bool = False
    """Apply every command unchanged (:class:`PassThroughActuator`), Res_u < 0 included."""


#: The kernels' potentiometer of :class:`PassThroughActuator`: no range, rate limit, lag or steps.
#: (The wiper moves by command - wiper, so a command can come out an ulp from the scalar path's.)
PASS_THROUGH_SETTINGS = kernels.PotentiometerSettings(-math.inf, math.inf, math.inf, 0.0, 0.0)


class PassThroughActuator:
    """Applies every command unchanged, including a negative Res_u.

    A negative Res_u would need an active voltage source in the circuit; it is not
    physical for a potentiometer. It is used only to show which results of the paper need
    Res_u < 0 (the paper does not say whether its Fig. 7 simulations clamp Res_u).
    """

    def __init__(self) -> None:
        self.infeasible_count = 0

    def update(self, command_ohm: float, dt_s: float) -> ActuatorOutput:
        """Same signature as :meth:`Potentiometer.update`; ``dt_s`` is not needed."""
        self.infeasible_count += command_ohm < 0.0
        return ActuatorOutput(command_ohm, False, False, False)


@dataclass(frozen=True)
class RunMetrics:
    """Outcome of one closed-loop run, reduced to the numbers the report needs."""

    ok: bool
    failure: str | None
    settled: bool
    """ok and final |p_A - p_A*| <= SETTLED_POSITION_TOLERANCE_M (linear laws)."""
    converged: bool
    """The core's criterion: x_A within 1 m of x_A* at the end, y_A bounded (FL laws)."""
    final_error_m: float
    y_peak_to_peak_after_maneuver_m: float
    res_total_min_ohm: float
    """Smallest applied Res_u + Res_i (ohm)."""
    res_total_commanded_min_ohm: float
    """Smallest commanded Res_u + Res_i (ohm); negative means an infeasible command."""
    res_u_feasible: bool
    """Every command had Res_u >= 0 and the law never lost authority: Res >= Res_i throughout."""
    max_y_excursion_m: float
    """max |y_A - y_A*| over the run (m)."""


def run_metrics(result: SimulationResult) -> RunMetrics:
    """Reduce a :class:`SimulationResult` to :class:`RunMetrics`."""
    if not result.time_s:
        # The core's summary() needs one sample; a run that fails at t = 0 has none.
        nan = math.nan
        return RunMetrics(False, result.failure, False, False, nan, nan, nan, nan, False, nan)
    summary: dict[str, Any] = result.summary()
    res_i = result.setup.model.inherent_resistance_ohm
    states = result.state_array
    return RunMetrics(
        ok=summary["ok"], failure=summary["failure"],
        settled=bool(summary["ok"] and summary["final_error_m"] <= SETTLED_POSITION_TOLERANCE_M),
        converged=summary["converged"], final_error_m=summary["final_error_m"],
        y_peak_to_peak_after_maneuver_m=summary["y_peak_to_peak_after_maneuver_m"],
        res_total_min_ohm=summary["res_total_min_ohm"],
        res_total_commanded_min_ohm=summary["res_u_commanded_min_ohm"] + res_i,
        res_u_feasible=bool(summary["res_u_commanded_min_ohm"] >= 0.0
                            and summary["authority_lost_count"] == 0),
        max_y_excursion_m=float(np.max(np.abs(states[:, 2] - result.setup.target.y_m))),
    )


@dataclass
class Run:
    """One labelled closed-loop run."""

    label: str
    result: SimulationResult
    metrics: RunMetrics

    @property
    def time_s(self) -> np.ndarray:
        return np.asarray(self.result.time_s)

    @property
    def states(self) -> np.ndarray:
        return self.result.state_array

    @property
    def res_total_applied_ohm(self) -> np.ndarray:
        return np.asarray(self.result.res_u_applied_ohm) + self.result.setup.model.inherent_resistance_ohm

    @property
    def res_total_commanded_ohm(self) -> np.ndarray:
        return np.asarray(self.result.res_u_commanded_ohm) + self.result.setup.model.inherent_resistance_ohm


class ScenarioRunner:
    """Builds and runs scenarios with cached models and equilibria.

    Only the ideal actuator of the paper is supported (``scenario.actuator == "ideal"``);
    ``actuator=PassThroughActuator()`` may replace it for the negative-Res_u studies.
    """

    def __init__(self) -> None:
        self._models: dict[TetherParameters, TetherModel] = {}
        self._equilibria: dict[tuple[TetherParameters, float, int], Equilibrium] = {}
        self._kept: dict[tuple[Scenario, Any], Run] = {}

    def model(self, tether: TetherParameters) -> TetherModel:
        if tether not in self._models:
            self._models[tether] = TetherModel(tether)
        return self._models[tether]

    def remember(self, equilibrium: Equilibrium, tether: TetherParameters) -> None:
        """Cache an equilibrium found elsewhere (e.g. by a family continuation, which polishes
        the same root of Eq. 22 with the same solver) so that no grid search repeats it."""
        self._equilibria.setdefault((tether, float(equilibrium.res_u_ohm), equilibrium.quadrant), equilibrium)

    def equilibrium(self, res_u_ohm: float, quadrant: int, tether: TetherParameters) -> Equilibrium:
        """The paper's equilibrium for ``res_u_ohm`` in ``quadrant`` (cached grid search)."""
        key = (tether, float(res_u_ohm), quadrant)
        if key not in self._equilibria:
            self._equilibria[key] = equilibrium_in_quadrant(res_u_ohm, quadrant, tether)
        return self._equilibria[key]

    def setup(self, scenario: Scenario, reference: ReferenceFactory | None = None,
              actuator: Any = None) -> ScenarioSetup:
        """Like :func:`edt_tether.scenario.build`, with cached equilibria.

        Parameters
        ----------
        scenario : the run; ``scenario.actuator`` must be ``"ideal"``.
        reference : replaces the quintic x_Ad of the FL law (FL scenarios only).
        actuator : replaces the ideal potentiometer (e.g. :class:`PassThroughActuator`).
        """
        if scenario.actuator != "ideal":
            raise ParameterError("the reproduction runs use the paper's ideal actuator only")
        model = self.model(scenario.tether)
        start = self.equilibrium(scenario.from_res_u_ohm, scenario.quadrant, scenario.tether)
        target = self.equilibrium(scenario.to_res_u_ohm, scenario.target_quadrant, scenario.tether)
        if reference is None:
            controller = build_controller(scenario, model, start, target)
        elif scenario.controller == "fl":
            controller = FeedbackLinearizationController(
                model, reference(start.x_m, target.x_m, scenario.maneuver_time_s), scenario.k1_per_s,
                scenario.k2_per_s2, scenario.implicit_fl, start.res_u_ohm)
        else:
            raise ParameterError("a custom reference needs controller = 'fl'")
        if actuator is None:
            actuator = Potentiometer(PotentiometerConfig.ideal(), start.res_u_ohm)
        return ScenarioSetup(scenario, model, start, target, controller, actuator)

    def run(self, label: str, scenario: Scenario, reference: ReferenceFactory | None = None,
            actuator: Any = None, keep: bool = False) -> Run:
        """One run of :meth:`run_many`."""
        return self.run_many([RunRequest(label, scenario, reference, actuator is not None)], keep)[0]

    def run_many(self, requests: Sequence[RunRequest], keep: bool = False) -> list[Run]:
        """Every request's run, on the batch engine (compiled kernels, samples recorded).

        A run kept earlier (``keep=True``) with the same scenario and reference is returned again
        under the new label instead of being repeated; pass-through runs are never shared. A
        custom reference (not the kernels' quintic) runs through :func:`simulate`.
        """
        from edt_tether import batch

        runs: list[Run | None] = [None] * len(requests)
        pending: list[tuple[int, ScenarioSetup, Any, Any]] = []
        for index, request in enumerate(requests):
            reference = request.reference
            if reference is QuinticReference and request.scenario.controller == "fl":
                reference = None  # the core's own x_Ad: the same controller as build_controller's
            key = None if request.pass_through else (request.scenario, reference)
            if key is not None and key in self._kept:
                kept = self._kept[key]
                runs[index] = Run(request.label, kept.result, kept.metrics)
                continue
            actuator = PassThroughActuator() if request.pass_through else None
            setup = self.setup(request.scenario, reference, actuator)
            if reference is not None and reference not in KERNEL_REFERENCES:
                result = simulate(setup)
                runs[index] = Run(request.label, result, run_metrics(result))
            else:
                pot = PASS_THROUGH_SETTINGS if request.pass_through else None
                pending.append((index, setup, batch.prepare_setup(setup, pot), key))
            if keep and key is not None and runs[index] is not None:
                self._kept[key] = runs[index]
        if pending:
            started = time.perf_counter()
            rows, samples = batch.run_recorded([case for _, _, case, _ in pending])
            per_case_s = (time.perf_counter() - started) / len(pending)
            for (index, setup, case, key), row, sample in zip(pending, rows, samples, strict=True):
                result = batch.simulation_result(setup, case, row, sample, per_case_s)
                if requests[index].pass_through:
                    result.infeasible_command_count = int(np.sum(sample[:, 5] < 0.0))
                run = Run(requests[index].label, result, run_metrics(result))
                runs[index] = run
                if keep and key is not None:
                    self._kept.setdefault(key, run)
        return [run for run in runs if run is not None]


def double_pole_gains(pole_per_s: float) -> tuple[float, float]:
    """K1, K2 of Eq. (32) that put both x_A error poles at -pole_per_s: (2 p, p^2)."""
    return 2.0 * pole_per_s, pole_per_s**2


# --- Paper's maneuvers -------------------------------------------------------------------

#: Settle window after each FL maneuver of Figs. 8-10 (s).
SETTLE_WINDOW_S = 30000.0

FL_FIGURES: dict[str, dict[str, Any]] = {
    "fig8": dict(from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=3, maneuver_time_s=30000.0),
    "fig9": dict(from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=3, maneuver_time_s=12000.0),
    "fig10": dict(from_res_u_ohm=10.0, to_res_u_ohm=300.0, quadrant=4, maneuver_time_s=30000.0),
}
"""Figs. 8-10 (Sec. V): FL maneuvers, each followed by ``SETTLE_WINDOW_S``."""


def fl_scenario(maneuver: dict[str, Any], **changes: Any) -> Scenario:
    """FL scenario of one paper maneuver plus the settle window; ``changes`` override fields."""
    values = dict(controller="fl", **maneuver)
    values.update(changes)
    values.setdefault("duration_s", values["maneuver_time_s"] + SETTLE_WINDOW_S)
    return Scenario(**values)


def fig5_scenario(**changes: Any) -> Scenario:
    """Fig. 5: linear law about Res_u = 50 ohm (q4) started at the Res_u = 10 ohm equilibrium."""
    values: dict[str, Any] = dict(controller="linear", from_res_u_ohm=10.0, to_res_u_ohm=50.0,
                                  quadrant=4, duration_s=60000.0)
    values.update(changes)
    return Scenario(**values)


def fig6_scenario(quadrant: int = 4, control_period_s: float = 10.0, **changes: Any) -> Scenario:
    """Fig. 6: linear law about Res_u = 120 ohm started 1 m off along e_r."""
    values: dict[str, Any] = dict(controller="linear", from_res_u_ohm=120.0, to_res_u_ohm=120.0,
                                  quadrant=quadrant, initial_offset_m=(1.0, 0.0), duration_s=60000.0,
                                  control_period_s=control_period_s,
                                  substep_s=min(5.0, control_period_s))
    values.update(changes)
    return Scenario(**values)


@dataclass
class ManeuverResults:
    """Runs of Figs. 5, 6 and 8-10 and of the extra checks."""

    fig5: Run
    fig6: list[Run]
    """Fig. 6 variants: quadrants 4 and 3 at a 10 s control period, quadrant 4 at 1 s."""
    fl: dict[str, Run]
    """Figs. 8-10 by key of ``FL_FIGURES``."""
    fl_explicit: Run
    """Fig. 8 with the paper's previous-step evaluation of Eq. (33)."""
    cross_quadrant: list[Run]
    """The Fig. 8 maneuver into the other quadrant: q3 -> q4 and q4 -> q3."""
    quadratic_off: Run | None
    """Fig. 8 with the first EMF term of Eq. (14) only (None in the quick run)."""
    hybrid: Run
    """Fig. 8 with the hybrid law (FL, then the linear law about the target; Sec. V, end)."""


#: Fig. 6 variants: (quadrant, control period in s).
FIG6_VARIANTS = ((4, 10.0), (3, 10.0), (4, 1.0))


def run_paper_maneuvers(runner: ScenarioRunner, quick: bool, tick: Callable[[], None]) -> ManeuverResults:
    """Figs. 5, 6, 8-10, the explicit-law, cross-quadrant, first-term-EMF and hybrid runs."""
    duration = 20000.0 if quick else 60000.0
    fl8 = FL_FIGURES["fig8"]
    requests = [RunRequest("Fig. 5: linear 10 -> 50 ohm, q4", fig5_scenario())]
    requests += [RunRequest(f"q{q}, {period:g} s control period",
                            fig6_scenario(q, period, duration_s=duration)) for q, period in FIG6_VARIANTS]
    requests += [RunRequest(key, fl_scenario(maneuver)) for key, maneuver in FL_FIGURES.items()]
    requests += [RunRequest("Fig. 8, previous-step Eq. (33)", fl_scenario(fl8, implicit_fl=False)),
                 RunRequest("q3 10 ohm -> q4 50 ohm", fl_scenario(fl8, to_quadrant=4)),
                 RunRequest("q4 10 ohm -> q3 50 ohm", fl_scenario(fl8, quadrant=4, to_quadrant=3)),
                 RunRequest("Fig. 8, hybrid", fl_scenario(fl8, controller="hybrid"))]
    # Only the runs table shows it (the claim uses the equilibrium shift): the quick run skips it.
    if not quick:
        requests.append(RunRequest("Fig. 8, first EMF term only",
                                   fl_scenario(fl8, tether=TetherParameters(include_quadratic_emf=False))))
    runs = runner.run_many(requests, keep=True)
    for _ in runs:
        tick()
    fig5, fig6, fl = runs[0], runs[1:4], dict(zip(FL_FIGURES, runs[4:7], strict=True))
    explicit, cross, hybrid = runs[7], runs[8:10], runs[10]
    quadratic_off = None if quick else runs[11]
    return ManeuverResults(fig5, fig6, fl, explicit, cross, quadratic_off, hybrid)


def paper_maneuver_run_count(quick: bool) -> int:
    """Number of runs :func:`run_paper_maneuvers` makes (for the progress bar)."""
    return 1 + len(FIG6_VARIANTS) + len(FL_FIGURES) + (4 if quick else 5)


# --- FL sensitivity ----------------------------------------------------------------------

@dataclass(frozen=True)
class SensitivityRow:
    """y_A oscillation of one FL maneuver variant."""

    figure: str
    reference: str
    pole_per_s: float
    maneuver_time_s: float
    metrics: RunMetrics


REFERENCES: dict[str, ReferenceFactory] = {"quintic": QuinticReference, "cubic": CubicReference}
#: References the kernels have (:attr:`LawSettings.reference_shape`): their runs go through the batch.
KERNEL_REFERENCES = (QuinticReference, CubicReference)


def fl_sensitivity(runner: ScenarioRunner, quick: bool,
                   tick: Callable[[], None]) -> tuple[list[SensitivityRow], list[SensitivityRow]]:
    """p2p of y_A for other gains and references (Figs. 8-10), and vs the maneuver time.

    Returns
    -------
    (gain_rows, trend_rows) : the Figs. 8-10 maneuvers for every (reference, double pole), and
        the Fig. 8 maneuver (10 -> 50 ohm, q3) for a range of maneuver times.
    """
    poles = sensitivity_poles(quick)
    keys, requests = [], []
    for figure, maneuver in FL_FIGURES.items():
        for name, factory in sensitivity_references(quick).items():
            for pole in poles:
                k1, k2 = double_pole_gains(pole)
                keys.append((figure, name, pole, maneuver["maneuver_time_s"]))
                requests.append(RunRequest(figure, fl_scenario(maneuver, k1_per_s=k1, k2_per_s2=k2), factory))
    gain_count = len(requests)
    for name, factory in sensitivity_references(quick).items():
        for maneuver_time_s in trend_maneuver_times(quick):
            keys.append(("fig8", name, DEFAULT_FL_POLE_PER_S, maneuver_time_s))
            scenario = fl_scenario(FL_FIGURES["fig8"], maneuver_time_s=maneuver_time_s)
            requests.append(RunRequest("trend", scenario, factory))
    rows = []
    for key, run in zip(keys, runner.run_many(requests), strict=True):
        rows.append(SensitivityRow(*key, run.metrics))
        tick()
    return rows[:gain_count], rows[gain_count:]


#: Double pole of the core's default gains K1 = 1e-2 1/s, K2 = 2.5e-5 1/s^2.
DEFAULT_FL_POLE_PER_S = 5.0e-3


def sensitivity_poles(quick: bool) -> tuple[float, ...]:
    return (2.5e-3, DEFAULT_FL_POLE_PER_S) if quick else (2.5e-3, DEFAULT_FL_POLE_PER_S, 1.0e-2)


def trend_maneuver_times(quick: bool) -> tuple[float, ...]:
    if quick:
        return (12000.0, 30000.0)
    return (8000.0, 12000.0, 16000.0, 20000.0, 25000.0, 30000.0, 40000.0)


def sensitivity_run_count(quick: bool) -> int:
    per_reference = len(FL_FIGURES) * len(sensitivity_poles(quick)) + len(trend_maneuver_times(quick))
    return len(sensitivity_references(quick)) * per_reference


def sensitivity_references(quick: bool) -> dict[str, ReferenceFactory]:
    """x_Ad shapes of the sensitivity study (the quick run keeps the core's quintic only)."""
    return {"quintic": QuinticReference} if quick else REFERENCES


# --- Comparisons --------------------------------------------------------------------------

@dataclass(frozen=True)
class VariantDifference:
    """Largest differences between two runs of the same scenario (sampled at the same times)."""

    max_res_u_difference_ohm: float
    max_position_difference_m: float


def compare_runs(first: Run, second: Run) -> VariantDifference:
    """Max |Res_u commanded difference| and max |p_A difference| over the common samples."""
    count = min(len(first.time_s), len(second.time_s))
    res_a = np.asarray(first.result.res_u_commanded_ohm[:count])
    res_b = np.asarray(second.result.res_u_commanded_ohm[:count])
    delta = first.states[:count] - second.states[:count]
    return VariantDifference(float(np.max(np.abs(res_a - res_b))),
                             float(np.max(np.hypot(delta[:, 0], delta[:, 2]))))

