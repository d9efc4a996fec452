"""Linear state feedback about an equilibrium by pole placement (Sec. IV, Eq. 29).

delta Res = -K delta Z with K from python-control's ``place`` so that eig(A - b K) are the
requested poles; the applied law is Res = Res* + delta Res (the paper's Figs. 5-6),
:func:`edt_tether.model.kernels.linear_command`.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from edt_tether.control.base import ControlMode, ControlOutput, control_output
from edt_tether.model import kernels
from edt_tether.model.dynamics import model_constants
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

    python-control is imported here, not at module import: it pulls in matplotlib and
    scipy.signal (~1.8 s here), which a run of the feedback-linearizing law never needs.

    Raises
    ------
    ParameterError
        If the poles are invalid (see :func:`validate_poles`).
    """
    import control

    poles = validate_poles(poles)
    gain = control.place(a_matrix, b_vector.reshape(4, 1), poles)
    return np.asarray(gain, dtype=float).reshape(4)


def validate_gain(gain: Sequence[float]) -> tuple[float, float, float, float]:
    """A gain row K of four finite numbers (ohm per m, per m/s)."""
    values = tuple(float(k) for k in gain)
    if len(values) != 4 or not all(math.isfinite(k) for k in values):
        raise ParameterError(f"gain = {list(gain)!r} must be 4 finite numbers")
    return values


def linear_law(equilibrium: Equilibrium, gain: Sequence[float], law: int = kernels.LAW_LINEAR,
               max_current_a: float = math.inf) -> kernels.LawSettings:
    """The kernels' settings of Res = Res* - K (Z - Z*) about ``equilibrium`` (FL fields unused)."""
    k = validate_gain(gain)
    return kernels.LawSettings(law, k[0], k[1], k[2], k[3], equilibrium.x_m, equilibrium.y_m,
                               equilibrium.res_total_ohm, equilibrium.x_m, equilibrium.x_m, 1.0,
                               0.0, 0.0, 0.0, True, math.inf, max_current_a)


@functools.lru_cache(maxsize=1024)
def placed_gain(equilibrium: Equilibrium, poles: tuple[complex, ...]) -> tuple[float, float, float, float]:
    """:func:`place_gain` at ``equilibrium`` (cached: a campaign places the same poles again and again)."""
    lin = equilibrium.linearization
    return tuple(float(k) for k in place_gain(lin.a_matrix, lin.b_vector, poles))


class LinearController:
    """Res = Res* - K (Z - Z*) about ``equilibrium`` (Sec. IV).

    Parameters
    ----------
    equilibrium : the equilibrium to hold (its tether parameters give Res_i and Eq. 14).
    poles : closed-loop poles for :func:`place_gain` (default: the paper's).
    gain : a gain row K to use instead of placing ``poles`` (a designed gain).
    max_current_a : the plasma contactor's current limit |I| <= I_max (default: none).
    """

    def __init__(self, equilibrium: Equilibrium, poles: Sequence[complex] = PAPER_POLES_PER_S,
                 gain: Sequence[float] | None = None, max_current_a: float = math.inf) -> None:
        self.equilibrium = equilibrium
        self.inherent_resistance_ohm = equilibrium.params.inherent_resistance_ohm
        if gain is None:
            self.poles = tuple(complex(p) for p in poles)
            gain = placed_gain(equilibrium, self.poles)
        else:
            self.poles = tuple(complex(p) for p in self._eigenvalues(np.asarray(gain, dtype=float)))
        self.gain = np.asarray(validate_gain(gain))
        self.law = linear_law(equilibrium, self.gain, max_current_a=max_current_a)
        self._constants = model_constants(equilibrium.params)

    def _eigenvalues(self, gain: np.ndarray) -> np.ndarray:
        lin = self.equilibrium.linearization
        return np.linalg.eigvals(lin.a_matrix - np.outer(lin.b_vector, gain))

    def closed_loop_eigenvalues(self) -> np.ndarray:
        return self._eigenvalues(self.gain)

    def command(self, time_s: float, state: Sequence[float], mode: int = ControlMode.LINEAR) -> ControlOutput:
        x, x_dot, y, y_dot = state
        return control_output(kernels.linear_command(self._constants, self.law, x, x_dot, y, y_dot, mode))
