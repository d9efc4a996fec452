"""Feedback linearization of the x_A dynamics with the control resistor (Sec. V).

The law imposes x_A_ddot = v (Eq. 32) by choosing the tension that Eq. (30) needs, which is
Eq. (33) written for T = R_t B0 |I|:

.. math:: T = \\frac{m_A r_A\\,[-v + (R_0 + x_A)\\omega^2 + 2\\dot y_A\\omega - GM(R_0+x_A)/R_A^3]}
               {x_A\\cos\\alpha - y_A\\sin\\alpha\\,\\mathrm{sgn}(I)}

alpha, R_t and sgn(I) depend on Res, so Eq. (33) is implicit. It is solved exactly here:
sgn(I) = sgn(EMF) does not depend on Res > 0; alpha depends on Res only through the stretch
||r'|| = 1 + T/EA (Eq. 21: d = ||r'|| L sin(alpha)/alpha), so a fixed-point iteration on T
converges to round-off in two or three passes. Then |I| = 2 alpha T / (||r'|| L B0)
(Eqs. 11, 20) and Res = |EMF| / |I|.

The paper's own variant ("previous-step value") evaluates alpha and R_t with the previous
resistance instead; select it with ``implicit=False``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from edt_tether.control.base import ControlMode, ControlOutput
from edt_tether.control.reference import ReferencePoint
from edt_tether.model.arc import inverse_sinc
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError

#: Default gains: double pole of the x_A error dynamics at -5e-3 1/s (the paper gives none).
DEFAULT_K1_PER_S = 1.0e-2
DEFAULT_K2_PER_S2 = 2.5e-5
#: Res_u commanded when the law needs a tension the resistor cannot make (T <= 0): the
#: largest resistance, i.e. the least tether force.
OPEN_CIRCUIT_RES_U_OHM = 1.0e6
_FIXED_POINT_TOLERANCE = 1.0e-15


class FeedbackLinearizationController:
    """Eqs. (32)-(33) tracking ``reference(t)``.

    Parameters
    ----------
    model : the tether model (its parameters give m_A, R0, L, EA, B0, w).
    reference : callable t -> ReferencePoint (x_Ad, x_Ad_dot, x_Ad_ddot).
    k1_per_s, k2_per_s2 : gains K1, K2 of Eq. (32); both > 0 for stable x_A error dynamics.
    implicit : solve Eq. (33) exactly (default) or use the previous step's alpha and R_t.
    initial_res_u_ohm : the "previous" resistance for the first step of the explicit variant.
    """

    def __init__(self, model: TetherModel, reference: Callable[[float], ReferencePoint],
                 k1_per_s: float = DEFAULT_K1_PER_S, k2_per_s2: float = DEFAULT_K2_PER_S2,
                 implicit: bool = True, initial_res_u_ohm: float = 0.0) -> None:
        for name, value in (("k1_per_s", k1_per_s), ("k2_per_s2", k2_per_s2)):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f"{name} = {value!r} must be finite and > 0")
        self.model = model
        self.reference = reference
        self.k1_per_s = k1_per_s
        self.k2_per_s2 = k2_per_s2
        self.implicit = implicit
        self.previous_res_u_ohm = initial_res_u_ohm
        p = model.params
        self._r0, self._gm, self._omega = p.orbit_radius_m, p.gm_m3_s2, p.orbital_rate_rad_s
        self._mass, self._length, self._stiffness = (p.subsatellite_mass_kg, p.tether_length_m,
                                                     p.axial_stiffness_n)
        self._b0, self._res_i = p.field_tesla, p.inherent_resistance_ohm

    def required_load(self, time_s: float, state: Sequence[float]) -> tuple[float, float, ReferencePoint]:
        """(tension T of Eq. 33 in N, current |I| in A that makes it, reference point).

        T <= 0 means the law asks for a push the tether cannot give (no authority); the
        current is then 0.
        """
        x, x_dot, y, y_dot = state
        ref = self.reference(time_s)
        v = ref.x_ddot_m_s2 - self.k1_per_s * (x_dot - ref.x_dot_m_s) - self.k2_per_s2 * (x - ref.x_m)
        radial = self._r0 + x
        radius2 = radial * radial + y * y
        chord = math.hypot(x, y)
        drive = (-v + radial * self._omega**2 + 2.0 * y_dot * self._omega
                 - self._gm * radial / (radius2 * math.sqrt(radius2)))
        sign = 1.0 if self.model.emf(x, y) > 0.0 else -1.0

        def tension_for(alpha: float) -> float:
            return self._mass * chord * drive / (x * math.cos(alpha) - y * math.sin(alpha) * sign)

        if not self.implicit:
            previous = self.model.evaluate(x, y, x_dot, y_dot,
                                           max(self.previous_res_u_ohm, 0.0) + self._res_i)
            tension = tension_for(previous.alpha_rad)
            return tension, max(tension, 0.0) / (previous.radius_m * self._b0), ref
        tension, alpha, stretch = 0.0, math.pi, 1.0
        for _ in range(20):
            alpha = inverse_sinc(chord / (stretch * self._length), alpha)
            new_tension = tension_for(alpha)
            stretch = 1.0 + max(new_tension, 0.0) / self._stiffness
            converged = abs(new_tension - tension) <= _FIXED_POINT_TOLERANCE * abs(new_tension)
            tension = new_tension
            if converged:
                break
        return tension, 2.0 * alpha * max(tension, 0.0) / (stretch * self._length * self._b0), ref

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        """Res_u realising Eq. (32) at this state, or the open-circuit value if T <= 0.

        Raises
        ------
        StraightTetherError
            If the tether at this state is straight (no arc solution).
        """
        x, _, y, _ = state
        tension, current, ref = self.required_load(time_s, state)
        if not (tension > 0.0 and current > 0.0):
            return ControlOutput(OPEN_CIRCUIT_RES_U_OHM, ControlMode.FEEDBACK_LINEARIZATION,
                                 ref.x_m, ref.x_dot_m_s, authority=False)
        res_u = abs(self.model.emf(x, y)) / current - self._res_i
        self.previous_res_u_ohm = res_u
        return ControlOutput(res_u, ControlMode.FEEDBACK_LINEARIZATION, ref.x_m, ref.x_dot_m_s)
