"""The plant: Eq. (28) integrated over one control period with the resistance held."""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import NonFiniteStateError, ParameterError, ZeroCurrentError
from edt_tether.model.plant import TetherPlant
from scipy.integrate import solve_ivp


def _scipy_reference(model: TetherModel, state, res_total: float, duration: float) -> np.ndarray:
    solution = solve_ivp(lambda _t, z: model.derivative(z, res_total), (0.0, duration), list(state),
                         method="DOP853", rtol=1e-12, atol=1e-12)
    assert solution.success
    return solution.y[:, -1]


@pytest.mark.parametrize(("res_u", "quadrant", "offset"), [(10.0, 3, (30.0, 0.0, -20.0, 0.01)),
                                                           (50.0, 4, (-50.0, 0.02, 10.0, 0.0))])
def test_rk4_period_agrees_with_tight_dop853(equilibria, res_u: float, quadrant: int, offset) -> None:
    """Off equilibrium, the open-loop motion over a 10 s period and over 600 s (60 periods)."""
    eq = equilibria.get(res_u, quadrant)
    state = tuple(eq.state + np.asarray(offset))
    model = TetherModel()
    plant = TetherPlant(model, state, substep_s=5.0)
    plant.advance(eq.res_total_ohm, 10.0)
    np.testing.assert_allclose(plant.state, _scipy_reference(TetherModel(), state, eq.res_total_ohm, 10.0),
                               rtol=0.0, atol=1e-9)
    for _ in range(59):
        plant.advance(eq.res_total_ohm, 10.0)
    reference = _scipy_reference(TetherModel(), state, eq.res_total_ohm, 600.0)
    assert abs(plant.state[0] - reference[0]) < 1e-6 and abs(plant.state[2] - reference[2]) < 1e-6
    # the motion is not trivial: A moved by metres
    assert math.hypot(reference[0] - state[0], reference[2] - state[2]) > 1.0


def test_equilibrium_stays_put(equilibria) -> None:
    eq = equilibria.get(50.0, 3)
    plant = TetherPlant(TetherModel(), tuple(eq.state))
    for _ in range(100):
        plant.advance(eq.res_total_ohm, 10.0)
    # unstable (growth ~3e-4 1/s over 1000 s): round-off grows by e^0.3 only
    assert abs(plant.state[0] - eq.x_m) < 1e-5 and abs(plant.state[2] - eq.y_m) < 1e-5


def test_substeps_cover_the_period_exactly(equilibria) -> None:
    """A 12 s period with 5 s substeps takes three 4 s steps: same as 4 s substeps."""
    eq = equilibria.get(10.0, 4)
    state = tuple(eq.state + np.array([5.0, 0.0, 0.0, 0.0]))
    a, b = TetherPlant(TetherModel(), state, 5.0), TetherPlant(TetherModel(), state, 4.0)
    assert a.advance(eq.res_total_ohm, 12.0) == b.advance(eq.res_total_ohm, 12.0)


def test_model_error_keeps_the_last_good_state(equilibria) -> None:
    """Reaching B's orbit circle (zero EMF) raises; the plant keeps its state.

    Open circuit (1e6 ohm): |I| = B0 w R0 |dx| / Res < 1e-7 A within 0.8 m of the circle. A
    starts 2 m off moving towards it at 1 m/s, so the second RK4 stage (t = 2.5 s) is inside."""
    y = -3000.0
    x_circle = -7671.0e3 + math.sqrt(7671.0e3**2 - y * y)
    start = (x_circle + 2.0, -1.0, y, 0.0)
    plant = TetherPlant(TetherModel(), start)
    with pytest.raises(ZeroCurrentError):
        plant.advance(1.0e6, 10.0)
    assert plant.state == start


@pytest.mark.parametrize("substep", [0.0, -5.0, math.nan, math.inf])
def test_invalid_substep(substep: float) -> None:
    with pytest.raises(ParameterError, match="substep_s"):
        TetherPlant(TetherModel(), (1000.0, 0.0, -3000.0, 0.0), substep)


@pytest.mark.parametrize("state", [(1000.0, 0.0, math.nan, 0.0), (1000.0, math.inf, -3000.0, 0.0),
                                   (1000.0, 0.0, -3000.0)])
def test_invalid_initial_state(state) -> None:
    with pytest.raises(NonFiniteStateError, match="initial state"):
        TetherPlant(TetherModel(), state)
