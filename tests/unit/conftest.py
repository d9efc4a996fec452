"""Shared objects of the unit tests of the ROS-free core.

Equilibria cost about a second each, so they are computed once per session and shared.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.equilibria import Equilibrium, equilibrium_in_quadrant
from edt_tether.model.parameters import TetherParameters

#: Paper, Sec. III and Appendix.
PAPER_ORBIT_RADIUS_M = 7671.0e3
PAPER_LENGTH_M = 5.0e3
PAPER_RESISTIVITY_OHM_M = 27.4e-9
PAPER_TETHER_RADIUS_M = 1.0e-3
PAPER_MASS_KG = 30.0
GM_M3_S2 = 3.986004418e14


class EquilibriumCache:
    """equilibrium_in_quadrant(res_u, quadrant, mass) computed at most once per session."""

    def __init__(self) -> None:
        self._cache: dict[tuple[float, int, float], Equilibrium] = {}

    def get(self, res_u_ohm: float, quadrant: int, mass_kg: float = PAPER_MASS_KG) -> Equilibrium:
        key = (float(res_u_ohm), int(quadrant), float(mass_kg))
        if key not in self._cache:
            params = TetherParameters(subsatellite_mass_kg=mass_kg)
            self._cache[key] = equilibrium_in_quadrant(res_u_ohm, quadrant, params)
        return self._cache[key]


@pytest.fixture(scope="session")
def equilibria() -> EquilibriumCache:
    return EquilibriumCache()


@pytest.fixture(scope="session")
def params() -> TetherParameters:
    return TetherParameters()


@pytest.fixture()
def model(params: TetherParameters) -> TetherModel:
    """A fresh model per test (the model caches a warm start)."""
    return TetherModel(params)


@pytest.fixture(scope="session")
def omega() -> float:
    """Orbital rate sqrt(GM / R0^3) computed here, not by the code under test."""
    return math.sqrt(GM_M3_S2 / PAPER_ORBIT_RADIUS_M**3)


@pytest.fixture(scope="session")
def res_i() -> float:
    """Paper's Appendix: Res_i = resistivity * L / area, area of a 1 mm radius wire."""
    return PAPER_RESISTIVITY_OHM_M * PAPER_LENGTH_M / (math.pi * PAPER_TETHER_RADIUS_M**2)


def _rest_acceleration(x_m: float, y_m: float, omega_rad_s: float,
                      r0_m: float = PAPER_ORBIT_RADIUS_M, gm: float = GM_M3_S2) -> tuple[float, float]:
    """Gravity + centrifugal acceleration of A in B's orbital frame (no Coriolis, no tether)."""
    radial = r0_m + x_m
    factor = omega_rad_s**2 - gm / math.hypot(radial, y_m) ** 3
    return radial * factor, y_m * factor


def _tether_unit_vector(x_m: float, y_m: float, alpha_rad: float, current_sign: float) -> tuple[float, float]:
    """u_hat of Eqs. (18)-(19): p_hat rotated by alpha towards p_perp = -sgn(I) p_hat x k."""
    chord = math.hypot(x_m, y_m)
    px, py = x_m / chord, y_m / chord
    # p_hat x k = (py, -px); p_perp = -sgn(I) (py, -px)
    perp_x, perp_y = -current_sign * py, current_sign * px
    return (math.cos(alpha_rad) * px + math.sin(alpha_rad) * perp_x,
            math.cos(alpha_rad) * py + math.sin(alpha_rad) * perp_y)


@pytest.fixture(scope="session")
def rest_acceleration():
    """Function (x, y, omega) -> gravity + centrifugal acceleration, written here."""
    return _rest_acceleration


@pytest.fixture(scope="session")
def tether_unit_vector():
    """Function (x, y, alpha, sgn I) -> u_hat of Eqs. (18)-(19), written here."""
    return _tether_unit_vector


def _central_differences(model: TetherModel, state, res_total_ohm: float) -> tuple[np.ndarray, np.ndarray]:
    """A = df/dZ and b = df/dRes of Eq. (28) by central differences of model.derivative
    (independent of the complex-step linearization under test)."""
    state = np.asarray(state, dtype=float)

    def f(z: np.ndarray, r: float) -> np.ndarray:
        return np.array(model.derivative(list(z), r))

    steps = [1e-2, 1e-5, 1e-2, 1e-5]  # m, m/s, m, m/s
    a = np.empty((4, 4))
    for column, h in enumerate(steps):
        dz = np.zeros(4)
        dz[column] = h
        a[:, column] = (f(state + dz, res_total_ohm) - f(state - dz, res_total_ohm)) / (2.0 * h)
    h = 1e-3  # ohm
    b = (f(state, res_total_ohm + h) - f(state, res_total_ohm - h)) / (2.0 * h)
    return a, b


@pytest.fixture(scope="session")
def central_differences():
    """Function (model, state, Res) -> (A, b) by central finite differences."""
    return _central_differences
