"""The plant: Eq. (28) integrated over one control period with the resistance held.

Classic fourth-order Runge-Kutta with a fixed number of substeps per period
(:func:`edt_tether.model.kernels.rk4_advance`). The motion's
time scales are the orbital period (6.7e3 s) and the closed-loop poles (>= 200 s), so 5 s
substeps keep the local error far below a millimetre; the tests and the benchmark check the
result against scipy's DOP853 at rtol 1e-9 with a brentq arc solve.
"""

from __future__ import annotations

import math

from edt_tether.model import kernels
from edt_tether.model.dynamics import TetherModel
from edt_tether.model.errors import NonFiniteStateError, ParameterError

State = tuple[float, float, float, float]


class TetherPlant:
    """Holds Z = [x, x_dot, y, y_dot] (m, m/s) and advances it under a held resistance."""

    def __init__(self, model: TetherModel, initial_state: State, substep_s: float = 5.0) -> None:
        if not (math.isfinite(substep_s) and substep_s > 0.0):
            raise ParameterError(f"substep_s = {substep_s!r} must be > 0")
        if len(initial_state) != 4 or not all(math.isfinite(v) for v in initial_state):
            raise NonFiniteStateError(f"initial state {initial_state!r} must be 4 finite numbers")
        self.model = model
        self.state: State = tuple(float(v) for v in initial_state)
        self.substep_s = substep_s

    def advance(self, res_total_ohm: float, duration_s: float) -> State:
        """Integrate for ``duration_s`` with ``res_total_ohm`` held; returns the new state.

        :func:`edt_tether.model.kernels.rk4_advance`. The state is only replaced when the
        whole period succeeded: on a model error the plant keeps the last good state and the
        exception propagates.
        """
        model = self.model
        x, xd, y, yd = self.state
        x, xd, y, yd, alpha, status, fail_x, fail_y = kernels.rk4_advance(
            model.constants, x, xd, y, yd, res_total_ohm, duration_s, self.substep_s, model.alpha_guess_rad)
        model.alpha_guess_rad = alpha
        if status != kernels.OK:
            raise model.error(status, fail_x, fail_y, res_total_ohm)
        self.state = (x, xd, y, yd)
        return self.state


class ReferencePlant(TetherPlant):
    """Straightforward baseline: scipy ``solve_ivp`` (DOP853, rtol 1e-9) over each period,
    with a brentq arc solve inside the right-hand side. Slow; for tests and benchmarks."""

    def __init__(self, model: TetherModel, initial_state: State, rtol: float = 1.0e-9,
                 atol: float = 1.0e-9) -> None:
        reference_model = TetherModel(model.params, arc_solver="brentq")
        super().__init__(reference_model, initial_state)
        self.rtol = rtol
        self.atol = atol

    def advance(self, res_total_ohm: float, duration_s: float) -> State:
        from scipy.integrate import solve_ivp

        solution = solve_ivp(lambda _t, z: self.model.derivative(z, res_total_ohm),
                             (0.0, duration_s), self.state, method="DOP853", rtol=self.rtol,
                             atol=self.atol)
        if not solution.success:
            raise NonFiniteStateError(f"solve_ivp failed: {solution.message}")
        self.state = tuple(float(v) for v in solution.y[:, -1])
        return self.state
