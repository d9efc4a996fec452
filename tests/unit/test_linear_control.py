"""Pole placement and the linear law Res = Res* - K (Z - Z*) (Sec. IV)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.control.base import ControlMode
from edt_tether.control.linear import PAPER_POLES_PER_S, LinearController, place_gain
from edt_tether.model.errors import ParameterError

POLE_SETS = [
    (-2.5e-3, -2.0e-3, -1.5e-3, -1.0e-3),
    (-1e-2, -5e-3, -2e-3, -1e-3),
    (-2e-3 + 1e-3j, -2e-3 - 1e-3j, -1e-3, -3e-3),
]


def test_paper_poles() -> None:
    assert tuple(PAPER_POLES_PER_S) == (-2.5e-3, -2.0e-3, -1.5e-3, -1.0e-3)  # Sec. IV


@pytest.mark.parametrize(("res_u", "quadrant"),
                         [(0.0, 4), (10.0, 4), (50.0, 4), (50.0, 3), (120.0, 4), (300.0, 4)])
@pytest.mark.parametrize("poles", POLE_SETS)
def test_closed_loop_eigenvalues_are_the_requested_poles(equilibria, res_u: float, quadrant: int,
                                                         poles) -> None:
    lin = equilibria.get(res_u, quadrant).linearization
    gain = place_gain(lin.a_matrix, lin.b_vector, poles)
    assert gain.shape == (4,)
    assert np.all(np.isfinite(gain))
    closed = np.sort_complex(np.linalg.eigvals(lin.a_matrix - np.outer(lin.b_vector, gain)))
    wanted = np.sort_complex(np.asarray(poles, dtype=complex))
    np.testing.assert_allclose(closed, wanted, rtol=1e-6, atol=1e-6 * np.max(np.abs(wanted)))
    # independent check: the characteristic polynomial of A - bK has the poles as roots
    np.testing.assert_allclose(np.poly(lin.a_matrix - np.outer(lin.b_vector, gain)).real,
                               np.poly(wanted).real, rtol=1e-6, atol=1e-6 * np.max(np.abs(np.poly(wanted))))


@pytest.mark.parametrize(("poles", "pattern"), [
    ((-1e-3, -2e-3, -3e-3, 1e-3), "negative real part"),
    ((-1e-3, -2e-3, -3e-3, 0.0), "negative real part"),
    ((-1e-3, -2e-3, -3e-3, 1e-3j), "negative real part"),
    ((-1e-3, -1e-3, -2e-3, -3e-3), "distinct"),
    ((-1e-3, -2e-3, -3e-3), "4 values"),
    ((-1e-3, -2e-3, -3e-3, -4e-3, -5e-3), "4 values"),
    ((-1e-3, -2e-3, -3e-3, math.nan), "finite"),
    ((-1e-3, -2e-3, -3e-3, -math.inf), "finite"),
])
def test_invalid_poles_rejected(equilibria, poles, pattern: str) -> None:
    lin = equilibria.get(50.0, 4).linearization
    with pytest.raises(ParameterError, match=pattern) as info:
        place_gain(lin.a_matrix, lin.b_vector, poles)
    assert "pole" in str(info.value)


def test_linear_controller_law(equilibria, res_i: float) -> None:
    eq = equilibria.get(50.0, 4)
    controller = LinearController(eq)
    np.testing.assert_allclose(np.sort_complex(controller.closed_loop_eigenvalues()),
                               np.sort_complex(np.array(PAPER_POLES_PER_S, dtype=complex)), rtol=1e-6)
    at_rest = controller.command(0.0, tuple(eq.state))
    assert at_rest.res_u_ohm == pytest.approx(50.0, abs=1e-9)
    assert at_rest.mode == ControlMode.LINEAR
    assert at_rest.x_ref_m == eq.x_m and at_rest.x_ref_dot_m_s == 0.0 and at_rest.authority
    offset = np.array([3.0, -1e-3, -2.0, 4e-3])
    out = controller.command(123.0, tuple(eq.state + offset))
    expected = eq.res_total_ohm - float(controller.gain @ offset) - res_i
    assert out.res_u_ohm == pytest.approx(expected, rel=1e-12)
    # linear in the offset
    double = controller.command(123.0, tuple(eq.state + 2.0 * offset))
    assert double.res_u_ohm - 50.0 == pytest.approx(2.0 * (out.res_u_ohm - 50.0), rel=1e-9)


def test_linear_controller_rejects_bad_poles(equilibria, res_i: float) -> None:
    with pytest.raises(ParameterError, match="poles"):
        LinearController(equilibria.get(50.0, 4), poles=(-1e-3, -2e-3))
