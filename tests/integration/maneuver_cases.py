"""The paper's maneuvers and the documented tolerances, shared by the integration tests."""

from __future__ import annotations

import math
from typing import Any

from edt_tether.scenario import Scenario

#: Paper, Appendix: Res_i = resistivity L / area of a 1 mm radius aluminium wire.
RES_I_OHM = 27.4e-9 * 5000.0 / (math.pi * 1.0e-6)
#: docs/control.md, "converged": |x_A - x_A*| <= 1 m at the end, |y_A - y_A*| <= 1000 m after
#: the maneuver.
CONVERGENCE_X_TOLERANCE_M = 1.0
CONVERGENCE_Y_BOUND_M = 1000.0
SETTLE_S = 30000.0

#: Sec. V: Fig. 8 (10 -> 50 ohm, quadrant 3, 30,000 s), Fig. 9 (the same in 12,000 s), Fig. 10
#: (10 -> 300 ohm, quadrant 4, 30,000 s); each followed by a 30,000 s settle window.
PAPER_FL_MANEUVERS: dict[str, dict[str, Any]] = {
    "fig8": dict(from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=3, maneuver_time_s=30000.0),
    "fig9": dict(from_res_u_ohm=10.0, to_res_u_ohm=50.0, quadrant=3, maneuver_time_s=12000.0),
    "fig10": dict(from_res_u_ohm=10.0, to_res_u_ohm=300.0, quadrant=4, maneuver_time_s=30000.0),
}


def maneuver_scenario(name: str, **changes: Any) -> Scenario:
    values: dict[str, Any] = dict(controller="fl", **PAPER_FL_MANEUVERS[name])
    values["duration_s"] = values["maneuver_time_s"] + SETTLE_S
    values.update(changes)
    return Scenario(**values)
