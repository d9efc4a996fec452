"""Equations of motion of A: current (Eq. 14), arc (Eqs. 11, 18-21) and Eqs. (30)-(31)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import (
    InfeasibleResistanceError,
    NonFiniteStateError,
    StraightTetherError,
    TetherModelError,
    ZeroCurrentError,
)
from edt_tether.model.parameters import TetherParameters
from hypothesis import given, settings
from hypothesis import strategies as st

R0 = 7671.0e3
GM = 3.986004418e14
OMEGA = math.sqrt(GM / R0**3)
B0 = math.sqrt(29619.4**2 + 1728.2**2 + 5186.1**2) * 1e-9 * (6371.2 / 7671.0) ** 3
MASS = 30.0

# positions (m) in all four quadrants, with zero and non-zero rates
STATES = [
    (1154.1, 0.0, -3597.7, 0.0),
    (3434.2, 0.0, -3025.7, 0.0),
    (-3440.3, 0.0, -3020.4, 0.0),
    (4000.0, 0.1, -1000.0, -0.2),
    (500.0, -0.3, -2000.0, 0.05),
    (-2000.0, 0.2, -3000.0, 0.1),
    (2500.0, 0.0, 3000.0, 0.0),
    (-1500.0, -0.1, 2500.0, 0.3),
]
RESISTANCES = [43.6, 93.6, 343.6, 5000.0]


def _current_eq14(x: float, y: float, res: float, quadratic: bool = True) -> float:
    return B0 / res * (OMEGA * R0 * x + (0.5 * OMEGA * (x * x + y * y) if quadratic else 0.0))


@pytest.mark.parametrize("state", STATES)
@pytest.mark.parametrize("res", RESISTANCES)
def test_current_is_eq14(model: TetherModel, state, res: float) -> None:
    x, xd, y, yd = state
    evaluation = model.evaluate(x, y, xd, yd, res)
    assert evaluation.current_a == pytest.approx(_current_eq14(x, y, res), rel=1e-12)
    assert evaluation.emf_v == pytest.approx(_current_eq14(x, y, res) * res, rel=1e-12)
    assert model.emf(x, y) == pytest.approx(evaluation.emf_v, rel=1e-14)
    # Sec. II.C: "If x_A > 0, then I > 0 and vice versa."
    assert math.copysign(1.0, evaluation.current_a) == math.copysign(1.0, x)


@pytest.mark.parametrize("state", STATES[:5])
def test_current_without_quadratic_term(state) -> None:
    x, xd, y, yd = state
    model = TetherModel(TetherParameters(include_quadratic_emf=False))
    evaluation = model.evaluate(x, y, xd, yd, 93.6)
    assert evaluation.current_a == pytest.approx(_current_eq14(x, y, 93.6, quadratic=False), rel=1e-12)


@pytest.mark.parametrize("state", STATES)
def test_tension_and_radius_are_consistent_with_current(model: TetherModel, state) -> None:
    """R_t = T / (|I| B0) (Eq. 11), alpha = ||r'|| L / (2 R_t) (Eq. 20), chord = 2 R_t sin(alpha)."""
    x, xd, y, yd = state
    ev = model.evaluate(x, y, xd, yd, 93.6)
    assert ev.radius_m == pytest.approx(ev.tension_n / (abs(ev.current_a) * B0), rel=1e-12)
    assert ev.alpha_rad == pytest.approx(ev.stretch * 5000.0 / (2.0 * ev.radius_m), rel=1e-12)
    assert 2.0 * ev.radius_m * math.sin(ev.alpha_rad) == pytest.approx(math.hypot(x, y), rel=1e-12)


@pytest.mark.parametrize("state", STATES)
def test_accelerations_match_eqs_30_31(model: TetherModel, state) -> None:
    """Eqs. (30)-(31) written out in the test with the model's T and alpha."""
    x, xd, y, yd = state
    ev = model.evaluate(x, y, xd, yd, 143.6)
    sgn = math.copysign(1.0, ev.current_a)
    r_a3 = math.hypot(R0 + x, y) ** 3
    pull = ev.radius_m * B0 * abs(ev.current_a) / (MASS * math.hypot(x, y))
    ca, sa = math.cos(ev.alpha_rad), math.sin(ev.alpha_rad)
    ax = (R0 + x) * OMEGA**2 + 2 * yd * OMEGA - GM * (R0 + x) / r_a3 - pull * (x * ca - y * sa * sgn)
    ay = y * OMEGA**2 - 2 * xd * OMEGA - GM * y / r_a3 - pull * (y * ca + x * sa * sgn)
    scale = OMEGA**2 * math.hypot(x, y)
    assert ev.x_ddot_m_s2 == pytest.approx(ax, abs=1e-9 * scale)
    assert ev.y_ddot_m_s2 == pytest.approx(ay, abs=1e-9 * scale)
    assert model.derivative(state, 143.6) == pytest.approx((xd, ax, yd, ay), abs=1e-9 * scale)


@pytest.mark.parametrize("state", STATES)
def test_tension_direction_is_tangent_of_the_arc_at_a(model: TetherModel, state,
                                                      rest_acceleration) -> None:
    """Build the circular arc from B to A in the test: radius R_t, bulging in the direction of the
    Lorentz force I r' x B (B = B0 k), and check that the model's tether force on A is -T times
    the arc's tangent at A (the tether leaves A towards B along the arc)."""
    x, xd, y, yd = state
    ev = model.evaluate(x, y, xd, yd, 93.6)
    gx, gy = rest_acceleration(x, y, OMEGA)
    tether = np.array([ev.x_ddot_m_s2 - gx - 2 * OMEGA * yd, ev.y_ddot_m_s2 - gy + 2 * OMEGA * xd])
    u_model = -tether * MASS / ev.tension_n
    assert np.linalg.norm(u_model) == pytest.approx(1.0, abs=1e-8)

    a = np.array([x, y])
    chord = np.linalg.norm(a)
    p_hat = a / chord
    sgn = math.copysign(1.0, ev.current_a)
    bulge = sgn * np.array([p_hat[1], -p_hat[0]])  # direction of I r' x k for r' ~ p_hat
    radius = ev.radius_m
    half = math.asin(min(1.0, chord / (2.0 * radius)))
    # alpha may exceed pi/2 (more than a half circle): pick the branch the model uses
    half = half if ev.alpha_rad <= math.pi / 2 else math.pi - half
    centre = a / 2.0 - radius * math.cos(half) * bulge
    assert np.linalg.norm(centre) == pytest.approx(radius, rel=1e-9)  # B on the circle
    assert np.linalg.norm(a - centre) == pytest.approx(radius, rel=1e-9)  # A on the circle
    sagitta_point = a / 2.0 + radius * (1.0 - math.cos(half)) * bulge

    theta_b = math.atan2(-centre[1], -centre[0])
    theta_a = math.atan2(a[1] - centre[1], a[0] - centre[0])
    for direction in (1.0, -1.0):  # counter-clockwise, clockwise from B to A
        sweep = (direction * (theta_a - theta_b)) % (2.0 * math.pi)
        mid = theta_b + direction * sweep / 2.0
        midpoint = centre + radius * np.array([math.cos(mid), math.sin(mid)])
        if np.linalg.norm(midpoint - sagitta_point) < 1e-6 * chord:
            break
    else:
        pytest.fail("no orientation of the circle passes through the sagitta point")
    # arc length 2 alpha R_t = ||r'|| L (Eq. 20)
    assert sweep * radius == pytest.approx(ev.stretch * 5000.0, rel=1e-9)
    assert sweep / 2.0 == pytest.approx(ev.alpha_rad, rel=1e-9)
    tangent_at_a = direction * np.array([-(a[1] - centre[1]), a[0] - centre[0]]) / radius
    np.testing.assert_allclose(u_model, tangent_at_a, atol=1e-8)
    # the tether pulls A back towards B: -T u . p_hat = -T cos(alpha) < 0 for alpha < pi/2
    assert float(np.dot(u_model, p_hat)) == pytest.approx(math.cos(ev.alpha_rad), abs=1e-8)


@pytest.mark.parametrize("scale_m", [200.0, 400.0, 800.0])
@pytest.mark.parametrize("angle", [0.3, 2.0, -1.0, -2.5])
def test_hill_clohessy_wiltshire_limit(scale_m: float, angle: float) -> None:
    """With a negligible tether load, small offsets give x'' = 3 w^2 x + 2 w y', y'' = -2 w x'
    up to the second-order gravity terms w^2 (-3 x^2 + 1.5 y^2) / R0 and 3 w^2 x y / R0."""
    model = TetherModel(TetherParameters(min_current_a=0.0))
    x, y = scale_m * math.cos(angle), scale_m * math.sin(angle)
    xd, yd = 1e-3, -2e-3
    ev = model.evaluate(x, y, xd, yd, 1e12)
    hill_x = 3.0 * OMEGA**2 * x + 2.0 * OMEGA * yd
    hill_y = -2.0 * OMEGA * xd
    second_order = OMEGA**2 * scale_m**2 / R0
    assert ev.tension_n / MASS < 1e-4 * second_order  # the tether is negligible
    # leading error is second order, not first
    assert abs(ev.x_ddot_m_s2 - hill_x) < 5.0 * second_order
    assert abs(ev.y_ddot_m_s2 - hill_y) < 5.0 * second_order
    # and it is the second-order term of the expansion of GM / R_A^3 (third order left)
    third_order = 20.0 * OMEGA**2 * scale_m**3 / R0**2 + 1e-13
    expected_x = OMEGA**2 * (-3.0 * x * x + 1.5 * y * y) / R0
    expected_y = OMEGA**2 * 3.0 * x * y / R0
    assert ev.x_ddot_m_s2 - hill_x == pytest.approx(expected_x, abs=third_order + 1e-3 * second_order)
    assert ev.y_ddot_m_s2 - hill_y == pytest.approx(expected_y, abs=third_order + 1e-3 * second_order)


def test_hill_error_scales_with_square_of_offset() -> None:
    model = TetherModel(TetherParameters(min_current_a=0.0))

    def error(scale: float) -> float:
        x, y = 0.8 * scale, -0.6 * scale
        ax, _ = model.accelerations(x, y, 0.0, 0.0, 1e12)
        return abs(ax - 3.0 * OMEGA**2 * x)

    ratio = error(1000.0) / error(500.0)
    assert ratio == pytest.approx(4.0, rel=1e-2)


MIRROR_POSITIONS = [(1154.0, -3597.0), (3434.0, -3026.0), (4000.0, -1000.0), (500.0, -2000.0)]


@pytest.mark.parametrize(("x", "y"), MIRROR_POSITIONS)
def test_mirror_symmetry_without_quadratic_emf(x: float, y: float) -> None:
    """Without the (1/2) p^2 term of Eq. (14), |I| is the same at (x, y) and (-x, y), so the tether
    forces mirror exactly; what remains is the even part of gravity-minus-centrifugal."""
    model = TetherModel(TetherParameters(include_quadratic_emf=False))
    right = model.evaluate(x, y, 0.0, 0.0, 80.0)
    left = model.evaluate(-x, y, 0.0, 0.0, 80.0)
    assert left.tension_n == pytest.approx(right.tension_n, rel=1e-13)
    assert left.alpha_rad == pytest.approx(right.alpha_rad, rel=1e-13)
    gravity_even_x = 2.0 * OMEGA**2 * (-3.0 * x * x + 1.5 * y * y) / R0
    gravity_odd_y = 6.0 * OMEGA**2 * x * y / R0
    tol = 1e-3 * OMEGA**2 * (x * x + y * y) / R0
    assert right.x_ddot_m_s2 + left.x_ddot_m_s2 == pytest.approx(gravity_even_x, abs=tol)
    assert right.y_ddot_m_s2 - left.y_ddot_m_s2 == pytest.approx(gravity_odd_y, abs=tol)


@pytest.mark.parametrize(("x", "y"), MIRROR_POSITIONS)
def test_mirror_symmetry_with_quadratic_emf(model: TetherModel, x: float, y: float,
                                            tether_unit_vector) -> None:
    """With the (1/2) p^2 term the mirror state has |EMF| smaller by the factor
    (R0 |x| - p^2/2) / (R0 |x| + p^2/2): the tension, and so the mirrored force, differ by that
    relative amount on top of the gravity-curvature term."""
    right = model.evaluate(x, y, 0.0, 0.0, 80.0)
    left = model.evaluate(-x, y, 0.0, 0.0, 80.0)
    p2 = x * x + y * y
    emf_ratio = (R0 * x - 0.5 * p2) / (R0 * x + 0.5 * p2)
    assert abs(left.current_a) / abs(right.current_a) == pytest.approx(emf_ratio, rel=1e-12)
    # T = k L / (2 (alpha - alpha_min)); alpha is fixed by the chord up to T/EA
    assert left.tension_n / right.tension_n == pytest.approx(emf_ratio, rel=1e-6)
    pull = right.tension_n / MASS
    u_x, u_y = tether_unit_vector(x, y, right.alpha_rad, 1.0)
    # right: -T_r u / m; left (mirrored u): x part +T_l u_x / m, y part -T_l u_y / m
    tether_x = (emf_ratio - 1.0) * pull * u_x
    tether_y = (emf_ratio - 1.0) * pull * u_y
    gravity_even_x = 2.0 * OMEGA**2 * (-3.0 * x * x + 1.5 * y * y) / R0
    gravity_odd_y = 6.0 * OMEGA**2 * x * y / R0
    tol = 1e-2 * (1.0 - emf_ratio) * pull + 1e-3 * OMEGA**2 * p2 / R0
    assert right.x_ddot_m_s2 + left.x_ddot_m_s2 == pytest.approx(gravity_even_x + tether_x, abs=tol)
    assert right.y_ddot_m_s2 - left.y_ddot_m_s2 == pytest.approx(gravity_odd_y + tether_y, abs=tol)
    # the quadratic term's share is not negligible at this order
    assert abs(tether_x) + abs(tether_y) > 10.0 * tol


def test_zero_current_raises(model: TetherModel) -> None:
    # On B's orbit circle, R0 x + p^2/2 = 0: no EMF, no current.
    y = -3000.0
    x = -R0 + math.sqrt(R0**2 - y * y)
    with pytest.raises(ZeroCurrentError, match="current"):
        model.evaluate(x, y, 0.0, 0.0, 50.0)
    with pytest.raises(ZeroCurrentError, match="current"):
        model.accelerations(x, y, 0.0, 0.0, 50.0)
    # |I| below min_current_a (1e-7 A) at a huge resistance
    with pytest.raises(ZeroCurrentError, match="below"):
        model.accelerations(1000.0, -3000.0, 0.0, 0.0, 1e10)
    with pytest.raises(ZeroCurrentError):
        model.accelerations(0.0, 0.0, 0.0, 0.0, 50.0)


def test_zero_emf_with_zero_min_current_is_a_typed_error() -> None:
    """min_current_a = 0 is an allowed value (range [0, 1]); a state with exactly zero EMF
    (x = 0 without the quadratic term) then has zero load: the model must still answer with a
    TetherModelError (ZeroCurrentError), not a ZeroDivisionError from R_t = T / k."""
    model = TetherModel(TetherParameters(min_current_a=0.0, include_quadratic_emf=False))
    with pytest.raises(ZeroCurrentError):
        model.evaluate(0.0, -3000.0, 0.0, 0.0, 50.0)


@pytest.mark.parametrize("res", [0.0, -1.0, -43.6, -math.inf])
def test_non_positive_resistance_raises(model: TetherModel, res: float) -> None:
    with pytest.raises(InfeasibleResistanceError, match="resistance"):
        model.accelerations(1154.0, -3597.0, 0.0, 0.0, res)
    with pytest.raises(InfeasibleResistanceError, match="not positive"):
        model.derivative((1154.0, 0.0, -3597.0, 0.0), res)


def test_infinite_resistance_raises_non_finite(model: TetherModel) -> None:
    with pytest.raises(NonFiniteStateError):
        model.accelerations(1154.0, -3597.0, 0.0, 0.0, math.inf)


@pytest.mark.parametrize("index", range(5))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_non_finite_input_raises_via_evaluate(model: TetherModel, index: int, bad: float) -> None:
    names = ("x_m", "y_m", "x_dot_m_s", "y_dot_m_s", "res_total_ohm")
    values = [1154.0, -3597.0, 0.0, 0.0, 53.6]
    values[index] = bad
    with pytest.raises(NonFiniteStateError, match=names[index]):
        model.evaluate(*values)


def test_nan_position_in_hot_path_raises_typed_error(model: TetherModel) -> None:
    with pytest.raises(NonFiniteStateError):
        model.accelerations(math.nan, -3597.0, 0.0, 0.0, 53.6)


def test_errors_are_typed() -> None:
    for error in (StraightTetherError, ZeroCurrentError, InfeasibleResistanceError, NonFiniteStateError):
        assert issubclass(error, TetherModelError)
        assert issubclass(error, ArithmeticError)


def test_straight_tether_raises_from_model(model: TetherModel) -> None:
    with pytest.raises(StraightTetherError):
        model.evaluate(5010.0, 0.0, 0.0, 0.0, 53.6)


@pytest.mark.parametrize("state", STATES)
def test_brentq_model_agrees_with_newton_model(model: TetherModel, state) -> None:
    reference = TetherModel(arc_solver="brentq")
    x, xd, y, yd = state
    fast = model.accelerations(x, y, xd, yd, 93.6)
    slow = reference.accelerations(x, y, xd, yd, 93.6)
    scale = OMEGA**2 * math.hypot(x, y)
    assert fast == pytest.approx(slow, abs=1e-10 * scale)


def test_unknown_arc_solver_rejected() -> None:
    with pytest.raises(ValueError, match="arc_solver"):
        TetherModel(arc_solver="secant")


@pytest.mark.parametrize("state", STATES[:4])
def test_complex_step_real_part_is_the_derivative(model: TetherModel, state) -> None:
    real = model.derivative(state, 93.6)
    complex_values = model.derivative_complex([complex(v) for v in state], complex(93.6))
    scale = OMEGA**2 * math.hypot(state[0], state[2])
    assert [v.real for v in complex_values] == pytest.approx(list(real), abs=1e-12 * scale)
    assert all(v.imag == 0.0 for v in complex_values)


def test_warm_start_cache_does_not_change_results() -> None:
    """The model caches alpha between calls; the answer must not depend on the call history."""
    fresh = [TetherModel().accelerations(s[0], s[2], s[1], s[3], 93.6) for s in STATES]
    shared = TetherModel()
    for s in reversed(STATES):
        shared.accelerations(s[0], s[2], s[1], s[3], 93.6)
    replay = [shared.accelerations(s[0], s[2], s[1], s[3], 93.6) for s in STATES]
    for a, b, s in zip(fresh, replay, STATES, strict=True):
        assert a == pytest.approx(b, abs=1e-13 * OMEGA**2 * math.hypot(s[0], s[2]))


@settings(max_examples=300, deadline=None, database=None)
@given(chord_fraction=st.floats(1e-3, 1.001), angle=st.floats(-math.pi, math.pi),
       x_dot=st.floats(-2.0, 2.0), y_dot=st.floats(-2.0, 2.0), res=st.floats(1.0, 1e9))
def test_property_model_is_finite_or_a_typed_error(chord_fraction: float, angle: float, x_dot: float,
                                                   y_dot: float, res: float) -> None:
    """Anywhere in reach of a 5 km tether (up to its stretch), at any Res: finite accelerations that
    satisfy Eq. (11) and Eq. (21), or a TetherModelError (straight tether, zero current); never NaN."""
    chord = chord_fraction * 5000.0
    x, y = chord * math.cos(angle), chord * math.sin(angle)
    model = TetherModel()
    try:
        ev = model.evaluate(x, y, x_dot, y_dot, res)
    except TetherModelError as error:
        assert isinstance(error, (StraightTetherError, ZeroCurrentError)), error
        if isinstance(error, ZeroCurrentError):
            assert abs(_current_eq14(x, y, res)) < 1e-7 * (1.0 + 1e-9)
        return
    assert all(math.isfinite(v) for v in ev)
    assert abs(ev.current_a) >= 1e-7
    assert 0.0 < ev.alpha_rad < math.pi and 0.0 < ev.tension_n <= 35e6 * math.pi * 1e-6 * (1 + 1e-12)
    assert ev.radius_m == pytest.approx(ev.tension_n / (abs(ev.current_a) * B0), rel=1e-10)
    assert 2.0 * ev.radius_m * math.sin(ev.alpha_rad) == pytest.approx(chord, rel=1e-9, abs=1e-9)
