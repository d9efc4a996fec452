"""Linearization of Eq. (28) about equilibria (Eq. 29)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.linearization import controllability_margin, linearize

CASES = [(10.0, 4), (50.0, 4), (50.0, 3), (120.0, 4), (300.0, 4)]
EA = 70e9 * math.pi * 1e-6


@pytest.mark.parametrize(("res_u", "quadrant"), CASES)
def test_jacobians_match_central_differences(equilibria, model: TetherModel, res_u: float,
                                             quadrant: int, central_differences) -> None:
    eq = equilibria.get(res_u, quadrant)
    lin = eq.linearization
    a_fd, b_fd = central_differences(model, eq.state, eq.res_total_ohm)
    for column in range(4):
        scale = np.max(np.abs(a_fd[:, column]))
        np.testing.assert_allclose(lin.a_matrix[:, column], a_fd[:, column], rtol=1e-6, atol=1e-6 * scale)
    np.testing.assert_allclose(lin.b_vector, b_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(b_fd)))


def test_jacobians_off_equilibrium(model: TetherModel, central_differences) -> None:
    state = np.array([2000.0, 0.3, -3500.0, -0.2])
    lin = linearize(model, state, 120.0)
    a_fd, b_fd = central_differences(model, state, 120.0)
    for column in range(4):
        scale = np.max(np.abs(a_fd[:, column]))
        np.testing.assert_allclose(lin.a_matrix[:, column], a_fd[:, column], rtol=1e-6, atol=1e-6 * scale)
    np.testing.assert_allclose(lin.b_vector, b_fd, rtol=1e-6, atol=1e-6 * np.max(np.abs(b_fd)))


@pytest.mark.parametrize(("res_u", "quadrant"), CASES)
def test_structure(equilibria, res_u: float, quadrant: int, omega: float) -> None:
    """Z = [x, x_dot, y, y_dot]: rows 0 and 2 are kinematic; the only velocity terms are the
    Coriolis terms 2 w y_dot and -2 w x_dot (the EMF's velocity term is dropped, Eq. 14)."""
    lin = equilibria.get(res_u, quadrant).linearization
    np.testing.assert_array_equal(lin.a_matrix[0], [0.0, 1.0, 0.0, 0.0])
    np.testing.assert_array_equal(lin.a_matrix[2], [0.0, 0.0, 0.0, 1.0])
    assert lin.b_vector[0] == 0.0 and lin.b_vector[2] == 0.0
    assert lin.a_matrix[1, 3] == pytest.approx(2.0 * omega, rel=1e-12)
    assert lin.a_matrix[3, 1] == pytest.approx(-2.0 * omega, rel=1e-12)
    assert lin.a_matrix[1, 1] == 0.0 and lin.a_matrix[3, 3] == 0.0
    np.testing.assert_allclose(np.sort_complex(lin.eigenvalues),
                               np.sort_complex(np.linalg.eigvals(lin.a_matrix)), rtol=1e-12)


@pytest.mark.parametrize(("res_u", "quadrant"), CASES)
def test_b_is_rest_acceleration_over_resistance(equilibria, res_u: float, quadrant: int,
                                                rest_acceleration, omega: float) -> None:
    """T is proportional to |I| ~ 1/Res at fixed geometry, so d(T u / m)/dRes = -(T u / m) / Res and
    at equilibrium T u / m = g (Eq. 22): b = (0, g_x, 0, g_y) / Res, up to the elastic coupling of
    alpha to T, of relative size (T/EA)(1 + 3/alpha^2)."""
    eq = equilibria.get(res_u, quadrant)
    gx, gy = rest_acceleration(eq.x_m, eq.y_m, omega)
    expected = np.array([0.0, gx, 0.0, gy]) / eq.res_total_ohm
    b = eq.linearization.b_vector
    tol = 5.0 * eq.tension_n / EA * (1.0 + 3.0 / eq.alpha_rad**2) * np.max(np.abs(b))
    np.testing.assert_allclose(b, expected, atol=tol)


def test_controllability_margin_detects_uncontrollable_pair(omega: float) -> None:
    a = np.diag([1e-3, -1e-3, 2e-3, -2e-3])
    assert controllability_margin(a, np.array([1.0, 1.0, 1.0, 0.0]), omega) < 1e-12
    assert controllability_margin(a, np.array([1.0, 1.0, 1.0, 1.0]), omega) > 1e-3
