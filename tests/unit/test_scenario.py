"""Scenario validation and the objects built from it."""

from __future__ import annotations

import math

import pytest
from edt_tether.actuator import PotentiometerConfig
from edt_tether.control.feedback_linearization import FeedbackLinearizationController
from edt_tether.control.hybrid import HybridController
from edt_tether.control.linear import LinearController
from edt_tether.model.errors import ParameterError
from edt_tether.model.parameters import TetherParameters
from edt_tether.scenario import Scenario, build_actuator, build_controller, initial_state


def test_defaults_are_the_fig8_maneuver() -> None:
    """Sec. V, Fig. 8: 10 -> 50 ohm in quadrant 3, 30,000 s maneuver (+ 30,000 s settle)."""
    s = Scenario()
    assert (s.controller, s.from_res_u_ohm, s.to_res_u_ohm, s.quadrant, s.target_quadrant) == (
        "fl", 10.0, 50.0, 3, 3)
    assert s.maneuver_time_s == 30000.0 and s.duration_s == 60000.0
    assert s.actuator == "ideal" and s.control_period_s == 10.0
    assert s.poles_per_s == (-2.5e-3, -2.0e-3, -1.5e-3, -1.0e-3)


@pytest.mark.parametrize(("changes", "name"), [
    ({"controller": "pid"}, "controller"),
    ({"actuator": "servo"}, "actuator"),
    ({"quadrant": 1}, "quadrant"),
    ({"to_quadrant": 2}, "to_quadrant"),
    ({"from_res_u_ohm": -1.0}, "from_res_u_ohm"),
    ({"from_res_u_ohm": math.nan}, "from_res_u_ohm"),
    ({"to_res_u_ohm": math.inf}, "to_res_u_ohm"),
    ({"to_res_u_ohm": 2.0e5}, "to_res_u_ohm"),
    ({"maneuver_time_s": 0.0}, "maneuver_time_s"),
    ({"duration_s": -1.0}, "duration_s"),
    ({"duration_s": 5.0}, "duration_s"),  # shorter than one control period
    ({"control_period_s": math.nan}, "control_period_s"),
    ({"substep_s": 0.0}, "substep_s"),
    ({"divergence_error_m": 0.0}, "divergence_error_m"),
    ({"initial_offset_m": (1.0, math.nan)}, "initial_offset_m"),
    ({"initial_offset_m": (1.0,)}, "initial_offset_m"),
    # checked for every controller, not only when the linear law is built
    ({"controller": "fl", "poles_per_s": (-1e-3, -2e-3, -3e-3, 1e-3)}, "poles"),
    ({"controller": "fl", "poles_per_s": (-1e-3, -2e-3, -3e-3)}, "poles"),
    ({"controller": "hybrid", "poles_per_s": (-1e-3, -1e-3, -2e-3, -3e-3)}, "poles"),
])
def test_invalid_values_rejected_naming_the_field(changes: dict, name: str) -> None:
    with pytest.raises(ParameterError, match=name):
        Scenario(**changes)


def test_from_dict_builds_nested_values_and_rejects_unknown_keys() -> None:
    s = Scenario.from_dict({"controller": "hybrid", "initial_offset_m": [1, 2],
                            "poles_per_s": [-1e-3, -2e-3, -3e-3, -4e-3],
                            "tether": {"subsatellite_mass_kg": 100.0},
                            "potentiometer": {"max_ohm": 500.0}})
    assert s.controller == "hybrid" and s.initial_offset_m == (1.0, 2.0)
    assert s.tether == TetherParameters(subsatellite_mass_kg=100.0)
    assert s.potentiometer == PotentiometerConfig(max_ohm=500.0)
    assert Scenario.from_dict(s.to_dict()) == s
    with pytest.raises(ParameterError, match="colour"):
        Scenario.from_dict({"colour": "red"})
    with pytest.raises(ParameterError, match="tether_length_m"):
        Scenario.from_dict({"tether": {"tether_length_m": 0.0}})
    with pytest.raises(ParameterError, match="subsatellite_mass_kg"):
        Scenario.from_dict({"tether": {"subsatellite_mass_kg": -30.0}})


def test_initial_state_is_start_plus_offset_at_rest(equilibria) -> None:
    start = equilibria.get(10.0, 3)
    assert initial_state(Scenario(initial_offset_m=(3.0, -4.0)), start) == (
        start.x_m + 3.0, 0.0, start.y_m - 4.0, 0.0)


@pytest.mark.parametrize(("controller", "kind"), [("linear", LinearController),
                                                  ("fl", FeedbackLinearizationController),
                                                  ("hybrid", HybridController)])
def test_build_controller_kinds(equilibria, model, controller: str, kind: type) -> None:
    start, target = equilibria.get(10.0, 3), equilibria.get(50.0, 3)
    law = build_controller(Scenario(controller=controller), model, start, target)
    assert isinstance(law, kind)
    if controller == "linear":
        assert law.equilibrium is target
    else:
        fl = law if controller == "fl" else law.nonlinear
        assert fl.reference(0.0).x_m == start.x_m and fl.reference(30000.0).x_m == pytest.approx(target.x_m)


def test_build_actuator_ideal_and_clamped_start() -> None:
    ideal = build_actuator(Scenario(), 10.0)
    assert ideal.config == PotentiometerConfig.ideal() and ideal.applied_ohm == 10.0
    scenario = Scenario(actuator="potentiometer", potentiometer=PotentiometerConfig(min_ohm=20.0))
    narrow = build_actuator(scenario, 10.0)
    assert narrow.applied_ohm == 20.0

def test_reference_of_a_maneuver_begun_away_from_the_start_starts_where_a_is(equilibria, model) -> None:
    start, target = equilibria.get(10.0, 3), equilibria.get(50.0, 3)
    begun_at_s, x_now_m = 5000.0, start.x_m - 700.0
    law = build_controller(Scenario(controller="fl"), model, start, target, begun_at_s, x_now_m)
    assert law.reference(begun_at_s).x_m == x_now_m
    assert law.reference(begun_at_s).x_dot_m_s == 0.0
    assert law.reference(begun_at_s + 30000.0).x_m == pytest.approx(target.x_m, abs=1e-9)
