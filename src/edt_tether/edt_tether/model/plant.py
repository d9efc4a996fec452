"""The plant: Eq. (28) integrated over one control period with the resistance held.

Classic fourth-order Runge-Kutta with a fixed number of substeps per period. The motion's
time scales are the orbital period (6.7e3 s) and the closed-loop poles (>= 200 s), so 5 s
substeps keep the local error far below a millimetre; the tests and the benchmark check the
result against scipy's DOP853 at rtol 1e-9 with a brentq arc solve.
"""

from __future__ import annotations

import math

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

        The state is only replaced when the whole period succeeded: on a model error the
        plant keeps the last good state and the exception propagates.
        """
        steps = max(1, math.ceil(duration_s / self.substep_s - 1e-9))
        h = duration_s / steps
        half = 0.5 * h
        accel = self.model.accelerations
        x, xd, y, yd = self.state
        for _ in range(steps):
            a1x, a1y = accel(x, y, xd, yd, res_total_ohm)
            v2x, v2y = xd + half * a1x, yd + half * a1y
            a2x, a2y = accel(x + half * xd, y + half * yd, v2x, v2y, res_total_ohm)
            v3x, v3y = xd + half * a2x, yd + half * a2y
            a3x, a3y = accel(x + half * v2x, y + half * v2y, v3x, v3y, res_total_ohm)
            v4x, v4y = xd + h * a3x, yd + h * a3y
            a4x, a4y = accel(x + h * v3x, y + h * v3y, v4x, v4y, res_total_ohm)
            x += h * (xd + 2.0 * v2x + 2.0 * v3x + v4x) / 6.0
            y += h * (yd + 2.0 * v2y + 2.0 * v3y + v4y) / 6.0
            xd += h * (a1x + 2.0 * a2x + 2.0 * a3x + a4x) / 6.0
            yd += h * (a1y + 2.0 * a2y + 2.0 * a3y + a4y) / 6.0
        if not all(math.isfinite(v) for v in (x, xd, y, yd)):
            raise NonFiniteStateError("integration produced a non-finite state")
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
