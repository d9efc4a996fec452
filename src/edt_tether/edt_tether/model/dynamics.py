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

from edt_tether.model import kernels
from edt_tether.model.arc import (
    arc_from_alpha,
    refine_arc_alpha_complex,
    solve_arc_alpha_brentq,
    straight_chord_message,
    straight_tether_message,
)
from edt_tether.model.errors import (
    InfeasibleResistanceError,
    NonFiniteStateError,
    StraightTetherError,
    TetherModelError,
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


def model_constants(params: TetherParameters) -> kernels.ModelConstants:
    """The kernels' view of the parameters (derived values computed once)."""
    omega = params.orbital_rate_rad_s
    b0 = params.field_tesla
    return kernels.ModelConstants(
        orbit_radius_m=params.orbit_radius_m, gm_m3_s2=params.gm_m3_s2, omega_rad_s=omega,
        field_tesla=b0, b0_omega=b0 * omega, quadratic=0.5 if params.include_quadratic_emf else 0.0,
        length_m=params.tether_length_m, stiffness_n=params.axial_stiffness_n,
        max_tension_n=params.max_tension_n, mass_kg=params.subsatellite_mass_kg,
        min_load_n_m=params.min_current_a * b0, res_i_ohm=params.inherent_resistance_ohm)


def model_error(params: TetherParameters, status: int, x_m: float, y_m: float, res_total_ohm: float,
                detail: float = math.nan) -> TetherModelError:
    """The typed error, with its sentence, of a kernel status at a position and resistance.

    ``detail`` is the kernel's value behind the status where the position does not give it
    (the chord-to-arc ratio of STRAIGHT_CHORD). One source of the model's failure sentences:
    the scalar path raises these, the batch path formats its cases' failures with them.
    """
    c = model_constants(params)
    if status == kernels.INFEASIBLE_RESISTANCE:
        return InfeasibleResistanceError(f"total resistance {res_total_ohm!r} ohm is not positive")
    if status == kernels.NON_FINITE:
        return NonFiniteStateError(f"non-finite position ({x_m!r}, {y_m!r}) or resistance")
    if status == kernels.NON_FINITE_RESULT:
        return NonFiniteStateError("integration produced a non-finite state")
    if status == kernels.STRAIGHT_CHORD:
        return StraightTetherError(straight_chord_message(detail))
    _, current, _, load, _ = kernels.tether_load(c, x_m, y_m, res_total_ohm)
    if status == kernels.ZERO_CURRENT:
        return ZeroCurrentError(f"tether current {current:.3g} A is below {params.min_current_a:g} A "
                                f"at x_A = {x_m:.6g} m, y_A = {y_m:.6g} m")
    if status == kernels.STRAIGHT_TETHER:
        return StraightTetherError(straight_tether_message(math.sqrt(x_m * x_m + y_m * y_m), load,
                                                           params.tether_length_m, params.max_tension_n))
    return TetherModelError(f"model status {status} at ({x_m!r}, {y_m!r}) m")


class TetherModel:
    """Evaluator of Eqs. (14), (30), (31) with an exact arc solve (the kernels, plus typed errors).

    The object caches the last arc half-angle as a warm start, so it is cheap to call along
    a trajectory. It is not thread-safe; give each integrator its own instance.

    Parameters
    ----------
    params : physical parameters (defaults: the paper's).
    arc_solver : ``"newton"`` (the kernels' safeguarded Halley solve, default) or ``"brentq"``
        (reference for tests and the benchmark baseline).
    """

    def __init__(self, params: TetherParameters | None = None, arc_solver: str = "newton") -> None:
        if arc_solver not in ("newton", "brentq"):
            raise ValueError(f"arc_solver must be 'newton' or 'brentq', got {arc_solver!r}")
        self.params = params if params is not None else TetherParameters()
        self.arc_solver = arc_solver
        self.constants = model_constants(self.params)
        c = self.constants
        self._r0 = c.orbit_radius_m
        self._gm = c.gm_m3_s2
        self._omega = c.omega_rad_s
        self._omega2 = self._omega**2
        self._b0 = c.field_tesla
        self._b0_omega = c.b0_omega
        self._quadratic = c.quadratic
        self._length = c.length_m
        self._stiffness = c.stiffness_n
        self._mass = c.mass_kg
        self._alpha_guess = math.pi

    @property
    def orbital_rate_rad_s(self) -> float:
        return self._omega

    @property
    def inherent_resistance_ohm(self) -> float:
        return self.params.inherent_resistance_ohm

    @property
    def alpha_guess_rad(self) -> float:
        """The arc warm start: the half-angle of the latest solve (pi before the first)."""
        return self._alpha_guess

    @alpha_guess_rad.setter
    def alpha_guess_rad(self, value: float) -> None:
        self._alpha_guess = value

    def emf(self, x_m: float, y_m: float) -> float:
        """EMF across the tether (V): B0 w (R0 x_A + (1/2) |p_AB|^2), Eq. (14)."""
        return kernels.emf_v(self.constants, x_m, y_m)

    def error(self, status: int, x_m: float, y_m: float, res_total_ohm: float,
              detail: float = math.nan) -> TetherModelError:
        """The typed error of a kernel ``status`` (:func:`model_error`)."""
        return model_error(self.params, status, x_m, y_m, res_total_ohm, detail)

    def accelerations(self, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                      res_total_ohm: float) -> tuple[float, float]:
        """(x_A_ddot, y_A_ddot) in m/s^2 from Eqs. (30)-(31).

        Raises
        ------
        TetherModelError
            Where the model has no valid solution (straight tether, zero current, ...).
        """
        if self.arc_solver == "brentq":
            return self._accelerations_brentq(x_m, y_m, x_dot_m_s, y_dot_m_s, res_total_ohm)
        ax, ay, alpha, status = kernels.accelerations(self.constants, x_m, y_m, x_dot_m_s, y_dot_m_s,
                                                      res_total_ohm, self._alpha_guess)
        if status != kernels.OK:
            raise self.error(status, x_m, y_m, res_total_ohm)
        self._alpha_guess = alpha
        return ax, ay

    def _accelerations_brentq(self, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                              res_total_ohm: float) -> tuple[float, float]:
        """Eqs. (30)-(31) with the independent brentq arc solve (the reference integrator's)."""
        _, _, sign, load, status = kernels.tether_load(self.constants, x_m, y_m, res_total_ohm)
        if status != kernels.OK:
            raise self.error(status, x_m, y_m, res_total_ohm)
        alpha = solve_arc_alpha_brentq(math.sqrt(x_m * x_m + y_m * y_m), load, self._length,
                                       self._stiffness, self.params.max_tension_n)
        tension = arc_from_alpha(alpha, load, self._length, self._stiffness).tension_n
        return kernels.arc_accelerations(self.constants, x_m, y_m, x_dot_m_s, y_dot_m_s, sign,
                                         math.sin(alpha), math.cos(alpha), tension)

    def derivative(self, state: tuple[float, float, float, float] | list[float],
                   res_total_ohm: float) -> tuple[float, float, float, float]:
        """dZ/dt for Z = [x, x_dot, y, y_dot], Eq. (28)."""
        x, xd, y, yd = state
        ax, ay = self.accelerations(x, y, xd, yd, res_total_ohm)
        return (xd, ax, yd, ay)

    def evaluate(self, x_m: float, y_m: float, x_dot_m_s: float, y_dot_m_s: float,
                 res_total_ohm: float) -> TetherEvaluation:
        """All model quantities at one state (validates that every input is finite)."""
        for name, value in (("x_m", x_m), ("y_m", y_m), ("x_dot_m_s", x_dot_m_s),
                            ("y_dot_m_s", y_dot_m_s), ("res_total_ohm", res_total_ohm)):
            if not math.isfinite(value):
                raise NonFiniteStateError(f"{name} = {value!r} is not finite")
        guess = self._alpha_guess
        emf, current, sign, alpha, sin_a, cos_a, tension, status = kernels.tether_arc(
            self.constants, x_m, y_m, res_total_ohm, guess, *kernels.guess_sin_cos(guess))
        if status != kernels.OK:
            raise self.error(status, x_m, y_m, res_total_ohm)
        self._alpha_guess = alpha
        ax, ay = kernels.arc_accelerations(self.constants, x_m, y_m, x_dot_m_s, y_dot_m_s, sign,
                                           sin_a, cos_a, tension)
        return TetherEvaluation(emf, current, alpha, tension, 1.0 + tension / self._stiffness,
                                tension / (abs(current) * self._b0), ax, ay)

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
