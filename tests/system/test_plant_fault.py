"""A model fault in the plant: reported in TetherState status and as an ERROR on /diagnostics;
the node keeps running, publishes no NaN and no further state."""

from __future__ import annotations

import math
import time

from edt_interfaces.msg import ActuatorState, TetherState
from edt_tether.model.equilibria import equilibrium_in_quadrant
from system_harness import START_TIMEOUT_S, stand_in_for_plant_peers, wait_until

#: Moves A from the 10 ohm equilibrium (-1160, -3597) m to (-1160, -5097) m: 5227 m from B, more
#: than the 5000 m tether can reach as an arc.
OFFSET_Y_M = -1500.0
_FLOATS = ("x_m", "y_m", "x_dot_m_s", "y_dot_m_s", "tension_n", "current_a", "emf_v", "alpha_rad",
           "radius_of_curvature_m", "res_total_ohm", "res_u_ohm")


def test_plant_reports_a_straight_tether_and_stops_stepping_alive(ros) -> None:
    probe = ros.probe()
    states, actuator = stand_in_for_plant_peers(probe)
    diagnostics = probe.watch_diagnostics()
    plant = ros.processes.start_node("plant_node", extra=(
        "-p", f"initial_offset_m:=[0.0, {OFFSET_Y_M}]", "-p", "duration_s:=100.0",
        "-p", "diagnostics_period_s:=0.05"))
    wait_until(lambda: len(states) >= 1, START_TIMEOUT_S, "the plant's state 0", ros.processes)
    state = states[0]
    assert state.status == TetherState.STATUS_FAULT
    assert state.status_message.startswith("StraightTetherError: chord 5227.25 m of a 5000 m tether")
    assert all(math.isfinite(getattr(state, name)) for name in _FLOATS)
    start = equilibrium_in_quadrant(10.0, 3)
    assert (state.x_m, state.y_m) == (start.x_m, start.y_m + OFFSET_Y_M)

    actuator.publish(ActuatorState(res_u_commanded_ohm=10.0, res_u_applied_ohm=10.0, step=0))
    wait_until(lambda: diagnostics.get("plant_node", {}).get("phase") == "failed", 20.0,
               "the plant's failure on /diagnostics", ros.processes)
    status = diagnostics["plant_node"]
    assert status["level"] == "2"  # ERROR
    assert status["message"].startswith("plant at t = 0 s: StraightTetherError: chord 5227.25 m")
    time.sleep(0.5)  # a second state would come within one loop turn; none may
    assert len(states) == 1
    assert plant.alive
