"""Feedback linearization of the x_A dynamics with the control resistor (Sec. V).

The law imposes x_A_ddot = v (Eq. 32) by choosing the tension that Eq. (30) needs, which is
Eq. (33) written for T = R_t B0 |I|:

.. math:: T = \\frac{m_A r_A\\,[-v + (R_0 + x_A)\\omega^2 + 2\\dot y_A\\omega - GM(R_0+x_A)/R_A^3]}
               {x_A\\cos\\alpha - y_A\\sin\\alpha\\,\\mathrm{sgn}(I)}

alpha, R_t and sgn(I) depend on Res, so Eq. (33) is implicit. It is solved exactly
(:func:`edt_tether.model.kernels.fl_required_load`): sgn(I) = sgn(EMF) does not depend on
Res > 0; alpha depends on Res only through the stretch ||r'|| = 1 + T/EA (Eq. 21:
d = ||r'|| L sin(alpha)/alpha), so a fixed-point iteration on T converges to round-off in two
or three passes. Then |I| = 2 alpha T / (||r'|| L B0) (Eqs. 11, 20) and Res = |EMF| / |I|.

The paper's own variant ("previous-step value") evaluates alpha and R_t with the previous
resistance instead; select it with ``implicit=False``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from edt_tether.control.base import ControlOutput, control_output
from edt_tether.control.reference import QuinticReference, ReferencePoint
from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import ParameterError

#: Default gains: double pole of the x_A error dynamics at -5e-3 1/s (the paper gives none).
DEFAULT_K1_PER_S = 1.0e-2
DEFAULT_K2_PER_S2 = 2.5e-5
OPEN_CIRCUIT_RES_U_OHM = kernels.OPEN_CIRCUIT_RES_U_OHM


class FeedbackLinearizationController:
    """Eqs. (32)-(33) tracking ``reference(t)``.

    Parameters
    ----------
    model : the tether model (its parameters give m_A, R0, L, EA, B0, w).
    reference : callable t -> ReferencePoint (x_Ad, x_Ad_dot, x_Ad_ddot).
    k1_per_s, k2_per_s2 : gains K1, K2 of Eq. (32); both > 0 for stable x_A error dynamics.
    implicit : solve Eq. (33) exactly (default) or use the previous step's alpha and R_t.
    initial_res_u_ohm : the "previous" resistance for the first step of the explicit variant.
    max_current_a : the plasma contactor's current limit |I| <= I_max (default: none).
    """

    def __init__(self, model: TetherModel, reference: Callable[[float], ReferencePoint],
                 k1_per_s: float = DEFAULT_K1_PER_S, k2_per_s2: float = DEFAULT_K2_PER_S2,
                 implicit: bool = True, initial_res_u_ohm: float = 0.0,
                 max_current_a: float = math.inf) -> None:
        for name, value in (("k1_per_s", k1_per_s), ("k2_per_s2", k2_per_s2)):
            if not (math.isfinite(value) and value > 0.0):
                raise ParameterError(f"{name} = {value!r} must be finite and > 0")
        if not max_current_a > 0.0:
            raise ParameterError(f"max_current_a = {max_current_a!r} must be > 0 (inf: no limit)")
        self.model = model
        self.reference = reference
        self.k1_per_s = k1_per_s
        self.k2_per_s2 = k2_per_s2
        self.implicit = implicit
        # the kernels' own shapes (quintic, cubic) run in campaigns too; any other callable only here
        known = isinstance(reference, QuinticReference)
        self.law = kernels.LawSettings(
            kernels.LAW_FL, 0.0, 0.0, 0.0, 0.0, math.nan, math.nan, math.nan,
            reference.start_m if known else math.nan, reference.end_m if known else math.nan,
            reference.duration_s if known else math.nan, reference.start_time_s if known else math.nan,
            k1_per_s, k2_per_s2, bool(implicit), math.inf, max_current_a,
            reference_shape=reference.shape if known else kernels.REFERENCE_QUINTIC)
        self.state = kernels.LawState(initial_res_u_ohm, math.pi, math.nan, 0)

    @property
    def previous_res_u_ohm(self) -> float:
        """The resistance at which the explicit variant evaluates alpha and R_t."""
        return self.state.previous_res_u_ohm

    @previous_res_u_ohm.setter
    def previous_res_u_ohm(self, value: float) -> None:
        self.state = self.state._replace(previous_res_u_ohm=float(value))

    def _point(self, time_s: float) -> ReferencePoint:
        return self.reference(time_s)

    def required_load(self, time_s: float, state: Sequence[float]) -> tuple[float, float, ReferencePoint]:
        """(tension T of Eq. 33 in N, current |I| in A that makes it, reference point).

        T <= 0 means the law asks for a push the tether cannot give (no authority); the
        current is then 0.

        Raises
        ------
        TetherModelError
            If the tether at this state has no arc solution.
        """
        x, x_dot, y, y_dot = state
        ref = self._point(time_s)
        tension, current, _, status, detail = kernels.fl_required_load(
            self.model.constants, self.law, self.state, ref.x_m, ref.x_dot_m_s, ref.x_ddot_m_s2,
            x, x_dot, y, y_dot)
        if status != kernels.OK:
            raise self.model.error(status, x, y, detail, detail)
        return tension, current, ref

    def command(self, time_s: float, state: Sequence[float]) -> ControlOutput:
        """Res_u realising Eq. (32) at this state, or the open-circuit value if T <= 0.

        Raises
        ------
        TetherModelError
            If the tether at this state has no arc solution (straight tether, ...).
        """
        x, x_dot, y, y_dot = state
        ref = self._point(time_s)
        out, self.state = kernels.fl_command(self.model.constants, self.law, self.state, ref.x_m,
                                             ref.x_dot_m_s, ref.x_ddot_m_s2, x, x_dot, y, y_dot)
        if out.status != kernels.OK:
            raise self.model.error(out.status, x, y, out.detail, out.detail)
        return control_output(out)
