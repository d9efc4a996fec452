"""Equations of motion of subsatellite A on the flexible electrodynamic tether.

State Z = [x_A, x_A_dot, y_A, y_A_dot] in the orbital frame of B (x along e_r, y along
e_theta; m and m/s). The only input is the total circuit resistance Res = Res_u + Res_i (ohm).

- current: Eq. (14), I = (B0 / Res) (w R0 x_A + (1/2) w |p_AB|^2)
- tether arc: Eqs. (7)-(12), (20)-(21), solved exactly by :mod:`edt_tether.model.arc`
- dynamics of A: Eq. (15), written out in the orbital frame as Eqs. (30)-(31)
"""

from __future__ import annotations

import cmath
import math
from typing import NamedTuple

from edt_tether.model.arc import (
    arc_from_alpha,
    refine_arc_alpha_complex,
    solve_arc_alpha,
    solve_arc_alpha_brentq,
)
from edt_tether.model.errors import (
    InfeasibleResistanceError,
    NonFiniteStateError,
    ZeroCurrentError,
)
from edt_tether.model.parameters import TetherParameters


class TetherEvaluation(NamedTuple):
    """Everything the model knows at one state and resistance."""

    emf_v: float
    current_a: float
    alpha_rad: float
    tension_n: float
    stretch: float
    radius_m: float
    x_ddot_m_s2: float
    y_ddot_m_s2: float


class TetherModel:
    """Fast evaluator of Eqs. (14), (30), (31) with an exact arc solve.

    The object caches the last arc half-angle as a warm start, so it is cheap to call along
    a trajectory. It is not thread-safe; give each integrator its own instance.

    Parameters
    ----------
    params : physical parameters (defaults: the paper's).
    arc_solver : ``"newton"`` (fast, default) or ``"brentq"`` (reference for tests and the
        benchmark baseline).
    """

    def __init__(self, params: TetherParameters | None = None, arc_solver: str = "newton") -> None:
        if arc_solver not in ("newton", "brentq"):
            raise ValueError(f"arc_solver must be 'newton' or 'brentq', got {arc_solver!r}")
        self.params = params if params is not None else TetherParameters()
        p = self.params
        self.arc_solver = arc_solver
        self._r0 = p.orbit_radius_m
        self._gm = p.gm_m3_s2
        self._omega = p.orbital_rate_rad_s
        self._omega2 = self._omega**2
        self._b0 = p.field_tesla
        self._b0_omega = self._b0 * self._omega
        self._quadratic = 0.5 if p.include_quadratic_emf else 0.0
        self._length = p.tether_length_m
        self._stiffness = p.axial_stiffness_n
        self._max_tension = p.max_tension_n
        self._mass = p.subsatellite_mass_kg
        self._min_load = p.min_current_a * self._b0
        self._alpha_guess = math.pi

    @property
    def orbital_rate_rad_s(self) -> float:
        return self._omega

    @property
    def inherent_resistance_ohm(self) -> float:
        return self.params.inherent_resistance_ohm

    def emf(self, x_m: float, y_m: float) -> float:
        """EMF across the tether (V): B0 w (R0 x_A + (1/2) |p_AB|^2), Eq. (14)."""
        return self._b0_omega * (self._r0 * x_m + self._quadratic * (x_m * x_m + y_m * y_m))

    def _alpha(self, chord: float, load: float) -> float:
        if self.arc_solver == "newton":
            alpha = solve_arc_alpha(chord, load, self._length, self._stiffness,
                                    self._max_tension, self._alpha_guess)
        else:
            alpha = solve_arc_alpha_brentq(chord, load, self._length, self._stiffness,
                                           self._max_tension)
        self._alpha_guess = alpha
        return alpha

    def _load(self, x_m: float, y_m: float, res_total_ohm: float) -> tuple[float, float, float]:
        """(EMF, I, sgn I) at a position; raises where the model has no authority."""
        if not res_total_ohm > 0.0:
            raise InfeasibleResistanceError(
                f"total resistance {res_total_ohm!r} ohm is not positive")
        emf = self._b0_omega * (self._r0 * x_m + self._quadratic * (x_m * x_m + y_m * y_m))
        current = emf / res_total_ohm
        sign = 1.0 if current > 0.0 else -1.0
        load = current * sign * self._b0
        # load > 0 too: min_current_a = 0 is allowed, and a zero load has no arc (R_t = T / k).
        if not (load >= self._min_load and load > 0.0):
            if not math.isfinite(current) or not math.isfinite(res_total_ohm):
                raise NonFiniteStateError(f"non-finite position ({x_m!r}, {y_m!r}) or resistance")
            raise ZeroCurrentError(
                f"tether current {current:.3g} A is below {self.params.min_current_a:g} A "
                f"at x_A = {x_m:.6g} m, y_A = {y_m:.6g} m")
        return emf, current, sign

    def accelerations(self, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                      res_total_ohm: float) -> tuple[float, float]:
        """(x_A_ddot, y_A_ddot) in m/s^2 from Eqs. (30)-(31); the integrators' hot path."""
        _, current, sign = self._load(x_m, y_m, res_total_ohm)
        load = current * sign * self._b0
        chord = math.sqrt(x_m * x_m + y_m * y_m)
        alpha = self._alpha(chord, load)
        tension = load * self._length / (2.0 * (alpha - load * self._length / (2.0 * self._stiffness)))
        radial = self._r0 + x_m
        radius2 = radial * radial + y_m * y_m
        gravity = self._gm / (radius2 * math.sqrt(radius2))
        pull = tension / (self._mass * chord)
        cos_a = math.cos(alpha)
        sin_a = math.sin(alpha) * sign
        return (
            radial * (self._omega2 - gravity) + 2.0 * self._omega * y_dot_m_s
            - pull * (x_m * cos_a - y_m * sin_a),
            y_m * (self._omega2 - gravity) - 2.0 * self._omega * x_dot_m_s
            - pull * (y_m * cos_a + x_m * sin_a),
        )

    def derivative(self, state: tuple[float, float, float, float] | list[float],
                   res_total_ohm: float) -> tuple[float, float, float, float]:
        """dZ/dt for Z = [x, x_dot, y, y_dot], Eq. (28)."""
        x, xd, y, yd = state
        ax, ay = self.accelerations(x, y, xd, yd, res_total_ohm)
        return (xd, ax, yd, ay)

    def evaluate(self, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                 res_total_ohm: float) -> TetherEvaluation:
        """All model quantities at one state (slower than :meth:`accelerations`; validates)."""
        for name, value in (("x_m", x_m), ("y_m", y_m), ("x_dot_m_s", x_dot_m_s),
                            ("y_dot_m_s", y_dot_m_s), ("res_total_ohm", res_total_ohm)):
            if not math.isfinite(value):
                raise NonFiniteStateError(f"{name} = {value!r} is not finite")
        emf, current, sign = self._load(x_m, y_m, res_total_ohm)
        load = current * sign * self._b0
        arc = arc_from_alpha(self._alpha(math.hypot(x_m, y_m), load), load, self._length,
                             self._stiffness)
        ax, ay = self.accelerations(x_m, y_m, x_dot_m_s, y_dot_m_s, res_total_ohm)
        return TetherEvaluation(emf, current, arc.alpha_rad, arc.tension_n, arc.stretch,
                                arc.radius_m, ax, ay)

    def derivative_complex(self, state: list[complex], res_total: complex) -> list[complex]:
        """dZ/dt for complex inputs with a tiny imaginary part: complex-step differentiation.

        Same equations as :meth:`accelerations` (Eqs. 14, 30, 31), with the arc half-angle
        Newton-refined in complex arithmetic; sgn(I) is taken from the real part.
        """
        x, xd, y, yd = state
        real_state = [complex(v).real for v in state]
        alpha_real = self.evaluate(real_state[0], real_state[2], real_state[1], real_state[3],
                                   complex(res_total).real).alpha_rad
        chord2 = x * x + y * y
        current = self._b0_omega * (self._r0 * x + self._quadratic * chord2) / res_total
        sign = 1.0 if current.real > 0.0 else -1.0
        load = current * sign * self._b0
        chord = cmath.sqrt(chord2)
        alpha = refine_arc_alpha_complex(alpha_real, chord, load, self._length, self._stiffness)
        tension = load * self._length / (2.0 * (alpha - load * self._length / (2.0 * self._stiffness)))
        radial = self._r0 + x
        radius2 = radial * radial + y * y
        gravity = self._gm / (radius2 * cmath.sqrt(radius2))
        pull = tension / (self._mass * chord)
        cos_a = cmath.cos(alpha)
        sin_a = cmath.sin(alpha) * sign
        return [
            xd,
            radial * (self._omega2 - gravity) + 2.0 * self._omega * yd - pull * (x * cos_a - y * sin_a),
            yd,
            y * (self._omega2 - gravity) - 2.0 * self._omega * xd - pull * (y * cos_a + x * sin_a),
        ]
