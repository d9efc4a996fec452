"""Linearization of Eq. (28) about a relative equilibrium: Eq. (29).

The Jacobians are computed by complex-step differentiation through the same equations the
simulator integrates (:meth:`TetherModel.derivative_complex`): no subtraction, so A and b
are exact to machine precision. Tests check them against central finite differences.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from edt_tether.model.dynamics import TetherModel

_COMPLEX_STEP = 1.0e-30


class Linearization(NamedTuple):
    """delta Z_dot = A delta Z + b delta Res (Eq. 29)."""

    a_matrix: np.ndarray
    """A = df/dZ (4 x 4, units mixed: 1/s and 1/s^2)."""
    b_vector: np.ndarray
    """b = df/dRes (4,), in (m/s)/ohm and (m/s^2)/ohm."""
    eigenvalues: np.ndarray
    """Eigenvalues of A (1/s)."""
    controllable: bool
    """Whether (A, b) is controllable (PBH test on the time-scaled pair)."""
    controllability_margin: float
    """Smallest singular value of [A - lambda I, b] over the eigenvalues, after scaling time by
    the orbital rate and b to unit norm (0 means uncontrollable)."""


def linearize(model: TetherModel, state: np.ndarray | list[float],
              res_total_ohm: float) -> Linearization:
    """A, b of Eq. (29) at ``state`` = [x, x_dot, y, y_dot] and total resistance ``res_total_ohm``."""
    base = [complex(v) for v in state]
    a_matrix = np.empty((4, 4))
    for column in range(4):
        perturbed = list(base)
        perturbed[column] += 1j * _COMPLEX_STEP
        derivative = model.derivative_complex(perturbed, complex(res_total_ohm))
        a_matrix[:, column] = [value.imag / _COMPLEX_STEP for value in derivative]
    derivative = model.derivative_complex(base, complex(res_total_ohm, _COMPLEX_STEP))
    b_vector = np.array([value.imag / _COMPLEX_STEP for value in derivative])
    eigenvalues = np.linalg.eigvals(a_matrix)
    margin = controllability_margin(a_matrix, b_vector, model.orbital_rate_rad_s)
    return Linearization(a_matrix, b_vector, eigenvalues, bool(margin > 1.0e-8), margin)


def controllability_margin(a_matrix: np.ndarray, b_vector: np.ndarray, rate_scale: float) -> float:
    """Smallest singular value of the PBH matrix [A - lambda I, b] over eig(A).

    Time is scaled by ``rate_scale`` (1/s) and b normalised so that the number is comparable
    between equilibria; a value near zero means a mode that the resistor cannot move.
    """
    a_scaled = a_matrix / rate_scale
    b_scaled = (b_vector / np.linalg.norm(b_vector)).reshape(-1, 1)
    margins = []
    for eigenvalue in np.linalg.eigvals(a_scaled):
        pbh = np.hstack([a_scaled - eigenvalue * np.eye(4), b_scaled])
        margins.append(np.linalg.svd(pbh, compute_uv=False)[-1])
    return float(min(margins))
