"""A run described by plain values, validated, and turned into model, laws and actuator.

The offline simulator, the CLI and the ROS nodes all build their objects here, so a lockstep
ROS run and an offline run of the same scenario use identical objects and settings.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from edt_tether.actuator import Potentiometer, PotentiometerConfig
from edt_tether.control.base import Controller
from edt_tether.control.feedback_linearization import (
    DEFAULT_K1_PER_S,
    DEFAULT_K2_PER_S2,
    FeedbackLinearizationController,
)
from edt_tether.control.hybrid import DEFAULT_SWITCH_RADIUS_M, HybridController
from edt_tether.control.linear import PAPER_POLES_PER_S, LinearController, placed_gain, validate_poles
from edt_tether.control.reference import QuinticReference
from edt_tether.control.scheduled import DEFAULT_SCHEDULE_MARGIN, ScheduledController, schedule_for
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium, equilibrium_in_quadrant
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.settings import (
    MAX_STEPS,
    POTENTIOMETER,
    RUN,
    SCENARIO,
    flatten,
    nest,
    validate_scenario_values,
)

CONTROLLERS = SCENARIO["controller"].choices
ACTUATORS = SCENARIO["actuator"].choices


@dataclass(frozen=True)
class Scenario:
    """Everything that defines a closed-loop run. Defaults: the paper's Fig. 8 maneuver."""

    controller: str = "fl"
    from_res_u_ohm: float = 10.0
    to_res_u_ohm: float = 50.0
    quadrant: int = 3
    to_quadrant: int | None = None
    maneuver_time_s: float = 30000.0
    duration_s: float = 60000.0
    initial_offset_m: tuple[float, float] = (0.0, 0.0)
    initial_velocity_m_s: tuple[float, float] = (0.0, 0.0)
    poles_per_s: tuple[float, ...] = PAPER_POLES_PER_S
    linear_gain: str = "poles"
    k1_per_s: float = DEFAULT_K1_PER_S
    k2_per_s2: float = DEFAULT_K2_PER_S2
    implicit_fl: bool = True
    switch_radius_m: float = DEFAULT_SWITCH_RADIUS_M
    schedule_margin: float = DEFAULT_SCHEDULE_MARGIN
    actuator: str = "ideal"
    potentiometer: PotentiometerConfig = field(default_factory=PotentiometerConfig)
    control_period_s: float = 10.0
    substep_s: float = 5.0
    divergence_error_m: float = 3000.0
    convergence_x_tolerance_m: float = 1.0
    convergence_y_bound_m: float = 1000.0
    tether: TetherParameters = field(default_factory=TetherParameters)

    def __post_init__(self) -> None:
        for setting in RUN:
            object.__setattr__(self, setting.key, setting.validate(getattr(self, setting.key)))
        if not isinstance(self.tether, TetherParameters):
            raise ParameterError(f"tether = {self.tether!r} must be a TetherParameters")
        if not isinstance(self.potentiometer, PotentiometerConfig):
            raise ParameterError(f"potentiometer = {self.potentiometer!r} must be a PotentiometerConfig")
        for setting in POTENTIOMETER:
            setting.validate(getattr(self.potentiometer, setting.leaf))
        if self.duration_s < self.control_period_s:
            raise ParameterError(f"duration_s = {self.duration_s!r} must be >= control_period_s = "
                                 f"{self.control_period_s!r}")
        if self.step_count > MAX_STEPS:
            raise ParameterError(f"duration_s = {self.duration_s:g} s is {self.step_count} control steps of "
                                 f"{self.control_period_s:g} s; at most {MAX_STEPS} are allowed")
        # checked whatever the controller: a run can switch to the linear law later (hybrid, ROS)
        validate_poles(self.poles_per_s)

    @classmethod
    def from_dict(cls, values: Mapping[str, Any], where: str = "") -> Scenario:
        """Build from plain values (YAML / JSON, nested or dotted keys).

        Every key is checked with its :data:`edt_tether.settings.SCENARIO` definition: an
        unknown key, a wrong type, a mapping where a value belongs or a value out of range is
        an error naming the key (prefixed by ``where``, e.g. the file's name).
        """
        if not isinstance(values, Mapping):
            raise ParameterError(f"{where}a scenario must be a mapping of scenario keys, got {values!r}")
        try:
            shaped = nest(flatten(values))
        except ParameterError as error:
            raise ParameterError(f"{where}{error}") from None
        flat = validate_scenario_values(shaped, where)
        nested = nest(flat)
        try:
            if "tether" in nested:
                nested["tether"] = TetherParameters(**nested["tether"])
            if "potentiometer" in nested:
                nested["potentiometer"] = PotentiometerConfig(**nested["potentiometer"])
            return cls(**nested)
        except ParameterError as error:
            raise ParameterError(f"{where}{error}") from None

    @property
    def step_count(self) -> int:
        """Control steps N of the run: states at t_k = k * control_period_s, k = 0 .. N."""
        return int(round(self.duration_s / self.control_period_s))

    @property
    def target_quadrant(self) -> int:
        """Quadrant of the target equilibrium (``to_quadrant``, else ``quadrant``)."""
        return self.quadrant if self.to_quadrant is None else self.to_quadrant

    def to_dict(self) -> dict[str, Any]:
        """The scenario as nested plain values (tuples as lists): what :meth:`from_dict` reads."""
        values: dict[str, Any] = {}
        for name in _FIELD_NAMES:
            value = getattr(self, name)
            if isinstance(value, (TetherParameters, PotentiometerConfig)):
                value = dict(vars(value))
            elif isinstance(value, tuple):
                value = list(value)
            values[name] = value
        return values


_FIELD_NAMES = tuple(f.name for f in fields(Scenario))


@dataclass
class ScenarioSetup:
    """The objects a run needs, built from a :class:`Scenario`."""

    scenario: Scenario
    model: TetherModel
    start: Equilibrium
    target: Equilibrium
    controller: Controller
    actuator: Potentiometer

    @property
    def initial_state(self) -> tuple[float, float, float, float]:
        return initial_state(self.scenario, self.start)


def initial_state(scenario: Scenario, start: Equilibrium) -> tuple[float, float, float, float]:
    """Z_0: the start equilibrium moved by ``initial_offset_m`` with the rates ``initial_velocity_m_s``."""
    dx, dy = scenario.initial_offset_m
    dx_dot, dy_dot = scenario.initial_velocity_m_s
    return (start.x_m + dx, dx_dot, start.y_m + dy, dy_dot)


def linear_gain(scenario: Scenario, equilibrium: Equilibrium) -> tuple[float, float, float, float]:
    """The gain K of the linear law about ``equilibrium`` that ``scenario.linear_gain`` names:
    placed at ``poles_per_s`` (``poles``) or the LQR design of :mod:`edt_tether.control.design`."""
    if scenario.linear_gain == "designed":
        from edt_tether.control.design import designed_gain

        return designed_gain(equilibrium)
    return placed_gain(equilibrium, tuple(complex(p) for p in scenario.poles_per_s))


def linear_controller(scenario: Scenario, equilibrium: Equilibrium) -> LinearController:
    """The linear law about ``equilibrium`` with the scenario's gain and current limit."""
    limit_a = scenario.tether.current_limit_a
    if scenario.linear_gain == "designed":
        return LinearController(equilibrium, gain=linear_gain(scenario, equilibrium), max_current_a=limit_a)
    return LinearController(equilibrium, scenario.poles_per_s, max_current_a=limit_a)


def build_controller(scenario: Scenario, model: TetherModel, start: Equilibrium,
                     target: Equilibrium, start_time_s: float = 0.0,
                     reference_start_m: float | None = None) -> Controller:
    """The control law named by ``scenario.controller``, for a maneuver start -> target.

    The reference x_Ad(t) runs from ``reference_start_m`` (default: the start equilibrium's
    x_A) to the target's; a maneuver begun away from an equilibrium (a new goal mid-flight)
    starts it where A is, so that the law does not first chase a distant reference. The
    scheduled law's chain starts at the start equilibrium's law whatever ``start_time_s``:
    it has no reference in time, and it moves on to the next stage as soon as A is in its
    entry ball.

    Raises
    ------
    ParameterError
        The scheduled law: no verified schedule (:func:`edt_tether.control.scheduled.schedule_for`).
    """
    limit_a = scenario.tether.current_limit_a
    if scenario.controller == "linear":
        return linear_controller(scenario, target)
    if scenario.controller == "scheduled":
        return ScheduledController(model, schedule_for(scenario, start, target), max_current_a=limit_a)
    reference = QuinticReference(start.x_m if reference_start_m is None else reference_start_m,
                                 target.x_m, scenario.maneuver_time_s, start_time_s)
    nonlinear = FeedbackLinearizationController(model, reference, scenario.k1_per_s,
                                                scenario.k2_per_s2, scenario.implicit_fl,
                                                start.res_u_ohm, max_current_a=limit_a)
    if scenario.controller == "fl":
        return nonlinear
    return HybridController(nonlinear, linear_controller(scenario, target),
                            reference.end_time_s, model.orbital_rate_rad_s,
                            scenario.switch_radius_m)


def build(scenario: Scenario,
          equilibrium: Callable[[float, int, TetherParameters], Equilibrium] | None = None
          ) -> ScenarioSetup:
    """Model, start and target equilibria, controller and actuator of a scenario.

    ``equilibrium(res_u_ohm, quadrant, tether)`` solves the ends (a campaign passes a cached
    :func:`~edt_tether.model.equilibria.equilibrium_in_quadrant`).

    Raises
    ------
    ParameterError
        If the start or target resistance has no equilibrium in the scenario's quadrant.
    """
    model = TetherModel(scenario.tether)
    ends = []
    for name, res_u, quadrant in (("from_res_u_ohm", scenario.from_res_u_ohm, scenario.quadrant),
                                  ("to_res_u_ohm", scenario.to_res_u_ohm, scenario.target_quadrant)):
        try:
            ends.append((equilibrium or equilibrium_in_quadrant)(res_u, quadrant, scenario.tether))
        except ParameterError:
            raise ParameterError(
                f"{name} = {res_u:g} ohm has no relative equilibrium in quadrant {quadrant}") from None
    start, target = ends
    controller = build_controller(scenario, model, start, target)
    return ScenarioSetup(scenario, model, start, target, controller,
                         build_actuator(scenario, start.res_u_ohm))


def build_actuator(scenario: Scenario, start_res_u_ohm: float) -> Potentiometer:
    """The actuator named by ``scenario.actuator``, its wiper at the start resistance (clamped)."""
    config = PotentiometerConfig.ideal() if scenario.actuator == "ideal" else scenario.potentiometer
    initial = min(max(start_res_u_ohm, config.min_ohm), config.max_ohm)
    return Potentiometer(config, initial)
