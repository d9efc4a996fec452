"""Hybrid law: FL for the maneuver, then the linear law about the target (Sec. V, last paragraph)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control.base import ControlMode
from edt_tether.control.feedback_linearization import FeedbackLinearizationController
from edt_tether.control.hybrid import DEFAULT_SWITCH_RADIUS_M, HybridController
from edt_tether.control.linear import LinearController
from edt_tether.control.reference import QuinticReference
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError

MANEUVER_S = 30000.0


@pytest.fixture()
def hybrid(equilibria, res_i: float, omega: float) -> HybridController:
    """Fig. 8's maneuver, quadrant 3, 10 -> 50 ohm."""
    start, target = equilibria.get(10.0, 3), equilibria.get(50.0, 3)
    model = TetherModel()
    reference = QuinticReference(start.x_m, target.x_m, MANEUVER_S)
    return HybridController(FeedbackLinearizationController(model, reference),
                            LinearController(target), MANEUVER_S, omega)


def _measure(state, target, omega: float, radius: float = DEFAULT_SWITCH_RADIUS_M) -> float:
    """docs/control.md: (|x - x*| + |y - y*|) / r + (|x_dot| + |y_dot|) / (w r)."""
    x, x_dot, y, y_dot = state
    return (abs(x - target.x_m) + abs(y - target.y_m)) / radius + (abs(x_dot) + abs(y_dot)) / (omega * radius)


def test_default_switch_radius_is_documented() -> None:
    assert DEFAULT_SWITCH_RADIUS_M == 500.0


@pytest.mark.parametrize("offset", [
    (0.0, 0.0, 0.0, 0.0), (499.0, 0.0, 0.0, 0.0), (-501.0, 0.0, 0.0, 0.0), (250.0, 0.0, -249.0, 0.0),
    (260.0, 0.0, 250.0, 0.0), (100.0, 0.1, -100.0, -0.1), (0.0, 0.3, 0.0, 0.2), (0.0, -0.2, 0.0, 0.2),
])
def test_switch_ball_is_the_documented_measure(hybrid: HybridController, equilibria, omega: float,
                                               offset) -> None:
    target = equilibria.get(50.0, 3)
    state = tuple(np.asarray(target.state) + np.asarray(offset))
    assert hybrid.in_switch_ball(state) is (_measure(state, target, omega) <= 1.0)


def test_rates_enter_scaled_by_the_orbital_rate(hybrid: HybridController, equilibria, omega: float) -> None:
    target = equilibria.get(50.0, 3)
    speed = omega * DEFAULT_SWITCH_RADIUS_M  # ~0.47 m/s: alone it fills the ball
    inside = (target.x_m, 0.99 * speed, target.y_m, 0.0)
    outside = (target.x_m, 0.6 * speed, target.y_m, -0.41 * speed)
    assert hybrid.in_switch_ball(inside)
    assert not hybrid.in_switch_ball(outside)


def test_fl_before_the_end_of_the_maneuver_even_at_the_target(hybrid: HybridController, equilibria) -> None:
    target = equilibria.get(50.0, 3)
    for time_s in (0.0, 15000.0, MANEUVER_S - 10.0):
        out = hybrid.command(time_s, tuple(target.state))
        assert out.mode == ControlMode.FEEDBACK_LINEARIZATION
    assert hybrid.switch_time_s is None


def test_switches_at_the_first_step_in_the_ball_after_the_maneuver_and_latches(
        hybrid: HybridController, equilibria, res_i: float) -> None:
    target = equilibria.get(50.0, 3)
    far = (target.x_m + 300.0, 0.0, target.y_m + 300.0, 0.0)  # measure 1.2
    near = (target.x_m + 20.0, 1e-3, target.y_m - 30.0, 0.0)
    assert hybrid.command(MANEUVER_S, far).mode == ControlMode.FEEDBACK_LINEARIZATION
    assert hybrid.switch_time_s is None
    out = hybrid.command(MANEUVER_S + 10.0, near)
    assert hybrid.switch_time_s == MANEUVER_S + 10.0
    assert out.mode == ControlMode.HYBRID_LINEAR
    # the linear law of Sec. IV: Res = Res* - K (Z - Z*)
    gain = hybrid.linear.gain
    expected = target.res_total_ohm - float(gain @ (np.asarray(near) - target.state)) - res_i
    assert out.res_u_ohm == pytest.approx(expected, rel=1e-12)
    assert out.x_ref_m == target.x_m
    # latched: leaving the ball does not hand back to FL
    later = hybrid.command(MANEUVER_S + 20.0, far)
    assert later.mode == ControlMode.HYBRID_LINEAR
    assert hybrid.switch_time_s == MANEUVER_S + 10.0
    assert later.res_u_ohm == pytest.approx(
        target.res_total_ohm - float(gain @ (np.asarray(far) - target.state)) - res_i, rel=1e-12)


@pytest.mark.parametrize("radius", [0.0, -10.0, math.nan, math.inf])
def test_invalid_switch_radius(equilibria, res_i: float, omega: float, radius: float) -> None:
    target = equilibria.get(50.0, 3)
    reference = QuinticReference(equilibria.get(10.0, 3).x_m, target.x_m, MANEUVER_S)
    with pytest.raises(ParameterError, match="switch_radius_m"):
        HybridController(FeedbackLinearizationController(TetherModel(), reference),
                         LinearController(target), MANEUVER_S, omega, switch_radius_m=radius)
