"""Linear state feedback about an equilibrium by pole placement (Sec. IV, Eq. 29).

delta Res = -K delta Z with K from python-control's ``place`` so that eig(A - b K) are the
requested poles; the applied law is Res = Res* + delta Res (the paper's Figs. 5-6).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import control
import numpy as np

from edt_tether.control.base import ControlMode, ControlOutput
from edt_tether.model.equilibria import Equilibrium
from edt_tether.model.errors import ParameterError

#: Closed-loop poles of the paper's Figs. 5-6 (1/s).
PAPER_POLES_PER_S = (-2.5e-3, -2.0e-3, -1.5e-3, -1.0e-3)


def validate_poles(poles: Sequence[complex]) -> list[complex]:
    """The poles as complex numbers, checked.

    Raises
    ------
    ParameterError
        If there are not four poles, a pole is not finite, not in the open left half plane,
        or the real poles repeat (``place`` needs distinct poles for one input).
    """
    poles = [complex(p) for p in poles]
    if len(poles) != 4:
        raise ParameterError(f"poles must be 4 values (one per state), got {len(poles)}")
    for pole in poles:
        if not (math.isfinite(pole.real) and math.isfinite(pole.imag) and pole.real < 0.0):
            raise ParameterError(f"poles: {pole} must be finite with a negative real part")
    if len(set(poles)) != 4:
        raise ParameterError(f"poles: {poles} must be distinct for single-input placement")
    return poles


def place_gain(a_matrix: np.ndarray, b_vector: np.ndarray, poles: Sequence[float]) -> np.ndarray:
    """Gain row K (ohm per state unit) with eig(A - b K) = poles.

    Raises
    ------
    ParameterError
        If the poles are invalid (see :func:`validate_poles`).
    """
    poles = validate_poles(poles)
    gain = control.place(a_matrix, b_vector.reshape(4, 1), poles)
    return np.asarray(gain, dtype=float).reshape(4)


class LinearController:
    """Res = Res* - K (Z - Z*) about ``equilibrium`` (Sec. IV)."""

    def __init__(self, equilibrium: Equilibrium, inherent_resistance_ohm: float,
                 poles: Sequence[float] = PAPER_POLES_PER_S) -> None:
        self.equilibrium = equilibrium
        self.inherent_resistance_ohm = inherent_resistance_ohm
        lin = equilibrium.linearization
        self.gain = place_gain(lin.a_matrix, lin.b_vector, poles)
        self.poles = tuple(complex(p) for p in poles)
        self._target = equilibrium.state
        self._gain_list = [float(g) for g in self.gain]
        self._target_list = [float(v) for v in self._target]

    def closed_loop_eigenvalues(self) -> np.ndarray:
        lin = self.equilibrium.linearization
        return np.linalg.eigvals(lin.a_matrix - np.outer(lin.b_vector, self.gain))

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        pairs = zip(self._gain_list, state, self._target_list, strict=True)
        delta_res = -sum(k * (z - z0) for k, z, z0 in pairs)
        res_total = self.equilibrium.res_total_ohm + delta_res
        return ControlOutput(res_total - self.inherent_resistance_ohm, ControlMode.LINEAR,
                             self.equilibrium.x_m, 0.0)
